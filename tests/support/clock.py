"""A hand-driven monotonic clock for code that takes ``clock=`` and ``sleep=`` callables."""

from __future__ import annotations


class FakeClock:
    """A monotonic clock (s) the test drives: ``advance(dt)`` stands for time passing (e.g. the env's
    computation between ticks); ``sleep(dt)`` advances it too and records the requested sleep."""

    def __init__(self, t: float = 100.0) -> None:
        self.t = t
        self.sleeps: list[float] = []

    def __call__(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt

    def sleep(self, dt: float) -> None:
        self.sleeps.append(dt)
        self.t += dt
