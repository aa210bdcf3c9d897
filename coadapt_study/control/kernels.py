"""Compiled (numba) algebra of one controller tick (eqs. 1-7) and of the task references.

Per tick, three of Pinocchio's C++ routines evaluate the robot's model: ``crba`` with the WORLD
convention (M(q), and on the way the joint placements ``oMi`` and the WORLD joint Jacobian ``J``),
``nonLinearEffects`` (C q_dot + g) and ``computeGeneralizedGravity`` (g). One call of :func:`osc_tick`
does everything else. The terms it derives from Pinocchio's outputs are exact identities, not
approximations:

- tip and elbow poses: ``oMf = oMi[parent] * placement`` (the frames' constant placements);
- J_dot: column j of the WORLD Jacobian is joint j's unit twist ``S_j``, and
  ``dS_j/dt = V_j x S_j`` (spatial motion cross product) with ``V_j = sum_{k<=j} S_k q_dot_k`` the
  spatial velocity of body j -- what ``computeJointJacobiansTimeVariation`` evaluates;
- kinematic Hessian: ``dS_j/dq_k = S_k x S_j`` for k < j and 0 otherwise -- what
  ``computeJointKinematicHessians`` evaluates (the tests check both against Pinocchio's routines);
- M^-1 enters only as solves with the Cholesky factor of M, never as an explicit inverse.

:mod:`coadapt_study.control.impedance_reference` is the same tick in plain numpy on Pinocchio's own
M^-1, J_dot and Hessian routines; the tests check the two agree to 1e-9.

Calling convention. A numba call costs about 0.07 us per array argument to type-check, and the tick
reads fifteen arrays, so the arrays are handed over once, as addresses in an int64 table ``io``
(layout ``IO_*`` below), and the tick is called with three arrays and the time. Every address must
stay valid while the table is in use: the caller keeps the owning arrays alive and never resizes them
(Pinocchio's ``data`` members and MuJoCo's ``MjData`` buffers are never reallocated).
:class:`~coadapt_study.control.impedance.OperationalSpaceImpedance` builds and owns the tables.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic

_JIT = {"nogil": True, "fastmath": False, "boundscheck": False}


_CACHE_REFUSED: list[str] = []  # kernels numba refused to cache (no writable cache folder)


def _njit(func: Callable[..., Any]) -> Callable[..., Any]:
    """``numba.njit`` with an on-disk cache, so a fresh process loads the kernels (about 0.1 s) instead of
    compiling them (about 5-13 s): see ``coadapt bench control``'s ``first_step_*_s``.

    numba picks the cache folder: ``NUMBA_CACHE_DIR`` if set, else ``__pycache__`` beside this file, else
    (a read-only install) the user's cache folder (``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``). When
    none is writable numba refuses ``cache=True``; the kernels are then compiled in each process, with a
    warning saying so, rather than failing the import.
    """
    try:
        return nb.njit(cache=True, **_JIT)(func)
    except RuntimeError as exc:  # numba: "cannot cache function ...: no locator available"
        if not _CACHE_REFUSED:  # one warning for the module, not one per kernel
            warnings.warn(
                f"numba kernel cache disabled ({exc}); set NUMBA_CACHE_DIR to a writable folder to keep "
                "the compiled kernels between runs",
                RuntimeWarning,
                stacklevel=2,
            )
        _CACHE_REFUSED.append(func.__name__)
        return nb.njit(cache=False, **_JIT)(func)


def kernel_cache_dir() -> str | None:
    """The folder numba caches these kernels in, or None when caching is off (no writable folder)."""
    return osc_tick.stats.cache_path


# Layout of the static configuration vector ``cfg`` (float64), written by the controller.
C_KP, C_KD, C_W, C_TAUMAX, C_QMID, C_QRANGE2, C_TAUEXTRA = 0, 6, 12, 19, 26, 33, 40
C_PARAMS = 47
P_K1, P_K2, P_K3, P_K4, P_K5 = 0, 1, 2, 3, 4
P_ELBOW_MIN, P_XI0, P_LAM2MAX, P_EPOS, P_EROT, P_V2MAX = 5, 6, 7, 8, 9, 10
P_ELBOW_NV = 11  # number of joints moving the elbow frame (its ancestors: Jacobian columns 0..n-1)
N_PARAMS = 12
C_TIP_T = C_PARAMS + N_PARAMS  # tip placement in the flange joint's frame: translation (m)
C_TIP_R = C_TIP_T + 3  # ... and rotation, row-major
C_ELBOW_T = C_TIP_R + 9  # elbow frame translation in its parent joint's frame (m)
C_TRAJ = C_ELBOW_T + 3  # task reference parameters (layout T_*)
# Layout of the task reference parameters.
T_KIND, T_X0, T_Y0, T_Z, T_OMEGA, T_AMP, T_RAMP, T_FREF, T_FRAMP = range(9)
T_ROT = 9  # the tool orientation reference, row-major (9)
N_TRAJ = 18
KIND_STATIC, KIND_LINE_Y, KIND_CIRCLE = 0.0, 1.0, 2.0
N_CFG = C_TRAJ + N_TRAJ

# Layout of a reference sample (float64): position, velocity, acceleration, rotation (row-major),
# reference contact force (N).
R_POS, R_VEL, R_ACC, R_ROT, R_FORCE = 0, 3, 6, 9, 18
N_REF = 19

# Layout of the output vector ``out`` (float64): results of the tick (and its reference sample).
O_TAU, O_TAURAW, O_FTSK, O_FCMD, O_E, O_SAT, O_J = 0, 7, 14, 20, 26, 32, 39
O_SCALE = O_J + 42  # factor applied to tau - g by the saturation (1 = none)
O_XI = O_SCALE + 1  # manipulability sqrt(det(J J^T))
O_LAM2 = O_XI + 1  # damping lambda^2 added to eq. 3 (1/kg)
O_TIP = O_LAM2 + 1  # tip position (m)
O_DJV = O_TIP + 3  # J_dot q_dot of the tip (LOCAL_WORLD_ALIGNED; m/s^2, rad/s^2)
O_TAUNL = O_DJV + 6  # eq. 7 null-space torque tau_nl before the projection N_p (N m)
O_REF = O_TAUNL + 7  # the reference sample the tick used (layout R_*)
N_OUT = O_REF + N_REF

# Layout of the address table ``io`` (int64): where the tick reads and writes.
IO_Q, IO_V, IO_J, IO_M, IO_NLE, IO_G = 0, 1, 2, 3, 4, 5
IO_P_FLANGE, IO_R_FLANGE, IO_P_ELBOWJ, IO_R_ELBOWJ = 6, 7, 8, 9
IO_FEXT = 10  # external wrench command F_ext (6; N, N m)
IO_TAU_DST = 11  # where to copy tau as well (e.g. MuJoCo's qfrc_applied); 0 = nowhere
IO_REF_MODE = 12  # REF_FROM_TRAJECTORY: evaluate the reference at t; REF_GIVEN: read out[O_REF:]
IO_WS = 13  # scratch workspace (N_WS floats)
N_IO = 14
REF_GIVEN, REF_FROM_TRAJECTORY = 0, 1


def layout(regions: tuple[tuple[str, int], ...]) -> tuple[dict[str, int], int]:
    """Offsets of consecutive regions ``(name, size)`` packed from 0, and the total size.

    Raises ValueError on a repeated name or a size below 1.
    """
    offsets: dict[str, int] = {}
    total = 0
    for name, size in regions:
        if name in offsets:
            raise ValueError(f"layout region {name!r} is listed twice")
        if size < 1:
            raise ValueError(f"layout region {name!r} has size {size}, must be >= 1")
        offsets[name] = total
        total += size
    return offsets, total


#: Layout of the scratch workspace ``ws`` (float64): the tick's temporaries, so it never allocates.
#: ``(name, size)`` in order; the offsets below are generated from it at import, before any kernel is
#: compiled, so numba freezes them as compile-time constants. The kernel slices ``ws[W_X : W_X + size]``
#: with the size listed here (the tests check both).
WORKSPACE: tuple[tuple[str, int], ...] = (
    ("W_LM", 49),  # Cholesky factor of M (7x7)
    ("W_MS", 49),  # M's lower triangle (7x7)
    ("W_TIP_ROT", 9),  # tip rotation (3x3)
    ("W_VT", 6),  # tip twist J v
    ("W_VB", 6),  # spatial velocity of body j
    ("W_SJ", 6),  # joint j's unit twist (Jacobian column)
    ("W_DS", 6),  # its time derivative / a cross product
    ("W_RERR", 9),  # R_ref R^T (3x3)
    ("W_ROT", 3),  # orientation error log(R_ref R^T)
    ("W_ACC", 6),  # commanded acceleration
    ("W_JMINV", 42),  # J M^-1 (6x7)
    ("W_ROW", 7),  # right-hand side of a solve with M
    ("W_SOL", 7),  # its solution
    ("W_LINV", 36),  # J M^-1 J^T (+ damping) (6x6)
    ("W_JJT", 36),  # Jw Jw^T (6x6)
    ("W_LJ", 36),  # its Cholesky factor
    ("W_LL", 36),  # Cholesky factor of Lambda^-1
    ("W_U", 6),  # a + A c - dJ v
    ("W_TAU_TSK", 7),  # J^T F_cmd
    ("W_COL", 6),  # (Jw Jw^T)^-1 S_j
    ("W_FSUM", 6),  # suffix sum of force cross products (the manipulability gradient)
    ("W_Y", 6),  # J M^-1 tau_nl
    ("W_Z", 6),  # Lambda y
)
WORKSPACE_OFFSETS, N_WS = layout(WORKSPACE)
W_LM = WORKSPACE_OFFSETS["W_LM"]
W_MS = WORKSPACE_OFFSETS["W_MS"]
W_TIP_ROT = WORKSPACE_OFFSETS["W_TIP_ROT"]
W_VT = WORKSPACE_OFFSETS["W_VT"]
W_VB = WORKSPACE_OFFSETS["W_VB"]
W_SJ = WORKSPACE_OFFSETS["W_SJ"]
W_DS = WORKSPACE_OFFSETS["W_DS"]
W_RERR = WORKSPACE_OFFSETS["W_RERR"]
W_ROT = WORKSPACE_OFFSETS["W_ROT"]
W_ACC = WORKSPACE_OFFSETS["W_ACC"]
W_JMINV = WORKSPACE_OFFSETS["W_JMINV"]
W_ROW = WORKSPACE_OFFSETS["W_ROW"]
W_SOL = WORKSPACE_OFFSETS["W_SOL"]
W_LINV = WORKSPACE_OFFSETS["W_LINV"]
W_JJT = WORKSPACE_OFFSETS["W_JJT"]
W_LJ = WORKSPACE_OFFSETS["W_LJ"]
W_LL = WORKSPACE_OFFSETS["W_LL"]
W_U = WORKSPACE_OFFSETS["W_U"]
W_TAU_TSK = WORKSPACE_OFFSETS["W_TAU_TSK"]
W_COL = WORKSPACE_OFFSETS["W_COL"]
W_FSUM = WORKSPACE_OFFSETS["W_FSUM"]
W_Y = WORKSPACE_OFFSETS["W_Y"]
W_Z = WORKSPACE_OFFSETS["W_Z"]

#: ``osc_tick`` return codes (in place of the saturation count)
DIVERGED_TORQUE, DIVERGED_STATE = -1, -2


@intrinsic
def _f64_ptr(typingctx, addr):  # pragma: no cover - compiled
    """Reinterpret an integer address as a ``double*`` (numba intrinsic)."""
    if not isinstance(addr, types.Integer):
        return None
    ptr_t = types.CPointer(types.float64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(ptr_t))

    return ptr_t(addr), codegen


@_njit
def smoothstep(u: float) -> tuple[float, float, float]:
    """Quintic smoothstep on [0, 1] and its first two derivatives with respect to u."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.0
    u2 = u * u
    u3 = u2 * u
    return (
        u3 * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - 2.0 * u + u2),
        60.0 * u * (1.0 - 3.0 * u + 2.0 * u2),
    )


