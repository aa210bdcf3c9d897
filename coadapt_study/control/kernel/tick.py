"""The compiled (numba) controller tick: eqs. 1-7 on Pinocchio's outputs, in one call.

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
M^-1, J_dot and Hessian routines; the tests check the two agree to 1e-9. The packed vectors' layouts are
:mod:`~coadapt_study.control.kernel.layouts`, the small algebra :mod:`~coadapt_study.control.kernel.algebra`,
the task reference :mod:`~coadapt_study.control.kernel.reference`.

Calling convention. numba type-checks every array argument of a call, and the tick reads fifteen arrays,
so the arrays are handed over once, as addresses in an int64 table ``io`` (layout ``IO_*``), and the
tick is called with three arrays and the time. Every address must stay valid while the table is in use:
the caller keeps the owning arrays alive and never resizes them (Pinocchio's ``data`` members and
MuJoCo's ``MjData`` buffers are never reallocated).
:class:`~coadapt_study.control.impedance.OperationalSpaceImpedance` builds and owns the tables.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic

from coadapt_study.control.kernel.algebra import (
    cholesky_inplace,
    cholesky_solve,
    force_cross,
    log3,
    motion_cross,
)
from coadapt_study.control.kernel.jit import cached_njit
from coadapt_study.control.kernel.layouts import (
    C_ELBOW_T,
    C_KD,
    C_KP,
    C_PARAMS,
    C_QMID,
    C_QRANGE2,
    C_TAUEXTRA,
    C_TAUMAX,
    C_TIP_R,
    C_TIP_T,
    C_TRAJ,
    C_W,
    IO_FEXT,
    IO_G,
    IO_J,
    IO_M,
    IO_NLE,
    IO_P_ELBOWJ,
    IO_P_FLANGE,
    IO_Q,
    IO_R_ELBOWJ,
    IO_R_FLANGE,
    IO_REF_MODE,
    IO_TAU_DST,
    IO_V,
    IO_WS,
    N_PARAMS,
    N_REF,
    N_TRAJ,
    N_WS,
    O_DJV,
    O_E,
    O_FCMD,
    O_FTSK,
    O_J,
    O_LAM2,
    O_REF,
    O_SAT,
    O_SCALE,
    O_TAU,
    O_TAUNL,
    O_TAURAW,
    O_TIP,
    O_XI,
    P_ELBOW_MIN,
    P_ELBOW_NV,
    P_EPOS,
    P_EROT,
    P_K1,
    P_K2,
    P_K3,
    P_K4,
    P_K5,
    P_LAM2MAX,
    P_V2MAX,
    P_XI0,
    R_ACC,
    R_POS,
    R_ROT,
    R_VEL,
    REF_FROM_TRAJECTORY,
    W_ACC,
    W_COL,
    W_DS,
    W_FSUM,
    W_JJT,
    W_JMINV,
    W_LINV,
    W_LJ,
    W_LL,
    W_LM,
    W_MS,
    W_RERR,
    W_ROT,
    W_ROW,
    W_SJ,
    W_SOL,
    W_TAU_TSK,
    W_TIP_ROT,
    W_U,
    W_VB,
    W_VT,
    W_Y,
    W_Z,
)
from coadapt_study.control.kernel.reference import reference_into

#: SHA-256 of the modules compiled into these kernels (numba's cache tracks only this file: a change
#: there must change this file too; ``tests/control/kernel/test_layouts.py`` holds them equal).
COMPILED_IN = {
    "algebra.py": "52b855d99fd9f83fd72420a745b5a826bb0e8e2b11e5f75d3ba63bf043d41ddb",
    "layouts.py": "15d11d87ee4a3f89599292a9dee03c32a10c535129f312bc8e32354d2a72d5a6",
    "reference.py": "9fcf5544e675bcbe95a2a72d0bd1085cea0859fa5a187f27b9da80fe70db3b96",
}


def kernel_cache_dir() -> str | None:
    """The folder numba caches these kernels in, or None when caching is off (no writable folder)."""
    return osc_tick.stats.cache_path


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


@cached_njit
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
        q,
        v,
        nb.farray(_f64_ptr(io[IO_J]), (6, n)),
        nb.farray(_f64_ptr(io[IO_M]), (n, n)),
        nb.carray(_f64_ptr(io[IO_NLE]), n),
        nb.carray(_f64_ptr(io[IO_G]), n),
        nb.carray(_f64_ptr(io[IO_P_FLANGE]), 3),
        nb.farray(_f64_ptr(io[IO_R_FLANGE]), (3, 3)),
        nb.carray(_f64_ptr(io[IO_P_ELBOWJ]), 3),
        nb.farray(_f64_ptr(io[IO_R_ELBOWJ]), (3, 3)),
        nb.carray(_f64_ptr(io[IO_FEXT]), 6),
        ref,
        cfg,
        out,
        nb.carray(_f64_ptr(io[IO_WS]), N_WS),
    )
    if code >= 0 and io[IO_TAU_DST] != 0:
        dst = nb.carray(_f64_ptr(io[IO_TAU_DST]), n)
        for j in range(n):
            dst[j] = out[O_TAU + j]
    return code


@cached_njit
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
