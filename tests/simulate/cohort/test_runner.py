"""`coadapt simulate`: a whole (tiny) cohort end to end (and shipped as a result), failures isolated,
Ray = local, the ppo_only arm read from the baselines."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from coadapt_study.analysis.comparison.rule_diagnostics import RULE_SUMMARY_FILE
from coadapt_study.analysis.results_tables import SHIPPED_TABLES, SIMULATION_TABLES, ship_results
from coadapt_study.cli.app import app
from coadapt_study.errors import RecordingError
from coadapt_study.protocol.loader import repo_protocols_dir
from coadapt_study.recording.records import EPISODE_COLUMNS
from coadapt_study.simulate.cohort.runner import Simulation, SimulationOptions, episodes_frame, simulate
from coadapt_study.simulate.jobs import JobResult, job_error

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
    for endpoint in ("episodes_to_first_success", "episodes_to_sustained_success"):
        assert (repro["quantity"] == f"{endpoint}, human-guided vs PPO-only").sum() == 3
    # shipped as a result: the cohort's aggregate tables, none of a participant's own rows
    shipped = ship_results(
        out, tmp_path / "repo" / "docs" / "results" / "sim", command="c", rule="r", endpoint="e"
    )
    names = {p.name for p in shipped}
    assert set(SIMULATION_TABLES) <= names and "outcomes.csv" not in names and "likert.csv" not in names
    assert names <= {*SHIPPED_TABLES, *SIMULATION_TABLES, RULE_SUMMARY_FILE, "README.md"}
    assert (shipped[0].parent / "stats.csv").read_bytes() == (out / "analysis" / "stats.csv").read_bytes()
    # rerunning resumes: nothing is redone, nothing changes (the analysis, checked above, is not redone)
    before = eps.drop(columns=WALL_CLOCK)
    again = simulate(
        SimulationOptions(
            cohort=2, protocol_path=tiny_protocol, out=out, workers=1, progress=False, analyze=False
        )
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


def _easy_tiny_protocol(folder: Path) -> Path:
    """The tiny cohort's settings (tests/simulate/conftest.py) on the easy regime, where PPO alone
    succeeds within a few episodes, with 2-s episodes, two seeds, a cap of 5 and tests after episodes
    1, 2 and 4 (the baseline's extra test after its last episode, 5, is off the schedule)."""
    src = repo_protocols_dir() / "coadaptation-easy.yaml"
    d = yaml.safe_load(src.read_text())
    for t in (1, 2, 3):
        d["tasks"][f"task{t}"]["duration_s"] = 2.0
    for block, n in zip(d["study"]["blocks"], (3, 3, 2), strict=True):
        block["max_episodes"] = n
    d["learning"]["baseline"] = {"episodes": {1: 5, 2: 5, 3: 2}, "seeds": [0, 1]}
    d["learning"]["evaluation"] |= {"test_every_episode_until": 2, "test_every_episodes": 2}
    d["study"]["retrain"] = [{"task": 2, "episodes": 2, "select": "worst_failed"}]
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(src.parent / d["study"]["consent"]["file"], folder / d["study"]["consent"]["file"])
    out = folder / "easy-tiny.yaml"
    out.write_text(yaml.safe_dump(d, sort_keys=False))
    return out


def test_the_ppo_only_arm_is_read_from_the_baselines_and_equals_a_trained_arm(tmp_path):
    proto = _easy_tiny_protocol(tmp_path / "protocols")
    common = dict(cohort=2, protocol_path=proto, workers=2, arms=("ppo_only",), analyze=False, progress=False)
    read = simulate(SimulationOptions(out=tmp_path / "read", **common))
    trained = simulate(SimulationOptions(out=tmp_path / "trained", baselines=False, **common))
    assert not read.failed and not trained.failed
    units = [f"arm ppo_only T{t} P0{i}" for t in (1, 2) for i in (1, 2)]  # paired: P01 seed 0, P02 seed 1
    assert read.arms_from_baselines == units and trained.arms_from_baselines == []
    executed = {j["name"] for j in json.loads((tmp_path / "read" / "jobs.json").read_text())}
    assert not any(n.startswith("arm ") for n in executed)  # no arm job ran
    assert "baseline T1 s0" in executed
    assert set(units) <= {j["name"] for j in json.loads((tmp_path / "trained" / "jobs.json").read_text())}

    a, b = (pd.read_csv(tmp_path / run / "analysis" / "comparison.csv") for run in ("read", "trained"))
    assert len(a) == 4 and a["success"].any()  # some seed succeeded: the truncation is exercised
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    detail = pd.read_csv(tmp_path / "read" / "analysis" / "arms_detail.csv")
    assert set(detail["source"]) == {"baseline"}
    assert set(pd.read_csv(tmp_path / "trained" / "analysis" / "arms_detail.csv")["source"]) == {"run"}

    # a rerun resumes: the finished baselines are kept and still stand in for the arm
    again = simulate(SimulationOptions(out=tmp_path / "read", **common))
    assert not again.failed and again.arms_from_baselines == units
    rerun = json.loads((tmp_path / "read" / "jobs.json").read_text())
    assert all(j["detail"].get("reused") for j in rerun if j["name"].startswith("baseline"))
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "read" / "analysis" / "comparison.csv"), a)

    # a baseline that failed, or whose run did not finish, leaves its arm job planned
    sim = Simulation(SimulationOptions(out=tmp_path / "read", **common))
    planned = sim._arm_jobs()
    (tmp_path / "read" / "runs" / "T2-s0" / "summary.json").unlink()
    failed = [JobResult("baseline T1 s1", False, 0.0, error="crashed")]
    run, derived = sim._arms_from_baselines(planned, failed)
    assert [j.name for j in run] == ["arm ppo_only T1 P02", "arm ppo_only T2 P01"]
    assert list(derived) == ["arm ppo_only T1 P01", "arm ppo_only T2 P02"]


