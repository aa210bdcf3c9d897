"""The paired comparison of two arms, unit by unit: which one succeeded first (exact sign test).

Units are paired across arms (the same participant and PPO seed). Both runs of a unit are compared as if
both had been stopped at the arms' common cap (the smaller one): the arm whose run succeeded at an
earlier episode wins the unit; the same episode, or no success in either by the common cap, is a tie. A
unit where one run was censored before the other's success (it stopped early) cannot be decided and
counts as a tie. The exact two-sided binomial test (``scipy.stats.binomtest``, p = 1/2) runs on the
units that are not tied.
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
