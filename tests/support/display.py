"""A window and a plant that record what the runner asks of them (no pygame window, no MuJoCo)."""

from __future__ import annotations

from typing import Any

import pygame

#: What a FakePlant hands out as its MuJoCo data unless told otherwise.
PLANT_DATA = "plant-data"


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
