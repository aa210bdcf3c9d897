"""The planned tests against values computed by hand on small fixed data sets."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from coadapt_study.analysis.inference import (
    DOMINANCE_FIRST,
    DOMINANCE_LAST,
    MEASURE_COLUMNS,
    STATS_COLUMNS,
    SUCCESS,
    VIBROTACTILE,
    VISUAL_ONLY,
    StatRow,
    cliffs_delta,
    fisher_success,
    holm,
    mann_whitney,
    median_ci,
    paired_rank_biserial,
    planned_tests,
    wilcoxon_paired,
)


def _measures(rows: list[tuple]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=MEASURE_COLUMNS)


def _success(vib: list[int], vis: list[int], task: int = 1) -> pd.DataFrame:
    rows = [(f"A{i}", VIBROTACTILE, task, SUCCESS, float(v)) for i, v in enumerate(vib)]
    rows += [(f"B{i}", VISUAL_ONLY, task, SUCCESS, float(v)) for i, v in enumerate(vis)]
    return _measures(rows)


def test_fisher_separated_3_of_3_vs_0_of_3_has_p_2_over_20():
    # Only the two extreme tables of C(6,3) = 20 equally likely splits are as extreme: p = 2/20.
    row = fisher_success(_success([1, 1, 1], [0, 0, 0]), 1)
    assert row.p == pytest.approx(0.1)
    assert row.n == 6
    assert row.effect == math.inf  # conditional MLE odds ratio of a separated table
    assert row.ci_low > 0 and row.ci_high == math.inf
    assert "3/3" in row.groups and "0/3" in row.groups


def test_fisher_4_of_5_vs_1_of_5_matches_the_hypergeometric_sum():
    # P(a=4) = C(5,4) C(5,1) / C(10,5) = 25/252, P(a=5) = 1/252; two-sided doubles the symmetric tail.
    row = fisher_success(_success([1, 1, 1, 1, 0], [1, 0, 0, 0, 0]), 1)
    assert row.p == pytest.approx(2 * 26 / 252)
    assert row.statistic == pytest.approx(16.0)  # sample odds ratio (4*4)/(1*1)
    assert 1.0 < row.effect < 16.0  # the conditional MLE shrinks the sample OR towards 1
    assert row.ci_low < 1.0 < row.ci_high


def test_fisher_with_an_empty_arm_says_why_and_has_no_numbers():
    row = fisher_success(_success([1, 0, 1], []), 1)
    assert "not run" in row.test and VISUAL_ONLY in row.test
    assert all(math.isnan(v) for v in (row.p, row.statistic, row.effect, row.ci_low, row.ci_high))


def test_mann_whitney_without_ties_has_the_exact_p_and_rank_biserial():
    # x entirely below y: U = 0; two-sided exact p = 2 / C(6,3) = 0.1; r = 2*0/9 - 1 = -1.
    row = mann_whitney("f", "o", np.array([1.0, 2, 3]), np.array([4.0, 5, 6]), np.random.default_rng(0))
    assert row.statistic == 0.0
    assert row.p == pytest.approx(0.1)
    assert row.effect == pytest.approx(-1.0)
    assert "exact" in row.test
    assert row.ci_low == pytest.approx(-1.0) and row.ci_high == pytest.approx(-1.0)


def test_mann_whitney_with_ties_uses_the_exact_permutation_distribution():
    # pooled ranks: 1 -> 1, 2,2 -> 2.5, 3 -> 4, 4,5,6 -> 5,6,7; R_x = 7.5, U_x = 7.5 - 6 = 1.5.
    x, y = np.array([1.0, 2, 3]), np.array([2.0, 4, 5, 6])
    row = mann_whitney("f", "o", x, y, np.random.default_rng(0))
    assert row.statistic == pytest.approx(1.5)
    assert row.effect == pytest.approx(2 * 1.5 / 12 - 1)
    # Of the C(7,3) = 35 equally likely splits, count those with U <= 1.5 (by enumeration, below:
    # {1,2,2} U = 0, {1,2,3} and {1,2',3} U = 1.5); two-sided p = twice the smaller tail = 2 * 3/35.
    import itertools

    pooled = np.concatenate([x, y])
    us = []
    for idx in itertools.combinations(range(7), 3):
        a = pooled[list(idx)]
        b = np.delete(pooled, list(idx))
        us.append(sum((ai > bj) + 0.5 * (ai == bj) for ai in a for bj in b))
    lower = sum(u <= 1.5 + 1e-12 for u in us)
    assert lower == 3
    assert row.p == pytest.approx(2 * lower / 35)
    assert "permutation" in row.test


def test_mann_whitney_with_one_value_per_arm_is_not_run():
    row = mann_whitney("f", "o", np.array([1.0]), np.array([2.0, 3.0]))
    assert "not run" in row.test and "too few" in row.test
    assert math.isnan(row.p)


def test_cliffs_delta_equals_the_pairwise_definition():
    x, y = np.array([1.0, 2, 3]), np.array([2.0, 4, 5, 6])
    # pairs with x > y: 3>2 -> 1; x < y: 1<(2,4,5,6)=4, 2<(4,5,6)=3, 3<(4,5,6)=3 -> 10; (1 - 10) / 12
    assert cliffs_delta(x, y) == pytest.approx((1 - 10) / 12)


def test_wilcoxon_all_increasing_five_pairs_has_exact_p_2_over_32():
    row = wilcoxon_paired("d", "o", np.zeros(5), np.array([1.0, 2, 3, 4, 5]), np.random.default_rng(0))
    assert row.statistic == 0.0  # T- = 0
    assert row.p == pytest.approx(2 / 32)
    assert row.effect == pytest.approx(1.0)
    assert "exact" in row.test


def test_wilcoxon_with_every_difference_zero_is_not_run():
    row = wilcoxon_paired("d", "o", np.ones(4), np.ones(4))
    assert "every difference is zero" in row.test
    assert math.isnan(row.p)


def test_paired_rank_biserial_by_hand():
    # d = 1, -2, 3, 0, 4: ranks of |d| without the zero 1, 2, 3, 4; T+ = 8, T- = 2 -> 6/10.
    assert paired_rank_biserial(np.array([1.0, -2, 3, 0, 4])) == pytest.approx(0.6)


def test_holm_adjusts_only_the_rows_that_ran():
    # p = 0.01, 0.04, 0.03: 3*0.01 = 0.03; 2*0.03 = 0.06; max(1*0.04, 0.06) = 0.06.
    rows = [StatRow("likert", f"i{k}", "MWU", "g", 6, p=p, p_adj=p) for k, p in enumerate([0.01, 0.04, 0.03])]
    rows.append(StatRow("likert", "i3", "MWU: not run", "g", 1))
    out = holm(rows)
    assert [r.p_adj for r in out[:3]] == pytest.approx([0.03, 0.06, 0.06])
    assert math.isnan(out[3].p_adj)


def test_median_ci_brackets_the_median_and_is_reproducible():
    values = np.array([3.0, 5, 7, 9, 11])
    a = median_ci("o", VIBROTACTILE, values, np.random.default_rng(1))
    b = median_ci("o", VIBROTACTILE, values, np.random.default_rng(1))
    assert a.effect == 7.0
    assert a.ci_low <= 7.0 <= a.ci_high and a.ci_low >= 3.0 and a.ci_high <= 11.0
    assert (a.ci_low, a.ci_high) == (b.ci_low, b.ci_high)
    assert "not run" in median_ci("o", VISUAL_ONLY, np.array([2.0]), np.random.default_rng(1)).test


def test_planned_tests_on_a_one_participant_study_do_not_crash_or_invent_numbers():
    measures = _measures(
        [
            ("P1", VIBROTACTILE, 1, SUCCESS, 1.0),
            ("P1", VIBROTACTILE, 1, "episodes_to_first_success", 7.0),
            ("P1", VIBROTACTILE, 1, "episodes_to_sustained_success", 9.0),
            ("P1", VIBROTACTILE, 1, DOMINANCE_FIRST, 0.4),
            ("P1", VIBROTACTILE, 1, DOMINANCE_LAST, 0.7),
            ("P1", VIBROTACTILE, 0, "likert:calm", 4.0),
        ]
    )
    frame = planned_tests(measures, [1], [("calm", "I was calm.")])
    assert list(frame.columns) == STATS_COLUMNS
    assert set(frame["family"]) == {
        "success_rate",
        "episodes_to_first_success",
        "episodes_to_sustained_success",
        "likert",
        "dominance",
        "median",
    }
    assert frame["test"].str.contains("not run").all()
    assert frame[["p", "p_adj", "statistic", "effect"]].isna().all().all()
