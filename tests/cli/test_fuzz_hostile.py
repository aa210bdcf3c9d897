"""The hostile inputs of issue 33, one case each: every one is refused in one line naming the file, field
or value, without a traceback, without blocking, and leaving nothing behind (or, where the input is
data, analysed with the problem named). Special files (a FIFO, a symlink to ``/dev/zero``) are fed to
each reader of a participant folder; every output folder is held by one command at a time."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
from pathlib import Path

import pytest

from coadapt_study.analysis import report
from coadapt_study.cli.app import main
from coadapt_study.errors import RecordingError
from coadapt_study.recording.folders import output_lock
from coadapt_study.recording.records import RUN_CURVE_COLUMNS, RUN_SUMMARY_FILE
from tests.cli.conftest import written


def one_line_refusal(args: list[str], capsys, needle: str) -> str:
    """Run ``args``; the exit code is 2 and stderr one ``error:`` line holding ``needle`` (returned)."""
    capsys.readouterr()
    code = main(args)
    err = capsys.readouterr().err.strip()
    assert code == 2, (args, err)
    assert len(err.splitlines()) == 1 and err.startswith("error: ") and "Traceback" not in err, err
    assert needle in err, err
    return err


#: Every command writing an output folder, with the options it needs to reach its work.
WRITERS = {
    "compare": ["compare", "--task", "1", "--arms", "ppo_only", "--units", "1", "--cap", "1"],
    "sweep": ["sweep", "--grid", "learning.ppo.n_epochs=2,3", "--task", "1", "--arms", "ppo_only",
              "--units", "1", "--cap", "1"],
    "simulate": ["simulate", "--cohort", "1", "--arms", "none", "--no-baselines"],
    "export": ["export", "--data", "nowhere"],
    "analyze": ["analyze", "--data", "nowhere"],
}  # fmt: skip


@pytest.mark.parametrize("name", list(WRITERS))
def test_a_second_command_on_one_output_folder_is_refused_in_one_line(tmp_path, capsys, name) -> None:
    out = tmp_path / "out"
    with output_lock(out):
        err = one_line_refusal(
            [*WRITERS[name], "--out", str(out)], capsys, "another coadapt command is writing"
        )
    assert f"--out {out}" in err
    assert not out.exists()


def test_a_baseline_a_full_disk_cut_short_runs_again(world, tmp_path, capsys) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "learning_curve.csv").write_text(",".join(RUN_CURVE_COLUMNS) + "\n")
    (run / "model.zip").write_bytes(b"PK")  # left by a full disk: the rerun was refused as 'not empty'
    args = ["baseline", "--protocol", str(world["protocol"]), "--task", "1", "--episodes", "1", "--seed", "0"]
    assert main([*args, "--out", str(run), "--json"]) == 0
    err = capsys.readouterr().err
    assert "an unfinished run moved to run.incomplete-" in err
    assert (run / RUN_SUMMARY_FILE).is_file()
    assert len(list(tmp_path.glob("run.incomplete-*"))) == 1


@pytest.fixture
def shared(world, tmp_path) -> Path:
    """A copy of the recorded cohort's participants, to put special files into."""
    data = tmp_path / "participants"
    shutil.copytree(world["cohort"].data, data)
    return data


@contextlib.contextmanager
def no_hang(seconds: int = 60):
    """Fail instead of hanging: a read that blocks (a FIFO opened for reading) is cut by SIGALRM."""

    def stop(signum, frame):
        raise TimeoutError(f"hung for {seconds} s")

    previous = signal.signal(signal.SIGALRM, stop)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _fifo(path: Path) -> None:
    path.unlink(missing_ok=True)
    os.mkfifo(path)


def _zero(path: Path) -> None:
    path.unlink(missing_ok=True)
    path.symlink_to("/dev/zero")


@pytest.mark.parametrize("special", [_fifo, _zero], ids=["fifo", "dev-zero"])
@pytest.mark.parametrize(
    ("name", "file"),
    [("export", "events.jsonl"), ("export", "episodes.csv"), ("retrain", "episodes.csv"),
     ("retrain", "manifest.json")],
)  # fmt: skip
def test_a_special_file_in_a_participant_folder_is_refused_without_blocking(
    shared, tmp_path, capsys, special, name, file
) -> None:
    special(shared / "P01" / file)
    before = written(shared)  # the generated cohort may hold a retrain of P01 already
    if name == "export":
        args = ["export", "--data", str(shared), "--participants", "P01", "--out", str(tmp_path / "ds")]
    else:
        args = ["retrain", "--participant", "P01", "--task", "1", "--episodes", "1", "--data", str(shared)]
    with no_hang():
        one_line_refusal(args, capsys, f"P01/{file}: is a FIFO, device or socket, not a regular file")
    assert not (tmp_path / "ds").exists() and written(shared) == before


@pytest.mark.parametrize(
    ("special", "file"),
    [
        (_fifo, "events.jsonl"),
        (_zero, "episodes.csv"),
        (_fifo, "questionnaires.csv"),
        (_zero, "manifest.json"),
    ],
    ids=["fifo-events", "dev-zero-episodes", "fifo-questionnaires", "dev-zero-manifest"],
)  # an analysis takes seconds: each reader once, with one kind of special file
def test_analyze_names_a_special_file_and_goes_on(shared, tmp_path, special, file) -> None:
    special(shared / "P01" / file)
    out = tmp_path / "analysis"
    with no_hang():
        assert main(["analyze", "--data", str(shared), "--out", str(out)]) == 0
    issues = (out / "issues.csv").read_text()
    assert f"{file} unreadable" in issues and "not a regular file" in issues, issues


def test_a_backtracking_id_pattern_is_matched_without_hanging(world, tmp_path, capsys) -> None:
    pattern = "study.participant_id.pattern=(P+)+Q"
    args = ["run", "--participant", "P" * 40, "--protocol", str(world["protocol"]), "--data", str(tmp_path),
            "--no-display", "--device", "synthetic", "--set", pattern]  # fmt: skip
    with no_hang(20):
        one_line_refusal(args, capsys, "does not match the pattern (P+)+Q")
    assert written(tmp_path) == {}


def test_an_analysis_a_full_disk_stops_leaves_no_folder_behind(world, tmp_path, capsys, monkeypatch) -> None:
    def full_disk(result):
        raise RecordingError(f"{result.out}/report.md: cannot write: No space left on device")

    monkeypatch.setattr(report, "write_report", full_disk)
    out = tmp_path / "analysis"
    args = ["analyze", "--data", str(world["cohort"].data), "--out", str(out)]
    one_line_refusal(args, capsys, "No space left")
    assert written(tmp_path) == {}
