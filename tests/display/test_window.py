"""StudyDisplay: the panel follows the state, frames are deterministic, screenshots are written."""

from __future__ import annotations

import dataclasses

import numpy as np
import pygame
import pytest

from coadapt_study.display import panel as pn
from coadapt_study.display.errors import DisplayError
from coadapt_study.display.state import PROMPT_START, DisplayState
from coadapt_study.display.window import StudyDisplay

from .pixels import color_mask, crop, red_mask

BASE = DisplayState(
    human_force_n=50.0, dominance=0.5, episode=3, episode_limit=10, task="Task 1: static press", prompt="Go"
)


def draw(display: StudyDisplay, data, **changes) -> np.ndarray:
    display.draw(data, dataclasses.replace(BASE, **changes))
    return display.frame_array()


def bar_fill_px(display: StudyDisplay, img: np.ndarray) -> int:
    """Height (px) of the input bar's fill, read down the bar's centre column."""
    x, y, w, h = display.layout.input_bar
    column = crop(img, (x + w // 2, y, 1, h))[:, 0]
    return int(color_mask(column, pn.HUMAN).sum())


def pointer_x(display: StudyDisplay, img: np.ndarray) -> float:
    """Column (px, window coordinates) of the dominance pointer, read along the gauge's middle row."""
    x, y, w, h = display.layout.dominance_gauge
    row = crop(img, (x, y + h // 2, w, 1))[0]
    cols = np.nonzero(color_mask(row, pn.POINTER))[0]
    assert cols.size > 0, "no pointer on the gauge"
    return x + float(cols.mean())


def test_input_bar_height_follows_the_force(display, contact_scene) -> None:
    data = contact_scene.plant.data
    h = display.layout.input_bar[3]
    low = bar_fill_px(display, draw(display, data, human_force_n=20.0))
    high = bar_fill_px(display, draw(display, data, human_force_n=80.0))
    assert low == pytest.approx(0.2 * h, abs=2)
    assert high == pytest.approx(0.8 * h, abs=2)
    full = bar_fill_px(display, draw(display, data, human_force_n=150.0))  # clipped at force_max_n
    assert full == h


def test_dominance_pointer_moves_from_human_to_robot_end(display, contact_scene) -> None:
    data = contact_scene.plant.data
    x, _, w, _ = display.layout.dominance_gauge
    at_02 = pointer_x(display, draw(display, data, dominance=0.2))
    at_08 = pointer_x(display, draw(display, data, dominance=0.8))
    assert at_02 == pytest.approx(x + 0.2 * (w - 1), abs=2)
    assert at_08 == pytest.approx(x + 0.8 * (w - 1), abs=2)


def test_no_dominance_value_draws_no_pointer(display, contact_scene) -> None:
    img = draw(display, contact_scene.plant.data, dominance=None)
    assert not color_mask(crop(img, display.layout.dominance_gauge), pn.POINTER).any()


def test_episode_text_changes_with_the_episode(display, contact_scene) -> None:
    data = contact_scene.plant.data
    L = display.layout
    header = (L.panel[0], 0, L.panel[2], L.task_y)
    ep3 = crop(draw(display, data, episode=3), header)
    ep4 = crop(draw(display, data, episode=4), header)
    assert not np.array_equal(ep3, ep4)
    assert np.array_equal(ep3, crop(draw(display, data, episode=3), header))


def test_progress_bar_only_during_an_update(display, contact_scene) -> None:
    data = contact_scene.plant.data
    rect = display.layout.progress_bar
    assert not color_mask(crop(draw(display, data), rect), pn.PROGRESS).any()
    quarter = color_mask(crop(draw(display, data, progress=0.25), rect), pn.PROGRESS).any(axis=0).sum()
    three_q = color_mask(crop(draw(display, data, progress=0.75), rect), pn.PROGRESS).any(axis=0).sum()
    assert quarter == pytest.approx(0.25 * rect[2], abs=2)
    assert three_q == pytest.approx(0.75 * rect[2], abs=2)


def test_long_prompt_wraps_above_the_progress_bar(display, contact_scene) -> None:
    img = draw(display, contact_scene.plant.data, prompt="word " * 40, progress=0.5)
    L = display.layout
    panel = crop(img, L.panel)
    rows = np.nonzero(color_mask(panel, pn.PROMPT).any(axis=1))[0]
    assert rows.size > 0
    assert rows.min() >= L.prompt_y and rows.max() < L.progress_bar[1]


def test_force_readout_hidden_unless_enabled(display, contact_scene) -> None:
    data = contact_scene.plant.data
    plain = draw(display, data)
    with_values = draw(display, data, measured_force_n=56.0, reference_force_n=80.0)
    shown = draw(display, data, measured_force_n=56.0, reference_force_n=80.0, show_force_readout=True)
    assert np.array_equal(plain, with_values)
    assert not np.array_equal(plain, shown)


def test_scene_region_shows_the_red_marker_in_contact(display, contact_scene) -> None:
    img = draw(display, contact_scene.plant.data)
    assert red_mask(crop(img, display.layout.scene)).sum() > 500


def test_same_state_draws_identical_frames(display, contact_scene) -> None:
    data = contact_scene.plant.data
    assert np.array_equal(draw(display, data, prompt=PROMPT_START), draw(display, data, prompt=PROMPT_START))


def test_windowed_frames_equal_headless_frames(display, contact_scene) -> None:
    """With SDL's dummy driver a real (invisible) window is opened; its frames match the headless ones."""
    data = contact_scene.plant.data
    headless = draw(display, data, human_force_n=33.0, contact=True)
    with StudyDisplay(contact_scene.plant.model, 1280, 720, headless=False) as windowed:
        assert pygame.display.get_surface() is not None
        windowed.draw(data, dataclasses.replace(BASE, human_force_n=33.0, contact=True))
        shown = np.asarray(pygame.surfarray.array3d(pygame.display.get_surface())).transpose(1, 0, 2)
        assert np.array_equal(windowed.frame_array(), headless)
        assert np.array_equal(shown, headless)


def test_screenshot_writes_a_non_blank_png(display, contact_scene, tmp_path) -> None:
    draw(display, contact_scene.plant.data)
    path = display.screenshot(tmp_path / "shots" / "frame.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = pygame.surfarray.array3d(pygame.image.load(str(path)))
    assert img.shape == (1280, 720, 3)
    assert img.std() > 20.0


def test_screenshot_before_any_frame_raises(contact_scene, tmp_path) -> None:
    with (
        StudyDisplay(contact_scene.plant.model, 640, 360, headless=True, render_scale=0.5) as d,
        pytest.raises(DisplayError, match="nothing drawn"),
    ):
        d.screenshot(tmp_path / "x.png")


def test_pump_returns_window_events_and_leaves_joystick_events(display) -> None:
    pygame.display.init()
    pygame.event.clear()
    pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_UP, mod=0, unicode="", scancode=0))
    pygame.event.post(pygame.event.Event(pygame.JOYBUTTONDOWN, button=0, joy=0, instance_id=0))
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    events = display.pump()
    assert [e.type for e in events] == [pygame.KEYDOWN, pygame.QUIT]
    assert display.quit_requested
    assert [e.type for e in pygame.event.get(eventtype=pygame.JOYBUTTONDOWN)] == [pygame.JOYBUTTONDOWN]
    display.quit_requested = False


def test_fps_meter_counts_drawn_frames(display, contact_scene) -> None:
    display.fps_meter.reset()
    for _ in range(3):
        display.draw(contact_scene.plant.data, BASE)
    assert display.fps_meter.frames == 3
    assert display.fps_meter.fps > 0.0
    assert display.last_timing.render_ms > 0.0


def test_half_scale_render_fills_the_scene_region(contact_scene) -> None:
    with StudyDisplay(contact_scene.plant.model, 640, 360, headless=True, render_scale=0.5) as d:
        d.draw(contact_scene.plant.data, BASE)
        scene = crop(d.frame_array(), d.layout.scene)
        assert d.renderer.width == round(0.5 * d.layout.scene[2])
        assert red_mask(scene).sum() > 20
        assert scene[:, -1].std() > 0.0  # the right-most column is rendered, not left black


def test_threaded_frames_equal_synchronous_frames(display, contact_scene) -> None:
    """The worker draws from a snapshot of the joint and marker positions: the same picture as a
    synchronous draw of those positions (after mj_step the plant's own xpos lag its qpos by a step)."""
    import mujoco

    model, data = contact_scene.plant.model, contact_scene.plant.data
    current = mujoco.MjData(model)
    current.qpos[:], current.mocap_pos[:], current.mocap_quat[:] = data.qpos, data.mocap_pos, data.mocap_quat
    mujoco.mj_forward(model, current)
    state = DisplayState(human_force_n=42.0, dominance=0.3, episode=2, episode_limit=10, contact=True)
    display.draw(current, state)
    sync = display.frame_array()
    with StudyDisplay(contact_scene.plant.model, 1280, 720, headless=True, threaded=True) as threaded:
        threaded.draw(contact_scene.plant.data, state)
        assert threaded.wait_for_frame()
        assert threaded.frames_drawn == 1
        assert np.array_equal(threaded.frame_array(), sync)


def test_threaded_draw_returns_at_once_and_drops_frames_it_cannot_draw(contact_scene) -> None:
    """The caller never waits for a render: 50 draws take far less than 50 renders would."""
    import time

    state = DisplayState(human_force_n=10.0, dominance=0.5, contact=True)
    with StudyDisplay(contact_scene.plant.model, 1280, 720, headless=True, threaded=True) as threaded:
        threaded.draw(contact_scene.plant.data, state)
        threaded.wait_for_frame()
        render_s = threaded.last_timing.render_ms / 1e3
        t0 = time.perf_counter()
        for _ in range(50):
            threaded.draw(contact_scene.plant.data, state)
        submit_s = time.perf_counter() - t0
        assert threaded.wait_for_frame()
        assert submit_s < 50 * render_s / 2
        assert threaded.frames_dropped > 0
        assert threaded.frames_drawn + threaded.frames_dropped == 51
