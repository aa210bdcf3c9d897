"""The human protocol section: the paper's setting in the shipped file, validation, required fields."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from pydantic import ValidationError

from coadapt_study.protocol.human import DualShockConfig, FeedbackConfig, HumanConfig, KeyboardKeys
from coadapt_study.protocol.loader import shipped_protocol

PROTOCOL_FILE = Path(__file__).resolve().parents[2] / "protocols" / "coadaptation.yaml"


def test_the_shipped_human_section_is_the_papers_setting() -> None:
    cfg = shipped_protocol().human
    fb = cfg.feedback
    assert (fb.a, fb.b, fb.sigma_w, fb.sigma_n, fb.mu) == (0.75, 1.0, 12.0, 6.0, 0.0)
    assert cfg.device.force_max_n == 100.0
    assert cfg.device.dualshock.vendor_id == 0x054C
    assert cfg.device.dualshock.axis == 3
    b = cfg.device.dualshock.buttons
    assert (b.confirm, b.end_early, b.pause) == (0, 3, 6)


def test_the_shipped_file_spells_out_every_human_field() -> None:
    data = yaml.safe_load(PROTOCOL_FILE.read_text(encoding="utf-8"))
    assert data["human"] == shipped_protocol().human.model_dump()  # defaults included


def test_unknown_field_is_rejected() -> None:
    with pytest.raises(ValidationError, match="sigma_x"):
        HumanConfig.model_validate({"feedback": {"sigma_x": 3.0}})


def test_a_field_that_changes_what_the_participant_feels_is_required() -> None:
    feedback = shipped_protocol().human.feedback.model_dump()
    del feedback["sigma_n"]
    with pytest.raises(ValidationError, match="sigma_n"):
        FeedbackConfig.model_validate(feedback)


@pytest.mark.parametrize(
    "kwargs",
    [{"name_pattern": "PS4("}, {"dead_zone": 0.6}, {"response_exponent": 0.0}, {"rumble_low_weight": 1.5},
     {"buttons": {"confirm": 0, "end_early": 0, "pause": 6, "back": 1}}, {"index": -1}, {"axis": "3"},
     {"invert": 1}],
)  # fmt: skip
def test_dualshock_config_rejects_invalid_values(kwargs: dict) -> None:
    base = shipped_protocol().human.device.dualshock.model_dump()
    DualShockConfig.model_validate(base)  # the shipped values pass
    with pytest.raises(ValidationError):
        DualShockConfig.model_validate(base | kwargs)


def test_keyboard_keys_must_be_distinct() -> None:
    keys = shipped_protocol().human.device.keyboard.keys.model_dump()
    with pytest.raises(ValidationError, match="distinct"):
        KeyboardKeys.model_validate(keys | {"up": "e"})
