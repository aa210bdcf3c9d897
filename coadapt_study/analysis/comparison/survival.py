"""Kaplan–Meier medians of episodes to success and the log-rank test, from lifelines.

The survival function here is the fraction of units that have not yet succeeded after ``t`` training
episodes. Its median is the first episode at which at most half the units are still unsuccessful; when
the curve stays above one half up to its last observation the median is *not reached* (returned as
``inf``, never as a number of episodes). The 95 % CI of the median is where lifelines' pointwise
confidence band of the survival function (exponential Greenwood, its default) crosses one half, by
``lifelines.utils.median_survival_times``. Where the curve sits exactly at one half, lifelines' survival
values can land a rounding error above it (its product of ``1 - d/n`` is summed in logs), which would
move the median one event later; the values are rounded to :data:`ROUND_DIGITS` decimals first.

:func:`bootstrap_medians` is the same median, vectorised over resamples given as unit weights, for the
bootstrap CIs of the median ratios; it is tested against lifelines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from lifelines import KaplanMeierFitter
from lifelines.statistics import logrank_test
from lifelines.utils import median_survival_times

ALPHA = 0.05
ROUND_DIGITS = 12  # survival values are rounded to this many decimals before the median is read off


@dataclass(frozen=True, slots=True)
class KmMedian:
    """A Kaplan–Meier median (episodes) with its 95 % CI; ``inf`` where the curve does not reach 1/2.

    ``followed_to`` is the last episode any unit was observed (the median is beyond it when not reached).
    """

    median: float
    ci_low: float
    ci_high: float
    units: int
    successes: int
    followed_to: float

    @property
    def reached(self) -> bool:
        """Whether at most half the units were still unsuccessful at some observed episode."""
        return math.isfinite(self.median)


@dataclass(frozen=True, slots=True)
class LogRank:
    """The log-rank test of two arms: chi-square statistic (1 degree of freedom) and two-sided p."""

    statistic: float
    p: float


def fit(durations: np.ndarray, events: np.ndarray, label: str = "KM_estimate") -> KaplanMeierFitter:
    """lifelines' Kaplan–Meier fit of episodes to success (``events``: True where the unit succeeded)."""
    return KaplanMeierFitter(alpha=ALPHA).fit(
        np.asarray(durations, dtype=float), event_observed=np.asarray(events, dtype=bool), label=label
    )


def km_median(durations: np.ndarray, events: np.ndarray) -> KmMedian:
    """The Kaplan–Meier median of episodes to success with its 95 % CI (lifelines)."""
    durations = np.asarray(durations, dtype=float)
    events = np.asarray(events, dtype=bool)
    kmf = fit(durations, events)
    median = float(median_survival_times(kmf.survival_function_.round(ROUND_DIGITS)))
    ci = median_survival_times(kmf.confidence_interval_.round(ROUND_DIGITS))
    low, high = (float(v) for v in np.asarray(ci, dtype=float).ravel())
    return KmMedian(median, low, high, int(durations.size), int(events.sum()), float(durations.max()))


def logrank(
    a_durations: np.ndarray, a_events: np.ndarray, b_durations: np.ndarray, b_events: np.ndarray
) -> LogRank:
    """lifelines' log-rank test of arm ``a`` against arm ``b`` (two-sided)."""
    res = logrank_test(
        np.asarray(a_durations, dtype=float),
        np.asarray(b_durations, dtype=float),
        event_observed_A=np.asarray(a_events, dtype=bool),
        event_observed_B=np.asarray(b_events, dtype=bool),
    )
    return LogRank(float(res.test_statistic), float(res.p_value))


def bootstrap_medians(durations: np.ndarray, events: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Kaplan–Meier medians for each row of ``weights`` (resamples x units: how often each unit is drawn).

    A row's curve is the Kaplan–Meier estimate of the data set in which unit ``i`` appears
    ``weights[b, i]`` times; ``inf`` where it does not reach one half. Same rule as :func:`km_median`.
    """
    durations = np.asarray(durations, dtype=float)
    events = np.asarray(events, dtype=bool)
    w = np.atleast_2d(np.asarray(weights, dtype=float))
    times = np.unique(durations[events])
    if times.size == 0:
        return np.full(w.shape[0], math.inf)
    died = (durations[:, None] == times[None, :]) & events[:, None]  # units x times
    at_risk = durations[:, None] >= times[None, :]
    d = w @ died
    n = w @ at_risk
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(n > 0, 1.0 - d / np.where(n > 0, n, 1.0), 1.0)
    survival = np.round(np.cumprod(factor, axis=1), ROUND_DIGITS)
    below = survival <= 0.5
    first = np.argmax(below, axis=1)
    return np.where(below.any(axis=1), times[first], math.inf)
