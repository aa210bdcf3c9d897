"""`coadapt simulate`: a whole (tiny) cohort end to end, failures isolated, Ray = local."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.recording.records import EPISODE_COLUMNS
from coadapt_study.simulate.runner import SimulationOptions, episodes_frame, simulate

#: wall-clock columns differ between any two runs; everything else must be identical
WALL_CLOCK = ["duration_s", "started_at", "ended_at"]


def test_two_participant_cohort_end_to_end(tmp_path, tiny_protocol):
    out = tmp_path / "sim"
    res = CliRunner().invoke(
        app,
        ["simulate", "--cohort", "2", "--protocol", str(tiny_protocol), "--out", str(out), "--workers", "2"],
    )
    assert res.exit_code == 0, res.output
    jobs = json.loads((out / "jobs.json").read_text())
    assert all(j["ok"] for j in jobs)
    names = {j["name"] for j in jobs}
    assert {"P01", "P02", "baseline T1 s0", "baseline T2 s0", "baseline T3 s0"} <= names
    assert {"P01 task 3", "P02 task 3"} & names  # best and worst of Task 2 do Task 3
    eps = episodes_frame(out / "participants")
    assert list(eps.columns) == EPISODE_COLUMNS and set(eps["participant"]) == {"P01", "P02"}
    reg = pd.read_csv(out / "participants" / "participants.csv")
    assert sorted(reg["condition"]) == ["vibrotactile_visual", "visual"]  # counterbalanced
    for f in ("report.md", "reproduction.md", "reproduction.csv", "dominance_task1.png"):
        assert (out / "analysis" / f).is_file(), f
    repro = pd.read_csv(out / "analysis" / "reproduction.csv")
    assert {"task", "quantity", "paper", "ours", "verdict"} <= set(repro.columns)
    assert (repro["quantity"] == "episodes to success, human-guided vs PPO-only").sum() == 3
    # rerunning resumes: nothing is redone, nothing changes
    before = eps.drop(columns=WALL_CLOCK)
    again = simulate(
        SimulationOptions(cohort=2, protocol_path=tiny_protocol, out=out, workers=1, progress=False)
    )
    assert not again.failed
    pd.testing.assert_frame_equal(episodes_frame(out / "participants").drop(columns=WALL_CLOCK), before)


def test_a_failing_participant_is_reported_and_the_others_finish(tmp_path, tiny_protocol):
    out = tmp_path / "sim"
    result = simulate(
        SimulationOptions(
            cohort=3, protocol_path=tiny_protocol, out=out, workers=2, baselines=False,
            fail_participants=("P02",),
            progress=False,
        )
    )  # fmt: skip
    failed = {r.name for r in result.failed}
    assert failed == {"P02"}
    assert "injected failure" in result.failed[0].error
    for pid in ("P01", "P03"):
        eps = pd.read_csv(out / "participants" / pid / "episodes.csv")
        assert (eps["phase"] == "test").sum() >= 2
    assert "P02" in (out / "analysis" / "reproduction.md").read_text()


def test_ray_runs_give_the_same_recorded_episodes_as_local_workers(tmp_path, tiny_protocol):
    pytest.importorskip("ray")
    common = dict(cohort=2, protocol_path=tiny_protocol, baselines=False, analyze=False, progress=False)
    local = simulate(SimulationOptions(out=tmp_path / "local", workers=2, **common))
    ray = simulate(SimulationOptions(out=tmp_path / "ray", workers=2, ray="local", **common))
    assert not local.failed and not ray.failed
    a = episodes_frame(tmp_path / "local" / "participants").drop(columns=WALL_CLOCK)
    b = episodes_frame(tmp_path / "ray" / "participants").drop(columns=WALL_CLOCK)
    assert len(a) > 0
    pd.testing.assert_frame_equal(a, b, check_exact=True)
