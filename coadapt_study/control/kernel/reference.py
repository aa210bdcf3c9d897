"""The compiled task reference: the pose, velocity, acceleration and contact force the tick tracks at t.

The path parameter ``s(t)`` has a speed rising from 0 to 1 by a quintic smoothstep over the ramp time, so
the path is traced exactly with no velocity or acceleration step. The parameters are the layout ``T_*``
and a sample the layout ``R_*`` (:mod:`~coadapt_study.control.kernel.layouts`);
:mod:`coadapt_study.control.references` builds the parameters from a task.
"""

from __future__ import annotations

import math

import numpy as np

from coadapt_study.control.kernel.jit import cached_njit
from coadapt_study.control.kernel.layouts import (
    KIND_LINE_Y,
    KIND_STATIC,
    R_ACC,
    R_FORCE,
    R_POS,
    R_ROT,
    R_VEL,
    T_AMP,
    T_FRAMP,
    T_FREF,
    T_KIND,
    T_OMEGA,
    T_RAMP,
    T_ROT,
    T_X0,
    T_Y0,
    T_Z,
)

#: SHA-256 of the modules compiled into these kernels (numba's cache tracks only this file: a change
#: there must change this file too; ``tests/control/kernel/test_layouts.py`` holds them equal).
COMPILED_IN = {"layouts.py": "15d11d87ee4a3f89599292a9dee03c32a10c535129f312bc8e32354d2a72d5a6"}


@cached_njit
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


@cached_njit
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
