"""Headless pygame/SDL for the human-side tests, the virtual PS4 pad and a fake clock."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from collections.abc import Iterator

import pytest

from coadapt_study.human.devices.base import pygame_with_events


class FakeClock:
    """A monotonic clock the test advances by hand (s)."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock(100.0)


@pytest.fixture
def pygame_events():
    """pygame with its event system (dummy video driver); no joystick may be left over from other tests."""
    pg = pygame_with_events()
    pg.event.pump()
    if pg.joystick.get_count():
        pytest.skip("a joystick is attached: these tests need a machine without game pads")
    return pg


@pytest.fixture
def virtual_pad(pygame_events) -> Iterator:
    """An attached virtual DualShock 4; detached after the test."""
    from coadapt_study.human.devices.virtual import VirtualPad

    pad = VirtualPad()
    pad.attach()
    pygame_events.event.pump()
    yield pad
    pad.detach()
    pygame_events.event.pump()
