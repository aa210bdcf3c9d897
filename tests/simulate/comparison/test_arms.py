"""The ablation arms: each arm's rule, paired planning, one short run of every arm, the files."""

from __future__ import annotations

import dataclasses

import pandas as pd
import pytest

from coadapt_study.arms import ARMS
from coadapt_study.ppo.diagnostics import UPDATE_DIAGNOSTICS_FILE
from coadapt_study.ppo.evaluation import count_test_episodes, is_test_episode
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.records import ARM_CURVE_COLUMNS, ARM_CURVE_FILE, ARM_OUTCOME_FILE
from coadapt_study.simulate.comparison.plan import Unit, plan_arm_jobs
from coadapt_study.simulate.comparison.run import (
    ArmJob,
    ArmOutcome,
    arm_rule,
    load_arm_outcome,
    run_arm,
    teacher_press_n,
)
from coadapt_study.simulate.comparison.tables import COMPARISON_COLUMNS, write_tables
from tests.ppo.conftest import changed


def test_tests_follow_every_episode_for_100_then_every_5th(protocol):
    cfg = protocol.learning.evaluation
    due = [e for e in range(1, 121) if is_test_episode(e, cfg)]
    assert due[:100] == list(range(1, 101))
    assert due[100:] == [105, 110, 115, 120]
    assert count_test_episodes(600, cfg) == 100 + 100 and count_test_episodes(102, cfg) == 101


def test_the_scripted_teacher_fades_linearly_to_nothing_over_the_human_phase():
    presses = [teacher_press_n(k, 10, 100.0) for k in range(1, 13)]
    assert presses[:10] == pytest.approx([100, 90, 80, 70, 60, 50, 40, 30, 20, 10])
    assert presses[10:] == [0.0, 0.0]


def test_each_arm_learns_by_its_own_rule(protocol):
    recomputed = changed(protocol, "learning.coadaptive.importance", "recomputed")
    rule = {name: arm_rule(spec, protocol, True) for name, spec in ARMS.items()}
    assert rule["coadaptive"].store_executed and rule["coadaptive"].importance == "behaviour"
    assert arm_rule(ARMS["coadaptive"], recomputed, True).importance == "recomputed"  # the protocol's
    assert arm_rule(ARMS["coadaptive_recomputed"], protocol, True).importance == "recomputed"
    for setting in (protocol, recomputed):  # whatever the protocol says
        decoupled = arm_rule(ARMS["coadaptive_decoupled"], setting, True)
        assert decoupled.importance == "decoupled" and decoupled.store_executed
        assert decoupled.rho_bar == setting.learning.coadaptive.rho_bar == 1.0
    assert not rule["disturbance"].store_executed and rule["disturbance"].demonstrations == "none"
    assert (
        rule["dapg"].demonstrations == "dapg"
        and arm_rule(ARMS["dapg"], protocol, False).demonstrations == "dapg"
    )
    assert (rule["dapg"].dapg_lambda0, rule["dapg"].dapg_lambda1) == (0.01, 0.95)  # the protocol's
    assert (rule["dapg"].bc_epochs, rule["dapg"].bc_batch_size, rule["dapg"].bc_learning_rate) == (
        5,
        32,
        1e-3,
    )
    bc_in, bc_after = rule["bc_shifted_mean"], arm_rule(ARMS["bc_shifted_mean"], protocol, False)
    assert bc_in.demonstrations == "bc" and not bc_in.policy_gradient
    assert bc_after.demonstrations == "none" and bc_after.policy_gradient


def test_every_arm_runs_every_unit_with_the_units_seed():
    units = [Unit("P01", 0, 7000, "visual", False), Unit("P02", 1, 7001, "vibrotactile_visual", True)]
    jobs = plan_arm_jobs(ProtocolSource.of(None), [1, 2], tuple(ARMS), units, 7, {1: 60, 2: 70})
    by_arm: dict[tuple[str, int], list[tuple[str, int]]] = {}
    for job in jobs:
        by_arm.setdefault((job.arm, job.task), []).append((job.unit, job.seed))
    assert set(by_arm) == {(a, t) for a in ARMS for t in (1, 2)}
    assert all(v == [("P01", 7000), ("P02", 7001)] for v in by_arm.values())  # paired, unit by unit
    coadaptive = [j for j in jobs if j.arm == "coadaptive" and j.task == 1]
    assert [(j.condition, j.vibrotactile) for j in coadaptive] == [
        ("visual", False),
        ("vibrotactile_visual", True),
    ]
    assert {j.condition for j in jobs if j.arm in ("ppo_only", "scripted_teacher")} == {"none"}
    assert {j.episodes for j in jobs if j.task == 2} == {70}


