"""rliable's definitions, computed with scipy: IQM, probability of improvement, stratified bootstrap."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from coadapt_study.analysis.comparison.aggregates import (
    bootstrap_ci,
    iqm,
    poi_ci,
    probability_of_improvement,
    stratified_indices,
)


def test_the_interquartile_mean_by_hand_and_as_scipys_trim_mean():
    assert iqm(np.arange(1.0, 9.0)) == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    x = np.random.default_rng(0).integers(1, 60, size=(7, 13)).astype(float)
    assert np.allclose(iqm(x), stats.trim_mean(x, 0.25, axis=-1))


def test_probability_of_improvement_by_hand():
    # x = [1, 3], y = [2, 3]: pairs (1,2) better, (1,3) better, (3,2) worse, (3,3) tie -> (2 + 0.5) / 4
    assert probability_of_improvement(np.array([1, 3]), np.array([2, 3])) == pytest.approx(0.625)
    assert probability_of_improvement(np.array([5, 5]), np.array([5, 5])) == 0.5


def test_probability_of_improvement_is_rliables_mann_whitney_form_on_negated_episodes():
    """rliable: P(X > Y) + 0.5 P(X = Y) = U / (n m) from ``mannwhitneyu(x, y, 'greater')`` for higher-is-
    better scores; fewer episodes are better, so its X and Y are the negated episode counts."""
    rng = np.random.default_rng(5)
    for _ in range(25):
        x = rng.integers(1, 12, int(rng.integers(2, 9))).astype(float)
        y = rng.integers(1, 12, int(rng.integers(2, 9))).astype(float)
        u = stats.mannwhitneyu(-x, -y, alternative="greater").statistic
        assert probability_of_improvement(x, y) == pytest.approx(u / (x.size * y.size))


def test_stratified_resamples_keep_each_stratum_and_draw_only_from_it():
    strata = np.array(["v", "v", "v", "o", "o", "n"])
    idx = stratified_indices(strata, 500, np.random.default_rng(1))
    assert idx.shape == (500, 6)
    assert np.all(strata[idx] == strata[None, :])
    assert len(np.unique(idx[:, 0])) == 3  # a stratum of three is resampled with replacement


def test_bootstrap_cis_bracket_the_estimate_and_repeat_with_the_seed():
    x = np.array([3.0, 5, 6, 8, 12, 13, 20, 40])
    strata = np.array(["a", "b"] * 4)
    lo, hi = bootstrap_ci(x, strata, iqm, 2000, np.random.default_rng(2))
    assert lo <= iqm(x) <= hi and lo < hi
    assert (lo, hi) == bootstrap_ci(x, strata, iqm, 2000, np.random.default_rng(2))
    one = np.zeros(8, dtype=int)
    plo, phi = poi_ci(x, one, x + 10, one, 2000, np.random.default_rng(3))
    assert 0.5 < plo <= probability_of_improvement(x, x + 10) <= phi <= 1.0


def test_a_constant_arm_has_a_degenerate_ci():
    x = np.full(6, 40.0)
    assert bootstrap_ci(x, np.zeros(6), iqm, 200, np.random.default_rng(0)) == (40.0, 40.0)
