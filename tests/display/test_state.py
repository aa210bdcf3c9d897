"""DisplayState checks, glyph fallbacks, the fps meter, tick steps."""

from __future__ import annotations

import math

import pytest

from coadapt_study.display.errors import DisplayError
from coadapt_study.display.fps import FpsMeter
from coadapt_study.display.panel import nice_tick_step
from coadapt_study.display.state import PROMPT_START, DisplayState


@pytest.mark.parametrize("changes", [
    {"dominance": 1.5}, {"dominance": math.nan}, {"human_force_n": -1.0}, {"human_force_n": math.inf},
    {"progress": -0.1}, {"force_max_n": 0.0}, {"episode": 11, "episode_limit": 10}, {"episode_limit": 0},
    {"measured_force_n": math.nan},
])  # fmt: skip
def test_invalid_state_raises_display_error(changes) -> None:
    with pytest.raises(DisplayError):
        DisplayState(**changes)


def test_force_fraction_is_clipped_to_full_scale() -> None:
    assert DisplayState(human_force_n=25.0).force_fraction == 0.25
    assert DisplayState(human_force_n=250.0).force_fraction == 1.0


def test_force_readout_is_off_by_default() -> None:
    assert DisplayState().show_force_readout is False


def test_missing_cross_glyph_falls_back_to_words() -> None:
    import pygame

    from coadapt_study.display.text import TextCache

    text = TextCache(pygame)
    shown = text.displayable(PROMPT_START, 30)
    assert shown == "Press X (cross) to start"  # freesansbold has no ✕
    assert text.displayable("Episode running", 30) == "Episode running"


def test_fps_meter_over_the_last_frames() -> None:
    t = [0.0]
    meter = FpsMeter(window=5, clock=lambda: t[0])
    assert meter.fps == 0.0
    for _ in range(20):
        meter.tick()
        t[0] += 0.02
    assert meter.fps == pytest.approx(50.0)
    assert meter.frames == 6
    with pytest.raises(DisplayError):
        FpsMeter(window=0)


@pytest.mark.parametrize(("full", "step"), [(100.0, 20.0), (50.0, 10.0), (80.0, 20.0), (10.0, 2.0)])
def test_nice_tick_step(full, step) -> None:
    assert nice_tick_step(full) == step
