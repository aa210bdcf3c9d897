"""How many times as many episodes an arm needs as the reference: the ratio of Kaplan–Meier medians.

For each group of runs (a sweep cell: the grid-key columns of ``sweep.csv``; the whole table when there
are none), each task and each arm other than the reference: the arm's KM median episodes to success
divided by the reference arm's, on the units both ran (paired), with a paired bootstrap 95 % CI (the same
resampled units for both arms). A ratio below 1 means the arm succeeds in fewer episodes. The input is one
endpoint's column of episodes to success (``runs.arm_runs`` reads it), so every statistic here is of one
endpoint.

A median that is not reached makes the ratio open-ended, and the table says so in ``relation``:

* ``=``: both medians reached; ``ratio`` is their quotient;
* ``>``: the arm's median is not reached; ``ratio`` is a lower bound (the arm's last observed episode
  over the reference's median);
* ``<``: the reference's median is not reached; ``ratio`` is an upper bound (the arm's median over the
  reference's last observed episode);
* ``undefined``: neither is reached; ``ratio`` is empty.

Every resample gets the same rule, as an interval ``[lo, hi]`` that holds its ratio: one value when both
medians are reached, ``[f_a / m_r, ∞)`` when the arm's is not (``f_a``: the arm's last observed episode in
the resample), ``(0, m_a / f_r]`` when the reference's is not, and ``(0, ∞)`` when neither is. A resample
is *below 1* when ``hi < 1``, *above 1* when ``lo > 1``, and *undefined* otherwise: its ratio may lie on
either side of 1 (neither median reached, or the bound of an open-ended ratio does not settle the side),
so it counts as "cannot tell". ``undefined_share`` is the share of undefined resamples among all
``n_boot``. The verdict is ``faster`` when at least 97.5 % of all resamples are below 1, ``slower`` when at
least 97.5 % are above 1, else ``cannot tell``; with more than 2.5 % undefined resamples there is no
verdict.

The CI is the percentile interval read off the same intervals, on their outer side: the lower end is the
value that at least 97.5 % of the resamples' ``lo`` reach, the upper end the value that at least 97.5 %
of their ``hi`` stay under, so that the CI excludes 1 exactly where there is a verdict. An end that an
open-ended resample leaves open is written as a bound, never as 0 or ∞: ``ci_low_relation`` ``<`` says
the lower end is below ``ci_low`` (read off the resamples' ``hi``), ``ci_high_relation`` ``>`` says the
upper end is above ``ci_high`` (read off their ``lo``); an end that no resample bounds is empty, with
relation ``?``. ``reported`` prints them as ``0.23 [< 0.05, 0.88]`` or ``>3.33 [2.10, > 5.00]``.

Each row also has the paired probability of improvement (the statistic of
:func:`.paired.paired_improvement`: the share of paired units the arm wins, a tie counting 1/2), with its
percentile CI over the ratio's own resamples of units.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence

import numpy as np
import pandas as pd

from coadapt_study.analysis.comparison import survival
from coadapt_study.analysis.comparison.arm_stats import BOOTSTRAP_SEED, MIN_UNITS, median_text
from coadapt_study.analysis.comparison.paired import first_to_succeed, improvement_scores
from coadapt_study.analysis.comparison.runs import (
    FIRST_SUCCESS,
    SWEEP_FILE,
    ArmRuns,
    Caps,
    arm_runs,
    grid_keys,
    paired,
    tasks_of,
)
from coadapt_study.arms import REFERENCE_ARM
from coadapt_study.errors import AnalysisError

RATIO_BOOTSTRAP = 2000
CONFIDENCE = 0.95
#: The share of all resamples that must lie on one side of 1 for a verdict (the CI's one-sided tail).
VERDICT_SHARE = 1.0 - (1.0 - CONFIDENCE) / 2.0
RATIO_COLUMNS: tuple[str, ...] = (
    "task",
    "arm",
    "reference",
    "pairs",
    "median",
    "reference_median",
    "ratio",
    "relation",
    "ci_low_relation",
    "ci_low",
    "ci_high_relation",
    "ci_high",
    "crosses_one",
    "below_one_share",
    "above_one_share",
    "undefined_share",
    "verdict",
    "reported",
    "paired_improvement",
    "paired_improvement_ci_low",
    "paired_improvement_ci_high",
    "note",
)
FASTER, SLOWER, CANNOT_TELL = "faster", "slower", "cannot tell"
#: ``ci_*_relation``: the end is this value, below it, above it, or not bounded by any resample.
EXACT, BELOW, ABOVE, UNBOUNDED = "=", "<", ">", "?"


def ratio_to_reference(
    frame: pd.DataFrame,
    caps: Caps,
    reference: str = REFERENCE_ARM,
    n_boot: int = RATIO_BOOTSTRAP,
    seed: int = BOOTSTRAP_SEED,
    *,
    keys: Sequence[str] | None = None,
    pair_on: str = "unit",
    source: str = SWEEP_FILE,
    endpoint: str = FIRST_SUCCESS,
) -> pd.DataFrame:
    """One row per (grid cell, task, arm other than ``reference``): :data:`RATIO_COLUMNS` after ``keys``.

    ``keys``: the columns that identify a cell (default: every column that is not a comparison column,
    e.g. ``cell`` and one column per grid key); ``endpoint``: the endpoint column the medians are of.
    Each row's bootstrap generator is seeded by ``seed``,
    the cell, the task and the arm, so a cell's result does not depend on the other cells.

    Raises:
        AnalysisError: bad input (see :func:`.runs.arm_runs`), a unit twice in one cell, arm and task,
            a key that is not a column, or ``n_boot`` < 1.
    """
    keys = list(grid_keys(frame) if keys is None else keys)
    for key in keys:
        if key not in frame.columns:
            raise AnalysisError(f"{source}: no column {key!r} to group the cells by")
    if n_boot < 1:
        raise AnalysisError(f"the number of bootstrap resamples must be ≥ 1 (got {n_boot})")
    groups = frame.groupby(keys, sort=False, dropna=False) if keys else [((), frame)]
    rows: list[dict] = []
    for values, cell in groups:
        values = values if isinstance(values, tuple) else (values,)
        cell_id = dict(zip(keys, values, strict=True))
        runs = arm_runs(cell, caps, endpoint=endpoint, source=source, pair_on=pair_on)
        for task in tasks_of(runs):
            ref = runs.get((reference, task))
            for (arm, t), r in runs.items():
                if t != task or arm == reference:
                    continue
                rng = np.random.default_rng([seed, task, _crc(arm), _crc(repr(values))])
                rows.append({**cell_id, **_ratio_row(r, ref, reference, n_boot, rng)})
    return pd.DataFrame(rows, columns=[*keys, *RATIO_COLUMNS])


def _crc(text: str) -> int:
    return zlib.crc32(text.encode())


def _empty_row(arm: ArmRuns, reference: str) -> dict:
    row = dict.fromkeys(RATIO_COLUMNS, math.nan)
    row.update(
        task=arm.task,
        arm=arm.arm,
        reference=reference,
        pairs=0,
        relation="undefined",
        ci_low_relation=UNBOUNDED,
        ci_high_relation=UNBOUNDED,
        crosses_one=True,
        verdict=CANNOT_TELL,
        reported="",
        note="",
    )
    return row


def _ratio_row(
    arm: ArmRuns, ref: ArmRuns | None, reference: str, n_boot: int, rng: np.random.Generator
) -> dict:
    row = _empty_row(arm, reference)
    if ref is None:
        row["note"] = f"not run: the reference arm {reference!r} has no runs in task {arm.task}"
        return row
    ia, ib = paired(arm, ref)
    row["pairs"] = int(ia.size)
    if ia.size < MIN_UNITS:
        row["note"] = f"not run: {ia.size} unit(s) in common with the reference (needs ≥ {MIN_UNITS})"
        return row
    ta, ea, tr, er = arm.durations[ia], arm.events[ia], ref.durations[ib], ref.events[ib]
    ka, kr = survival.km_median(ta, ea), survival.km_median(tr, er)
    row["median"] = ka.median if ka.reached else math.nan
    row["reference_median"] = kr.median if kr.reached else math.nan
    relation, ratio = _point(ka, kr)
    row["relation"], row["ratio"] = relation, ratio
    draws = rng.integers(0, ia.size, size=(n_boot, ia.size))
    weights = np.zeros((n_boot, ia.size))
    np.add.at(weights, (np.arange(n_boot)[:, None], draws), 1.0)
    lo, hi = resample_bounds(ta, ea, tr, er, weights)
    row.update(bootstrap_summary(lo, hi))
    scores = improvement_scores(first_to_succeed(arm, ref))
    row["paired_improvement"] = float(scores.mean())
    boot = weights @ scores / ia.size
    tail = (1.0 - CONFIDENCE) / 2.0
    row["paired_improvement_ci_low"] = float(np.quantile(boot, tail))
    row["paired_improvement_ci_high"] = float(np.quantile(boot, 1.0 - tail))
    if relation == "undefined":
        row["verdict"], row["crosses_one"] = CANNOT_TELL, True
    row["reported"] = f"{ratio_text(relation, ratio)} [{ci_text(row)}]"
    row["note"] = f"KM median {median_text(ka)} vs {median_text(kr)} episodes on {ia.size} paired units"
    if row["undefined_share"] > 0:
        row["note"] += (
            f"; {row['undefined_share']:.1%} of resamples cannot be placed on a side of 1 (a median not "
            "reached) and count as cannot tell"
        )
    return row


def resample_bounds(
    ta: np.ndarray, ea: np.ndarray, tr: np.ndarray, er: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per resample (a row of ``weights``): the interval ``[lo, hi]`` that holds its ratio (module doc).

    ``lo`` is 0 where the reference's median is not reached, ``hi`` is ``inf`` where the arm's is not;
    both where neither is.
    """
    ma = survival.bootstrap_medians(ta, ea, weights)
    mr = survival.bootstrap_medians(tr, er, weights)
    drawn = weights > 0
    fa = np.where(drawn, ta[None, :], -math.inf).max(axis=1)
    fr = np.where(drawn, tr[None, :], -math.inf).max(axis=1)
    a_in, r_in = np.isfinite(ma), np.isfinite(mr)
    lo = np.zeros(ma.shape)
    hi = np.full(ma.shape, math.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        both = a_in & r_in
        lo[both] = hi[both] = ma[both] / mr[both]
        only_r = ~a_in & r_in  # the arm's median lies beyond its last observed episode
        lo[only_r] = fa[only_r] / mr[only_r]
        only_a = a_in & ~r_in  # the reference's median lies beyond its last observed episode
        hi[only_a] = ma[only_a] / fr[only_a]
    return lo, hi


def bootstrap_summary(lo: np.ndarray, hi: np.ndarray) -> dict:
    """The CI ends with their relations, the shares below / above 1 and undefined, and the verdict."""
    n = lo.size
    n_below, n_above = int(np.sum(hi < 1.0)), int(np.sum(lo > 1.0))
    k = verdict_count(n)
    low_outer, low_inner = np.sort(lo)[n - k], np.sort(hi)[n - k]
    high_outer, high_inner = np.sort(hi)[k - 1], np.sort(lo)[k - 1]
    out: dict = {
        "below_one_share": n_below / n,
        "above_one_share": n_above / n,
        "undefined_share": (n - n_below - n_above) / n,
    }
    if low_outer > 0:
        out["ci_low_relation"], out["ci_low"] = EXACT, float(low_outer)
    elif math.isfinite(low_inner):
        out["ci_low_relation"], out["ci_low"] = BELOW, float(low_inner)
    else:
        out["ci_low_relation"], out["ci_low"] = UNBOUNDED, math.nan
    if math.isfinite(high_outer):
        out["ci_high_relation"], out["ci_high"] = EXACT, float(high_outer)
    elif high_inner > 0:
        out["ci_high_relation"], out["ci_high"] = ABOVE, float(high_inner)
    else:
        out["ci_high_relation"], out["ci_high"] = UNBOUNDED, math.nan
    verdict = FASTER if n_below >= k else SLOWER if n_above >= k else CANNOT_TELL
    out["verdict"], out["crosses_one"] = verdict, verdict == CANNOT_TELL
    return out


def verdict_count(n_boot: int) -> int:
    """The resamples (of ``n_boot``) that must lie on one side of 1 for a verdict: 97.5 %, rounded up."""
    tail_permille = round(1000 * (1.0 - CONFIDENCE) / 2.0)  # 25: integer arithmetic, no rounding drift
    return -(-n_boot * (1000 - tail_permille) // 1000)


def _point(ka: survival.KmMedian, kr: survival.KmMedian) -> tuple[str, float]:
    if ka.reached and kr.reached:
        return "=", ka.median / kr.median
    if kr.reached:
        return ">", ka.followed_to / kr.median
    if ka.reached:
        return "<", ka.median / kr.followed_to
    return "undefined", math.nan


def ratio_text(relation: str, ratio: float) -> str:
    """``0.45``, ``>2.73``, ``<0.10`` or ``undefined``."""
    if relation == "undefined" or not math.isfinite(ratio):
        return "undefined"
    return f"{'' if relation == '=' else relation}{ratio:.2f}"


def bound_text(relation: str, value: float, spec: str = ".2f") -> str:
    """One CI end (``spec``: its number format): ``0.25``, ``< 0.25``, ``> 2.30``, or ``–`` where no
    resample bounds it."""
    if relation == UNBOUNDED or not math.isfinite(float(value)):
        return "–"
    number = format(float(value), spec)
    return number if relation == EXACT else f"{relation} {number}"


def ci_text(row: dict | pd.Series, spec: str = ".2f") -> str:
    """Both CI ends of a ratio row: ``0.05, 0.88`` or ``< 0.05, > 2.30``."""
    low = bound_text(str(row["ci_low_relation"]), float(row["ci_low"]), spec)
    high = bound_text(str(row["ci_high_relation"]), float(row["ci_high"]), spec)
    return f"{low}, {high}"
