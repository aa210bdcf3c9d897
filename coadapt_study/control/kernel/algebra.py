"""Compiled linear and spatial algebra of the controller tick: Cholesky factor and solve, SO(3) log, and
the spatial motion and force cross products, each on preallocated arrays (nothing allocates per call).
"""

from __future__ import annotations

import math

import numpy as np

from coadapt_study.control.kernel.jit import cached_njit


@cached_njit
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


@cached_njit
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


@cached_njit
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


@cached_njit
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


@cached_njit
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
