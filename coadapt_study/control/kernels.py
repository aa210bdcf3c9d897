"""Compiled (numba) linear algebra of one controller tick, eqs. 1-7.

Pinocchio's C++ routines evaluate the robot's terms (M^-1, g, C q_dot, J, J_dot, Hessian); this kernel
combines them in one compiled call so a tick costs a handful of microseconds instead of ~30 numpy
calls. :mod:`coadapt_study.control.impedance_reference` is the same tick written in plain numpy; the
tests check the two agree. Every array argument is preallocated by the caller.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_JIT = {"cache": True, "nogil": True, "fastmath": False, "boundscheck": False}

# Layout of the static configuration vector ``cfg`` (float64), written by the controller.
C_KP, C_KD, C_W, C_TAUMAX, C_QMID, C_QRANGE2, C_TAUEXTRA = 0, 6, 12, 19, 26, 33, 40
C_PARAMS = 47
P_K1, P_K2, P_K3, P_K4, P_K5 = 0, 1, 2, 3, 4
P_ELBOW_MIN, P_XI0, P_LAM2MAX, P_EPOS, P_EROT, P_V2MAX = 5, 6, 7, 8, 9, 10
N_PARAMS = 11
#: ``osc_tick`` return codes (in place of the saturation count)
DIVERGED_TORQUE, DIVERGED_STATE = -1, -2
N_CFG = C_PARAMS + N_PARAMS

# Layout of the output vector ``out`` (float64): results of the tick.
O_TAU, O_TAURAW, O_FTSK, O_FCMD, O_E, O_SAT, O_J = 0, 7, 14, 20, 26, 32, 39
O_SCALE = O_J + 42
N_OUT = O_SCALE + 1

# Layout of a reference sample ``ref`` (float64): position, velocity, acceleration, rotation (row-major).
R_POS, R_VEL, R_ACC, R_ROT = 0, 3, 6, 9
N_REF = 18


@nb.njit(**_JIT)
def cholesky_inplace(A: np.ndarray, L: np.ndarray) -> bool:
    """Lower Cholesky factor of the SPD matrix A into L; False if A is not positive definite."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
        for j in range(i + 1, n):
            L[i, j] = 0.0
    return True


