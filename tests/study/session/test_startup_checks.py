"""What a session refuses before it records anything, and what it refuses to continue."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.errors import DeviceError, ParticipantError, ProtocolError, RecordingError
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.recording.readers import read_events, read_manifest
from coadapt_study.recording.recorder import ParticipantRecorder
from coadapt_study.recording.records import REGISTRY_FILE
from coadapt_study.study.participants import Registry
from coadapt_study.study.session.lock import acquire_participant_lock
from coadapt_study.study.session.run import Session, SessionOptions, run_session
from coadapt_study.study.terminal import Terminal

QUIET = Terminal(echo=False)


def _opts(protocol: Path, data: Path, **kw) -> SessionOptions:
    return SessionOptions(
        **{
            "participant": "P01",
            "task": 1,
            "protocol_path": protocol,
            "device": "synthetic",
            "data": data,
            **kw,
        }
    )


def _nothing_written(data: Path) -> bool:
    return not (data / "P01").exists() and not (data / REGISTRY_FILE).exists()


def test_a_second_session_of_the_same_participant_is_refused_at_once(tmp_path, short_protocol) -> None:
    data = tmp_path / "participants"
    lock = acquire_participant_lock(data, "P01")
    try:
        with pytest.raises(ParticipantError, match="P01 is in a session right now"):
            run_session(_opts(short_protocol, data), QUIET)
    finally:
        lock.release()
    assert _nothing_written(data)


def test_an_out_of_range_answer_is_refused_before_anything_is_written(tmp_path, short_protocol) -> None:
    answers = tmp_path / "answers.yaml"
    answers.write_text(yaml.safe_dump({"pre": {"prior_joystick_use": 9}}))
    data = tmp_path / "participants"
    with pytest.raises(ProtocolError, match=r"answers\.yaml.*prior_joystick_use.*9"):
        Session(_opts(short_protocol, data, answers=answers), QUIET)
    assert _nothing_written(data)


def test_a_missing_pad_is_found_before_consent(tmp_path, short_protocol, monkeypatch) -> None:
    from coadapt_study.human.devices.base import pygame_with_events

    if pygame_with_events().joystick.get_count():
        pytest.skip("a joystick is attached")
    data = tmp_path / "participants"
    asked: list[str] = []
    term = Terminal(echo=False)
    monkeypatch.setattr(term, "ask", lambda prompt: asked.append(prompt) or "yes")
    with pytest.raises(DeviceError, match="PS4"):
        run_session(_opts(short_protocol, data, device="ps4", display=False), term)
    assert asked == [] and not data.exists()  # not even the lock folder


def _one_session(protocol: Path, data: Path) -> None:
    run_session(_opts(protocol, data), QUIET)


def test_resume_refuses_a_changed_protocol_and_a_changed_device(tmp_path, short_protocol) -> None:
    data = tmp_path / "participants"
    _one_session(short_protocol, data)
    changed = yaml.safe_load(short_protocol.read_text())
    changed["tasks"]["task2"]["reference_force_n"] = 40.0
    other = short_protocol.with_name("changed.yaml")
    other.write_text(yaml.safe_dump(changed, sort_keys=False))
    with pytest.raises(
        ParticipantError,
        match=r"changed\.yaml: differs from the protocol P01 .*changed: tasks\.task2\.reference_force_n",
    ):
        run_session(_opts(other, data, task=2, resume=True), QUIET)
    script = tmp_path / "f.csv"
    script.write_text("t_s,force_n\n0,10\n")
    with pytest.raises(ParticipantError, match="started with --device synthetic"):
        run_session(_opts(short_protocol, data, task=2, device=f"scripted:{script}", resume=True), QUIET)


def test_a_deleted_registry_is_rebuilt_from_the_manifests(tmp_path, short_protocol) -> None:
    data = tmp_path / "participants"
    _one_session(short_protocol, data)
    condition = read_manifest(data / "P01")["condition"]
    (data / REGISTRY_FILE).unlink()
    run_session(_opts(short_protocol, data, task=2), QUIET)
    entry = Registry(data).get("P01")
    assert entry is not None and entry.condition == condition and entry.sessions == 2


def test_the_original_error_is_reported_when_marking_the_interruption_fails(
    tmp_path, short_protocol, monkeypatch
) -> None:
    data = tmp_path / "participants"

    def disk_full(self, task, episode, write_fn):
        raise RecordingError(f"{self.folder}/models: no space left on device")

    original_update = Registry.update

    def update(self, participant, *, status=None, new_session=False):
        if status == "interrupted":
            raise RecordingError(f"{self.path}: cannot write (no space left on device)")
        return original_update(self, participant, status=status, new_session=new_session)

    monkeypatch.setattr(ParticipantRecorder, "save_model", disk_full)
    monkeypatch.setattr(Registry, "update", update)
    term = Terminal(echo=False)
    with pytest.raises(RecordingError, match="models: no space left"):
        run_session(_opts(short_protocol, data), term)
    assert any("could not mark P01 interrupted" in line for line in term.log)
    assert any(e["event"] == "session_interrupted" for e in read_events(data / "P01"))
    monkeypatch.undo()
    # the next session of P01 finds the stale status (nobody holds the lock) and sets it right
    assert Registry(data).get("P01").status == "in_progress"
    run_session(_opts(short_protocol, data, resume=True), QUIET)
    assert Registry(data).get("P01").status in ("in_progress", "completed")


def test_the_registry_of_a_crashed_session_is_marked_interrupted_on_the_next_start(
    tmp_path, short_protocol, monkeypatch
) -> None:
    data = tmp_path / "participants"
    _one_session(short_protocol, data)
    Registry(data).update("P01", status="in_progress")  # as a killed session leaves it
    calls: list[str | None] = []
    original_update = Registry.update

    def spy(self, participant, *, status=None, new_session=False):
        calls.append(status)
        return original_update(self, participant, status=status, new_session=new_session)

    monkeypatch.setattr(Registry, "update", spy)
    run_session(_opts(short_protocol, data, task=2), QUIET)
    # first the stale status is set right (this session holds the lock), then the new session starts
    assert calls[:2] == ["interrupted", "in_progress"]
    assert Registry(data).get("P01").status == "completed"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (
            ["retrain", "--participant", "../elsewhere/P01", "--task", "1", "--episodes", "1"],
            "../elsewhere/P01",
        ),
        (["run", "--participant", "P01/../x"], "P01/../x"),
    ],
)
def test_a_participant_id_that_is_a_path_is_refused(tmp_path, short_protocol, args, needle) -> None:
    data = tmp_path / "participants"
    res = CliRunner().invoke(app, [*args, "--data", str(data), "--protocol", str(short_protocol)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0]
    assert not (tmp_path / "elsewhere").exists()


@pytest.mark.parametrize("command", ["baseline", "simulate"])
def test_an_out_path_that_is_a_file_is_a_one_line_error(tmp_path, short_protocol, command) -> None:
    target = tmp_path / "out.txt"
    target.write_text("not a folder")
    extra = ["--task", "1", "--episodes", "1", "--seed", "0"] if command == "baseline" else ["--cohort", "1"]
    res = CliRunner().invoke(app, [command, *extra, "--out", str(target), "--protocol", str(short_protocol)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "out.txt" in lines[0] and "not a folder" in lines[0]
    assert target.read_text() == "not a folder"


def test_a_protocol_or_answers_file_that_is_not_utf8_is_a_one_line_error(tmp_path, short_protocol) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(short_protocol.read_bytes().replace(b"coadaptation", b"co\xffadaptation", 1))
    with pytest.raises(ProtocolError, match=r"bad\.yaml: protocol file is not UTF-8"):
        load_protocol(bad)
    answers = tmp_path / "answers.yaml"
    answers.write_bytes(b"pre:\n  prior_joystick_use: \xff\n")
    with pytest.raises(ProtocolError, match=r"answers\.yaml: answers file is not UTF-8"):
        Session(_opts(short_protocol, tmp_path / "participants", answers=answers), QUIET)


def test_a_device_that_reads_through_the_window_is_refused_without_it(tmp_path, short_protocol) -> None:
    data = tmp_path / "participants"
    with pytest.raises(DeviceError, match=r"device 'keyboard' reads keys through the display window"):
        Session(_opts(short_protocol, data, device="keyboard", display=False), QUIET)
    assert not data.exists()


def test_questions_no_one_can_answer_are_refused_before_consent(tmp_path, short_protocol) -> None:
    """A scripted device answers nothing; with standard input at /dev/null (a job without input), the
    questionnaires missing from --answers would fail after consent: refused at start-up instead."""
    script = tmp_path / "f.csv"
    script.write_text("t_s,force_n\n0,35\n")
    answers = tmp_path / "consent.yaml"
    answers.write_text("consent:\n  given: 'yes'\n")
    data = tmp_path / "participants"
    cmd = [sys.executable, "-m", "coadapt_study", "run", "--participant", "P01", "--task", "1",
           "--no-display", "--device", f"scripted:{script}", "--answers", str(answers), "--data", str(data),
           "--protocol", str(short_protocol)]  # fmt: skip
    with open(os.devnull) as devnull:
        res = subprocess.run(cmd, stdin=devnull, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        f"error: --device scripted:{script} answers no questions and no one can at this terminal "
        "(standard input is closed or /dev/null): give pre in --answers"
    ]
    assert not data.exists()


@pytest.mark.parametrize(
    ("option", "make", "needle"),
    [
        ("screenshot_dir", lambda d: (d / "f").write_text("x") and d / "f", "is a file, not a folder"),
        (
            "screenshot_dir",
            lambda d: (d / "f").write_text("x") and d / "f" / "shots",
            "is a file, not a folder",
        ),
        ("rerun_save", lambda d: (d / "live.rrd").mkdir() or d / "live.rrd", "is a folder, not a file"),
        ("rerun_save", lambda d: d / "live.txt", r"must end in \.rrd"),
        (
            "rerun_save",
            lambda d: (d / "f").write_text("x") and d / "f" / "live.rrd",
            "is a file, not a folder",
        ),
        ("screenshot", lambda d: d / "shot.jpg", r"must end in \.png"),
        ("screenshot", lambda d: (d / "s.png").mkdir() or d / "s.png", "is a folder, not a file"),
    ],
)
def test_an_output_the_session_could_not_write_is_refused_before_consent(
    tmp_path, short_protocol, option, make, needle
) -> None:
    """Each of these failed only after consent (a traceback, or an error with the folder written)."""
    data = tmp_path / "participants"
    path = make(tmp_path)
    with pytest.raises(RecordingError, match=f"--{option.replace('_', '-')} .*{needle}"):
        Session(_opts(short_protocol, data, **{option: path}), QUIET)
    assert not data.exists()


def test_outputs_that_do_not_exist_yet_are_accepted(tmp_path, short_protocol) -> None:
    data = tmp_path / "participants"
    opts = _opts(
        short_protocol, data, screenshot_dir=tmp_path / "a" / "shots", rerun_save=tmp_path / "b" / "x.RRD"
    )
    Session(opts, QUIET)  # the folders are created when the session writes to them
    assert not (tmp_path / "a").exists() and not data.exists()
