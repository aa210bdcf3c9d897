"""The protocol schema refuses what a study must not run with: strings for numbers, missing study-defining
fields, files outside the protocol's folder, unsafe id patterns, sessions too costly to run."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.loader import default_protocol_path, protocol_from_mapping
from coadapt_study.protocol.schema import MAX_EPISODE_AGENT_TICKS, MAX_EPISODE_PHYSICS_STEPS
from coadapt_study.protocol.study import unsafe_id_admitted


@pytest.fixture(scope="module")
def shipped() -> dict:
    return yaml.safe_load(default_protocol_path().read_text())


def _check(data: dict, changes: dict[tuple, Any]) -> str:
    bad = copy.deepcopy(data)
    for path, value in changes.items():
        node = bad
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    with pytest.raises(ProtocolError) as err:
        protocol_from_mapping(bad, source="p.yaml", base_dir=default_protocol_path().parent)
    return str(err.value)


def test_numbers_are_strict_but_an_int_is_a_float(shipped: dict) -> None:
    assert "learning.ppo.learning_rate: Input should be a valid number (got '0.0003')" in _check(
        shipped, {("learning", "ppo", "learning_rate"): "0.0003"}
    )
    assert "learning.ppo.batch_size: Input should be a valid integer (got 50.0)" in _check(
        shipped, {("learning", "ppo", "batch_size"): 50.0}
    )
    assert "study.conditions.0.vibrotactile: Input should be a valid boolean (got 1)" in _check(
        shipped, {("study", "conditions", 0, "vibrotactile"): 1}
    )
    assert "study.blocks.0.task: Input should be a valid integer (got True)" in _check(
        shipped, {("study", "blocks", 0, "task"): True}
    )
    ok = copy.deepcopy(shipped)
    ok["human"]["feedback"]["a"] = 1  # a YAML int where a float belongs
    assert protocol_from_mapping(ok, "p.yaml", default_protocol_path().parent).human.feedback.a == 1.0


@pytest.mark.parametrize("name", ["/etc/passwd", "../README.md", "../../etc/passwd"])
def test_a_consent_file_outside_the_protocols_folder_is_refused(shipped: dict, name: str) -> None:
    message = _check(shipped, {("study", "consent", "file"): name})
    assert (
        message.startswith("p.yaml: study.consent: consent file ")
        and "outside the protocol's folder" in message
    )


def test_a_huge_consent_file_is_refused_before_it_is_read(tmp_path: Path, shipped: dict) -> None:
    (tmp_path / "consent.md").write_text("x" * (300 << 10))
    bad = copy.deepcopy(shipped)
    bad["study"]["consent"]["file"] = "consent.md"
    with pytest.raises(ProtocolError, match="over the consent file limit of 262144 bytes"):
        protocol_from_mapping(bad, "p.yaml", tmp_path)


@pytest.mark.parametrize(
    ("pattern", "admitted"),
    [(".*", ""), ("P.+", None), ("[^a]+", None), ("x|\\.\\.", ".."), ("P[0-9/]+", None)],
)
def test_an_id_pattern_that_admits_a_path_is_refused(
    shipped: dict, pattern: str, admitted: str | None
) -> None:
    found = unsafe_id_admitted(pattern)
    assert found is not None and (admitted is None or found == admitted)
    assert any(c in found for c in "/\\\x00") or found in ("", ".", "..")
    message = _check(shipped, {("study", "participant_id", "pattern"): pattern})
    assert "study.participant_id.pattern: admits the id" in message


@pytest.mark.parametrize(
    "pattern", [r"^P(0[1-9]|[1-9][0-9]{1,2})$", r"[A-Za-z0-9_-]+", r"S\d{3}", r"(?i)p\d+"]
)
def test_safe_id_patterns_pass(pattern: str) -> None:
    assert unsafe_id_admitted(pattern) is None


@pytest.mark.parametrize("pattern", [r"(a)\1", r"^a$|^b$", r"P\d{100}\d{100}"])
def test_an_id_pattern_the_check_cannot_decide_is_refused_saying_so(shipped: dict, pattern: str) -> None:
    message = _check(shipped, {("study", "participant_id", "pattern"): pattern})
    assert "study.participant_id.pattern:" in message and (
        "cannot be checked" in message or "multiply" in message
    )


def test_a_timestep_below_the_physics_range_is_refused_with_the_bound(shipped: dict) -> None:
    message = _check(shipped, {("scene", "timestep_s"): 1e-9})
    assert "scene.timestep_s: Input should be greater than or equal to 0.0001 (got 1e-09)" in message


def test_an_episode_too_long_in_physics_steps_or_ticks_is_refused_with_the_bound(shipped: dict) -> None:
    steps = _check(
        shipped,
        {
            ("scene", "timestep_s"): 0.0002,
            ("learning", "agent_rate_hz"): 50.0,
            ("tasks", "task2", "duration_s"): 60.0,
        },
    )
    assert f"more than the {MAX_EPISODE_PHYSICS_STEPS} an episode may have" in steps
    assert "tasks.task2.duration_s = 60 s is 300000 physics steps" in steps
    ticks = _check(shipped, {("learning", "agent_rate_hz"): 500.0, ("tasks", "task1", "duration_s"): 20.0})
    assert f"is 10000 agent ticks at 500 Hz, more than the {MAX_EPISODE_AGENT_TICKS}" in ticks


def test_a_post_questionnaire_no_block_administers_is_refused(shipped: dict) -> None:
    message = _check(shipped, {("study", "blocks", 1, "questionnaire_after"): None})
    assert "the post-questionnaire would never be administered" in message


def test_a_static_task_has_no_motion_and_a_moving_one_needs_it(shipped: dict) -> None:
    assert "tasks.task1: period_s: a 'static' task does not move" in _check(
        shipped, {("tasks", "task1", "period_s"): 4.0}
    )
    bad = copy.deepcopy(shipped)
    del bad["tasks"]["task3"]["period_s"]
    with pytest.raises(ProtocolError, match=r"tasks\.task3: period_s is required for a 'circle' task"):
        protocol_from_mapping(bad, "p.yaml", default_protocol_path().parent)
