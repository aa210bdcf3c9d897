"""The human protocol section: paper defaults, validation, and the YAML fragment staying in sync."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from pydantic import ValidationError

from coadapt_study.protocol.human import DualShockConfig, HumanConfig, KeyboardKeys

PROTOCOL_FILE = Path(__file__).resolve().parents[2] / "protocols" / "coadaptation.yaml"


def test_default_human_config_is_the_papers_setting() -> None:
    cfg = HumanConfig()
    fb = cfg.feedback
    assert (fb.a, fb.b, fb.sigma_w, fb.sigma_n, fb.mu) == (0.75, 1.0, 12.0, 6.0, 0.0)
    assert cfg.device.force_max_n == 100.0
    assert cfg.device.dualshock.vendor_id == 0x054C
    assert cfg.device.dualshock.axis == 3
    b = cfg.device.dualshock.buttons
    assert (b.confirm, b.end_early, b.pause) == (0, 3, 6)


def test_protocol_human_section_lists_exactly_the_defaults() -> None:
    data = yaml.safe_load(PROTOCOL_FILE.read_text(encoding="utf-8"))
    assert HumanConfig.model_validate(data["human"]) == HumanConfig()
    assert data["human"] == HumanConfig().model_dump()  # every field spelled out


def test_unknown_field_is_rejected() -> None:
    with pytest.raises(ValidationError, match="sigma_x"):
        HumanConfig.model_validate({"feedback": {"sigma_x": 3.0}})


@pytest.mark.parametrize(
    "kwargs",
    [{"name_pattern": "PS4("}, {"dead_zone": 0.6}, {"response_exponent": 0.0}, {"rumble_low_weight": 1.5},
     {"buttons": {"confirm": 0, "end_early": 0}}, {"index": -1}],
)  # fmt: skip
def test_dualshock_config_rejects_invalid_values(kwargs: dict) -> None:
    with pytest.raises(ValidationError):
        DualShockConfig.model_validate(kwargs)


def test_keyboard_keys_must_be_distinct() -> None:
    with pytest.raises(ValidationError, match="distinct"):
        KeyboardKeys(up="e")
