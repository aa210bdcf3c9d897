"""Frames per second over the last N frames."""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

from coadapt_study.display.errors import DisplayError


class FpsMeter:
    """Counts frames: ``tick()`` once per drawn frame, ``fps`` over the last ``window`` frame intervals.

    Args:
        window: number of frame intervals averaged (>= 1).
        clock: monotonic time in s.
    """

    def __init__(self, window: int = 60, clock: Callable[[], float] = time.perf_counter) -> None:
        if window < 1:
            raise DisplayError(f"FpsMeter window must be >= 1 frame, got {window}")
        self._clock = clock
        self._times: deque[float] = deque(maxlen=window + 1)

    def tick(self) -> None:
        """Record that a frame was drawn now."""
        self._times.append(self._clock())

    def reset(self) -> None:
        """Forget all frames (e.g. after a pause)."""
        self._times.clear()

    @property
    def frames(self) -> int:
        """Frames recorded in the window (at most ``window + 1``)."""
        return len(self._times)

    @property
    def fps(self) -> float:
        """Frames per second over the window; 0.0 before two frames were recorded."""
        if len(self._times) < 2:
            return 0.0
        span = self._times[-1] - self._times[0]
        return (len(self._times) - 1) / span if span > 0.0 else 0.0
