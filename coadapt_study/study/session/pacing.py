"""The wall clock a paced session keeps: real time for a person, or an accelerated one for rehearsals.

A person's session waits for each agent tick's deadline (:class:`~coadapt_study.human.channel.HumanChannel`),
for the rumble demonstration's steps and for the "press ✕ to start" prompt. All of them take their clock
and their sleep from one :class:`Pacing`, so an end-to-end test (or an experimenter's dry run) can run the
very same paced session ``speed`` times faster than real time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Pacing:
    """A monotonic clock (s) and a matching sleep (s) for a paced session."""

    clock: Callable[[], float] = time.perf_counter
    sleep: Callable[[float], None] = time.sleep

    @classmethod
    def accelerated(cls, speed: float) -> Pacing:
        """A clock that runs ``speed`` times faster than the wall clock (``speed`` > 0; 1 = real time).

        ``sleep(s)`` then takes ``s / speed`` wall seconds, and ``clock()`` advances by ``speed`` s per
        wall second, so deadlines, the schedule's drift correction and late-tick counts keep their
        meaning in the accelerated time.
        """
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        t0 = time.perf_counter()

        def clock() -> float:
            return t0 + (time.perf_counter() - t0) * speed

        def sleep(seconds: float) -> None:
            time.sleep(max(0.0, seconds) / speed)

        return cls(clock, sleep)


#: Real time.
REAL_TIME = Pacing()
