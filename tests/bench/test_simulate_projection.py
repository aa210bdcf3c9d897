"""``coadapt bench simulate``'s projection: the same formula from wall-clock and from CPU costs."""

from __future__ import annotations

from coadapt_study.arms import ARMS
from coadapt_study.bench.simulate import _project
from coadapt_study.ppo.evaluation import count_test_episodes
from coadapt_study.protocol.loader import load_protocol


def _timed(episode_s: float, test_s: float) -> dict[int, dict[str, float]]:
    return {t: {"episode_s_median": episode_s, "test_episode_s": test_s} for t in (1, 2, 3)}


def test_the_projection_scales_with_the_measured_costs_and_counts_the_protocols_runs():
    proto = load_protocol(None)
    one = _project(proto, _timed(1.0, 0.5), 2.0, "episode_s_median", "test_episode_s")
    two = _project(proto, _timed(2.0, 1.0), 2.0, "episode_s_median", "test_episode_s")
    for key in ("baseline", "arms", "task3_retrain"):
        assert abs(two[key] - 2 * one[key]) < 1e-9, key
    base, ev = proto.learning.baseline, proto.learning.evaluation
    runs = [(base.episodes[t], count_test_episodes(base.episodes[t], ev)) for t in (1, 2, 3)]
    expected = sum(len(base.seeds) * (episodes * 1.0 + tests * 0.5) for episodes, tests in runs) / 60.0
    assert abs(one["baseline"] - expected) < 1e-9
    assert abs(one["total"] - (10 * 2.0 + one["baseline"] + one["arms"] + one["task3_retrain"])) < 1e-9


def test_the_arms_read_from_the_baselines_cost_nothing_and_the_trained_ones_run_to_their_cap():
    proto = load_protocol(None)
    one = _project(proto, _timed(1.0, 0.5), 2.0, "episode_s_median", "test_episode_s")
    base, ev = proto.learning.baseline, proto.learning.evaluation
    trained = [a for a, spec in ARMS.items() if not spec.from_baseline]
    assert trained == [a for a in ARMS if a != "ppo_only"]
    expected = 0.0
    for _ in trained:
        units = 10  # every arm on the 10 participants' paired units
        for t in (1, 2):  # the regular tasks (Task 3 is selected_only)
            expected += (
                units * (base.episodes[t] * 1.0 + count_test_episodes(base.episodes[t], ev) * 0.5) / 60.0
            )
    assert abs(one["arms"] - expected) < 1e-9


def _write_outcome(folder, **kw) -> None:
    import dataclasses
    import json

    from coadapt_study.simulate.comparison.run import ArmOutcome

    base = dict(arm="coadaptive", task=1, unit="P01", seed=0, condition="visual",
                episodes_to_first_success=None, episodes_to_sustained_success=None, sustain_tests=2,
                episodes_run=10, human_episodes=10, success_in_human_phase=False)  # fmt: skip
    outcome = ArmOutcome(**(base | kw))
    folder.mkdir(parents=True)
    (folder / "outcome.json").write_text(json.dumps(dataclasses.asdict(outcome)))


def test_the_arms_can_be_costed_at_the_episodes_a_finished_run_took(tmp_path):
    import pytest

    from coadapt_study.bench.simulate import _arms_measured, finished_arm_runs
    from coadapt_study.errors import AnalysisError

    arms = tmp_path / "arms"
    _write_outcome(arms / "T1-coadaptive-P01", episodes_run=30, tests=[(e, 1.0) for e in range(1, 31)])
    _write_outcome(arms / "T2-dapg-P02", arm="dapg", task=2, episodes_run=40, tests=[(1, 1.0), (2, 0.1)])
    _write_outcome(arms / "T1-ppo_only-P01", arm="ppo_only", episodes_run=99, source="baseline")
    (arms / "T2-dapg-P03.incomplete-20261218T000000Z").mkdir()  # set aside by a resume: not counted
    (arms / "T2-dapg-P04").mkdir()  # unfinished (no outcome): not counted
    runs = finished_arm_runs(tmp_path)
    assert [(o.arm, o.task, o.episodes_run) for o in runs] == [("coadaptive", 1, 30), ("dapg", 2, 40)]
    proto = load_protocol(None)
    base, ev = proto.learning.baseline, proto.learning.evaluation
    timed = {1: {"e": 1.0, "t": 0.5}, 2: {"e": 2.0, "t": 1.0}, 3: {"e": 9.0, "t": 9.0}}
    minutes, at_cap = _arms_measured(proto, runs, timed, "e", "t")
    # one finished run per group stands for the reproduction's 10 participants; the other groups at their cap
    measured = 10 * (30 * 1.0 + 30 * 0.5) + 10 * (40 * 2.0 + 2 * 1.0)
    capped = 0.0
    trained = [a for a in ARMS if a != "ppo_only"]
    for arm in trained:
        units = 10
        for t in (1, 2):
            if (arm, t) not in {("coadaptive", 1), ("dapg", 2)}:
                e, te = timed[t]["e"], timed[t]["t"]
                capped += units * (base.episodes[t] * e + count_test_episodes(base.episodes[t], ev) * te)
    assert abs(minutes - (measured + capped) / 60.0) < 1e-9
    groups = [f"{a} T{t}" for a in trained for t in (1, 2)]
    assert at_cap == [g for g in groups if g not in ("coadaptive T1", "dapg T2")]
    with pytest.raises(AnalysisError, match="no finished arm run"):
        finished_arm_runs(tmp_path / "elsewhere")
