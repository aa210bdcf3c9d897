"""Test-wide settings: headless rendering and SDL, one torch thread, shared (session-scoped) simulation
objects, the virtual PS4 pad."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
# One intra-op thread per test process, as every simulation job runs (ppo.training.single_thread), set
# before torch is imported: the suite runs one pytest-xdist worker per core, so a second torch thread per
# worker would only oversubscribe the cores (a Task 1 update costs ~5x the CPU time with 2 threads on a
# loaded 2-core machine). Tests of results that depend on the thread count set it themselves.
os.environ.setdefault("OMP_NUM_THREADS", "1")

from collections.abc import Iterator
from typing import Any

import pytest

from coadapt_study.protocol import Protocol, load_protocol
from coadapt_study.protocol.loader import shipped_protocol


@pytest.fixture(scope="session")
def protocol() -> Protocol:
    """The shipped protocol (``protocols/coadaptation.yaml``), loaded and validated: every test that needs
    a study's settings takes them from it (or from ``shipped_protocol()`` outside a fixture), since a
    protocol has no defaults for what defines a study."""
    return shipped_protocol()


@pytest.fixture(scope="session")
def easy_protocol() -> Protocol:
    """The earlier, easy regime (protocols/coadaptation-easy.yaml): the untrained policy already presses."""
    from coadapt_study.protocol.loader import repo_protocols_dir

    return load_protocol(repo_protocols_dir() / "coadaptation-easy.yaml")


@pytest.fixture(scope="session")
def loop(protocol: Protocol):
    """One closed control loop (plant + controller) shared by the control and sim tests."""
    from coadapt_study.loop import ControlLoop

    return ControlLoop(protocol)


@pytest.fixture
def pygame_events() -> Any:
    """pygame with its event system (dummy video driver); skipped on a machine with a real pad attached, and
    no joystick may be left over from other tests."""
    from coadapt_study.human.devices.base import pygame_with_events

    pg = pygame_with_events()
    pg.event.pump()
    if pg.joystick.get_count():
        pytest.skip("a joystick is attached: this test needs a machine without game pads")
    return pg


@pytest.fixture
def virtual_pad(pygame_events: Any) -> Iterator[Any]:
    """SDL's virtual DualShock 4, attached for one test and detached after it."""
    from coadapt_study.human.devices.base import pygame_with_events
    from coadapt_study.human.devices.virtual import VirtualPad

    pad = VirtualPad()
    pad.attach()
    pygame_events.event.pump()
    yield pad
    pad.detach()
    pygame_with_events().event.pump()  # the window of the session or demo closed the video subsystem
