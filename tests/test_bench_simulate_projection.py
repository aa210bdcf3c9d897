"""``coadapt bench simulate``'s projection: the same formula from wall-clock and from CPU costs."""

from __future__ import annotations

from coadapt_study.bench.simulate import _project
from coadapt_study.learning.evaluation import count_test_episodes
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.simulate.arms import ARMS, PARTICIPANT_ARMS
from coadapt_study.simulate.from_baseline import ARMS_FROM_BASELINES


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
    assert {"ppo_only"} == ARMS_FROM_BASELINES
    trained = [a for a in ARMS if a not in ARMS_FROM_BASELINES]
    assert trained == ["coadaptive", "disturbance", "scripted_teacher", "dapg"]
    expected = 0.0
    for arm in trained:
        units = 10 if arm in PARTICIPANT_ARMS else len(base.seeds)
        for t in (1, 2):  # the regular tasks (Task 3 is selected_only)
            expected += (
                units * (base.episodes[t] * 1.0 + count_test_episodes(base.episodes[t], ev) * 0.5) / 60.0
            )
    assert abs(one["arms"] - expected) < 1e-9
