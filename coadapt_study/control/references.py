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

from coadapt_study.control import kernels as kn
from coadapt_study.protocol.control import TaskReference

#: Tool orientation reference: the tool axis (flange +z) points straight down.
TOOL_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


_KIND_CODE = {"static": kn.KIND_STATIC, "line_y": kn.KIND_LINE_Y, "circle": kn.KIND_CIRCLE}


class ReferenceSample:
    """One sample of a reference; arrays are reused from call to call.

    ``pos``, ``vel``, ``acc`` (3,) and ``rot`` (3x3) are views into one packed buffer ``packed``
    (layout ``kernels.R_*``: position, velocity, acceleration, row-major rotation, reference force),
    which the compiled controller kernel reads.
    """

    __slots__ = ("acc", "packed", "pos", "rot", "vel")

    def __init__(self, packed: np.ndarray | None = None) -> None:
        """``packed``: a buffer to view (N_REF floats; its rotation is set to TOOL_DOWN), or a new one."""
        self.packed = np.zeros(kn.N_REF) if packed is None else packed
        self.pos = self.packed[kn.R_POS : kn.R_POS + 3]
        self.vel = self.packed[kn.R_VEL : kn.R_VEL + 3]
        self.acc = self.packed[kn.R_ACC : kn.R_ACC + 3]
        self.rot = self.packed[kn.R_ROT : kn.R_ROT + 9].reshape(3, 3)
        self.rot[:] = TOOL_DOWN

    @property
    def force_n(self) -> float:
        """Reference contact force (N, >= 0)."""
        return float(self.packed[kn.R_FORCE])


class TaskTrajectory:
    """The reference of one task, evaluated at simulated time ``t`` (s) since the episode start.

    The evaluation itself is :func:`coadapt_study.control.kernels.reference_into`, compiled, so the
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
        p = np.zeros(kn.N_TRAJ)
        p[kn.T_KIND] = _KIND_CODE[task.kind]
        p[kn.T_X0], p[kn.T_Y0], p[kn.T_Z] = self.x0, self.y0, self.z_ref
        p[kn.T_OMEGA], p[kn.T_AMP], p[kn.T_RAMP] = (
            2.0 * math.pi / task.motion_period_s,
            task.motion_amplitude_m,
            task.ramp_s,
        )
        p[kn.T_FREF], p[kn.T_FRAMP] = task.reference_force_n, task.force_ramp_s
        p[kn.T_ROT : kn.T_ROT + 9] = TOOL_DOWN.reshape(-1)
        self.params = p
        self.sample_out = ReferenceSample()

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time ``t`` (s); the returned object is reused by the next call."""
        kn.reference_into(self.params, t, self.sample_out.packed)
        return self.sample_out

    def start_position(self) -> np.ndarray:
        """Where the tip starts: the path's start point, touching the surface (m)."""
        return np.array([self.x0, self.y0, self.touch_height_m])
