"""Stand-ins for what a session drives, each recording what it is asked: a hand-driven clock
(:class:`FakeClock`), a device that replays commands (:class:`ListDevice`), and a window and a plant
without pygame's window or MuJoCo (:class:`FakeDisplay`, :class:`FakePlant`).
"""

from __future__ import annotations

from typing import Any

import pygame

from coadapt_study.human.channel import DisplayPercept
from coadapt_study.human.devices.base import HumanCommand, HumanDevice

#: What a FakePlant hands out as its MuJoCo data unless told otherwise.
PLANT_DATA = "plant-data"


class FakeClock:
    """A monotonic clock (s) the test drives, for code that takes ``clock=`` and ``sleep=`` callables:
    ``advance(dt)`` stands for time passing (e.g. the env's computation between ticks); ``sleep(dt)``
    advances it too and records the requested sleep."""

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


class ListDevice(HumanDevice):
    """A human device that replays a list of commands (the last one repeats); records every call it
    receives."""

    def __init__(self, commands: list[HumanCommand]) -> None:
        super().__init__()
        self.commands = commands
        self.i = 0
        self.calls: list[tuple[str, Any]] = []

    @property
    def name(self) -> str:
        return "list"

    def _open(self) -> None: ...

    def _close(self) -> None: ...

    def _read(self) -> HumanCommand:
        self.calls.append(("read", None))
        cmd = self.commands[min(self.i, len(self.commands) - 1)]
        self.i += 1
        return cmd

    def _send_feedback(self, intensity: float) -> None:
        self.calls.append(("send_feedback", intensity))

    def observe(self, percept: DisplayPercept) -> None:
        self.calls.append(("observe", percept))

    def new_episode(self) -> None:
        self.calls.append(("new_episode", None))


class FakePlant:
    """Stands for ``MujocoPlant``: ``data`` is handed to the display, ``update_marker`` calls are counted."""

    def __init__(self, data: Any = PLANT_DATA) -> None:
        self.data = data
        self.marker_updates = 0

    def update_marker(self) -> None:
        self.marker_updates += 1


class FakeDisplay:
    """Stands for ``StudyDisplay``: records every drawn ``(data, state)`` (``frames``; the states alone in
    ``states``) and checks the data is ``expected_data``; ``pump`` hands out the pygame events queued
    for each poll and sets ``quit_requested`` from poll ``quit_at`` on."""

    pygame = pygame

    def __init__(
        self,
        events_per_poll: list[list[Any]] | None = None,
        quit_at: int | None = None,
        expected_data: Any = PLANT_DATA,
    ) -> None:
        self.frames: list[tuple[Any, Any]] = []
        self.states: list[Any] = []
        self.events_per_poll = events_per_poll or []
        self.pumps = 0
        self.quit_at = quit_at
        self.quit_requested = False
        self.expected_data = expected_data

    def draw(self, data: Any, state: Any) -> None:
        assert data == self.expected_data
        self.frames.append((data, state))
        self.states.append(state)

    def pump(self) -> list[Any]:
        events = self.events_per_poll[self.pumps] if self.pumps < len(self.events_per_poll) else []
        if self.quit_at is not None and self.pumps >= self.quit_at:
            self.quit_requested = True
        self.pumps += 1
        return events
