"""`coadapt demo` (one episode on the session's path, screenshot headless) and `coadapt bench loop --json`."""

from __future__ import annotations

import json

import pygame
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from tests.display.pixels import red_mask

#: The scene occupies the left 70 % of the 1280 px frame; the panel's red contact dot is excluded.
SCENE_WIDTH_PX = round(0.7 * 1280)


def test_demo_synthetic_saves_a_contact_screenshot_and_prints_the_summary(tmp_path) -> None:
    shot = tmp_path / "demo.png"
    res = CliRunner().invoke(app, ["demo", "--device", "synthetic", "--screenshot", str(shot)])
    assert res.exit_code == 0, res.output
    img = pygame.surfarray.array3d(pygame.image.load(str(shot))).transpose(1, 0, 2)
    assert img.shape == (720, 1280, 3)
    assert img.std() > 10.0  # not blank
    assert red_mask(img[:, :SCENE_WIDTH_PX]).sum() > 50  # the contact marker in the scene
    for label in ("force MAE vs reference", "mean human force", "dominance", "rumble mean", str(shot)):
        assert label in res.stdout


def test_demo_with_an_unknown_device_exits_2_with_one_line_naming_it() -> None:
    res = CliRunner().invoke(app, ["demo", "--device", "bogus"])
    assert res.exit_code == 2
    assert res.stderr.count("\n") == 1
    assert res.stderr.startswith("error: ") and "bogus" in res.stderr
    assert res.stdout == ""


def test_bench_loop_prints_one_json_object_with_positive_figures() -> None:
    res = CliRunner().invoke(app, ["bench", "loop", "--json"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    for key in ("fps", "real_time_factor", "input_to_force_ms", "frames", "episode_s", "render_ms"):
        assert obj[key] > 0, key
