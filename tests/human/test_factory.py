"""open_device: the spec strings."""

from __future__ import annotations

from pathlib import Path

import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.device_registry import open_device
from coadapt_study.human.devices import DualShockDevice, ScriptedDevice
from coadapt_study.protocol.loader import shipped_protocol


def test_unknown_spec_names_value_and_valid_choices() -> None:
    with pytest.raises(DeviceError) as info:
        open_device("bogus", shipped_protocol().human.device)
    message = str(info.value)
    assert (
        "'bogus'" in message and "ps4" in message and "keyboard" in message and "scripted:PATH.csv" in message
    )
    assert "\n" not in message


def test_scripted_spec_needs_tick_period(tmp_path: Path) -> None:
    path = tmp_path / "s.csv"
    path.write_text("t_s,force_n\n0,12.5\n", encoding="utf-8")
    with pytest.raises(DeviceError, match="tick_s"):
        open_device(f"scripted:{path}", shipped_protocol().human.device)
    with open_device(f"scripted:{path}", shipped_protocol().human.device, tick_s=0.02) as device:
        assert isinstance(device, ScriptedDevice)
        assert device.read().force_n == 12.5


def test_ps4_spec_opens_the_virtual_pad(virtual_pad) -> None:
    with open_device("ps4", shipped_protocol().human.device) as device:
        assert isinstance(device, DualShockDevice) and device.is_open
    assert not device.is_open
