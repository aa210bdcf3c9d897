"""Ctrl-C stops `coadapt simulate` cleanly (no job recorded as failed) and the same command resumes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from coadapt_study.recording.readers import read_events
from coadapt_study.simulate.progress import recorded_episodes


def _cmd(protocol, out) -> list[str]:
    return [sys.executable, "-m", "coadapt_study", "simulate", "--cohort", "2", "--protocol", str(protocol),
            "--out", str(out), "--workers", "2", "--no-baselines"]  # fmt: skip


def _as_at_a_terminal() -> None:
    """SIGINT's default action in the child, as for a command typed at a terminal: a shell without job
    control starts background commands with SIGINT ignored, and children inherit that (so does a test
    suite run with ``&``), which would make the Ctrl-C below a no-op."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_stops_the_simulation_and_a_rerun_resumes(tmp_path, tiny_protocol) -> None:
    out = tmp_path / "sim"
    env = {**os.environ, "MUJOCO_GL": "egl", "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    proc = subprocess.Popen(
        _cmd(tiny_protocol, out), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True, preexec_fn=_as_at_a_terminal,
    )  # fmt: skip
    deadline = time.monotonic() + 240
    while recorded_episodes(out) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C at a terminal signals the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "run the same command again to resume" in lines[0]
    assert "FAILED" not in err
    assert not (out / "jobs.json").exists()  # nothing was recorded as a finished (or failed) job
    interrupted = [
        p.name for p in (out / "participants").iterdir()
        if p.is_dir() and not p.name.startswith(".")
        and any(e["event"] == "session_interrupted" for e in read_events(p))
    ]  # fmt: skip
    assert interrupted  # the sessions in flight logged the interruption
    done = subprocess.run(_cmd(tiny_protocol, out), env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    jobs = json.loads((out / "jobs.json").read_text())
    assert all(j["ok"] for j in jobs)
    for pid in interrupted:
        assert any(e["event"] == "session_resumed" for e in read_events(out / "participants" / pid))


def test_recorded_episodes_counts_rows_and_skips_set_aside_data(tmp_path) -> None:
    (tmp_path / "participants" / "P01").mkdir(parents=True)
    (tmp_path / "participants" / "P01" / "episodes.csv").write_text("h\n1\n2\n3")  # a partial last line
    run = tmp_path / "runs" / "T1-s0"
    run.mkdir(parents=True)
    (run / "learning_curve.csv").write_text("h\n1\n2\n")
    aside = tmp_path / "runs" / "T1-s1.incomplete-20260101T000000Z"
    aside.mkdir(parents=True)
    (aside / "learning_curve.csv").write_text("h\n1\n2\n")
    assert recorded_episodes(tmp_path) == 2 + 2


def test_the_row_counter_reads_only_appended_bytes_and_recounts_a_replaced_file(tmp_path) -> None:
    from coadapt_study.simulate.progress import RowCounter

    path = tmp_path / "learning_curve.csv"
    path.write_bytes(b"h\n1\n2")  # a partial last line
    counter = RowCounter()
    assert counter.rows(path) == 1
    with path.open("ab") as f:
        f.write(b"\n3\n4\n")
    assert counter.rows(path) == 4
    assert counter._seen[path][1] == path.stat().st_size  # what was read is not read again
    path.write_bytes(b"h\n1\n")  # rewritten shorter in place
    assert counter.rows(path) == 1
    bigger = tmp_path / "new.csv"  # another file, larger, moved over it (a restarted run's curve)
    bigger.write_bytes(b"h\n" + b"x\n" * 40)
    os.replace(bigger, path)
    assert counter.rows(path) == 40
    assert counter.rows(tmp_path / "missing.csv") == 0
    assert recorded_episodes(tmp_path, counter) == 40
