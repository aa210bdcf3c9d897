"""Task references: x_ref, x_dot_ref, x_ddot_ref and F_ref(t) for Tasks 1-3.

- Task 1 (``static``): a fixed tool pose, z ``z_offset_m`` above the touching height.
- Task 2 (``line_y``): back and forth along y, ``y = y0 + A sin(omega s(t))``.
- Task 3 (``circle``): a circle of radius A in x-y through the start point,
  ``x = x0 + A sin(omega s)``, ``y = y0 + A (1 - cos(omega s))``.

The motion starts smoothly: the path parameter ``s(t)`` has a speed that rises from 0 to 1 with a
quintic smoothstep over ``ramp_s`` (so the path is traced exactly, with no velocity or acceleration
step), and the reference force rises as ``F_ref * smoothstep(t / force_ramp_s)``. Positions in m, velocities
in m/s, accelerations in m/s^2, forces in N (contact normal force, >= 0).
"""

from __future__ import annotations

import math

import numpy as np

from coadapt_study.control.kernel import layouts as kl
from coadapt_study.control.kernel.reference import reference_into
from coadapt_study.protocol.control import TaskReference

#: Tool orientation reference: the tool axis (flange +z) points straight down.
TOOL_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


_KIND_CODE = {"static": kl.KIND_STATIC, "line_y": kl.KIND_LINE_Y, "circle": kl.KIND_CIRCLE}


class ReferenceSample:
    """One sample of a reference; arrays are reused from call to call.

    ``pos``, ``vel``, ``acc`` (3,) and ``rot`` (3x3) are views into one packed buffer ``packed``
    (layout ``kernel.layouts.R_*``: position, velocity, acceleration, row-major rotation, reference force),
    which the compiled controller kernel reads.
    """

    __slots__ = ("acc", "packed", "pos", "rot", "vel")

    def __init__(self, packed: np.ndarray | None = None) -> None:
        """``packed``: a buffer to view (N_REF floats; its rotation is set to TOOL_DOWN), or a new one."""
        self.packed = np.zeros(kl.N_REF) if packed is None else packed
        self.pos = self.packed[kl.R_POS : kl.R_POS + 3]
        self.vel = self.packed[kl.R_VEL : kl.R_VEL + 3]
        self.acc = self.packed[kl.R_ACC : kl.R_ACC + 3]
        self.rot = self.packed[kl.R_ROT : kl.R_ROT + 9].reshape(3, 3)
        self.rot[:] = TOOL_DOWN

    @property
    def force_n(self) -> float:
        """Reference contact force (N, >= 0)."""
        return float(self.packed[kl.R_FORCE])


class TaskTrajectory:
    """The reference of one task, evaluated at simulated time ``t`` (s) since the episode start.

    The evaluation itself is :func:`coadapt_study.control.kernel.reference.reference_into`, compiled, so the
    controller kernel can evaluate the same reference inside its tick; ``params`` holds its inputs.
    """

    def __init__(self, task: TaskReference, touch_height_m: float, z_offset_m: float | None = None) -> None:
        """``touch_height_m``: tip-centre height at which the tip touches the surface (m).
        ``z_offset_m`` overrides the protocol's z offset (e.g. to track in free space)."""
        self.task = task
        self.x0, self.y0 = task.start_xy_m
        offset = task.z_offset_m if z_offset_m is None else z_offset_m
        self.z_ref = touch_height_m + offset
        self.touch_height_m = touch_height_m
        p = np.zeros(kl.N_TRAJ)
        p[kl.T_KIND] = _KIND_CODE[task.kind]
        p[kl.T_X0], p[kl.T_Y0], p[kl.T_Z] = self.x0, self.y0, self.z_ref
        p[kl.T_OMEGA], p[kl.T_AMP], p[kl.T_RAMP] = (
            2.0 * math.pi / task.motion_period_s,
            task.motion_amplitude_m,
            task.ramp_s,
        )
        p[kl.T_FREF], p[kl.T_FRAMP] = task.reference_force_n, task.force_ramp_s
        p[kl.T_ROT : kl.T_ROT + 9] = TOOL_DOWN.reshape(-1)
        self.params = p
        self.sample_out = ReferenceSample()

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time ``t`` (s); the returned object is reused by the next call."""
        reference_into(self.params, t, self.sample_out.packed)
        return self.sample_out

    def start_position(self) -> np.ndarray:
        """Where the tip starts: the path's start point, touching the surface (m)."""
        return np.array([self.x0, self.y0, self.touch_height_m])
