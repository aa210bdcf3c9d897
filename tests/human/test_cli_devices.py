"""``coadapt devices`` on a local Typer app (the main app wires the same ``register``)."""

from __future__ import annotations

import typer
from typer.testing import CliRunner

from coadapt_study.cli.devices import register


def _app() -> typer.Typer:
    app = typer.Typer()

    @app.callback()
    def main() -> None:
        """Test app."""

    register(app)
    return app


def test_devices_virtual_lists_the_virtual_ps4_pad(pygame_events) -> None:
    result = CliRunner().invoke(_app(), ["devices", "--virtual"])
    assert result.exit_code == 0, result.output
    assert "'Wireless Controller'" in result.stdout
    assert "vid:pid=054c:09cc" in result.stdout and "PS4 match" in result.stdout
    assert pygame_events.joystick.get_count() == 0  # detached again


def test_devices_require_without_pad_exits_2_with_one_line(pygame_events) -> None:
    result = CliRunner().invoke(_app(), ["devices", "--require"])
    assert result.exit_code == 2
    assert result.stderr.startswith("error: no PS4 pad found")
    assert result.stderr.count("\n") == 1


def test_devices_virtual_test_shows_force_and_rumbles(pygame_events) -> None:
    result = CliRunner().invoke(_app(), ["devices", "--virtual", "--test", "--seconds", "0.3"])
    assert result.exit_code == 0, result.output
    assert "testing PS4 pad 'Wireless Controller'" in result.stdout
    assert " N  rumble=1" in result.stdout
