"""Scripted device: deterministic replay from a function or a CSV force script."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices import HumanCommand, ScriptedDevice


def _csv(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "script.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_function_script_uses_tick_time_not_wall_clock() -> None:
    with ScriptedDevice(lambda t: 10.0 * t, force_max_n=100.0, tick_s=0.5) as device:
        assert [device.read().force_n for _ in range(4)] == [0.0, 5.0, 10.0, 15.0]
    with ScriptedDevice(lambda t: 10.0 * t, force_max_n=100.0, tick_s=0.5) as device:  # reopen restarts
        assert device.read().force_n == 0.0


def test_function_values_are_clipped_and_nan_is_an_error() -> None:
    with ScriptedDevice(lambda t: 150.0 if t == 0 else -5.0, 100.0, 0.1) as device:
        assert device.read().force_n == 100.0
        assert device.read().force_n == 0.0
    with ScriptedDevice(lambda t: math.nan, 100.0, 0.1) as device, pytest.raises(DeviceError, match="NaN"):
        device.read()


def test_csv_script_holds_force_and_reports_events_once(tmp_path: Path) -> None:
    path = _csv(tmp_path, "t_s,force_n,confirm,end_early,pause\n0.1,20,1,0,0\n0.3,40,,,true\n0.35,50,0,1,0\n")
    with ScriptedDevice(path, force_max_n=45.0, tick_s=0.1) as device:
        cmds = [device.read() for _ in range(6)]  # t = 0, 0.1, ..., 0.5
    assert [c.force_n for c in cmds] == [0.0, 20.0, 20.0, 40.0, 45.0, 45.0]
    assert [c.confirm for c in cmds] == [False, True, False, False, False, False]
    assert [c.pause for c in cmds] == [False, False, False, True, False, False]
    assert [c.end_early for c in cmds] == [False, False, False, False, True, False]


def test_feedback_values_are_logged() -> None:
    with ScriptedDevice(lambda t: 0.0, 100.0, 0.02) as device:
        device.send_feedback(0.25)
        device.send_feedback(1.0)
        assert device.feedback_log == [0.25, 1.0]
        assert device.read() == HumanCommand(force_n=0.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("time,force_n\n0,1\n", "missing column 't_s'"),
        ("t_s,force_n\n0,abc\n", "line 2, column 'force_n': not a number"),
        ("t_s,force_n,confirm\n0,1,maybe\n", "column 'confirm'"),
        ("t_s,force_n\n0,1\n0,2\n", "'t_s' must strictly increase"),
        ("t_s,force_n,grip\n0,1,0\n", "unknown column 'grip'"),
        ("t_s,force_n\n", "no rows"),
        ("t_s,force_n\n-1,0\n", "column 't_s'"),
    ],
)
def test_malformed_csv_names_the_file_and_column(tmp_path: Path, text: str, message: str) -> None:
    path = _csv(tmp_path, text)
    with pytest.raises(DeviceError, match=message) as info:
        ScriptedDevice(path, 100.0, 0.02)
    assert str(path) in str(info.value)


def test_missing_csv_file_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(DeviceError, match=r"nope\.csv"):
        ScriptedDevice(tmp_path / "nope.csv", 100.0, 0.02)


def test_command_rejects_negative_force() -> None:
    with pytest.raises(DeviceError, match="force_n"):
        HumanCommand(force_n=-1.0)


def test_a_negative_scripted_force_is_refused_and_one_above_full_scale_clipped(tmp_path: Path) -> None:
    with pytest.raises(DeviceError, match=r"line 3, column 'force_n': must be a press force >= 0 N"):
        ScriptedDevice(_csv(tmp_path, "t_s,force_n\n0,10\n1,-5\n"), 100.0, 0.02)
    with ScriptedDevice(_csv(tmp_path, "t_s,force_n\n0,250\n"), 100.0, 0.02) as device:
        assert device.read().force_n == 100.0
