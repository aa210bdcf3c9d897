"""`coadapt compare`: paired arm runs into one folder, resumed after a stop, bad input refused in one line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.recording.records import ARM_OUTCOME_FILE
from coadapt_study.simulate.comparison.tables import COMPARISON_COLUMNS
from coadapt_study.simulate.progress import recorded_episodes


def _args(
    protocol: Path, out: Path, *extra: str, arms: str = "ppo_only,coadaptive", cap: str = "4"
) -> list[str]:
    return ["compare", "--task", "1", "--arms", arms, "--units", "2", "--cap", cap, "--workers", "1",
            "--protocol", str(protocol), "--out", str(out), "--no-progress", *extra]  # fmt: skip


def test_compare_runs_every_arm_on_paired_units_and_resumes_what_is_unfinished(tmp_path, tiny_protocol):
    out = tmp_path / "cmp"
    result = CliRunner().invoke(app, _args(tiny_protocol, out))
    assert result.exit_code == 0, result.output
    table = pd.read_csv(out / "comparison.csv")
    assert tuple(table.columns) == COMPARISON_COLUMNS
    assert sorted(zip(table["arm"], table["unit"], table["seed"], strict=True)) == [
        ("coadaptive", "P01", 0), ("coadaptive", "P02", 1), ("ppo_only", "P01", 0), ("ppo_only", "P02", 1),
    ]  # fmt: skip
    assert set(table.loc[table["arm"] == "ppo_only", "condition"]) == {"none"}
    assert set(table.loc[table["arm"] == "coadaptive", "condition"]) <= {"visual", "vibrotactile_visual"}
    both = table.dropna(subset=["episodes_to_first_success", "episodes_to_sustained_success"])
    assert (both["episodes_to_sustained_success"] >= both["episodes_to_first_success"]).all()
    sustained_only = (
        table["episodes_to_sustained_success"].notna() & table["episodes_to_first_success"].isna()
    )
    assert not sustained_only.any()
    assert set(table["sustain_tests"]) == {2}
    stats = pd.read_csv(out / "comparison_stats.csv")
    assert list(dict.fromkeys(stats["endpoint"])) == [
        "episodes_to_first_success",
        "episodes_to_sustained_success",
    ]
    for slug in ("first", "sustained"):
        assert (out / f"km_task1_{slug}.png").is_file() and (out / f"km_task1_{slug}.pdf").is_file()
    words = (out / "comparison.md").read_text()
    assert "## `episodes_to_first_success`" in words and "## `episodes_to_sustained_success`" in words
    runs = sorted(p for p in (out / "arms").iterdir())
    assert [p.name for p in runs] == [
        "T1-coadaptive-P01",
        "T1-coadaptive-P02",
        "T1-ppo_only-P01",
        "T1-ppo_only-P02",
    ]
    stamps = {p.name: (p / ARM_OUTCOME_FILE).stat().st_mtime_ns for p in runs}
    (runs[0] / ARM_OUTCOME_FILE).unlink()  # as if that run had been stopped before it finished
    again = CliRunner().invoke(app, _args(tiny_protocol, out))
    assert again.exit_code == 0, again.output
    after = {p.name: p for p in (out / "arms").iterdir()}
    assert any(name.startswith("T1-coadaptive-P01.incomplete-") for name in after)  # set aside, not lost
    for p in runs[1:]:  # finished runs were kept, not run again
        assert (p / ARM_OUTCOME_FILE).stat().st_mtime_ns == stamps[p.name]
    assert pd.read_csv(out / "comparison.csv").equals(table)  # the rerun reproduces the run it replaced


def test_an_out_folder_that_holds_another_comparison_is_refused_in_one_line(tmp_path, tiny_protocol):
    out = tmp_path / "cmp"
    assert CliRunner().invoke(app, _args(tiny_protocol, out, arms="ppo_only")).exit_code == 0
    other = CliRunner().invoke(app, _args(tiny_protocol, out, arms="ppo_only", cap="5"))
    assert other.exit_code == 2
    lines = [ln for ln in other.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "other settings" in lines[0] and "cap 4 (now 5)" in lines[0]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"arms": "ppo_only,bogus"}, "unknown arm(s) bogus"),
        ({"cap": "2"}, "--cap 2 is below task 1's human phase of 3 episodes"),
        ({"units": "0"}, "--units must be >= 1, got 0"),
        ({"units": "11"}, "--units 11 exceeds what the conditions hold (10"),
        ({"task": "7"}, "--task: '7' is not a task"),
    ],
)
def test_bad_input_is_refused_in_one_line_and_nothing_is_written(tmp_path, tiny_protocol, change, message):
    out = tmp_path / "cmp"
    args = _args(tiny_protocol, out, arms=change.get("arms", "ppo_only"), cap=change.get("cap", "4"))
    for option in ("units", "task"):
        if option in change:
            args[args.index(f"--{option}") + 1] = change[option]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0], result.output
    assert not out.exists()


def _as_at_a_terminal() -> None:
    """SIGINT's default action in the child, as for a command typed at a terminal (see test_interrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_stops_the_comparison_and_the_same_command_resumes(tmp_path, tiny_protocol):
    out = tmp_path / "cmp"
    cmd = [sys.executable, "-m", "coadapt_study", *_args(tiny_protocol, out, cap="6")]
    cmd[cmd.index("--workers") + 1] = "2"
    env = {**os.environ, "MUJOCO_GL": "egl", "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=_as_at_a_terminal,
    )  # fmt: skip
    deadline = time.monotonic() + 240
    while recorded_episodes(out) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "run the same command again to resume" in lines[0]
    assert not (out / "comparison.csv").exists()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert len(pd.read_csv(out / "comparison.csv")) == 4
