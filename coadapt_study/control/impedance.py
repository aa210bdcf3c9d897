"""Operational-space impedance control, eqs. 1-7 of the paper, computed with Pinocchio.

For the tool tip (position in m, orientation on SO(3)):

- eq. 3  ``Lambda = (J M^-1 J^T)^-1`` (kg), damped near singularities (below)
- eq. 4  ``eta = Lambda (J M^-1 C q_dot - J_dot q_dot)`` (N)
- eq. 2  ``F_tsk = Lambda (x_ddot_ref + K_p e + K_d e_dot) + eta`` (N, N m), with ``e = x_ref - x``
         (position error in m, orientation error ``log(R_ref R^T)`` in rad, both in world axes) and
         ``e_dot = x_dot_ref - x_dot`` from the tip twist ``J q_dot``
- the external command ``F_ext`` (this is where F_AI and F_human enter) is added:
         ``F_cmd = F_tsk + F_ext``
- eq. 1  ``tau_tsk = J^T F_cmd``;  eq. 5  ``tau = tau_tsk + g + N_p tau_nl``
- eq. 6  ``N_p = 1 - J^T Lambda J M^-1`` (dynamically consistent; applied as
         ``tau_nl - J^T Lambda (J M^-1 tau_nl)``, never formed as a matrix)
- eq. 7  ``tau_nl = -k1 M^-1 W tau_tsk - k2 q_dot + k3 grad xi - k4 grad J_lim - k5 grad J_elbow``
         with ``W = diag(1 / tau_max_i^2)``; ``xi = sqrt(det(J J^T))`` (manipulability, maximised);
         ``J_lim = sum_i ((q_i - qmid_i) / (qmax_i - qmin_i))^2`` (joint-limit avoidance);
         ``J_elbow = 0.5 min(0, z_elbow - h_min)^2`` (penalises the elbow below ``h_min``).
         The paper prints ``-k1 M^-1 diag(W tau_tsk - k2 q_dot)``, which as typeset would feed joint
         velocity back positively; we implement the stated intent, minimising task torque and joint
         velocity, with the velocity term as a plain joint damping (N m s/rad).

Stiffness and damping: ``K_p = diag(kx, ky, kz, kr, kr, kr)`` in 1/s^2 (it is multiplied by Lambda,
so the physical stiffness along z is ``Lambda_zz * kz`` in N/m). Damping for a critically damped
(``zeta = 1``) unit-mass error dynamics ``e_ddot + K_d e_dot + K_p e = 0``:
``K_d,i = 2 zeta sqrt(K_p,i)`` in 1/s.

Singularities: with ``xi < xi_0`` (``manipulability_threshold``) the inverse of eq. 3 is damped,
``Lambda = (J M^-1 J^T + lambda^2 1)^-1`` with ``lambda^2 = lambda_max^2 (1 - (xi/xi_0)^2)`` (1/kg):
never a crash or NaN. The position and orientation errors are bounded in norm before use, so a far
reference cannot demand an unbounded force. Joint torques respect the Panda's limits: when any
joint would exceed its limit, the non-gravity part ``tau - g`` is scaled down uniformly until every
joint is within its limit (the torque's direction is kept; clipping joints one by one distorts it and
made the arm whirl under a 2000 N command), and every tick reports which joints saturated and the
scale. A non-finite torque or a joint speed above the protocol's bound
raises :class:`~coadapt_study.errors.SimulationDivergedError`.

Computation: per tick Pinocchio's ``crba``, ``nonLinearEffects`` and ``computeGeneralizedGravity``
evaluate M, C q_dot + g, g, the joint placements and the WORLD Jacobian; one compiled kernel
(:mod:`coadapt_study.control.kernel.tick`) derives J_dot and the kinematic Hessian from the Jacobian's
columns (exact Lie-bracket identities), applies M^-1 through Cholesky solves and evaluates every term
above. :mod:`coadapt_study.control.impedance_reference` computes the same tick in numpy from
Pinocchio's own M^-1, J_dot and Hessian routines; the tests hold the two equal to 1e-9.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coadapt_study.control.dynamics import RobotDynamics
from coadapt_study.control.kernel import layouts as kl
from coadapt_study.control.kernel import tick as kn
from coadapt_study.control.references import ReferenceSample, TaskTrajectory
from coadapt_study.errors import SimulationDivergedError
from coadapt_study.protocol.control import ControllerConfig

_WORLD_CONVENTION = pin.Convention.WORLD  # crba then also fills data.oMi and the WORLD Jacobian data.J


class TickResult(NamedTuple):
    """One controller tick. The arrays are the controller's buffers: copy them to keep them."""

    tau: np.ndarray  # applied joint torque (after saturation), N m
    F_tsk: np.ndarray  # eq. 2 wrench (before F_ext), N / N m
    F_cmd: np.ndarray  # F_tsk + F_ext, N / N m
    saturated: np.ndarray  # per joint, 1.0 where |tau| was clipped this tick (else 0.0)
    n_saturated: int  # number of clipped joints
    manipulability: float  # xi = sqrt(det(J J^T))
    singular_damping: float  # lambda^2 applied to eq. 3 (0 away from singularities)
    saturation_scale: float  # factor applied to tau - g to respect the limits (1.0 = none)