@_njit
def reference_into(p: np.ndarray, t: float, ref: np.ndarray) -> None:
    """Write the task reference (layout ``R_*``) at time ``t`` (s) for parameters ``p`` (layout ``T_*``).

    The path parameter ``s(t)`` has a speed rising from 0 to 1 by a quintic smoothstep over the ramp
    time, so the path is traced exactly with no velocity or acceleration step; the reference force
    rises as ``F_ref * smoothstep(t / force_ramp)``. See :mod:`coadapt_study.control.references`.
    """
    for i in range(9):
        ref[i] = 0.0
    ref[R_POS] = p[T_X0]
    ref[R_POS + 1] = p[T_Y0]
    ref[R_POS + 2] = p[T_Z]
    kind = p[T_KIND]
    if kind != KIND_STATIC:
        r = p[T_RAMP]
        if r <= 0.0:
            s, sd, sdd = t, 1.0, 0.0
        elif t >= r:
            s, sd, sdd = t - 0.5 * r, 1.0, 0.0
        else:
            u = t / r
            s = r * u**4 * (2.5 - 3.0 * u + u * u)  # integral of the smoothstep
            sd, sdd, _ = smoothstep(u)
            sdd /= r
        w, a = p[T_OMEGA], p[T_AMP]
        sn, cs = math.sin(w * s), math.cos(w * s)
        if kind == KIND_LINE_Y:
            ref[R_POS + 1] += a * sn
            ref[R_VEL + 1] = a * w * cs * sd
            ref[R_ACC + 1] = -a * w * w * sn * sd * sd + a * w * cs * sdd
        else:  # circle through the start point
            ref[R_POS] += a * sn
            ref[R_POS + 1] += a * (1.0 - cs)
            ref[R_VEL] = a * w * cs * sd
            ref[R_VEL + 1] = a * w * sn * sd
            ref[R_ACC] = -a * w * w * sn * sd * sd + a * w * cs * sdd
            ref[R_ACC + 1] = a * w * w * cs * sd * sd + a * w * sn * sdd
    for i in range(9):
        ref[R_ROT + i] = p[T_ROT + i]
    fr = p[T_FRAMP]
    ref[R_FORCE] = p[T_FREF] * (smoothstep(t / fr)[0] if fr > 0.0 else 1.0)


