"""How many times as many episodes an arm needs as the reference: the ratio of Kaplan–Meier medians.

For each group of runs (a sweep cell: the grid-key columns of ``sweep.csv``; the whole table when there
are none), each task and each arm other than the reference: the arm's KM median episodes to success
divided by the reference arm's, on the units both ran (paired), with a paired bootstrap 95 % CI (the same
resampled units for both arms). A ratio below 1 means the arm succeeds in fewer episodes.

A median that is not reached makes the ratio open-ended, and the table says so in ``relation``:

* ``=``: both medians reached; ``ratio`` is their quotient;
* ``>``: the arm's median is not reached; ``ratio`` is a lower bound (the arm's last observed episode
  over the reference's median);
* ``<``: the reference's median is not reached; ``ratio`` is an upper bound;
* ``undefined``: neither is reached; ``ratio`` is empty.

In a resample the same rule gives ``inf`` (arm not reached), ``0`` (reference not reached) or no value
(neither; left out of the CI, counted in ``undefined_share``). The CI is the percentile interval of the
resampled ratios, read as actual resample values (``lower`` / ``higher`` order statistics) so that an
unbounded side is ``inf`` rather than an interpolation. ``crosses_one`` is True when the CI contains 1
(or the ratio is undefined): there the data cannot tell the arm from the reference.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence

import numpy as np
import pandas as pd

from coadapt_study.analysis.comparison import survival
from coadapt_study.analysis.comparison.arm_stats import BOOTSTRAP_SEED, MIN_UNITS, REFERENCE, median_text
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
from coadapt_study.errors import AnalysisError

RATIO_BOOTSTRAP = 2000
CONFIDENCE = 0.95
RATIO_COLUMNS: tuple[str, ...] = (
    "task", "arm", "reference", "pairs", "median", "reference_median", "ratio", "relation", "ci_low",
    "ci_high", "crosses_one", "undefined_share", "verdict", "reported", "note",
)  # fmt: skip
FASTER, SLOWER, CANNOT_TELL = "faster", "slower", "cannot tell"


def ratio_to_reference(
    frame: pd.DataFrame,
    caps: Caps,
    reference: str = REFERENCE,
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


def _ratio_row(
    arm: ArmRuns, ref: ArmRuns | None, reference: str, n_boot: int, rng: np.random.Generator
) -> dict:
    row: dict = {"task": arm.task, "arm": arm.arm, "reference": reference, "pairs": 0, "median": math.nan,
                 "reference_median": math.nan, "ratio": math.nan, "relation": "undefined",
                 "ci_low": math.nan, "ci_high": math.nan, "crosses_one": True, "undefined_share": math.nan,
                 "verdict": CANNOT_TELL, "reported": "", "note": ""}  # fmt: skip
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
    ratios = _quotients(
        survival.bootstrap_medians(ta, ea, weights), survival.bootstrap_medians(tr, er, weights)
    )
    defined = ratios[~np.isnan(ratios)]
    row["undefined_share"] = 1.0 - defined.size / n_boot
    if defined.size:
        tail = (1.0 - CONFIDENCE) / 2.0
        row["ci_low"] = float(np.quantile(defined, tail, method="lower"))
        row["ci_high"] = float(np.quantile(defined, 1.0 - tail, method="higher"))
    lo, hi = row["ci_low"], row["ci_high"]
    crosses = relation == "undefined" or not defined.size or lo <= 1.0 <= hi
    row["crosses_one"] = bool(crosses)
    row["verdict"] = CANNOT_TELL if crosses else (FASTER if hi < 1.0 else SLOWER)
    row["reported"] = f"{ratio_text(relation, ratio)} [{_bound(lo)}, {_bound(hi)}]"
    row["note"] = f"KM median {median_text(ka)} vs {median_text(kr)} episodes on {ia.size} paired units"
    if row["undefined_share"] > 0:
        row["note"] += (
            f"; {row['undefined_share']:.1%} of resamples reached neither median (left out of the CI)"
        )
    return row


def _point(ka: survival.KmMedian, kr: survival.KmMedian) -> tuple[str, float]:
    if ka.reached and kr.reached:
        return "=", ka.median / kr.median
    if kr.reached:
        return ">", ka.followed_to / kr.median
    if ka.reached:
        return "<", ka.median / kr.followed_to
    return "undefined", math.nan


def _quotients(arm: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """arm / ref in the extended reals: inf / finite = inf, finite / inf = 0, inf / inf = NaN."""
    out = np.full(arm.shape, np.nan)
    both = np.isfinite(arm) & np.isfinite(ref)
    out[both] = arm[both] / ref[both]
    out[~np.isfinite(arm) & np.isfinite(ref)] = math.inf
    out[np.isfinite(arm) & ~np.isfinite(ref)] = 0.0
    return out


def ratio_text(relation: str, ratio: float) -> str:
    """``0.45``, ``>2.73``, ``<0.10`` or ``undefined``."""
    if relation == "undefined" or not math.isfinite(ratio):
        return "undefined"
    return f"{'' if relation == '=' else relation}{ratio:.2f}"


def _bound(value: float) -> str:
    if math.isnan(value):
        return "–"
    return "∞" if math.isinf(value) else f"{value:.2f}"
