"""The demo screenshot helper and the display frame-timing benchmark (short run)."""

from __future__ import annotations

import pygame

from coadapt_study.bench.loop_display import measure_display_fps
from coadapt_study.display import render_demo_screenshot

from .pixels import red_mask


def test_demo_screenshot_in_contact_shows_the_marker(tmp_path) -> None:
    path = render_demo_screenshot(tmp_path / "demo.png", in_contact=True, width=640, height=360)
    img = pygame.surfarray.array3d(pygame.image.load(str(path))).transpose(1, 0, 2)
    assert img.shape == (360, 640, 3)
    assert red_mask(img[:, : round(0.7 * 640)]).sum() > 50


def test_measure_display_fps_reports_the_frame_timing() -> None:
    result = measure_display_fps(0.3, width=640, height=360, render_scale=0.5)
    assert set(result) >= {"fps", "render_ms", "compose_ms"}
    assert result["fps"] > 0.0 and result["render_ms"] > 0.0 and result["compose_ms"] > 0.0
