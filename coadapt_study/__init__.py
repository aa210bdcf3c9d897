"""coadapt-study: run, simulate and analyse human-robot co-adaptation studies for contact tasks.

Sign convention, used everywhere: world frame, +z up. Forces that press the tool onto the surface are
reported as *press* magnitudes in N (>= 0), acting along -z; contact force is the surface's normal force
on the tool, in N (>= 0).
"""

from __future__ import annotations

import os as _os

# Headless machines (no DISPLAY): render offscreen through EGL unless the user chose a backend.
if not _os.environ.get("DISPLAY") and not _os.environ.get("WAYLAND_DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"

from coadapt_study.learning.registration import register_envs

register_envs()

__all__ = ["__version__"]
