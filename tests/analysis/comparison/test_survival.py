"""Kaplan–Meier medians against hand computation and against lifelines itself; the log-rank wrapper."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lifelines import KaplanMeierFitter
from lifelines.statistics import logrank_test
from lifelines.utils import median_survival_times

from coadapt_study.analysis.comparison.survival import bootstrap_medians, km_median, logrank


def test_the_median_of_a_censored_sample_by_hand():
    # t: 2, 4, 4+, 6, 8+, 8+ (+ censored). S(2) = 5/6, S(4) = 5/6 * 4/5 = 2/3 (n = 5 at risk, one event),
    # S(6) = 2/3 * (1 - 1/3) = 4/9 <= 1/2 (at risk at 6: 6, 8+, 8+): the median is 6
    km = km_median(np.array([2, 4, 4, 6, 8, 8]), np.array([1, 1, 0, 1, 0, 0], bool))
    assert km.median == 6.0 and km.reached and km.units == 6 and km.successes == 3 and km.followed_to == 8.0


def test_a_curve_landing_exactly_on_one_half_has_its_median_there():
    # 6 events at 1..6: S(3) = 1/2 exactly; lifelines' log-summed product lands a hair above 1/2 and,
    # unrounded, would report 4
    assert km_median(np.arange(1, 7), np.ones(6, bool)).median == 3.0
    assert km_median(np.arange(1, 9), np.ones(8, bool)).median == 4.0
    assert km_median(np.arange(1, 21), np.ones(20, bool)).median == 10.0


def test_a_median_not_reached_is_infinite_and_remembers_how_far_the_units_were_followed():
    # 2 of 5 succeed before the cap 40: S stays at 3/5 > 1/2
    km = km_median(np.array([3, 9, 40, 40, 40]), np.array([1, 1, 0, 0, 0], bool))
    assert not km.reached and math.isinf(km.median) and km.followed_to == 40.0


def test_the_median_and_its_ci_are_lifelines_own_when_no_value_sits_on_one_half():
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(5, 25))
        t = rng.integers(1, 60, n).astype(float)
        e = rng.random(n) < 0.7
        kmf = KaplanMeierFitter().fit(t, e)
        ci = np.asarray(median_survival_times(kmf.confidence_interval_), dtype=float).ravel()
        km = km_median(t, e)
        if not np.any(np.isclose(kmf.survival_function_.to_numpy(), 0.5)):
            assert km.median == kmf.median_survival_time_
        if not np.any(np.isclose(kmf.confidence_interval_.to_numpy(), 0.5)):
            assert (km.ci_low, km.ci_high) == (ci[0], ci[1])


def test_bootstrap_medians_equal_lifelines_fits_of_the_resampled_data():
    rng = np.random.default_rng(11)
    t = rng.integers(1, 30, 12).astype(float)
    e = rng.random(12) < 0.6
    draws = rng.integers(0, 12, size=(40, 12))
    weights = np.zeros((40, 12))
    np.add.at(weights, (np.arange(40)[:, None], draws), 1.0)
    fast = bootstrap_medians(t, e, weights)
    for b in range(40):
        assert fast[b] == km_median(t[draws[b]], e[draws[b]]).median, b


def test_bootstrap_medians_of_unit_weights_are_the_point_estimate_and_inf_without_events():
    t, e = np.array([2.0, 4, 4, 6, 8, 8]), np.array([1, 1, 0, 1, 0, 0], bool)
    assert bootstrap_medians(t, e, np.ones((3, 6))).tolist() == [6.0, 6.0, 6.0]
    assert np.all(np.isinf(bootstrap_medians(t, np.zeros(6, bool), np.ones((2, 6)))))


def test_logrank_is_lifelines_logrank_test():
    a, ea = np.array([3.0, 5, 5, 8]), np.array([1, 1, 1, 1], bool)
    b, eb = np.array([6.0, 10, 10, 10]), np.array([1, 0, 0, 0], bool)
    res = logrank(a, ea, b, eb)
    ref = logrank_test(a, b, event_observed_A=ea, event_observed_B=eb)
    assert res.statistic == pytest.approx(ref.test_statistic) and res.p == pytest.approx(ref.p_value)
    assert res.p < 0.05
