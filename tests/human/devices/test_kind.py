"""kind.py: the record a device module declares, and the tick a kind that advances per read needs."""

from __future__ import annotations

import pytest

from coadapt_study.errors import DeviceError
from coadapt_study.human.devices.kind import required_tick
from coadapt_study.human.devices.scripted import KIND as SCRIPTED
from coadapt_study.protocol.loader import shipped_protocol


def test_a_kind_needing_the_tick_gets_it_or_a_one_line_refusal():
    assert required_tick(0.02) == 0.02
    with pytest.raises(DeviceError, match="tick_s"):
        required_tick(None)


def test_a_kinds_factory_builds_its_device_from_the_protocol_section(tmp_path):
    script = tmp_path / "f.csv"
    script.write_text("t_s,force_n\n0,5\n", encoding="utf-8")
    device = SCRIPTED.factory(str(script), shipped_protocol().human.device, 0.02)
    assert device.tick_s == 0.02
    with pytest.raises(DeviceError, match="tick_s"):
        SCRIPTED.factory(str(script), shipped_protocol().human.device, None)
