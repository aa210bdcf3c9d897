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

from coadapt_study.protocol.control import TaskReference

#: Tool orientation reference: the tool axis (flange +z) points straight down.
TOOL_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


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


class ReferenceSample:
    """One sample of a reference; arrays are reused from call to call.

    ``pos``, ``vel``, ``acc`` (3,) and ``rot`` (3x3) are views into one packed buffer ``packed``
    (18 floats: position, velocity, acceleration, row-major rotation), which the compiled controller
    kernel reads in one argument.
    """

    __slots__ = ("acc", "force_n", "packed", "pos", "rot", "vel")

    def __init__(self) -> None:
        self.packed = np.zeros(18)
        self.pos = self.packed[0:3]
        self.vel = self.packed[3:6]
        self.acc = self.packed[6:9]
        self.rot = self.packed[9:18].reshape(3, 3)
        self.rot[:] = TOOL_DOWN
        self.force_n = 0.0


class TaskTrajectory:
    """The reference of one task, evaluated at simulated time ``t`` (s) since the episode start."""

    def __init__(self, task: TaskReference, touch_height_m: float, z_offset_m: float | None = None) -> None:
        """``touch_height_m``: tip-centre height at which the tip touches the surface (m).
        ``z_offset_m`` overrides the protocol's z offset (e.g. to track in free space)."""
        self.task = task
        self.x0, self.y0 = task.start_xy_m
        offset = task.z_offset_m if z_offset_m is None else z_offset_m
        self.z_ref = touch_height_m + offset
        self.touch_height_m = touch_height_m
        self.omega = 2.0 * math.pi / task.period_s
        self.amp = task.amplitude_m
        self.ramp = task.ramp_s
        self.kind = task.kind
        self.sample_out = ReferenceSample()

    def _path(self, t: float) -> tuple[float, float, float]:
        """Path parameter s(t) (s) and its first two time derivatives."""
        r = self.ramp
        if r <= 0.0:
            return t, 1.0, 0.0
        if t >= r:
            return t - 0.5 * r, 1.0, 0.0
        u = t / r
        u4 = u**4
        s = r * u4 * (2.5 - 3.0 * u + u * u)  # integral of smoothstep
        sd, sdd, _ = smoothstep(u)
        return s, sd, sdd / r

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time ``t`` (s); the returned object is reused by the next call."""
        out = self.sample_out
        pos, vel, acc = out.pos, out.vel, out.acc
        pos[0], pos[1], pos[2] = self.x0, self.y0, self.z_ref
        vel[:] = 0.0
        acc[:] = 0.0
        if self.kind != "static":
            s, sd, sdd = self._path(t)
            w, a = self.omega, self.amp
            sn, cs = math.sin(w * s), math.cos(w * s)
            if self.kind == "line_y":
                pos[1] += a * sn
                vel[1] = a * w * cs * sd
                acc[1] = -a * w * w * sn * sd * sd + a * w * cs * sdd
            else:  # circle
                pos[0] += a * sn
                pos[1] += a * (1.0 - cs)
                vel[0] = a * w * cs * sd
                vel[1] = a * w * sn * sd
                acc[0] = -a * w * w * sn * sd * sd + a * w * cs * sdd
                acc[1] = a * w * w * cs * sd * sd + a * w * sn * sdd
        fr = self.task.force_ramp_s
        out.force_n = self.task.reference_force_n * (smoothstep(t / fr)[0] if fr > 0 else 1.0)
        return out

    def start_position(self) -> np.ndarray:
        """Where the tip starts: the path's start point, touching the surface (m)."""
        return np.array([self.x0, self.y0, self.touch_height_m])
