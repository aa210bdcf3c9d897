"""`coadapt demo` with a person's device: SDL's virtual DualShock 4 held by a thread, paced at wall clock.

The demo asks the device whether a person holds it (``paced``): then it waits for ✕ on the session's start
screen before the episode and runs the episode at wall-clock pace.
"""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MUJOCO_GL", "egl")

import threading

import pygame
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.human.devices.virtual import VirtualPad
from coadapt_study.study.demo_episode import run_demo
from tests.display.pixels import red_mask

RIGHT_Y, CROSS = 3, 0
STICK = -0.7  # pushed forward: (0.7 - 0.08) / 0.92 of full scale = 67.4 N
#: The scene occupies the left 70 % of the 1280 px frame; the panel's red contact dot is excluded.
SCENE_WIDTH_PX = round(0.7 * 1280)


def _hold(pad: VirtualPad, stop: threading.Event, started: threading.Event) -> None:
    """The stick held forward; ✕ pressed once the demo has been waiting for a while, and held until the
    demo returns. SDL reports a virtual pad's buttons as their state at each poll, so a tap shorter than
    one start-screen frame (slow on a loaded machine) could fall between two polls and never arrive, and a
    press before the prompt would be drained as stale when the device opens."""
    pad.set_axis(RIGHT_Y, STICK)
    while not started.wait(0.1):
        if stop.is_set():
            return
    stop.wait(0.3)
    pad.set_button(CROSS, True)
    stop.wait()
    pad.set_button(CROSS, False)


def test_a_pad_demo_waits_for_cross_then_runs_one_paced_episode(tmp_path, virtual_pad) -> None:
    stop, started = threading.Event(), threading.Event()
    said: list[str] = []

    def say(line: str) -> None:
        said.append(line)
        started.set()  # the demo prompts for ✕ just before it starts waiting

    holder = threading.Thread(target=_hold, args=(virtual_pad, stop, started), daemon=True)
    holder.start()
    shot = tmp_path / "pad_demo.png"
    try:
        result = run_demo("ps4", screenshot=shot, display=False, say=say)
    finally:
        stop.set()
        holder.join()

    assert any("press X (cross)" in line for line in said)
    assert result.steps == 200 and not result.ended_early  # the whole 4 s episode of task 1
    assert result.wall_s >= 0.9 * result.sim_s  # paced at wall clock, not as fast as the CPU allows
    assert result.f_human_mean_n > 40.0  # the held stick's 67.4 N (after the unit delay)
    assert result.rumble_mean > 0.0 and virtual_pad.rumble_log  # the pad rumbled
    assert result.screenshot == shot and result.screenshot_in_contact
    img = pygame.surfarray.array3d(pygame.image.load(str(shot))).transpose(1, 0, 2)
    assert red_mask(img[:, :SCENE_WIDTH_PX]).sum() > 50


def test_a_keyboard_demo_without_the_window_exits_2_naming_the_device() -> None:
    res = CliRunner().invoke(app, ["demo", "--device", "keyboard", "--no-display"])
    assert res.exit_code == 2
    assert res.stderr.count("\n") == 1
    assert "device 'keyboard' reads keys through the display window" in res.stderr
