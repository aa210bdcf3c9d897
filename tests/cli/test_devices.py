"""``coadapt devices`` on a local Typer app (the main app wires the same ``register``)."""

from __future__ import annotations

import re

import pytest
from typer.testing import CliRunner

from coadapt_study.cli.devices import register
from coadapt_study.human.feedback import vibrotactile_intensity
from coadapt_study.protocol.loader import shipped_protocol
from tests.support.cli import app_with


def test_devices_virtual_lists_the_virtual_ps4_pad(pygame_events) -> None:
    result = CliRunner().invoke(app_with(register), ["devices", "--virtual"])
    assert result.exit_code == 0, result.output
    assert "'Wireless Controller'" in result.stdout
    assert "vid:pid=054c:09cc" in result.stdout and "PS4 match" in result.stdout
    assert pygame_events.joystick.get_count() == 0  # detached again


def test_devices_require_without_pad_exits_2_with_one_line(pygame_events) -> None:
    result = CliRunner().invoke(app_with(register), ["devices", "--require"])
    assert result.exit_code == 2
    assert result.stderr.startswith("error: no PS4 pad found")
    assert result.stderr.count("\n") == 1


def test_devices_virtual_test_shows_force_and_rumbles(pygame_events, tmp_path) -> None:
    shot = tmp_path / "pad.png"
    result = CliRunner().invoke(
        app_with(register), ["devices", "--virtual", "--test", "--seconds", "2.2", "--screenshot", str(shot)]
    )
    assert result.exit_code == 0, result.output
    assert "tested PS4 pad 'Wireless Controller'" in result.stdout
    lines = [line for line in result.stdout.splitlines() if line.startswith("t=")]
    assert len(lines) >= 10
    fb = shipped_protocol().human.feedback
    for line in lines:  # the rumble sent follows eq. 13 of the sweep's force error
        fields = dict(re.findall(r"(\w+)=\s*([-+\d.]+)", line))
        expected = vibrotactile_intensity(float(fields["error"]), fb)
        assert float(fields["rumble"]) == pytest.approx(expected, abs=2e-3)
    forces = [float(re.search(r"force=\s*([\d.]+) N", line).group(1)) for line in lines]
    assert max(forces) > 90.0 and min(forces) < 60.0  # the virtual stick sweeps
    assert "buttons seen: confirm, back, end_early, pause, up, down, left, right" in result.stdout
    img = pygame_events.image.load(str(shot))
    assert img.get_size() == (1280, 720)
    assert pygame_events.surfarray.array3d(img).std() > 10.0