@nb.njit(**_JIT)
def cholesky_solve(L: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """Solve (L L^T) x = b."""
    n = L.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@nb.njit(**_JIT)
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


@nb.njit(**_JIT)
def osc_tick(
    Jw, dJw, H_raw, Minv_upper, g, nle, q, v, tip_pos, tip_rot, elbow_pos, ref, F_ext, cfg, out
):  # pragma: no cover - compiled; exercised through OperationalSpaceImpedance
    """One tick of eqs. 1-7. Returns (n_saturated, xi, lambda^2); n_saturated is DIVERGED_STATE when
    the joint speed exceeds its bound or q is not finite, DIVERGED_TORQUE when the torque is not finite.

    Inputs straight from Pinocchio: ``Jw``/``dJw`` are the WORLD-frame joint Jacobian of the flange
    joint and its time variation (``data.J``, ``data.dJ``: all 7 joints are its ancestors); the
    tip's LOCAL_WORLD_ALIGNED Jacobian is ``J_lin = Jw_lin + Jw_ang x p_tip`` and its derivative
    ``dJ_lin = dJw_lin + dJw_ang x p_tip + Jw_ang x (J_lin v)``. ``H_raw`` is the WORLD Hessian as
    the binding returns it: ``H[i, j, k] = dJw[i, j]/dq_k`` sits at flat index ``i + 6 j + 42 k``.
    The elbow's dz/dq row is ``(Jw_lin + Jw_ang x p_elbow)[z]`` over joints 1-4.
    """
    n = 7
    vv = 0.0
    qs = 0.0
    for j in range(n):
        vv += v[j] * v[j]
        qs += q[j]
    if not (vv <= cfg[C_PARAMS + P_V2MAX]) or not math.isfinite(qs):
        return DIVERGED_STATE, 0.0, 0.0
    Kp = cfg[C_KP : C_KP + 6]
    Kd = cfg[C_KD : C_KD + 6]
    W = cfg[C_W : C_W + n]
    tau_max = cfg[C_TAUMAX : C_TAUMAX + n]
    q_mid = cfg[C_QMID : C_QMID + n]
    q_range2 = cfg[C_QRANGE2 : C_QRANGE2 + n]
    tau_extra = cfg[C_TAUEXTRA : C_TAUEXTRA + n]
    params = cfg[C_PARAMS : C_PARAMS + N_PARAMS]
    tau = out[O_TAU : O_TAU + n]
    tau_raw = out[O_TAURAW : O_TAURAW + n]
    F_tsk = out[O_FTSK : O_FTSK + 6]
    F_cmd = out[O_FCMD : O_FCMD + 6]
    e = out[O_E : O_E + 6]
    saturated = out[O_SAT : O_SAT + n]
    J = out[O_J : O_J + 42].reshape((6, n))
    px, py, pz = tip_pos[0], tip_pos[1], tip_pos[2]
    # tip Jacobian (LOCAL_WORLD_ALIGNED) from the WORLD joint Jacobian
    for j in range(n):
        wx, wy, wz = Jw[3, j], Jw[4, j], Jw[5, j]
        J[0, j] = Jw[0, j] + wy * pz - wz * py
        J[1, j] = Jw[1, j] + wz * px - wx * pz
        J[2, j] = Jw[2, j] + wx * py - wy * px
        J[3, j], J[4, j], J[5, j] = wx, wy, wz
    # tip linear velocity and dJ v (LOCAL_WORLD_ALIGNED)
    vt = np.zeros(6)
    for i in range(6):
        s = 0.0
        for j in range(n):
            s += J[i, j] * v[j]
        vt[i] = s
    dJv = np.zeros(6)
    for j in range(n):
        wx, wy, wz = Jw[3, j], Jw[4, j], Jw[5, j]
        dwx, dwy, dwz = dJw[3, j], dJw[4, j], dJw[5, j]
        c0 = dJw[0, j] + dwy * pz - dwz * py + wy * vt[2] - wz * vt[1]
        c1 = dJw[1, j] + dwz * px - dwx * pz + wz * vt[0] - wx * vt[2]
        c2 = dJw[2, j] + dwx * py - dwy * px + wx * vt[1] - wy * vt[0]
        vj = v[j]
        dJv[0] += c0 * vj
        dJv[1] += c1 * vj
        dJv[2] += c2 * vj
        dJv[3] += dwx * vj
        dJv[4] += dwy * vj
        dJv[5] += dwz * vj
    Minv = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            Minv[i, j] = Minv_upper[i, j] if i <= j else Minv_upper[j, i]
    # errors, bounded
    for i in range(3):
        e[i] = ref[R_POS + i] - tip_pos[i]
    Rerr = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += ref[R_ROT + 3 * i + k] * tip_rot[j, k]
            Rerr[i, j] = s
    rot = np.empty(3)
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
    a = np.empty(6)
    for i in range(6):
        de = -vt[i]
        if i < 3:
            de += ref[R_VEL + i]
        a[i] = Kp[i] * e[i] + Kd[i] * de
        if i < 3:
            a[i] += ref[R_ACC + i]
    # A = J M^-1 (6x7), L_inv = A J^T
    A = np.empty((6, n))
    for i in range(6):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += J[i, k] * Minv[k, j]
            A[i, j] = s
    Linv = np.empty((6, 6))
    for i in range(6):
        for j in range(i + 1):
            s = 0.0
            for k in range(n):
                s += A[i, k] * J[j, k]
            Linv[i, j] = s
            Linv[j, i] = s
    # manipulability xi = sqrt(det(Jw Jw^T)) via Cholesky
    JJt = np.empty((6, 6))
    for i in range(6):
        for j in range(i + 1):
            s = 0.0
            for k in range(n):
                s += Jw[i, k] * Jw[j, k]
            JJt[i, j] = s
            JJt[j, i] = s
    Lj = np.empty((6, 6))
    ok = cholesky_inplace(JJt, Lj)
    xi = 0.0
    if ok:
        xi = 1.0
        for i in range(6):
            xi *= Lj[i, i]
    lam2 = 0.0
    if xi < params[P_XI0]:
        r = xi / params[P_XI0]
        lam2 = params[P_LAM2MAX] * (1.0 - r * r)
        for i in range(6):
            Linv[i, i] += lam2
    Ll = np.empty((6, 6))
    if not cholesky_inplace(Linv, Ll):
        lam2 = params[P_LAM2MAX]
        for i in range(6):
            Linv[i, i] += lam2
        cholesky_inplace(Linv, Ll)
    # u = a + A c - dJ v  (c = nle - g), F_tsk = Lambda u   (eqs. 2-4)
    u = np.empty(6)
    for i in range(6):
        s = a[i] - dJv[i]
        for k in range(n):
            s += A[i, k] * (nle[k] - g[k])
        u[i] = s
    cholesky_solve(Ll, u, F_tsk)
    for i in range(6):
        F_cmd[i] = F_tsk[i] + F_ext[i]
    # eq. 1: tau_tsk = J^T F_cmd
    tau_tsk = np.empty(n)
    for j in range(n):
        s = 0.0
        for i in range(6):
            s += J[i, j] * F_cmd[i]
        tau_tsk[j] = s
    # eq. 7
    tau_nl = np.empty(n)
    for j in range(n):
        s = 0.0
        for k in range(n):
            s += Minv[j, k] * W[k] * tau_tsk[k]
        tau_nl[j] = (
            -params[P_K1] * s
            - params[P_K2] * v[j]
            - 2.0 * params[P_K4] * (q[j] - q_mid[j]) / q_range2[j]
            + tau_extra[j]
        )
    if ok and params[P_K3] != 0.0:
        # B = (Jw Jw^T)^-1 Jw, grad_k = sum_ij B_ij H_ijk, tau += k3 xi grad
        col = np.empty(6)
        bcol = np.empty(6)
        B = np.empty((6, n))
        for j in range(n):
            for i in range(6):
                col[i] = Jw[i, j]
            cholesky_solve(Lj, col, bcol)
            for i in range(6):
                B[i, j] = bcol[i]
        Hf = H_raw.reshape(-1)
        k3xi = params[P_K3] * xi
        for k in range(n):
            s = 0.0
            for j in range(n):
                for i in range(6):
                    s += B[i, j] * Hf[i + 6 * j + 42 * k]
            tau_nl[k] += k3xi * s
    dz = elbow_pos[2] - params[P_ELBOW_MIN]
    if dz < 0.0:
        ex, ey = elbow_pos[0], elbow_pos[1]
        for j in range(4):
            jz = Jw[2, j] + Jw[3, j] * ey - Jw[4, j] * ex
            tau_nl[j] -= params[P_K5] * dz * jz
    # eqs. 5, 6: tau = tau_tsk + g + tau_nl - J^T Lambda (A tau_nl)
    y = np.empty(6)
    for i in range(6):
        s = 0.0
        for k in range(n):
            s += A[i, k] * tau_nl[k]
        y[i] = s
    z = np.empty(6)
    cholesky_solve(Ll, y, z)
    # saturation: scale the non-gravity part uniformly so every |tau_j| <= tau_max_j (direction kept)
    n_sat = 0
    finite = True
    scale = 1.0
    for j in range(n):
        s = 0.0
        for i in range(6):
            s += J[i, j] * z[i]
        t = tau_tsk[j] + g[j] + tau_nl[j] - s
        tau_raw[j] = t
        if not math.isfinite(t):
            finite = False
        lim = tau_max[j]
        saturated[j] = 0.0
        if t > lim or t < -lim:
            saturated[j] = 1.0
            n_sat += 1
            r = t - g[j]
            bound = lim if r > 0.0 else -lim
            sj = (bound - g[j]) / r if r != 0.0 else 0.0
            if sj < scale:
                scale = max(sj, 0.0)
    for j in range(n):
        t = g[j] + scale * (tau_raw[j] - g[j])
        lim = tau_max[j]
        tau[j] = min(lim, max(-lim, t))
    out[O_SCALE] = scale
    if not finite:
        n_sat = DIVERGED_TORQUE
    return n_sat, xi, lam2