def critical_damping(stiffness: np.ndarray, damping_ratio: float = 1.0) -> np.ndarray:
    """K_d = 2 zeta sqrt(K_p) (1/s) for stiffness K_p in 1/s^2."""
    return 2.0 * damping_ratio * np.sqrt(stiffness)


def _address(arr: np.ndarray, shape: tuple[int, ...], what: str) -> int:
    """Address of a float64 array the kernel reads through a raw pointer (see ``kernel.tick``).

    Vectors must be contiguous, matrices column-major (Eigen's order, as Pinocchio hands them out).
    """
    ok = arr.dtype == np.float64 and arr.shape == shape
    ok = ok and (arr.flags.c_contiguous if len(shape) == 1 else arr.flags.f_contiguous)
    if not ok:
        order = "contiguous" if len(shape) == 1 else "column-major"
        raise ValueError(
            f"{what}: expected a {order} float64 array of shape {shape}, got {arr.dtype} {arr.shape} "
            f"(flags C={arr.flags.c_contiguous} F={arr.flags.f_contiguous})"
        )
    return int(arr.ctypes.data)


class _Param:
    """A scalar gain or limit stored only in the controller's packed ``cfg_vec`` (at ``C_PARAMS + index``),
    the vector the compiled kernel reads: reading and setting the attribute go through it."""

    def __init__(self, index: int) -> None:
        self.index = kl.C_PARAMS + index

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: OperationalSpaceImpedance | None, owner: type | None = None) -> float:
        if obj is None:
            return self  # type: ignore[return-value]  # the descriptor itself, on the class
        return float(obj.cfg_vec[self.index])

    def __set__(self, obj: OperationalSpaceImpedance, value: float) -> None:
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"controller {self.name} must be finite, got {value}")
        obj.cfg_vec[self.index] = value


class _Joints:
    """A per-joint vector stored only in the packed ``cfg_vec`` (at ``start``): a read-only view of it."""

    def __init__(self, start: int) -> None:
        self.start = start

    def __get__(self, obj: OperationalSpaceImpedance | None, owner: type | None = None) -> np.ndarray:
        if obj is None:
            return self  # type: ignore[return-value]
        view = obj.cfg_vec[self.start : self.start + obj.dyn.nv]
        view.flags.writeable = False
        return view


_TAU_MAX = _Joints(kl.C_TAUMAX)


