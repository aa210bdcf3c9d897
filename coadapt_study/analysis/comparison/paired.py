"""The paired comparison of two arms, unit by unit: which one succeeded first (exact sign test).

Units are paired across arms (the same participant and PPO seed). Both runs of a unit are compared as if
both had been stopped at the arms' common cap (the smaller one): the arm whose run succeeded at an
earlier episode wins the unit; the same episode, or no success in either by the common cap, is a tie. A
unit where one run was censored before the other's success (it stopped early) cannot be decided and
counts as a tie. The exact two-sided binomial test (``scipy.stats.binomtest``, p = 1/2) runs on the
units that are not tied.

The paired probability of improvement (:func:`paired_improvement`) is the share of paired units the arm
wins, a tie counting 1/2: 0.5 is no difference, 1 an arm that wins every unit. Unlike the unpaired
probability of improvement of :mod:`.aggregates` (all pairs of runs, any unit against any), it compares
each unit with itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from coadapt_study.analysis.comparison.runs import ArmRuns, paired


@dataclass(frozen=True, slots=True)
class SignTest:
    """Units where ``arm`` succeeded first (``wins``), later (``losses``) or tied, and the exact p.

    ``statistic`` is the share of wins among the untied units (NaN when every unit is tied, and then
    ``p`` is NaN too: the test cannot run).
    """

    pairs: int
    wins: int
    losses: int
    ties: int
    common_cap: int
    statistic: float
    p: float


def first_to_succeed(arm: ArmRuns, reference: ArmRuns) -> np.ndarray:
    """Per paired unit: +1 where ``arm`` succeeded first, -1 where ``reference`` did, 0 for a tie."""
    ia, ib = paired(arm, reference)
    cap = min(arm.cap, reference.cap)
    ta, ea = arm.truncated(cap)
    tb, eb = reference.truncated(cap)
    ta, ea, tb, eb = ta[ia], ea[ia], tb[ib], eb[ib]
    # a run wins when it succeeded and the other had not by then: the other succeeded later, or was
    # observed up to that episode without success; a run censored before the other's success is undecided
    wins = ea & np.where(eb, ta < tb, tb >= ta)
    losses = eb & np.where(ea, tb < ta, ta >= tb)
    return np.where(wins, 1, np.where(losses, -1, 0))


def sign_test(arm: ArmRuns, reference: ArmRuns) -> SignTest:
    """The exact two-sided sign test of which arm succeeded first, over the paired units."""
    outcome = first_to_succeed(arm, reference)
    wins, losses = int(np.sum(outcome > 0)), int(np.sum(outcome < 0))
    ties = int(outcome.size - wins - losses)
    cap = min(arm.cap, reference.cap)
    if wins + losses == 0:
        return SignTest(int(outcome.size), wins, losses, ties, cap, math.nan, math.nan)
    res = stats.binomtest(wins, wins + losses, 0.5, alternative="two-sided")
    return SignTest(int(outcome.size), wins, losses, ties, cap, wins / (wins + losses), float(res.pvalue))


def improvement_scores(outcome: np.ndarray) -> np.ndarray:
    """Per paired unit, how much it counts toward the arm's paired probability of improvement: 1 where the
    arm succeeded first, 0 where the reference did, 1/2 for a tie (:func:`first_to_succeed`)."""
    return (np.asarray(outcome, dtype=float) + 1.0) / 2.0


@dataclass(frozen=True, slots=True)
class PairedImprovement:
    """The share of paired units where the arm beats the reference (ties count 1/2), with its 95 % CI."""

    pairs: int
    wins: int
    losses: int
    ties: int
    common_cap: int
    estimate: float
    ci_low: float
    ci_high: float


def paired_improvement(
    arm: ArmRuns, reference: ArmRuns, n_boot: int, rng: np.random.Generator, confidence: float = 0.95
) -> PairedImprovement:
    """The paired probability of improvement: the mean of :func:`improvement_scores` over the paired
    units, with a percentile-bootstrap CI that resamples the paired units (both arms' runs of a unit
    together), ``n_boot`` times from ``rng``.

    Why the bootstrap and not a Wilson or Clopper–Pearson interval: a tie counts 1/2, so the estimate is
    not a binomial proportion of the units, and those intervals would need the ties dropped (the sign
    test's question, already in :func:`sign_test`) or counted as wins or losses. With few units (10 per
    cell) the percentile bootstrap is discrete and tends to be narrow; it is the same resampling as the
    bootstrap CIs of the other comparison statistics.
    """
    outcome = first_to_succeed(arm, reference)
    scores = improvement_scores(outcome)
    wins, losses = int(np.sum(outcome > 0)), int(np.sum(outcome < 0))
    cap = min(arm.cap, reference.cap)
    n = int(scores.size)
    if n == 0:
        return PairedImprovement(0, 0, 0, 0, cap, math.nan, math.nan, math.nan)
    boot = scores[rng.integers(0, n, size=(n_boot, n))].mean(axis=1)
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(boot, [tail, 100.0 - tail])
    return PairedImprovement(
        n, wins, losses, n - wins - losses, cap, float(scores.mean()), float(low), float(high)
    )