@_njit
def cholesky_inplace(A: np.ndarray, L: np.ndarray) -> bool:
    """Cholesky factor ``A = L L^T`` of the SPD matrix A (its lower triangle is read) into L.

    L's strict lower triangle holds the factor and its diagonal the *reciprocals* ``1 / L_ii``, so
    :func:`cholesky_solve` multiplies instead of dividing; ``det(A) = prod(L_ii)^-2``. The strict upper
    triangle is left untouched. Returns False if A is not positive definite.
    """
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                L[i, i] = 1.0 / math.sqrt(s)
            else:
                L[i, j] = s * L[j, j]
    return True


@_njit
def cholesky_solve(L: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """Solve ``(L L^T) x = b`` with a factor from :func:`cholesky_inplace` (x may not alias b)."""
    n = L.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s * L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s * L[i, i]


@_njit
def log3(R: np.ndarray, out: np.ndarray) -> None:
    """Rotation vector (rad) of the rotation matrix R (the SO(3) logarithm)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = 0.5 * (tr - 1.0)
    c = min(1.0, max(-1.0, c))
    theta = math.acos(c)
    wx = R[2, 1] - R[1, 2]
    wy = R[0, 2] - R[2, 0]
    wz = R[1, 0] - R[0, 1]
    if theta < 1e-6:
        out[0], out[1], out[2] = 0.5 * wx, 0.5 * wy, 0.5 * wz
    elif theta < math.pi - 1e-4:
        f = theta / (2.0 * math.sin(theta))
        out[0], out[1], out[2] = f * wx, f * wy, f * wz
    else:  # near pi: axis from the symmetric part
        ax = math.sqrt(max(0.0, (R[0, 0] + 1.0) * 0.5))
        ay = math.sqrt(max(0.0, (R[1, 1] + 1.0) * 0.5))
        az = math.sqrt(max(0.0, (R[2, 2] + 1.0) * 0.5))
        if wx < 0.0:
            ax = -ax
        if wy < 0.0:
            ay = -ay
        if wz < 0.0:
            az = -az
        out[0], out[1], out[2] = theta * ax, theta * ay, theta * az


@_njit
def motion_cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Spatial motion cross product ``a x b`` of twists [linear; angular] (Featherstone's ``crm(a) b``)."""
    av0, av1, av2, aw0, aw1, aw2 = a[0], a[1], a[2], a[3], a[4], a[5]
    bv0, bv1, bv2, bw0, bw1, bw2 = b[0], b[1], b[2], b[3], b[4], b[5]
    out[0] = aw1 * bv2 - aw2 * bv1 + av1 * bw2 - av2 * bw1
    out[1] = aw2 * bv0 - aw0 * bv2 + av2 * bw0 - av0 * bw2
    out[2] = aw0 * bv1 - aw1 * bv0 + av0 * bw1 - av1 * bw0
    out[3] = aw1 * bw2 - aw2 * bw1
    out[4] = aw2 * bw0 - aw0 * bw2
    out[5] = aw0 * bw1 - aw1 * bw0


@_njit
def force_cross(a: np.ndarray, f: np.ndarray, out: np.ndarray) -> None:
    """Spatial force cross product ``a x* f`` of a twist a and a wrench f, both [linear; angular]
    (Featherstone's ``crf(a) f = -crm(a)^T f``)."""
    av0, av1, av2, aw0, aw1, aw2 = a[0], a[1], a[2], a[3], a[4], a[5]
    f0, f1, f2, n0, n1, n2 = f[0], f[1], f[2], f[3], f[4], f[5]
    out[0] = aw1 * f2 - aw2 * f1
    out[1] = aw2 * f0 - aw0 * f2
    out[2] = aw0 * f1 - aw1 * f0
    out[3] = aw1 * n2 - aw2 * n1 + av1 * f2 - av2 * f1
    out[4] = aw2 * n0 - aw0 * n2 + av2 * f0 - av0 * f2
    out[5] = aw0 * n1 - aw1 * n0 + av0 * f1 - av1 * f0


@_njit
def osc_tick(io: np.ndarray, t: float, cfg: np.ndarray, out: np.ndarray) -> int:  # pragma: no cover
    """One tick of eqs. 1-7 on the arrays the table ``io`` points at (see the module docstring).

    Pinocchio's ``crba`` (WORLD convention), ``nonLinearEffects`` and ``computeGeneralizedGravity``
    must have been evaluated at the ``q`` (and ``q_dot``) the table points at. Writes the results into
    ``out`` (and tau into ``io[IO_TAU_DST]`` when set). Returns the number of saturated joints, or
    DIVERGED_STATE when the joint speed exceeds its bound, q is not finite or M is not positive
    definite, DIVERGED_TORQUE when the torque is not finite (nothing is copied to the destination then).
    """
    n = 7
    q = nb.carray(_f64_ptr(io[IO_Q]), n)
    v = nb.carray(_f64_ptr(io[IO_V]), n)
    ref = out[O_REF : O_REF + N_REF]
    if io[IO_REF_MODE] == REF_FROM_TRAJECTORY:
        reference_into(cfg[C_TRAJ : C_TRAJ + N_TRAJ], t, ref)
    code = _osc(
        q, v,
        nb.farray(_f64_ptr(io[IO_J]), (6, n)),
        nb.farray(_f64_ptr(io[IO_M]), (n, n)),
        nb.carray(_f64_ptr(io[IO_NLE]), n),
        nb.carray(_f64_ptr(io[IO_G]), n),
        nb.carray(_f64_ptr(io[IO_P_FLANGE]), 3),
        nb.farray(_f64_ptr(io[IO_R_FLANGE]), (3, 3)),
        nb.carray(_f64_ptr(io[IO_P_ELBOWJ]), 3),
        nb.farray(_f64_ptr(io[IO_R_ELBOWJ]), (3, 3)),
        nb.carray(_f64_ptr(io[IO_FEXT]), 6),
        ref, cfg, out,
        nb.carray(_f64_ptr(io[IO_WS]), N_WS),
    )  # fmt: skip
    if code >= 0 and io[IO_TAU_DST] != 0:
        dst = nb.carray(_f64_ptr(io[IO_TAU_DST]), n)
        for j in range(n):
            dst[j] = out[O_TAU + j]
    return code


@_njit
def _osc(q, v, Jw, Mu, nle, g, p7, R7, pj, Rj, F_ext, ref, cfg, out, ws):  # pragma: no cover - compiled
    """The algebra of :func:`osc_tick` on plain arrays.

    ``Jw``: WORLD joint Jacobian (6x7, all 7 joints are the flange's ancestors); ``Mu``: M with its upper
    triangle valid; ``p7``/``R7``: flange joint placement; ``pj``/``Rj``: the elbow frame's parent joint.
    The tip's LOCAL_WORLD_ALIGNED Jacobian is ``J_lin = Jw_lin + Jw_ang x p_tip``, its derivative
    ``dJ_lin = dJw_lin + dJw_ang x p_tip + Jw_ang x (J_lin v)``; the elbow's dz/dq row is
    ``(Jw_lin + Jw_ang x p_elbow)[z]`` over the elbow's ancestor joints (1-4 on the Panda).
    """
    n = 7
    vv = 0.0
    qs = 0.0
    for j in range(n):
        vv += v[j] * v[j]
        qs += q[j]
    if not (vv <= cfg[C_PARAMS + P_V2MAX]) or not math.isfinite(qs):
        return DIVERGED_STATE
    Kp = cfg[C_KP : C_KP + 6]
    Kd = cfg[C_KD : C_KD + 6]
    W = cfg[C_W : C_W + n]
    tau_max = cfg[C_TAUMAX : C_TAUMAX + n]
    q_mid = cfg[C_QMID : C_QMID + n]
    q_range2 = cfg[C_QRANGE2 : C_QRANGE2 + n]
    tau_extra = cfg[C_TAUEXTRA : C_TAUEXTRA + n]
    params = cfg[C_PARAMS : C_PARAMS + N_PARAMS]
    tip_t = cfg[C_TIP_T : C_TIP_T + 3]
    tip_r = cfg[C_TIP_R : C_TIP_R + 9]
    elbow_t = cfg[C_ELBOW_T : C_ELBOW_T + 3]
    tau = out[O_TAU : O_TAU + n]
    tau_raw = out[O_TAURAW : O_TAURAW + n]
    F_tsk = out[O_FTSK : O_FTSK + 6]
    F_cmd = out[O_FCMD : O_FCMD + 6]
    e = out[O_E : O_E + 6]
    saturated = out[O_SAT : O_SAT + n]
    J = out[O_J : O_J + 42].reshape((6, n))
    tip_pos = out[O_TIP : O_TIP + 3]
    dJv = out[O_DJV : O_DJV + 6]
    # M = L L^T (eq. 3 and the null space use M^-1 only through solves)
    Lm = ws[W_LM : W_LM + 49].reshape((n, n))
    Ms = ws[W_MS : W_MS + 49].reshape((n, n))
    for i in range(n):
        for j in range(i + 1):
            Ms[i, j] = Mu[j, i]
    if not cholesky_inplace(Ms, Lm):
        return DIVERGED_STATE
    # frame placements: tip = oMi[flange] * placement, elbow = oMi[parent] * placement
    tip_rot = ws[W_TIP_ROT : W_TIP_ROT + 9].reshape((3, 3))
    for i in range(3):
        s = p7[i]
        for k in range(3):
            s += R7[i, k] * tip_t[k]
        tip_pos[i] = s
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += R7[i, k] * tip_r[3 * k + j]
            tip_rot[i, j] = s
    ex = pj[0] + Rj[0, 0] * elbow_t[0] + Rj[0, 1] * elbow_t[1] + Rj[0, 2] * elbow_t[2]
    ey = pj[1] + Rj[1, 0] * elbow_t[0] + Rj[1, 1] * elbow_t[1] + Rj[1, 2] * elbow_t[2]
    ez = pj[2] + Rj[2, 0] * elbow_t[0] + Rj[2, 1] * elbow_t[1] + Rj[2, 2] * elbow_t[2]
    px, py, pz = tip_pos[0], tip_pos[1], tip_pos[2]
    # tip Jacobian (LOCAL_WORLD_ALIGNED) from the WORLD joint Jacobian
    for j in range(n):
        wx, wy, wz = Jw[3, j], Jw[4, j], Jw[5, j]
        J[0, j] = Jw[0, j] + wy * pz - wz * py
        J[1, j] = Jw[1, j] + wz * px - wx * pz
        J[2, j] = Jw[2, j] + wx * py - wy * px
        J[3, j], J[4, j], J[5, j] = wx, wy, wz
    vt = ws[W_VT : W_VT + 6]
    for i in range(6):
        s = 0.0
        for j in range(n):
            s += J[i, j] * v[j]
        vt[i] = s
    # J_dot v: WORLD columns dS_j = V_j x S_j, then shifted to the tip
    Vb = ws[W_VB : W_VB + 6]  # spatial velocity of body j
    Vb[:] = 0.0
    Sj = ws[W_SJ : W_SJ + 6]
    dS = ws[W_DS : W_DS + 6]
    for i in range(6):
        dJv[i] = 0.0
    for j in range(n):
        for i in range(6):
            Sj[i] = Jw[i, j]
            Vb[i] += Sj[i] * v[j]
        motion_cross(Vb, Sj, dS)
        wx, wy, wz = Sj[3], Sj[4], Sj[5]
        dwx, dwy, dwz = dS[3], dS[4], dS[5]
        c0 = dS[0] + dwy * pz - dwz * py + wy * vt[2] - wz * vt[1]
        c1 = dS[1] + dwz * px - dwx * pz + wz * vt[0] - wx * vt[2]
        c2 = dS[2] + dwx * py - dwy * px + wx * vt[1] - wy * vt[0]
        vj = v[j]
        dJv[0] += c0 * vj
        dJv[1] += c1 * vj
        dJv[2] += c2 * vj
        dJv[3] += dwx * vj
        dJv[4] += dwy * vj
        dJv[5] += dwz * vj
    # errors, bounded
    for i in range(3):
        e[i] = ref[R_POS + i] - tip_pos[i]
    Rerr = ws[W_RERR : W_RERR + 9].reshape((3, 3))
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += ref[R_ROT + 3 * i + k] * tip_rot[j, k]
            Rerr[i, j] = s
    rot = ws[W_ROT : W_ROT + 3]
    log3(Rerr, rot)
    e[3], e[4], e[5] = rot[0], rot[1], rot[2]
    npos = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    if npos > params[P_EPOS]:
        f = params[P_EPOS] / npos
        e[0] *= f
        e[1] *= f
        e[2] *= f
    nrot = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
    if nrot > params[P_EROT]:
        f = params[P_EROT] / nrot
        e[3] *= f
        e[4] *= f
        e[5] *= f
    # commanded acceleration a = x_ddot_ref + Kp e + Kd e_dot, e_dot = x_dot_ref - J v
    a = ws[W_ACC : W_ACC + 6]
    for i in range(6):
        de = -vt[i]
        if i < 3:
            de += ref[R_VEL + i]
        a[i] = Kp[i] * e[i] + Kd[i] * de
        if i < 3:
            a[i] += ref[R_ACC + i]
    # A = J M^-1 (6x7): row i solves M x = J[i, :]; L_inv = A J^T
    A = ws[W_JMINV : W_JMINV + 42].reshape((6, n))
    row = ws[W_ROW : W_ROW + 7]
    sol = ws[W_SOL : W_SOL + 7]
    for i in range(6):
        for j in range(n):
            row[j] = J[i, j]
        cholesky_solve(Lm, row, sol)
        for j in range(n):
            A[i, j] = sol[j]
    Linv = ws[W_LINV : W_LINV + 36].reshape((6, 6))
    for i in range(6):
        for j in range(i + 1):
            s = 0.0
            for k in range(n):
                s += A[i, k] * J[j, k]
            Linv[i, j] = s
            Linv[j, i] = s
    # manipulability xi = sqrt(det(Jw Jw^T)) via Cholesky
    JJt = ws[W_JJT : W_JJT + 36].reshape((6, 6))
    for i in range(6):
        for j in range(i + 1):
            s = 0.0
            for k in range(n):
                s += Jw[i, k] * Jw[j, k]
            JJt[i, j] = s
            JJt[j, i] = s
    Lj = ws[W_LJ : W_LJ + 36].reshape((6, 6))
    ok = cholesky_inplace(JJt, Lj)
    xi = 0.0
    if ok:
        inv_xi = 1.0
        for i in range(6):
            inv_xi *= Lj[i, i]
        xi = 1.0 / inv_xi
    lam2 = 0.0
    if xi < params[P_XI0]:
        r = xi / params[P_XI0]
        lam2 = params[P_LAM2MAX] * (1.0 - r * r)
        for i in range(6):
            Linv[i, i] += lam2
    Ll = ws[W_LL : W_LL + 36].reshape((6, 6))
    if not cholesky_inplace(Linv, Ll):
        lam2 = params[P_LAM2MAX]
        for i in range(6):
            Linv[i, i] += lam2
        cholesky_inplace(Linv, Ll)
    # u = a + A c - dJ v  (c = nle - g), F_tsk = Lambda u   (eqs. 2-4)
    u = ws[W_U : W_U + 6]
    for i in range(6):
        s = a[i] - dJv[i]
        for k in range(n):
            s += A[i, k] * (nle[k] - g[k])
        u[i] = s
    cholesky_solve(Ll, u, F_tsk)
    for i in range(6):
        F_cmd[i] = F_tsk[i] + F_ext[i]
    # eq. 1: tau_tsk = J^T F_cmd
    tau_tsk = ws[W_TAU_TSK : W_TAU_TSK + 7]
    for j in range(n):
        s = 0.0
        for i in range(6):
            s += J[i, j] * F_cmd[i]
        tau_tsk[j] = s
    # eq. 7: -k1 M^-1 W tau_tsk - k2 q_dot - k4 grad J_lim + extra (+ k3 and k5 terms below)
    for j in range(n):
        row[j] = W[j] * tau_tsk[j]
    cholesky_solve(Lm, row, sol)
    tau_nl = out[O_TAUNL : O_TAUNL + n]
    for j in range(n):
        tau_nl[j] = (
            -params[P_K1] * sol[j]
            - params[P_K2] * v[j]
            - 2.0 * params[P_K4] * (q[j] - q_mid[j]) / q_range2[j]
            + tau_extra[j]
        )
    if ok and params[P_K3] != 0.0:
        # d xi / d q_k = xi sum_j b_j . dS_j/dq_k with b_j = ((Jw Jw^T)^-1 Jw)[:, j] and
        # dS_j/dq_k = S_k x S_j (k < j). As b . (S_k x S_j) = S_k . (S_j x* b) (x*: the force cross
        # product), grad_k = S_k . sum_{j > k} (S_j x* b_j): one suffix sum, O(n) instead of O(n^2).
        col = ws[W_COL : W_COL + 6]
        fsum = ws[W_FSUM : W_FSUM + 6]
        fsum[:] = 0.0
        k3xi = params[P_K3] * xi
        for j in range(n - 1, 0, -1):
            for i in range(6):
                Sj[i] = Jw[i, j]
            cholesky_solve(Lj, Sj, col)
            force_cross(Sj, col, dS)
            s = 0.0
            for i in range(6):
                fsum[i] += dS[i]
                s += Jw[i, j - 1] * fsum[i]
            tau_nl[j - 1] += k3xi * s
    dz = ez - params[P_ELBOW_MIN]
    if dz < 0.0:
        for j in range(int(params[P_ELBOW_NV])):
            jz = Jw[2, j] + Jw[3, j] * ey - Jw[4, j] * ex
            tau_nl[j] -= params[P_K5] * dz * jz
    # eqs. 5, 6: tau = tau_tsk + g + tau_nl - J^T Lambda (A tau_nl)
    y = ws[W_Y : W_Y + 6]
    for i in range(6):
        s = 0.0
        for k in range(n):
            s += A[i, k] * tau_nl[k]
        y[i] = s
    z = ws[W_Z : W_Z + 6]
    cholesky_solve(Ll, y, z)
    # saturation: scale the non-gravity part uniformly so every |tau_j| <= tau_max_j (direction kept)
    n_sat = 0
    finite = True
    scale = 1.0
    for j in range(n):
        s = 0.0
        for i in range(6):
            s += J[i, j] * z[i]
        tq = tau_tsk[j] + g[j] + tau_nl[j] - s
        tau_raw[j] = tq
        if not math.isfinite(tq):
            finite = False
        lim = tau_max[j]
        saturated[j] = 0.0
        if tq > lim or tq < -lim:
            saturated[j] = 1.0
            n_sat += 1
            r = tq - g[j]
            bound = lim if r > 0.0 else -lim
            sj = (bound - g[j]) / r if r != 0.0 else 0.0
            if sj < scale:
                scale = max(sj, 0.0)
    for j in range(n):
        tq = g[j] + scale * (tau_raw[j] - g[j])
        lim = tau_max[j]
        tau[j] = min(lim, max(-lim, tq))
    out[O_SCALE] = scale
    out[O_XI] = xi
    out[O_LAM2] = lam2
    if not finite:
        return DIVERGED_TORQUE
    return n_sat