class OperationalSpaceImpedance:
    """The paper's controller. Call :meth:`set_stiffness` when the agent changes K_p, then :meth:`torque`.

    Two ways to run a tick:

    - :meth:`torque` ``(q, v, ref, F_ext)``: any state and reference; returns a :class:`TickResult`.
    - the bound hot path: :meth:`bind` the plant's state, command and torque arrays once,
      :meth:`set_trajectory` per episode, then :meth:`tick` ``(t)`` per physics step. It evaluates the
      task reference at ``t`` inside the compiled kernel and writes tau straight into the plant's
      applied-force buffer (this is what ``coadapt bench control`` times).

    The gains and limits (``k1`` ... ``k5``, ``elbow_min``, ``xi0``, ``lam2_max``, ``e_pos_max``,
    ``e_rot_max``, ``v2_max``, ``tau_max``) have one home, the packed ``cfg_vec`` the kernel reads, so
    setting one changes the next tick of both the kernel and the numpy reference.
    """

    k1 = _Param(kl.P_K1)  #: eq. 7 task-torque minimisation gain
    k2 = _Param(kl.P_K2)  #: eq. 7 joint damping (N m s/rad)
    k3 = _Param(kl.P_K3)  #: eq. 7 manipulability-gradient gain
    k4 = _Param(kl.P_K4)  #: eq. 7 joint-limit avoidance gain (N m)
    k5 = _Param(kl.P_K5)  #: eq. 7 elbow-height gain (N/m)
    elbow_min = _Param(kl.P_ELBOW_MIN)  #: elbow height below which the k5 term acts (m)
    xi0 = _Param(kl.P_XI0)  #: manipulability below which eq. 3 is damped
    lam2_max = _Param(kl.P_LAM2MAX)  #: largest singular damping lambda^2 (1/kg)
    e_pos_max = _Param(kl.P_EPOS)  #: bound on the position error's norm (m)
    e_rot_max = _Param(kl.P_EROT)  #: bound on the orientation error's norm (rad)
    v2_max = _Param(kl.P_V2MAX)  #: squared joint-speed norm above which the state diverged (rad^2/s^2)
    W = _Joints(kl.C_W)  #: eq. 7 weights diag(1 / tau_max^2) (1/(N m)^2), derived from ``tau_max``
    q_mid = _Joints(kl.C_QMID)  #: joint-range mid points (rad)
    q_range2 = _Joints(kl.C_QRANGE2)  #: squared joint ranges (rad^2)

    def __init__(
        self,
        dynamics: RobotDynamics,
        config: ControllerConfig,
        torque_limits_nm: tuple[float, ...] | np.ndarray,
    ) -> None:
        self.dyn = dynamics
        self.cfg = config
        n = dynamics.nv
        ns = config.null_space
        # the static configuration and the outputs live in two packed vectors the compiled kernel reads;
        # every gain and limit below is stored there only (the class attributes ``_Param``/``_Joints``
        # read and write it), so setting e.g. ``ctl.k3`` changes the kernel's torque and numpy's alike
        self.cfg_vec = np.zeros(kl.N_CFG)
        cv = self.cfg_vec
        self.Kp = cv[kl.C_KP : kl.C_KP + 6]
        self.Kd = cv[kl.C_KD : kl.C_KD + 6]
        self.tau_max = torque_limits_nm  # also sets W
        cv[kl.C_QMID : kl.C_QMID + n] = 0.5 * (dynamics.q_lower + dynamics.q_upper)
        cv[kl.C_QRANGE2 : kl.C_QRANGE2 + n] = (dynamics.q_upper - dynamics.q_lower) ** 2
        #: extra null-space torque (N m) added to tau_nl: a seam for experiments and tests
        self.tau_nl_extra = cv[kl.C_TAUEXTRA : kl.C_TAUEXTRA + n]
        self.k1, self.k2, self.k3, self.k4, self.k5 = ns.k1, ns.k2, ns.k3, ns.k4, ns.k5
        self.elbow_min = ns.elbow_min_height_m
        self.xi0 = config.manipulability_threshold
        self.lam2_max = config.max_damping**2
        self.e_pos_max = config.max_position_error_m
        self.e_rot_max = config.max_orientation_error_rad
        self.v2_max = config.divergence_joint_speed_rad_s**2
        prm = cv[kl.C_PARAMS : kl.C_PARAMS + kl.N_PARAMS]
        model = dynamics.model
        tip = model.frames[dynamics.tip_id]
        elbow = model.frames[dynamics.elbow_id]
        if tip.parentJoint != dynamics.flange_joint_id:
            raise ValueError(f"the tip frame must hang on the flange joint, not joint {tip.parentJoint}")
        cv[kl.C_TIP_T : kl.C_TIP_T + 3] = tip.placement.translation
        cv[kl.C_TIP_R : kl.C_TIP_R + 9] = tip.placement.rotation.reshape(-1)  # row-major
        cv[kl.C_ELBOW_T : kl.C_ELBOW_T + 3] = elbow.placement.translation
        self._elbow_joint = int(elbow.parentJoint)
        # a serial chain: the elbow frame moves with the joints up to its parent (Jacobian columns 0..k-1)
        ej = model.joints[self._elbow_joint]
        prm[kl.P_ELBOW_NV] = ej.idx_v + ej.nv
        self.out = np.zeros(kl.N_OUT)
        o = self.out
        self.tau = o[kl.O_TAU : kl.O_TAU + n]
        self.tau_raw = o[kl.O_TAURAW : kl.O_TAURAW + n]
        self.F_tsk = o[kl.O_FTSK : kl.O_FTSK + 6]
        self.F_cmd = o[kl.O_FCMD : kl.O_FCMD + 6]
        self.e = o[kl.O_E : kl.O_E + 6]
        self.saturated = o[kl.O_SAT : kl.O_SAT + n]  # 1.0 where the joint's torque hit its limit
        self.J_tip = o[kl.O_J : kl.O_J + 6 * n].reshape(6, n)
        self.tip_pos = o[kl.O_TIP : kl.O_TIP + 3]
        self.dJv = o[kl.O_DJV : kl.O_DJV + 6]
        self.tau_nl = o[kl.O_TAUNL : kl.O_TAUNL + n]  # eq. 7, before the projection (N m)
        #: the reference sample the last tick used
        self.reference = ReferenceSample(o[kl.O_REF : kl.O_REF + kl.N_REF])
        s = config.stiffness
        self.set_stiffness(s.x, s.y, s.z)
        self._q = np.zeros(n)
        self._v = np.zeros(n)
        self._F = np.zeros(6)
        self._ws = np.zeros(kl.N_WS)  # the kernel's scratch space
        self._bind_pinocchio()
        self._io_own = self._table(self._q, self._v, self._F, None, kl.REF_GIVEN)
        # until bind(): the controller's own buffers, reference evaluated at t
        self._io_bound = self._table(self._q, self._v, self._F, None, kl.REF_FROM_TRAJECTORY)
        self._bound_q, self._bound_v = self._q, self._v

    def __reduce__(self) -> None:
        """Refused: the address tables point into this process's Pinocchio and MuJoCo buffers, and a
        copy would carry them to memory it does not own."""
        raise TypeError(
            "OperationalSpaceImpedance holds raw addresses of Pinocchio/MuJoCo buffers and cannot be "
            "pickled or copied; build a new controller (or ControlLoop) instead"
        )

    @property
    def tau_max(self) -> np.ndarray:
        """Joint torque limits (N m): a read-only view of the packed configuration; set the attribute to
        change them (W = 1 / tau_max^2 follows)."""
        return _TAU_MAX.__get__(self)

    @tau_max.setter
    def tau_max(self, limits_nm: tuple[float, ...] | np.ndarray) -> None:
        n = self.dyn.nv
        lim = np.asarray(limits_nm, dtype=float)
        if lim.shape != (n,):
            raise ValueError(f"torque_limits_nm must have {n} entries, got {lim.shape}")
        if not (np.isfinite(lim).all() and (lim > 0.0).all()):
            raise ValueError(f"torque_limits_nm must be finite and positive, got {lim}")
        self.cfg_vec[kl.C_TAUMAX : kl.C_TAUMAX + n] = lim
        self.cfg_vec[kl.C_W : kl.C_W + n] = 1.0 / lim**2

    def set_stiffness(self, kx: float, ky: float, kz: float, k_rot: float | None = None) -> None:
        """Set the translational K_p diagonal (1/s^2) and, optionally, the rotational one."""
        kr = self.cfg.stiffness.rotation if k_rot is None else k_rot
        self.Kp[0], self.Kp[1], self.Kp[2] = kx, ky, kz
        self.Kp[3:] = kr
        self.Kd[:] = critical_damping(self.Kp, self.cfg.damping_ratio)

    def set_trajectory(self, trajectory: TaskTrajectory) -> None:
        """The task reference the bound :meth:`tick` evaluates. Its parameters are copied: a later change
        to ``trajectory`` takes effect only through another call (ControlLoop.reset makes one)."""
        self.cfg_vec[kl.C_TRAJ : kl.C_TRAJ + kl.N_TRAJ] = trajectory.params

    def torque(
        self,
        q: np.ndarray,
        v: np.ndarray,
        ref: ReferenceSample,
        F_ext: np.ndarray | None = None,
    ) -> TickResult:
        """Joint torques (N m) for state (q in rad, v in rad/s), a reference and an external wrench.

        ``F_ext`` (N, N m; world axes, +z up) is added to F_tsk before eq. 1.
        """
        self._q[:] = q
        self._v[:] = v
        self._F[:] = 0.0 if F_ext is None else F_ext
        self.reference.packed[:] = ref.packed
        return self.result(self._evaluate(self._io_own, self._q, self._v, 0.0))

    def bind(self, q: np.ndarray, v: np.ndarray, F_ext: np.ndarray, tau_out: np.ndarray) -> None:
        """Bind the arrays the hot path :meth:`tick` reads and writes, by address (kept alive here).

        ``q`` (rad), ``v`` (rad/s): the plant's joint state (7, e.g. views of MuJoCo's qpos/qvel);
        ``F_ext``: the external wrench command (6; N, N m); ``tau_out``: where tau (N m) is written
        each tick as well (e.g. a view of MuJoCo's qfrc_applied).
        """
        self._io_bound = self._table(q, v, F_ext, tau_out, kl.REF_FROM_TRAJECTORY)
        self._bound_q, self._bound_v = q, v
        self._bound_keep = (F_ext, tau_out)  # the arrays behind the table's addresses stay alive

    def tick(self, t: float) -> int:
        """The hot path: one tick on the bound arrays at reference time ``t`` (s) since the episode start.

        Fills the controller's buffers (``tau``, ``F_cmd``, ``reference`` ...) and the bound torque
        destination; returns the number of saturated joints; raises SimulationDivergedError.
        """
        return self._evaluate(self._io_bound, self._bound_q, self._bound_v, t)

    def _evaluate(self, io: np.ndarray, q: np.ndarray, v: np.ndarray, t: float) -> int:
        """Pinocchio's three routines at (q, v), then the kernel on the table ``io`` (which points at
        the same q and v); returns the saturation count, raises SimulationDivergedError."""
        model, data = self._model, self._data
        self._crba(model, data, q, _WORLD_CONVENTION)
        self._nle(model, data, q, v)
        self._grav(model, data, q)
        code = kn.osc_tick(io, t, self.cfg_vec, self.out)
        if code < 0:
            self._raise_diverged(code, q, v)
        return code

    def result(self, n_saturated: int) -> TickResult:
        """The last tick as a :class:`TickResult` (its arrays are the controller's buffers)."""
        o = self.out
        return TickResult(
            self.tau,
            self.F_tsk,
            self.F_cmd,
            self.saturated,
            n_saturated,
            float(o[kl.O_XI]),
            float(o[kl.O_LAM2]),
            float(o[kl.O_SCALE]),
        )

    def _bind_pinocchio(self) -> None:
        """Take the addresses of Pinocchio's ``data`` members once (``data`` is never resized)."""
        dyn = self.dyn
        model, data = dyn.model, dyn.data
        n = model.nv
        q0 = pin.neutral(model)
        pin.crba(model, data, q0, _WORLD_CONVENTION)
        pin.nonLinearEffects(model, data, q0, np.zeros(n))
        pin.computeGeneralizedGravity(model, data, q0)
        self._model, self._data = model, data
        flange, elbow = data.oMi[dyn.flange_joint_id], data.oMi[self._elbow_joint]
        # the views whose addresses the tables hold; they do not own their memory: ``self._data``
        # (and ``self.dyn``) keep Pinocchio's data alive, and its members are never reallocated
        self._pin_arrays = [
            (data.J, (6, n), "pinocchio data.J"),
            (data.M, (n, n), "pinocchio data.M"),
            (data.nle, (n,), "pinocchio data.nle"),
            (data.g, (n,), "pinocchio data.g"),
            (flange.translation, (3,), "pinocchio data.oMi[flange].translation"),
            (flange.rotation, (3, 3), "pinocchio data.oMi[flange].rotation"),
            (elbow.translation, (3,), "pinocchio data.oMi[elbow].translation"),
            (elbow.rotation, (3, 3), "pinocchio data.oMi[elbow].rotation"),
        ]
        self._crba = pin.crba
        self._nle = pin.nonLinearEffects
        self._grav = pin.computeGeneralizedGravity

    def _table(
        self, q: np.ndarray, v: np.ndarray, F_ext: np.ndarray, tau_out: np.ndarray | None, ref_mode: int
    ) -> np.ndarray:
        n = self.dyn.nv
        io = np.zeros(kl.N_IO, dtype=np.int64)
        io[kl.IO_Q] = _address(q, (n,), "q")
        io[kl.IO_V] = _address(v, (n,), "v")
        io[kl.IO_FEXT] = _address(F_ext, (6,), "F_ext")
        io[kl.IO_TAU_DST] = 0 if tau_out is None else _address(tau_out, (n,), "tau_out")
        slots = (
            kl.IO_J,
            kl.IO_M,
            kl.IO_NLE,
            kl.IO_G,
            kl.IO_P_FLANGE,
            kl.IO_R_FLANGE,
            kl.IO_P_ELBOWJ,
            kl.IO_R_ELBOWJ,
        )
        for slot, (arr, shape, what) in zip(slots, self._pin_arrays, strict=True):
            io[slot] = _address(arr, shape, what)
        io[kl.IO_REF_MODE] = ref_mode
        io[kl.IO_WS] = _address(self._ws, (kl.N_WS,), "workspace")
        return io

    def _raise_diverged(self, code: int, q: np.ndarray, v: np.ndarray) -> None:
        if code == kn.DIVERGED_STATE:
            raise SimulationDivergedError(
                f"joint state diverged: |q_dot| = {math.sqrt(float(v @ v)):.3g} rad/s "
                f"(bound {math.sqrt(self.v2_max):.3g}), q finite = {bool(np.isfinite(q).all())}"
            )
        raise SimulationDivergedError(f"controller torque is not finite: {self.tau_raw}")

    def operational_inertia(self, q: np.ndarray) -> np.ndarray:
        """Lambda(q) (6x6; kg for the linear rows, kg m^2 for the angular ones), undamped."""
        J = self.dyn.tip_jacobian(q)
        M = self.dyn.mass_matrix(q)
        return np.linalg.inv(J @ np.linalg.solve(M, J.T))
