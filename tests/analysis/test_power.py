"""Resampling power of the planned tests, against values computed by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from coadapt_study.analysis.inference import MEASURE_COLUMNS, SUCCESS, VIBROTACTILE, VISUAL_ONLY
from coadapt_study.analysis.power import POWER_COLUMNS, Pool, simulate_power


def _separated(per_arm: int = 10) -> pd.DataFrame:
    """Every vibrotactile participant succeeds in task 1, no visual-only one does; Likert all 3."""
    rows = []
    for arm, ok in ((VIBROTACTILE, 1.0), (VISUAL_ONLY, 0.0)):
        for i in range(per_arm):
            pid = f"{arm[:3]}{i}"
            rows.append((pid, arm, 1, SUCCESS, ok))
            rows.append((pid, arm, 0, "likert:calm", 3.0))
    return pd.DataFrame(rows, columns=MEASURE_COLUMNS)


def test_draws_without_replacement_while_the_arm_is_large_enough():
    pool = Pool(_separated(4))
    cohort = pool.draw(3, np.random.default_rng(0))
    per_arm = cohort.loc[cohort["outcome"] == SUCCESS].groupby("arm")["participant"].nunique()
    assert per_arm.to_dict() == {VIBROTACTILE: 3, VISUAL_ONLY: 3}
    originals = cohort["participant"].str.split("#").str[0]
    assert originals.nunique() == 6  # no participant twice
    big = pool.draw(6, np.random.default_rng(0))  # more than the 4 per arm: with replacement
    assert big.loc[big["outcome"] == SUCCESS, "participant"].nunique() == 12


def test_separated_success_has_power_one_at_five_and_zero_at_two_per_arm():
    # Fisher 5/5 vs 0/5: p = 2 / C(10,5) = 0.0079 < 0.05 in every draw; 2/2 vs 0/2: p = 2 / C(4,2) = 1/3.
    table, draws = simulate_power(_separated(), [2, 5], 20, [1], [("calm", "I was calm.")], seed=1)
    assert list(table.columns) == POWER_COLUMNS
    success = table.loc[table["outcome"] == "task 1: test success"].set_index("n")
    assert success.loc[5, "power"] == 1.0 and success.loc[2, "power"] == 0.0
    # Clopper-Pearson for 20/20: lower bound 0.025 ** (1/20)
    assert success.loc[5, "ci_low"] == pytest.approx(0.025 ** (1 / 20))
    assert success.loc[2, "ci_high"] == pytest.approx(1 - 0.025 ** (1 / 20))
    calm = table.loc[table["outcome"].str.startswith("calm")]
    assert (calm["power"] == 0.0).all()  # identical answers in both arms never differ
    # two sizes x 20 draws x five planned tests (success, first and sustained success, calm, dominance;
    # the two endpoints and dominance have no data and cannot run)
    assert len(draws) == 2 * 20 * 5


def test_power_is_reproducible_for_a_seed():
    a, _ = simulate_power(_separated(), [3], 10, [1], [], seed=4)
    b, _ = simulate_power(_separated(), [3], 10, [1], [], seed=4)
    pd.testing.assert_frame_equal(a, b)


def test_cohort_sizes_at_or_above_the_pool_are_flagged():
    from coadapt_study.analysis.power import size_warnings

    warnings = size_warnings([5, 10, 20], {VIBROTACTILE: 10, VISUAL_ONLY: 12})
    assert len(warnings) == 2
    assert warnings[0].startswith("n = 10 equals") and "0 or 1" in warnings[0]
    assert warnings[1].startswith("n = 20 exceeds") and "optimistic" in warnings[1]
    assert size_warnings([5], {VIBROTACTILE: 10, VISUAL_ONLY: 10}) == []
