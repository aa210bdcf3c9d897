"""The study section of the protocol (protocols/coadaptation.yaml) validates through StudyConfig."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml
from pydantic import ValidationError

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.loader import format_validation_errors
from coadapt_study.protocol.study import ConsentConfig, LikertItem, StudyConfig

PROTOCOLS = Path(__file__).resolve().parents[2] / "protocols"


@pytest.fixture(scope="module")
def section() -> dict[str, Any]:
    return yaml.safe_load((PROTOCOLS / "coadaptation.yaml").read_text())["study"]


def validate(data: dict[str, Any]) -> StudyConfig:
    return StudyConfig.model_validate(data, context={"base_dir": PROTOCOLS})


def test_fragment_validates_with_the_paper_procedure(section: dict[str, Any]) -> None:
    study = validate(section)
    assert [(b.task, b.max_episodes, b.selected_only) for b in study.blocks] == [
        (1, 10, False),
        (2, 15, False),
        (3, 20, True),
    ]
    assert study.block(2).questionnaire_after == study.post_questionnaire.id
    assert [(c.id, c.vibrotactile, c.cap) for c in study.conditions] == [
        ("vibrotactile_visual", True, 5),
        ("visual", False, 5),
    ]
    assert "voluntary" in study.consent.text.lower() and study.consent.version == "1"
    groups = {item.group for item in study.post_questionnaire.items}
    assert {"feedback", "adaptation", "agency_trust", "difficulty"} <= groups
    likert = [i for i in study.post_questionnaire.items if isinstance(i, LikertItem)]
    assert all(i.anchors[0] == "Strongly disagree" and i.anchors[4] == "Strongly agree" for i in likert)
    optional = {i.id for i in study.pre_questionnaire.items if i.optional}
    assert optional == {"age_band", "gender"}


def test_zero_max_episodes_is_refused_naming_the_field(section: dict[str, Any]) -> None:
    bad = copy.deepcopy(section)
    bad["blocks"][0]["max_episodes"] = 0
    with pytest.raises(ValidationError) as info:
        validate(bad)
    (line,) = format_validation_errors("study.yaml", info.value)
    assert "blocks.0.max_episodes" in line and "got 0" in line


def test_duplicate_item_ids_are_refused(section: dict[str, Any]) -> None:
    bad = copy.deepcopy(section)
    bad["post_questionnaire"]["items"][1]["id"] = bad["post_questionnaire"]["items"][0]["id"]
    with pytest.raises(ValidationError, match="duplicate item id 'task_difficulty'"):
        validate(bad)


def test_unknown_item_type_and_field_are_refused(section: dict[str, Any]) -> None:
    bad = copy.deepcopy(section)
    bad["pre_questionnaire"]["items"][0]["type"] = "slider"
    with pytest.raises(ValidationError, match=r"pre_questionnaire\.items\.0"):
        validate(bad)
    bad = copy.deepcopy(section)
    bad["conditions"][0]["colour"] = "red"
    with pytest.raises(ValidationError, match="colour"):
        validate(bad)


def test_questionnaire_after_must_name_a_questionnaire(section: dict[str, Any]) -> None:
    bad = copy.deepcopy(section)
    bad["blocks"][1]["questionnaire_after"] = "post_task9"
    with pytest.raises(ValidationError, match="post_task9"):
        validate(bad)


def test_likert_anchors_must_label_every_point(section: dict[str, Any]) -> None:
    bad = copy.deepcopy(section)
    bad["post_questionnaire"]["items"][0]["anchors"] = ["no", "yes"]
    with pytest.raises(ValidationError, match="2 anchors for a 5-point scale"):
        validate(bad)


def test_missing_consent_file_is_refused_when_base_dir_known(tmp_path: Path) -> None:
    with pytest.raises(ValidationError, match="consent file not found"):
        ConsentConfig.model_validate({"file": "nope.md", "version": "1"}, context={"base_dir": tmp_path})
    unchecked = ConsentConfig.model_validate({"file": "nope.md", "version": "1"})
    assert unchecked.version == "1"
    with pytest.raises(ProtocolError, match="not loaded"):
        _ = unchecked.text
