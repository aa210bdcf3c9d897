"""The ablation arms: schedule, teacher, planning, one short run of every arm, and the comparison files."""

from __future__ import annotations

import pandas as pd
import pytest

from coadapt_study.errors import ProtocolError
from coadapt_study.ppo.evaluation import count_test_episodes, is_test_episode
from coadapt_study.protocol import default_protocol_path, load_protocol
from coadapt_study.simulate.arms import (
    ARMS,
    COMPARISON_COLUMNS,
    ArmJob,
    ArmOutcome,
    arms_markdown,
    parse_arms,
    plan_arm_jobs,
    run_arm,
    summarise,
    teacher_press_n,
    write_comparison,
)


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


def test_arms_option_parses_names_all_and_none_and_rejects_unknown_ones():
    assert parse_arms("all") == ARMS and parse_arms("none") == ()
    assert parse_arms("dapg, ppo_only,dapg") == ("dapg", "ppo_only")
    with pytest.raises(ProtocolError, match=r"bogus.*valid: ppo_only"):
        parse_arms("ppo_only,bogus")


def test_plan_runs_participant_arms_per_participant_and_the_others_per_seed():
    path = default_protocol_path()
    people = [("P01", 0, True), ("P02", 1, False)]
    jobs = plan_arm_jobs(load_protocol(path), path, [1, 2], ARMS, [0, 1, 2], people, 7, {1: 60, 2: 70})
    units: dict[tuple[str, int], list[str]] = {}
    for job in jobs:
        units.setdefault((job.arm, job.task), []).append(job.unit)
    for task in (1, 2):
        assert units[("ppo_only", task)] == units[("scripted_teacher", task)] == ["s0", "s1", "s2"]
        assert units[("coadaptive", task)] == units[("disturbance", task)] == units[("dapg", task)]
        assert units[("dapg", task)] == ["P01", "P02"]
    coadaptive = [j for j in jobs if j.arm == "coadaptive" and j.task == 1]
    got = [(j.unit, j.seed, j.vibrotactile) for j in coadaptive]
    assert got == [("P01", 7000, True), ("P02", 7001, False)]
    assert {j.episodes for j in jobs if j.task == 2} == {70}


@pytest.fixture(scope="module")
def outcomes() -> list[ArmOutcome]:
    """Every arm for 2 episodes of Task 1 (a participant of cohort 0, vibrotactile)."""
    path = default_protocol_path()
    human = ("coadaptive", "disturbance", "dapg")
    return [run_arm(ArmJob(arm, 1, "P01" if arm in human else "s0", 0, 2, path)) for arm in ARMS]


def test_every_arm_trains_and_tests_after_every_episode(outcomes):
    for o in outcomes:
        assert o.episodes_run == 2 or o.episodes_to_success is not None
        assert [e for e, _ in o.tests] == list(range(1, o.episodes_run + 1))
    by_arm = {o.arm: o for o in outcomes}
    assert by_arm["ppo_only"].diagnostics == [] and by_arm["ppo_only"].human_episodes == 0
    for arm in ("coadaptive", "disturbance", "scripted_teacher", "dapg"):
        o = by_arm[arm]
        assert o.human_episodes == 10 or o.human_episodes == 2  # the block's max, capped at the run
        assert len(o.diagnostics) == o.episodes_run and o.diagnostics[0]["human_ticks"] > 0
    assert by_arm["coadaptive"].condition == "vibrotactile" and by_arm["ppo_only"].condition == "none"


def test_comparison_csv_has_the_issue_columns_and_one_row_per_run(outcomes, tmp_path):
    path = write_comparison(outcomes, tmp_path)
    table = pd.read_csv(path)
    assert tuple(table.columns) == COMPARISON_COLUMNS
    assert sorted(table["arm"]) == sorted(ARMS) and set(table["task"]) == {1}
    diag = pd.read_csv(tmp_path / "arm_diagnostics.csv")
    assert {"clip_fraction_human", "mean_shift_toward_executed", "sigma_mean"} <= set(diag.columns)
    assert set(diag["arm"]) == set(ARMS) - {"ppo_only"}


def test_summary_reports_median_and_iqr_with_failures_censored_at_the_cap():
    def o(arm, unit, eps):
        return ArmOutcome(arm, 1, unit, "none", eps, eps or 60, 0, False)

    rows = [
        o("ppo_only", "s0", 10),
        o("ppo_only", "s1", 20),
        o("ppo_only", "s2", 30),
        o("ppo_only", "s3", None),
    ]
    (s,) = summarise(rows, {("ppo_only", 1): 60})
    assert (s.units, s.successes, s.median, s.q1, s.q3) == (4, 3, 25.0, 17.5, None)  # values 10, 20, 30, 61
    text = arms_markdown(rows, {("ppo_only", 1): 60})
    assert "| 1 | ppo_only | 4 | 3 | 25 | 17.5–>60 |" in text


def test_an_arm_run_folder_gets_a_row_per_episode_as_it_goes_and_its_outcome_last(tmp_path):
    import dataclasses

    from coadapt_study.recording.records import ARM_CURVE_COLUMNS, ARM_CURVE_FILE, ARM_OUTCOME_FILE
    from coadapt_study.simulate.arms import load_arm_outcome

    path = default_protocol_path()
    out = tmp_path / "T1-dapg-P01"
    seen: list[tuple[int, int, bool]] = []

    def during(episode: int) -> None:  # what is on disk while the run goes on
        rows = pd.read_csv(out / ARM_CURVE_FILE)
        seen.append((episode, len(rows), (out / ARM_OUTCOME_FILE).exists()))

    job = ArmJob("dapg", 1, "P01", 0, 3, path, out=out)
    outcome = run_arm(job, on_episode=during)
    assert seen == [(1, 1, False), (2, 2, False), (3, 3, False)]
    curve = pd.read_csv(out / ARM_CURVE_FILE)
    assert list(curve.columns) == ARM_CURVE_COLUMNS and list(curve["episode"]) == [1, 2, 3]
    assert list(curve["test_mae_ratio"]) == [r for _, r in outcome.tests]  # the same doubles
    assert (curve["f_human_mean_n"] > 0).all()  # the participant pressed in the human phase
    assert load_arm_outcome(out) == outcome
    assert dataclasses.asdict(load_arm_outcome(out))["diagnostics"] == outcome.diagnostics
    with pytest.raises(Exception, match="not empty"):  # a run is never written over
        run_arm(job)
    assert load_arm_outcome(tmp_path / "nothing-here") is None