@pytest.fixture(scope="module")
def outcomes() -> list[ArmOutcome]:
    """Every arm for 2 episodes of Task 1 (unit P01 of cohort 0, vibrotactile)."""
    source = ProtocolSource.of(None)
    return [run_arm(ArmJob(arm, 1, "P01", 0, 2, source, condition="vibrotactile_visual")) for arm in ARMS]


def test_every_arm_trains_and_tests_after_every_episode(outcomes):
    for o in outcomes:
        assert o.episodes_run == 2 or o.episodes_to_sustained_success is not None
        assert [e for e, _ in o.tests] == list(range(1, o.episodes_run + 1))
        assert o.seed == 0 and o.unit == "P01"
    by_arm = {o.arm: o for o in outcomes}
    assert by_arm["ppo_only"].diagnostics == [] and by_arm["ppo_only"].human_episodes == 0
    for arm, spec in ARMS.items():
        if spec.pusher != "none":
            o = by_arm[arm]
            assert o.human_episodes == 2  # the block's 10, capped at the run
            assert len(o.diagnostics) == o.episodes_run and o.diagnostics[0]["human_ticks"] > 0


def test_comparison_files_have_the_issue_columns_and_one_row_per_run(outcomes, tmp_path):
    table = pd.read_csv(write_tables(outcomes, tmp_path))
    assert tuple(table.columns) == COMPARISON_COLUMNS
    assert list(table["arm"]) == list(ARMS) and set(table["task"]) == {1} and set(table["seed"]) == {0}
    diag = pd.read_csv(tmp_path / "arm_diagnostics.csv")
    assert {"clip_fraction_human", "mean_shift_toward_executed", "ratio_start_human"} <= set(diag.columns)
    assert set(diag["arm"]) == {a for a, s in ARMS.items() if s.pusher != "none"}


def test_an_arm_run_folder_gets_a_row_per_episode_as_it_goes_and_its_outcome_last(tmp_path):
    out = tmp_path / "T1-dapg-P01"
    seen: list[tuple[int, int, bool]] = []

    def during(episode: int) -> None:  # what is on disk while the run goes on
        rows = pd.read_csv(out / ARM_CURVE_FILE)
        seen.append((episode, len(rows), (out / ARM_OUTCOME_FILE).exists()))

    job = ArmJob("dapg", 1, "P01", 0, 3, ProtocolSource.of(None), out=out)
    outcome = run_arm(job, on_episode=during)
    assert seen == [(1, 1, False), (2, 2, False), (3, 3, False)]
    curve = pd.read_csv(out / ARM_CURVE_FILE)
    assert list(curve.columns) == ARM_CURVE_COLUMNS and list(curve["episode"]) == [1, 2, 3]
    assert list(curve["test_mae_ratio"]) == [r for _, r in outcome.tests]  # the same doubles
    updates = pd.read_csv(out / UPDATE_DIAGNOSTICS_FILE)  # the rule's diagnostics, one row per update
    assert list(updates["update"]) == [1, 2, 3] and (updates["human_ticks"] > 0).all()
    assert list(updates["r0_q50"]) == [d["r0_q50"] for d in outcome.diagnostics]
    assert (curve["f_human_mean_n"] > 0).all()  # the participant pressed in the human phase
    assert load_arm_outcome(out) == outcome
    assert dataclasses.asdict(load_arm_outcome(out))["diagnostics"] == outcome.diagnostics
    with pytest.raises(Exception, match="not empty"):  # a run is never written over
        run_arm(job)
    assert load_arm_outcome(tmp_path / "nothing-here") is None
