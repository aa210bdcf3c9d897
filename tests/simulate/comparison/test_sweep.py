"""`coadapt sweep`: the grid, its cells' protocols, one queue of paired arm runs, resume, bad input."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.records import ARM_OUTCOME_FILE
from coadapt_study.simulate.comparison.sweep_grid import parse_grid, plan_cells, split_values
from coadapt_study.simulate.progress import recorded_episodes


def test_grid_values_split_at_top_level_commas_only():
    assert split_values("-1, 0,0.5") == ["-1", "0", "0.5"]
    assert split_values("[32,32],[64, 64]") == ["[32,32]", "[64, 64]"]
    assert split_values("'a,b',c") == ["'a,b'", "c"]


@pytest.mark.parametrize(
    ("items", "message"),
    [
        ((), "--grid: give at least one KEY=V1,V2"),
        (("learning.ppo.log_std_init",), "expected KEY=V1,V2"),
        (("learning.ppo.log_std_init=-1,,0",), "an empty value"),
        (("learning.ppo.log_std_init=0,0",), "a value is listed twice"),
        (("a=1", "a=2"), "--grid a: given more than once"),
        (("learning.ppo.n_epochs=2,3 # x",), r"holds a YAML comment \('#'\); give the value alone"),
        (("learning.ppo.n_epochs=2,3\x1b[0m",), "quotes or control characters in a value"),
    ],
)
def test_a_malformed_grid_is_refused_in_one_line(items, message):
    with pytest.raises(ProtocolError, match=message) as err:
        parse_grid(items)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("item", "sets", "message"),
    [
        (
            "learning.ppo.log_std_int=-1,0",
            (),
            "--grid learning.ppo.log_std_int=-1: "
            "learning.ppo.log_std_int is not a protocol field; did you mean learning.ppo.log_std_init",
        ),
        (
            "learning.ppo.log_std_init=-1,.nan",
            (),
            "--grid learning.ppo.log_std_init=.nan: "
            "learning.ppo.log_std_init: Input should be a finite number",
        ),
        (
            "learning.ppo.log_std_init=-1,5",
            (),
            "--grid learning.ppo.log_std_init=5: "
            "learning.ppo.log_std_init: Input should be less than or equal to 2",
        ),
        (
            "learning.ppo.log_std_init=-1",
            ("learning.ppo.n_epochs=0",),
            "--set learning.ppo.n_epochs=0: learning.ppo.n_epochs",
        ),
        ("tasks.task3.reference_force_n=50,60", (), "change nothing task(s) 1 use"),
        ("name=a,b", (), "--grid name: its values change nothing task(s) 1 use"),
        ("version=v1,v2", (), "--grid version: its values change nothing task(s) 1 use"),
        (f"learning.ppo.n_epochs=2,{'3' * 300}", (), "bytes, over the 255 a file system allows"),
        ("learning.ppo.log_std_init=-1,0", ("learning.ppo.log_std_init=0",), "also set with --set"),
        (
            "personas.all.learning.prior_guess_mean_n=0,-5",
            (),
            "--grid personas.all.learning.prior_guess_mean_n=-5: "
            "personas.attentive.learning.prior_guess_mean_n: Input should be greater than or equal to 0",
        ),
    ],
)
def test_a_grid_the_protocol_refuses_is_refused_in_one_line_before_anything_runs(item, sets, message):
    with pytest.raises(ProtocolError) as err:
        plan_cells(ProtocolSource.of(None, sets), parse_grid([item]), [1])
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_each_cell_is_the_protocol_with_its_values_written_in():
    grid = parse_grid(["learning.ppo.log_std_init=-1,0", "learning.ppo.n_epochs=5,10"])
    cells = plan_cells(ProtocolSource.of(None), grid, [1])
    key = "learning.ppo.log_std_init={},learning.ppo.n_epochs={}"
    assert [c.id for c in cells] == [key.format(s, e) for s in (-1, 0) for e in (5, 10)]
    loaded = [c.source.load().learning.ppo for c in cells]
    assert [(p.log_std_init, p.n_epochs) for p in loaded] == [(-1, 5), (-1, 10), (0, 5), (0, 10)]


def test_the_human_share_axis_writes_the_geometry_it_resolves_to_into_the_cells_protocol():
    from coadapt_study.regime.human_share import human_share

    (cell,) = plan_cells(ProtocolSource.of(None), parse_grid(["regime.human_share=0.5"]), [1])
    assert any(d.startswith("tasks.task1.z_offset_m=") for d in cell.derived)
    assert [str(o) for o in cell.source.overrides if o.key.startswith("tasks.")] == list(
        d for d in cell.derived if d.startswith("tasks.")
    )
    assert human_share(cell.source.load(), 1) == pytest.approx(0.5, abs=0.01)


def _args(
    protocol: Path, out: Path, grid: str = "learning.ppo.log_std_init=-1,0", workers: str = "1"
) -> list:
    return ["sweep", "--grid", grid, "--task", "1", "--arms", "ppo_only,coadaptive", "--units", "2",
            "--cap", "4", "--workers", workers, "--protocol", str(protocol), "--out", str(out),
            "--no-progress"]  # fmt: skip


def test_a_sweep_runs_every_cell_writes_its_files_and_resumes(tmp_path, tiny_protocol):
    out = tmp_path / "sweep"
    result = CliRunner().invoke(app, _args(tiny_protocol, out))
    assert result.exit_code == 0, result.output
    table = pd.read_csv(out / "sweep.csv")
    assert list(table.columns[:2]) == ["cell", "learning.ppo.log_std_init"]
    assert len(table) == 2 * 2 * 2  # cells x arms x units
    assert set(table["learning.ppo.log_std_init"]) == {-1, 0}
    stats = pd.read_csv(out / "sweep_stats.csv")
    assert set(stats["arm"]) == {"coadaptive"} and len(stats) == 2 * 2  # one ratio per cell and endpoint
    assert (
        list(stats["endpoint"]) == ["episodes_to_first_success"] * 2 + ["episodes_to_sustained_success"] * 2
    )
    assert {"ratio", "ci_low", "ci_high", "verdict", "median", "reference_median"} <= set(stats.columns)
    for slug in ("first", "sustained"):
        assert list((out / "figures").glob(f"sweep_{slug}_task1_*.png"))
    words = (out / "sweep.md").read_text()
    assert words.startswith("# Sweep") and "## `episodes_to_sustained_success`" in words
    for cell in ("learning.ppo.log_std_init=-1", "learning.ppo.log_std_init=0"):
        assert (out / "cells" / cell / "comparison.csv").is_file()
    outcomes = sorted((out / "cells").glob(f"*/arms/*/{ARM_OUTCOME_FILE}"))
    stamps = [p.stat().st_mtime_ns for p in outcomes]
    again = CliRunner().invoke(app, _args(tiny_protocol, out))
    assert again.exit_code == 0, again.output
    assert [p.stat().st_mtime_ns for p in outcomes] == stamps  # nothing finished was run again
    assert pd.read_csv(out / "sweep.csv").equals(table)
    other = CliRunner().invoke(app, _args(tiny_protocol, out, grid="learning.ppo.log_std_init=-1,0.5"))
    assert other.exit_code == 2
    lines = [ln for ln in other.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "holds a sweep with other settings" in lines[0]


def test_a_local_ray_cluster_gives_the_same_sweep_as_local_workers(tmp_path, tiny_protocol):
    pytest.importorskip("ray")
    local, ray = tmp_path / "local", tmp_path / "ray"
    assert CliRunner().invoke(app, _args(tiny_protocol, local, workers="2")).exit_code == 0
    result = CliRunner().invoke(app, [*_args(tiny_protocol, ray, workers="2"), "--ray", "local"])
    assert result.exit_code == 0, result.output
    a, b = pd.read_csv(local / "sweep.csv"), pd.read_csv(ray / "sweep.csv")
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_a_killed_worker_fails_its_runs_and_the_same_command_resumes_without_redoing_finished_ones(
    tmp_path, tiny_protocol
):
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "coadapt_study", *_args(tiny_protocol, out, workers="2")]
    env = {**os.environ, "MUJOCO_GL": "egl", "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while recorded_episodes(out) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    workers = psutil.Process(proc.pid).children(recursive=True)
    assert proc.poll() is None and workers, proc.communicate()
    os.kill(workers[-1].pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1 and "FAILED" in err, err
    finished = {p: p.stat().st_mtime_ns for p in out.glob(f"cells/*/arms/*/{ARM_OUTCOME_FILE}")}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert all(p.stat().st_mtime_ns == t for p, t in finished.items())
    assert len(pd.read_csv(out / "sweep.csv")) == 8


def test_a_refused_grid_leaves_no_sweep_folder_behind(tmp_path):
    out = tmp_path / "sw"
    grid = f"learning.ppo.n_epochs=2,{'3' * 300}"
    args = ["--arms", "ppo_only", "--units", "1", "--cap", "1", "--out", str(out)]
    res = CliRunner().invoke(app, ["sweep", "--grid", grid, "--task", "1", *args])
    assert res.exit_code == 2 and len(res.stderr.splitlines()) == 1, res.output
    assert list(tmp_path.iterdir()) == []


def test_a_persona_axis_gives_each_cell_its_persona_file_and_counts_as_a_change():
    grid = parse_grid(["personas.all.learning.prior_guess_mean_n=0,50"])
    cells = plan_cells(ProtocolSource.of(None), grid, [1])
    guesses = [{p.learning.prior_guess_mean_n for p in c.source.personas().personas.values()} for c in cells]
    assert guesses == [{0.0}, {50.0}]
    assert cells[0].source.load().model_dump() == cells[1].source.load().model_dump()
