"""coadapt-study: run, simulate and analyse human-robot co-adaptation studies for contact tasks.

Sign convention, used everywhere: world frame, +z up. Forces that press the tool onto the surface are
reported as *press* magnitudes in N (>= 0), acting along -z; contact force is the surface's normal force
on the tool, in N (>= 0).
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
