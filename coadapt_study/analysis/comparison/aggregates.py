"""rliable's aggregate statistics for episodes to success, computed with scipy and numpy.

rliable 1.2.0 (Agarwal et al., 2021, "Deep RL at the edge of the statistical precipice") does not work
with this toolkit's pinned libraries: it requires ``arch < 8``, and arch 7.2 fails on import under
pandas 3 (``deprecate_kwarg`` lost an argument). Its definitions are small, and these are them:

* interquartile mean: ``scipy.stats.trim_mean(x, 0.25)`` (rliable's ``aggregate_iqm``);
* probability of improvement of X over Y: ``P(X better than Y) + 0.5 P(X = Y)`` over all pairs of runs
  (rliable's ``probability_of_improvement``, there ``P(X > Y)`` for "higher is better"; here fewer
  episodes are better, so "better" is ``X < Y``);
* CIs: percentile bootstrap (rliable's default method), resampling runs with replacement within each
  stratum; for the probability of improvement each arm is resampled independently (rliable's
  ``StratifiedIndependentBootstrap``).

rliable's strata are tasks; every statistic here is per task, so its strata are the study's feedback
conditions instead (a resample keeps each condition's count of units). Arms without conditions (PPO
only) are one stratum, which is the plain bootstrap of runs.

A unit that never succeeded counts as the cap (its score is the cap, not a censored value); the
probability of improvement compares both arms at their common (smaller) cap.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy import stats

TRIM = 0.25  # the interquartile mean trims a quarter of the runs at each end
CONFIDENCE = 0.95


def iqm(scores: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean along ``axis`` (rliable's ``aggregate_iqm``)."""
    return stats.trim_mean(np.asarray(scores, dtype=float), TRIM, axis=axis)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X < Y) + 0.5 P(X = Y) over all pairs (fewer episodes are better), along the last axis."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    diff = x[..., :, None] - y[..., None, :]
    return np.mean((diff < 0) + 0.5 * (diff == 0), axis=(-2, -1))


def stratified_indices(strata: np.ndarray, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """``n_boot`` x n indices that resample the units with replacement within each stratum."""
    strata = np.asarray(strata)
    idx = np.empty((n_boot, strata.size), dtype=np.intp)
    for stratum in np.unique(strata):
        members = np.flatnonzero(strata == stratum)
        idx[:, members] = members[rng.integers(0, members.size, size=(n_boot, members.size))]
    return idx


def percentile_ci(values: np.ndarray) -> tuple[float, float]:
    """The central :data:`CONFIDENCE` percentile interval of bootstrap ``values``."""
    tail = 100.0 * (1.0 - CONFIDENCE) / 2.0
    low, high = np.percentile(values, [tail, 100.0 - tail])
    return float(low), float(high)


def bootstrap_ci(
    scores: np.ndarray,
    strata: np.ndarray,
    statistic: Callable[[np.ndarray], np.ndarray],
    n_boot: int,
    rng: np.random.Generator,
) -> tuple[float, float]:
    """Stratified percentile-bootstrap CI of ``statistic`` (vectorised over the last axis) of ``scores``."""
    scores = np.asarray(scores, dtype=float)
    resampled = scores[stratified_indices(strata, n_boot, rng)]
    return percentile_ci(statistic(resampled))


def poi_ci(
    x: np.ndarray,
    x_strata: np.ndarray,
    y: np.ndarray,
    y_strata: np.ndarray,
    n_boot: int,
    rng: np.random.Generator,
) -> tuple[float, float]:
    """Percentile-bootstrap CI of the probability of improvement, each arm resampled independently."""
    xb = np.asarray(x, dtype=float)[stratified_indices(x_strata, n_boot, rng)]
    yb = np.asarray(y, dtype=float)[stratified_indices(y_strata, n_boot, rng)]
    return percentile_ci(probability_of_improvement(xb, yb))
