"""Output folders and files named on the command line: checked in one line, without creating anything,
and locked for one command at a time."""

from __future__ import annotations

from pathlib import Path

import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.recording.folders import (
    check_output_path,
    output_folder,
    output_lock,
    set_aside_unfinished_run,
)


def test_output_folder_creates_a_folder_and_refuses_a_file(tmp_path: Path) -> None:
    assert output_folder(tmp_path / "a" / "b").is_dir()
    (tmp_path / "f").write_text("x")
    with pytest.raises(RecordingError, match=r"--out .*f: is a file, not a folder"):
        output_folder(tmp_path / "f")


def test_check_output_path_refuses_what_cannot_be_written_and_creates_nothing(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    (tmp_path / "d.rrd").mkdir()
    with pytest.raises(RecordingError, match=r"--tensorboard .*f: is a file, not a folder"):
        check_output_path("--tensorboard", tmp_path / "f", None)
    with pytest.raises(RecordingError, match=r"--tensorboard .*f/tb: .*f is a file, not a folder"):
        check_output_path("--tensorboard", tmp_path / "f" / "tb", None)
    with pytest.raises(RecordingError, match="is a folder, not a file"):
        check_output_path("--rerun-save", tmp_path / "d.rrd", ".rrd")
    with pytest.raises(RecordingError, match=r"must end in \.png"):
        check_output_path("--screenshot", tmp_path / "x.jpg", ".png")
    with pytest.raises(RecordingError, match="/dev/null is a file, not a folder"):
        check_output_path("--tensorboard", Path("/dev/null/tb"), None)
    before = sorted(tmp_path.rglob("*"))
    check_output_path("--tensorboard", tmp_path / "new" / "tb", None)
    check_output_path("--screenshot", tmp_path / "new" / "s.PNG", ".png")
    assert sorted(tmp_path.rglob("*")) == before  # nothing created


def test_a_second_holder_of_an_output_folder_is_refused_in_one_line(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    with output_lock(out):
        out.mkdir()
        with pytest.raises(RecordingError) as info, output_lock(tmp_path / "x" / ".." / "cmp"):
            pass  # the same folder spelled otherwise
        assert "another coadapt command is writing this folder right now" in str(info.value)
        assert "\n" not in str(info.value)
    with output_lock(out):  # released when the first command ended
        pass


def test_a_failed_command_leaves_no_folder_it_created(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), output_lock(tmp_path / "sub" / "ds"):
        (tmp_path / "sub" / "ds").mkdir()
        raise RuntimeError("refused")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "kept").mkdir()
    with pytest.raises(RuntimeError), output_lock(tmp_path / "kept"):
        raise RuntimeError("refused")
    assert (tmp_path / "kept").is_dir()  # it was there before


def test_an_unwritable_parent_is_refused_in_one_line() -> None:
    with (
        pytest.raises(RecordingError, match=r"^--out /proc/ds: cannot take the output lock"),
        output_lock(Path("/proc/ds")),
    ):
        pass


def test_only_an_unfinished_run_folder_is_set_aside(tmp_path: Path) -> None:
    run = tmp_path / "T1-s0"
    run.mkdir()
    (run / "learning_curve.csv").write_text("episode\n1\n")
    (run / "model.zip").write_bytes(b"")  # what a full disk left
    aside = set_aside_unfinished_run(run)
    assert aside is not None and aside.name.startswith("T1-s0.incomplete-") and not run.exists()
    assert sorted(p.name for p in aside.iterdir()) == ["learning_curve.csv", "model.zip"]
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("not a run's")
    (other / "learning_curve.csv").write_text("")
    assert set_aside_unfinished_run(other) is None and other.is_dir()  # not only a run's files
    done = tmp_path / "done"
    done.mkdir()
    (done / "summary.json").write_text("{}")
    assert set_aside_unfinished_run(done) is None and set_aside_unfinished_run(tmp_path / "nope") is None
