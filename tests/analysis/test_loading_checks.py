"""The analysis names what it cannot use: non-numeric numbers, out-of-range pre-questionnaire answers,
and what the session's events say happened (interruptions, fallbacks, divergence, late ticks)."""

from __future__ import annotations

import json
import os

import pytest

from coadapt_study.analysis.loading import load_study
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal
from coadapt_study.testing.protocols import write_short_protocol


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    root = tmp_path_factory.mktemp("analysis_checks")
    protocol = write_short_protocol(root / "protocols", episodes=(2, 1, 1))
    data = root / "participants"
    run_session(
        SessionOptions(participant="P01", task=1, protocol_path=protocol, device="synthetic", data=data),
        Terminal(echo=False),
    )
    return data


def _copy(session, tmp_path):
    import shutil

    target = tmp_path / "participants"
    shutil.copytree(session, target)
    return target


def test_a_real_session_has_no_event_issues(session) -> None:
    reasons = [i.reason for i in load_study(session).issues]
    assert not any("interrupted" in r or "diverged" in r or "torn" in r for r in reasons)


def test_a_non_numeric_force_mae_is_named_not_silently_missing(session, tmp_path) -> None:
    data = _copy(session, tmp_path)
    path = data / "P01" / "episodes.csv"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("force_mae_n")
    cells = lines[1].split(",")
    cells[col] = "abc"
    lines[1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    reasons = [i.reason for i in load_study(data).issues if i.participant == "P01"]
    assert any("row 1: force_mae_n = 'abc' is not a number" in r for r in reasons), reasons


def test_an_out_of_range_pre_questionnaire_answer_is_reported(session, tmp_path) -> None:
    data = _copy(session, tmp_path)
    path = data / "P01" / "questionnaires.csv"
    text = path.read_text().splitlines()
    header = text[0].split(",")
    row = next(ln for ln in text[1:] if ",prior_joystick_use," in ln)
    cells = row.split(",")
    cells[header.index("value")] = "9"
    text.append(",".join(cells))  # a later row supersedes the recorded answer
    path.write_text("\n".join(text) + "\n")
    reasons = [i.reason for i in load_study(data).issues if i.participant == "P01"]
    assert any("pre item 'prior_joystick_use' has value '9' (expected 1..5)" in r for r in reasons), reasons


def test_the_events_of_the_session_are_reported(session, tmp_path) -> None:
    data = _copy(session, tmp_path)
    events = data / "P01" / "events.jsonl"
    extra = [
        {"event": "session_interrupted", "session": 1, "error": "KeyboardInterrupt", "message": ""},
        {
            "event": "checkpoint_fallback",
            "task": 1,
            "episode": 2,
            "reason": "task1_ep002.zip: not a whole zip",
        },
        {"event": "episode_diverged", "task": 1, "phase": "human", "episode": 1, "steps": 17},
        {"event": "pacing", "task": 1, "episode": 1, "ticks": 50, "late_ticks": 5, "late_fraction": 0.1},
    ]
    with events.open("a") as fh:
        for e in extra:
            stamp = {"time": "2026-01-01T00:00:00+00:00", "participant": "P01", "session": 1}
            fh.write(json.dumps({**stamp, **e}) + "\n")
    reasons = [i.reason for i in load_study(data).issues if i.participant == "P01"]
    assert any("session 1 interrupted (KeyboardInterrupt" in r for r in reasons), reasons
    assert any("checkpoint of episode 2 torn" in r for r in reasons)
    assert any("diverged after 17 ticks" in r for r in reasons)
    assert any("10.0 % of the paced ticks were late" in r for r in reasons)


def _edit_episodes(data, edit) -> None:
    path = data / "P01" / "episodes.csv"
    rows = [line.split(",") for line in path.read_text().splitlines()]
    edit(rows)
    path.write_text("\n".join(",".join(r) for r in rows) + "\n")


def test_an_extra_episodes_column_is_named(session, tmp_path) -> None:
    data = _copy(session, tmp_path)
    _edit_episodes(data, lambda rows: [r.append("extra" if i == 0 else "1") for i, r in enumerate(rows)])
    reasons = [i.reason for i in load_study(data).issues]
    assert "episodes.csv has columns outside the contract ('extra'); ignored" in reasons


def test_a_nan_return_is_named(session, tmp_path) -> None:
    data = _copy(session, tmp_path)

    def nan_return(rows) -> None:
        rows[1][rows[0].index("return")] = "nan"

    _edit_episodes(data, nan_return)
    reasons = [i.reason for i in load_study(data).issues]
    assert "episodes.csv row 1: return = nan is missing or not finite" in reasons


def test_a_steps_file_copied_over_another_episodes_is_named(session, tmp_path) -> None:
    data = _copy(session, tmp_path)
    steps = sorted((data / "P01" / "steps").glob("task1_*.parquet"))
    assert len(steps) >= 2
    steps[0].write_bytes(steps[1].read_bytes())  # a later episode's ticks under the first one's name
    reasons = [i.reason for i in load_study(data).issues]
    assert any(r.startswith(f"steps/{steps[0].name} holds the ticks of task 1 ") for r in reasons), reasons


def test_a_fifo_steps_file_is_skipped_without_opening_it(session, tmp_path) -> None:
    data = _copy(session, tmp_path)
    fifo = sorted((data / "P01" / "steps").glob("task1_*.parquet"))[0]
    fifo.unlink()
    os.mkfifo(fifo)
    reasons = [i.reason for i in load_study(data).issues]
    assert f"steps/{fifo.name}: not a regular file; skipped" in reasons
