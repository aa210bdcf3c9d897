"""The paired sign test: who succeeded first, unit by unit, at the common cap; exact binomial p."""

from __future__ import annotations

import math

import pytest

from coadapt_study.analysis.comparison.paired import first_to_succeed, sign_test
from coadapt_study.analysis.comparison.runs import arm_runs


def test_units_are_won_lost_or_tied_at_the_common_cap(frame_of):
    frame = frame_of({
        "ppo_only":   [10, 5,  None, 30,   None, 7, None],
        "coadaptive": [4,  9,  6,    None, 50,   7, None],
    })  # fmt: skip
    # ppo_only capped at 40, coadaptive at 60: compared at 40. U01 win (4 < 10), U02 loss, U03 win (the
    # reference never succeeded), U04 loss, U05 tie (50 is past the common cap), U06 tie (same episode),
    # U07 tie (neither)
    runs = arm_runs(frame, {("ppo_only", 1): 40, ("coadaptive", 1): 60})
    outcome = first_to_succeed(runs[("coadaptive", 1)], runs[("ppo_only", 1)])
    assert outcome.tolist() == [1, -1, 1, -1, 0, 0, 0]


def test_a_run_that_stopped_before_the_others_success_is_undecided(frame_of):
    frame = frame_of({"ppo_only": [None, None], "coadaptive": [12, 3]})
    frame.loc[frame["arm"] == "ppo_only", "episodes_run"] = [8, 8]  # stopped at 8: before 12, after 3
    runs = arm_runs(frame, 40)
    assert first_to_succeed(runs[("coadaptive", 1)], runs[("ppo_only", 1)]).tolist() == [0, 1]


def test_the_sign_test_p_is_the_exact_binomial_tail(frame_of):
    # 8 wins, 1 loss, 1 tie: two-sided exact p = 2 * P(X <= 1 | n = 9, 1/2) = 2 * 10 / 512
    frame = frame_of({"ppo_only": [20] * 8 + [2, None], "coadaptive": [5] * 8 + [9, None]})
    runs = arm_runs(frame, 30)
    res = sign_test(runs[("coadaptive", 1)], runs[("ppo_only", 1)])
    assert (res.pairs, res.wins, res.losses, res.ties, res.common_cap) == (10, 8, 1, 1, 30)
    assert res.p == pytest.approx(20 / 512) and res.statistic == pytest.approx(8 / 9)


def test_only_units_both_arms_ran_are_paired(frame_of):
    frame = frame_of({"ppo_only": [20, 20, 20], "coadaptive": [5, 5]})
    runs = arm_runs(frame, 30)
    assert sign_test(runs[("coadaptive", 1)], runs[("ppo_only", 1)]).pairs == 2


def test_all_ties_leave_the_test_without_a_p(frame_of):
    runs = arm_runs(frame_of({"ppo_only": [None, 4], "coadaptive": [None, 4]}), 30)
    res = sign_test(runs[("coadaptive", 1)], runs[("ppo_only", 1)])
    assert res.ties == 2 and math.isnan(res.p) and math.isnan(res.statistic)
