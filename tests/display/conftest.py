"""Headless rendering (EGL) and pygame without a screen; one demo scene per contact state per session."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from collections.abc import Iterator

import pytest

from coadapt_study.display.demo import DemoScene, build_demo_scene
from coadapt_study.display.window import StudyDisplay


@pytest.fixture(scope="session")
def contact_scene() -> DemoScene:
    """The tool pressed onto the table (contact force ~56 N), marker shown."""
    scene = build_demo_scene(in_contact=True)
    assert scene.plant.model.geom_rgba[scene.plant.marker_geom, 3] == 1.0
    return scene


@pytest.fixture(scope="session")
def air_scene() -> DemoScene:
    """The tool held above the table, marker hidden."""
    scene = build_demo_scene(in_contact=False)
    assert scene.plant.model.geom_rgba[scene.plant.marker_geom, 3] == 0.0
    return scene


@pytest.fixture(scope="session")
def display(contact_scene: DemoScene) -> Iterator[StudyDisplay]:
    """A headless 1280x720 display of the contact scene."""
    with StudyDisplay(contact_scene.plant.model, 1280, 720, headless=True) as d:
        yield d
