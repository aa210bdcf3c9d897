"""Test-wide settings: headless rendering and SDL, shared (session-scoped) simulation objects."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import pytest

from coadapt_study.protocol import Protocol, load_protocol


@pytest.fixture(scope="session")
def protocol() -> Protocol:
    """The repository's protocol file, loaded and validated."""
    return load_protocol()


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
