"""Terminal and scripted questionnaires."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.study import Questionnaire
from coadapt_study.study.questionnaire import answer_from_mapping, ask_questionnaire, load_answers

#: The labels of a 5-point agreement scale (a protocol names its own).
AGREE = ["Strongly disagree", "Disagree", "Neutral", "Agree", "Strongly agree"]
Q = Questionnaire.model_validate(
    {
        "id": "post_task2",
        "title": "After Task 2",
        "instructions": "",
        "items": [
            {
                "id": "comfortable_over_time",
                "type": "likert",
                "group": "adaptation",
                "text": "Comfortable.",
                "anchors": AGREE,
            },
            {
                "id": "age_band",
                "type": "choice",
                "optional": True,
                "text": "Age",
                "options": ["18-24", "25-34"],
            },
            {
                "id": "trusted_robot",
                "type": "likert",
                "group": "agency_trust",
                "text": "Trusted.",
                "anchors": AGREE,
            },
            {"id": "comments", "type": "free_text", "optional": True, "text": "Comments?"},
        ],
    }
)


class Terminal:
    """Scripted replies; records everything shown and every answer passed on."""

    def __init__(self, replies: list[str]) -> None:
        self._replies: Iterator[str] = iter(replies)
        self.shown: list[str] = []
        self.prompts: list[str] = []
        self.recorded: list[tuple[str, object]] = []

    def ask(self, prompt: str) -> str:
        self.prompts.append(prompt)
        return next(self._replies)

    def say(self, text: str) -> None:
        self.shown.append(text)

    def on_answer(self, item: str, value: object) -> None:
        self.recorded.append((item, value))

    def run(self, answered: frozenset[str] = frozenset()) -> dict:
        return ask_questionnaire(Q, self.ask, self.say, self.on_answer, answered)


def test_likert_reasks_on_out_of_range_and_text_then_accepts_4() -> None:
    term = Terminal(["7", "abc", "4", "", "5", ""])
    term.run()
    assert term.recorded[0] == ("comfortable_over_time", 4)
    assert any("7 is out of range" in s for s in term.shown)
    assert any("whole number" in s and "'abc'" in s for s in term.shown)


def test_anchor_labels_are_shown() -> None:
    term = Terminal(["4", "", "5", ""])
    term.run()
    assert "1 = Strongly disagree" in "\n".join(term.shown)
    assert "5 = Strongly agree" in "\n".join(term.shown)


def test_optional_items_skip_on_empty_input_required_ones_do_not() -> None:
    term = Terminal(["", "4", "", "5", ""])
    term.run()
    assert any("required" in s for s in term.shown)
    assert ("age_band", None) in term.recorded and ("comments", None) in term.recorded
    assert "Enter to skip" in term.prompts[2]


def test_progress_is_shown_for_each_item() -> None:
    term = Terminal(["4", "", "5", ""])
    term.run()
    assert [s[:5] for s in term.shown if s.startswith("[")] == ["[1/4]", "[2/4]", "[3/4]", "[4/4]"]


def test_every_answer_is_passed_on_in_order_as_given() -> None:
    term = Terminal(["4", "2", "5", "more breaks please"])
    given = term.run()
    assert term.recorded == [
        ("comfortable_over_time", 4),
        ("age_band", "25-34"),
        ("trusted_robot", 5),
        ("comments", "more breaks please"),
    ]
    assert given == dict(term.recorded)


def test_resume_skips_answered_items_and_keeps_positions() -> None:
    term = Terminal(["3", ""])
    term.run(answered=frozenset({"comfortable_over_time", "age_band"}))
    assert [item for item, _ in term.recorded] == ["trusted_robot", "comments"]
    assert any(s.startswith("[3/4]") for s in term.shown)


def test_scripted_answers_are_validated_and_ordered() -> None:
    answers = {"trusted_robot": 5, "comfortable_over_time": "4", "age_band": "18-24"}
    assert answer_from_mapping(Q, answers) == [
        ("comfortable_over_time", 4),
        ("age_band", "18-24"),
        ("trusted_robot", 5),
        ("comments", None),
    ]


@pytest.mark.parametrize(
    ("answers", "message"),
    [
        ({"comfortable_over_time": 7, "trusted_robot": 4}, r"post_task2\.comfortable_over_time.*7"),
        ({"comfortable_over_time": 4, "trusted_robot": True}, r"trusted_robot.*True"),
        ({"comfortable_over_time": 4, "trusted_robot": 4, "age_band": "90+"}, r"age_band.*90\+"),
        ({"comfortable_over_time": 4}, r"trusted_robot.*required"),
        ({"comfortable_over_time": 4, "trusted_robot": 4, "typo": 1}, r"unknown items \['typo'\]"),
    ],
)
def test_scripted_bad_value_error_names_the_item(answers: dict, message: str) -> None:
    with pytest.raises(ProtocolError, match=message):
        answer_from_mapping(Q, answers)


def test_load_answers_reads_yaml_and_json(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text("post_task2:\n  trusted_robot: 5\n")
    (tmp_path / "a.json").write_text(json.dumps({"post_task2": {"trusted_robot": 5}}))
    assert (
        load_answers(tmp_path / "a.yaml")
        == load_answers(tmp_path / "a.json")
        == {"post_task2": {"trusted_robot": 5}}
    )
    with pytest.raises(ProtocolError, match=r"unknown questionnaires \['post_task2'\]"):
        load_answers(tmp_path / "a.yaml", questionnaire_ids=["pre"])
    (tmp_path / "bad.yaml").write_text("- 1\n")
    with pytest.raises(ProtocolError, match=r"bad\.yaml"):
        load_answers(tmp_path / "bad.yaml")
