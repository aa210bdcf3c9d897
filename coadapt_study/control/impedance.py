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
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coadapt_study.control import kernels as kn
from coadapt_study.control.dynamics import WORLD, RobotDynamics
from coadapt_study.control.references import ReferenceSample
from coadapt_study.errors import SimulationDivergedError
from coadapt_study.protocol.control import ControllerConfig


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


class OperationalSpaceImpedance:
    """The paper's controller. Call :meth:`set_stiffness` when the agent changes K_p, then :meth:`torque`."""

    def __init__(
        self,
        dynamics: RobotDynamics,
        config: ControllerConfig,
        torque_limits_nm: tuple[float, ...] | np.ndarray,
    ) -> None:
        self.dyn = dynamics
        self.cfg = config
        n = dynamics.nv
        self.tau_max = np.asarray(torque_limits_nm, dtype=float).copy()
        if self.tau_max.shape != (n,):
            raise ValueError(f"torque_limits_nm must have {n} entries, got {self.tau_max.shape}")
        self.W = 1.0 / self.tau_max**2
        ns = config.null_space
        self.k1, self.k2, self.k3, self.k4, self.k5 = ns.k1, ns.k2, ns.k3, ns.k4, ns.k5
        self.elbow_min = ns.elbow_min_height_m
        self.q_mid = 0.5 * (dynamics.q_lower + dynamics.q_upper)
        self.q_range2 = (dynamics.q_upper - dynamics.q_lower) ** 2
        self.xi0 = config.manipulability_threshold
        self.lam2_max = config.max_damping**2
        self.e_pos_max = config.max_position_error_m
        self.e_rot_max = config.max_orientation_error_rad
        self.v2_max = config.divergence_joint_speed_rad_s**2
        # static configuration and outputs live in two packed vectors the compiled kernel reads;
        # the named attributes below are views into them
        self.cfg_vec = np.zeros(kn.N_CFG)
        cv = self.cfg_vec
        self.Kp = cv[kn.C_KP : kn.C_KP + 6]
        self.Kd = cv[kn.C_KD : kn.C_KD + 6]
        cv[kn.C_W : kn.C_W + n] = self.W
        cv[kn.C_TAUMAX : kn.C_TAUMAX + n] = self.tau_max
        cv[kn.C_QMID : kn.C_QMID + n] = self.q_mid
        cv[kn.C_QRANGE2 : kn.C_QRANGE2 + n] = self.q_range2
        #: extra null-space torque (N m) added to tau_nl: a seam for experiments and tests
        self.tau_nl_extra = cv[kn.C_TAUEXTRA : kn.C_TAUEXTRA + n]
        prm = cv[kn.C_PARAMS : kn.C_PARAMS + kn.N_PARAMS]
        prm[[kn.P_K1, kn.P_K2, kn.P_K3, kn.P_K4, kn.P_K5]] = (ns.k1, ns.k2, ns.k3, ns.k4, ns.k5)
        prm[kn.P_ELBOW_MIN] = ns.elbow_min_height_m
        prm[kn.P_XI0] = self.xi0
        prm[kn.P_LAM2MAX] = self.lam2_max
        prm[kn.P_EPOS] = self.e_pos_max
        prm[kn.P_EROT] = self.e_rot_max
        prm[kn.P_V2MAX] = self.v2_max
        self.out = np.zeros(kn.N_OUT)
        o = self.out
        self.tau = o[kn.O_TAU : kn.O_TAU + n]
        self.tau_raw = o[kn.O_TAURAW : kn.O_TAURAW + n]
        self.F_tsk = o[kn.O_FTSK : kn.O_FTSK + 6]
        self.F_cmd = o[kn.O_FCMD : kn.O_FCMD + 6]
        self.e = o[kn.O_E : kn.O_E + 6]
        self.saturated = o[kn.O_SAT : kn.O_SAT + n]  # 1.0 where the joint's torque hit its limit
        self.J_tip = o[kn.O_J : kn.O_J + 6 * n].reshape(6, n)
        s = config.stiffness
        self.set_stiffness(s.x, s.y, s.z)
        self._zero6 = np.zeros(6)
        self._bind_views()

    def set_stiffness(self, kx: float, ky: float, kz: float, k_rot: float | None = None) -> None:
        """Set the translational K_p diagonal (1/s^2) and, optionally, the rotational one."""
        kr = self.cfg.stiffness.rotation if k_rot is None else k_rot
        self.Kp[0], self.Kp[1], self.Kp[2] = kx, ky, kz
        self.Kp[3:] = kr
        self.Kd[:] = critical_damping(self.Kp, self.cfg.damping_ratio)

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
        n_sat, xi, lam2 = self.tick(q, v, ref.packed, self._zero6 if F_ext is None else F_ext)
        return TickResult(
            self.tau, self.F_tsk, self.F_cmd, self.saturated, n_sat, xi, lam2, float(self.out[kn.O_SCALE])
        )

    def tick(
        self, q: np.ndarray, v: np.ndarray, ref_packed: np.ndarray, F_ext: np.ndarray
    ) -> tuple[int, float, float]:
        """The hot path of :meth:`torque`: fills the controller's buffers (``tau`` etc.) and returns
        (n_saturated, manipulability, singular damping); raises SimulationDivergedError.

        Pinocchio's routines write into ``data``; the arrays handed to the kernel are numpy views of
        ``data``'s members taken once (:meth:`_bind_views`), so no wrapper is created per tick.
        """
        model, data = self._model, self._data
        self._jjtv(model, data, q, v)
        self._ufp(model, data)
        self._hess(model, data)
        self._minv(model, data, q)
        self._grav(model, data, q)
        self._nle(model, data, q, v)
        hess = self._get_hess(model, data, self._flange, WORLD)
        n_sat, xi, lam2 = kn.osc_tick(
            self._J, self._dJ, hess, self._Minv, self._g, self._nle_v, q, v, self._tip_t, self._tip_R,
            self._elbow_t, ref_packed, F_ext, self.cfg_vec, self.out,
        )  # fmt: skip
        if n_sat < 0:
            self._raise_diverged(n_sat, q, v)
        return n_sat, xi, lam2

    def _bind_views(self) -> None:
        """Views of Pinocchio's ``data`` members (they stay valid: ``data`` is never resized)."""
        dyn = self.dyn
        model, data = dyn.model, dyn.data
        q0 = pin.neutral(model)
        pin.computeJointJacobiansTimeVariation(model, data, q0, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        pin.computeMinverse(model, data, q0)
        pin.computeGeneralizedGravity(model, data, q0)
        pin.nonLinearEffects(model, data, q0, np.zeros(model.nv))
        self._model, self._data = model, data
        self._J, self._dJ, self._Minv, self._g, self._nle_v = data.J, data.dJ, data.Minv, data.g, data.nle
        tip = data.oMf[dyn.tip_id]
        self._tip_t, self._tip_R = tip.translation, tip.rotation
        self._elbow_t = data.oMf[dyn.elbow_id].translation
        self._flange = dyn.flange_joint_id
        self._jjtv = pin.computeJointJacobiansTimeVariation
        self._ufp = pin.updateFramePlacements
        self._hess = pin.computeJointKinematicHessians
        self._get_hess = pin.getJointKinematicHessian
        self._minv = pin.computeMinverse
        self._grav = pin.computeGeneralizedGravity
        self._nle = pin.nonLinearEffects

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