def test_the_arms_share_the_first_phase_and_every_queue_runs_longest_first(tmp_path, monkeypatch):
    """One queue for the study's sessions, the baselines and the arms (ppo_only waits for its baseline),
    each queue in decreasing work (episodes x ticks: Task 2's episodes are made longer here), and a
    row per arm run in comparison.csv."""
    from coadapt_study.simulate.cohort import runner

    proto = _easy_tiny_protocol(tmp_path / "protocols")
    d = yaml.safe_load(proto.read_text())
    d["tasks"]["task2"]["duration_s"] = 3.0
    proto.write_text(yaml.safe_dump(d, sort_keys=False))
    queues: list[list] = []
    real_run = runner.LocalExecutor.run

    def spy(executor, jobs, on_done=None):
        queues.append(list(jobs))
        return real_run(executor, jobs, on_done)

    monkeypatch.setattr(runner.LocalExecutor, "run", spy)
    opts = SimulationOptions(
        cohort=2, protocol_path=proto, workers=1, arms=("ppo_only", "disturbance"), analyze=False,
        progress=False, out=tmp_path / "sim",
    )  # fmt: skip
    result = simulate(opts)
    assert not result.failed
    first = [j.name for j in queues[0]]
    assert {"P01", "P02", "baseline T1 s0", "baseline T2 s1"} <= set(first)
    assert {f"arm disturbance T{t} P0{i}" for t in (1, 2) for i in (1, 2)} <= set(first)
    assert not any(n.startswith("arm ppo_only") for q in queues for n in (j.name for j in q))
    sim = runner.Simulation(opts)
    for q in queues:
        costs = [sim._cost(j) for j in q]
        assert costs == sorted(costs, reverse=True), [(j.name, c) for j, c in zip(q, costs, strict=True)]
    # the work estimate tells the tasks apart: 5-episode baselines of 2-s and 3-s episodes
    rate = d["learning"]["agent_rate_hz"]
    named = {j.name: j for j in queues[0]}
    assert sim._cost(named["baseline T1 s0"]) == 5 * 2.0 * rate
    assert sim._cost(named["baseline T2 s0"]) == 5 * 3.0 * rate
    order = [j.name for j in queues[0]]
    assert order.index("baseline T2 s1") < order.index("baseline T1 s0")  # plan order is T1 first
    rows = (tmp_path / "sim" / "analysis" / "comparison.csv").read_text().splitlines()
    assert sum(r.startswith("ppo_only,") for r in rows) == 4
    assert sum(r.startswith("disturbance,") for r in rows) == 4


def test_a_resumed_simulation_keeps_finished_arm_runs_and_sets_an_unfinished_one_aside(tmp_path):
    """Finished arm runs are read back, not trained again; a run cut short (no outcome yet) is renamed,
    never deleted, and run again; the comparison does not change."""
    from coadapt_study.recording.records import ARM_OUTCOME_FILE, ARM_RUNS_DIR

    proto = _easy_tiny_protocol(tmp_path / "protocols")
    out = tmp_path / "sim"
    opts = SimulationOptions(
        cohort=1, protocol_path=proto, workers=1, arms=("disturbance",), baselines=False, analyze=False,
        progress=False, out=out,
    )  # fmt: skip
    assert not simulate(opts).failed
    arms = out / ARM_RUNS_DIR
    runs = sorted(p.name for p in arms.iterdir())
    assert runs == ["T1-disturbance-P01", "T2-disturbance-P01"]
    before = (out / "analysis" / "comparison.csv").read_text()
    kept = arms / "T1-disturbance-P01"
    kept_outcome = (kept / ARM_OUTCOME_FILE).read_text()
    cut = arms / "T2-disturbance-P01"
    (cut / ARM_OUTCOME_FILE).unlink()  # as if the run had been interrupted before its end
    second = simulate(opts)
    assert not second.failed
    assert (kept / ARM_OUTCOME_FILE).read_text() == kept_outcome  # read back, not trained again
    aside = [p.name for p in arms.iterdir() if p.name.startswith("T2-disturbance-P01.incomplete-")]
    assert len(aside) == 1 and (arms / aside[0] / "learning_curve.csv").is_file()
    assert (cut / ARM_OUTCOME_FILE).is_file()  # run again
    assert (out / "analysis" / "comparison.csv").read_text() == before


def test_a_failed_job_reports_the_refusal_message_not_its_class_path() -> None:
    assert job_error(RecordingError("P01/events.jsonl: not a JSON line\nsecond")) == (
        "P01/events.jsonl: not a JSON line second"
    )
    assert job_error(ValueError("bad")) == "ValueError: bad"
