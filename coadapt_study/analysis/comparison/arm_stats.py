"""``comparison_stats.csv``: per arm and task, how many episodes it took to succeed, against a reference arm.

One row per (endpoint, task, arm, test), :data:`COMPARISON_STATS_COLUMNS`: every test is run once per
endpoint of :mod:`coadapt_study.learning.success` that the table has (``endpoint`` column:
``episodes_to_first_success`` or ``episodes_to_sustained_success``). Every arm gets every test of its task,
and a test that cannot run (too few units, the reference arm absent, no common unit) is a row whose
``note`` says why, with empty numbers. Tests (``test`` column):

* ``km_median``: the Kaplan–Meier median of episodes to success, units that never succeeded censored
  at their cap, with its 95 % CI (lifelines; :mod:`.survival`). A median that is not reached is empty
  in ``estimate`` and ``not reached`` in ``reported``; so is a CI bound that is not reached.
* ``iqm_failures_at_cap``: the interquartile mean of episodes to success where a unit that never
  succeeded counts as the cap, with a stratified-bootstrap 95 % CI (:mod:`.aggregates`).
* ``logrank`` (arms other than the reference): lifelines' log-rank test against the reference arm;
  ``statistic`` is the chi-square (1 dof), ``p_holm`` Holm-adjusted across the arms of the task.
* ``unpaired_probability_of_improvement``: P(arm needs fewer episodes than the reference) + 0.5 P(tie)
  over all pairs of runs (any unit against any), both at their common cap, with a bootstrap 95 % CI
  (:mod:`.aggregates`); 0.5 is no difference.
* ``sign_test``: the paired test, unit by unit, of which arm succeeded first (exact binomial sign test,
  :mod:`.paired`), with ``wins`` / ``losses`` / ``ties`` counts from the arm's side, ``statistic`` the
  share of wins among untied units, ``p_holm`` Holm-adjusted across the arms of the task.
* ``paired_probability_of_improvement``: the share of paired units where the arm succeeded first, a tie
  counting 1/2 (:func:`.paired.paired_improvement`), with a paired-bootstrap 95 % CI over the units and
  the ``wins`` / ``losses`` / ``ties`` counts; 0.5 is no difference.

Holm's correction comes from pingouin (``multicomp``), the log-rank test and the KM fit from lifelines,
the sign test from scipy; nothing here re-implements a test.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import numpy as np
import pandas as pd
from numpy.random import Generator
from pingouin import multicomp

from coadapt_study.analysis.comparison import aggregates, survival
from coadapt_study.analysis.comparison.paired import paired_improvement, sign_test
from coadapt_study.analysis.comparison.runs import (
    COMPARISON_FILE,
    ENDPOINTS,
    ArmRuns,
    Caps,
    arm_runs,
    arms_in_order,
    paired,
    tasks_of,
)
from coadapt_study.arms import REFERENCE_ARM

COMPARISON_STATS_COLUMNS: tuple[str, ...] = (
    "endpoint",
    "task",
    "arm",
    "reference",
    "test",
    "method",
    "units",
    "successes",
    "estimate",
    "ci_low",
    "ci_high",
    "reported",
    "statistic",
    "p",
    "p_holm",
    "wins",
    "losses",
    "ties",
    "note",
)
BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 20250301
MIN_UNITS = 2  # per arm, for a CI or a test (and paired units for the sign test)
ALPHA = 0.05

KM_MEDIAN = "km_median"
IQM = "iqm_failures_at_cap"
LOGRANK = "logrank"
POI = "unpaired_probability_of_improvement"
SIGN_TEST = "sign_test"
PAIRED_POI = "paired_probability_of_improvement"


@dataclass(slots=True)
class StatsRow:
    """One row of ``comparison_stats.csv`` (numbers NaN where empty)."""

    task: int
    arm: str
    reference: str
    test: str
    units: int
    successes: int
    method: str = ""
    estimate: float = math.nan
    ci_low: float = math.nan
    ci_high: float = math.nan
    reported: str = ""
    statistic: float = math.nan
    p: float = math.nan
    p_holm: float = math.nan
    wins: float = math.nan
    losses: float = math.nan
    ties: float = math.nan
    note: str = field(default="")
    endpoint: str = ""

    def __post_init__(self) -> None:
        self.method = self.method or TESTS[self.test].method


class PairedCounts(Protocol):
    """What a paired test's result gives: the untied and tied paired units (:mod:`.paired`)."""

    wins: int
    losses: int
    ties: int
    pairs: int


#: A test's row of one arm against the reference (None for the tests of the reference arm itself);
#: its generator is the arm's (:func:`_rng`), shared by its bootstrap tests in row order.
RowFunction = Callable[[ArmRuns, Any, str, int, Generator], StatsRow]


@dataclass(frozen=True, slots=True)
class ArmTest:
    """One test of ``comparison_stats.csv``: adding a test is one record of :data:`ARM_TESTS` and its row
    function.

    Attributes:
        name: the ``test`` column.
        method: the ``method`` column: what the test is and where its numbers come from.
        row: makes the row of one arm (with ``vs_reference``, only once both arms have enough units).
        vs_reference: the test compares an arm with the reference (the reference arm has no row).
        holm: its p values are Holm-adjusted across the arms of a task (``p_holm``).
    """

    name: str
    method: str
    row: RowFunction
    vs_reference: bool = True
    holm: bool = False


def comparison_stats(
    frame: pd.DataFrame,
    caps: Caps,
    reference: str = REFERENCE_ARM,
    *,
    n_boot: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
    pair_on: str = "unit",
    source: str = COMPARISON_FILE,
) -> pd.DataFrame:
    """Every test of every arm and task in ``frame`` (a ``comparison.csv`` table), as one table, for each
    endpoint column the table has (:data:`~.runs.ENDPOINTS`, in that order; at least one).

    ``caps``: the episode cap of each (arm, task) (or one for all); a unit that never succeeded is
    censored at it. Units are paired on ``pair_on`` for the sign test. Bootstrap CIs use ``n_boot``
    resamples from a generator seeded by ``seed``, the task and the arm (so one arm's CI does not
    depend on which other arms are in the table).

    Raises:
        AnalysisError: bad input (:func:`~coadapt_study.analysis.comparison.runs.arm_runs`).
    """
    endpoints = [e for e in ENDPOINTS if e in frame.columns] or [ENDPOINTS[0]]
    rows: list[StatsRow] = []
    for endpoint in endpoints:
        runs = arm_runs(frame, caps, endpoint=endpoint, source=source, pair_on=pair_on)
        at = len(rows)
        rows += _endpoint_rows(runs, reference, n_boot, seed)
        for row in rows[at:]:
            row.endpoint = endpoint
    table = pd.DataFrame([asdict(r) for r in rows], columns=list(COMPARISON_STATS_COLUMNS))
    return table.astype({c: "Int64" for c in ("task", "units", "successes", "wins", "losses", "ties")})


def _endpoint_rows(
    runs: dict[tuple[str, int], ArmRuns], reference: str, n_boot: int, seed: int
) -> list[StatsRow]:
    """The rows of one endpoint's runs: every test of :data:`ARM_TESTS` for every arm, in that order."""
    rows: list[StatsRow] = []
    for task in tasks_of(runs):
        ref = runs.get((reference, task))
        task_rows: list[StatsRow] = []
        for arm in arms_in_order(runs, task, reference):
            r = runs[(arm, task)]
            rng = _rng(seed, task, arm)
            for test in ARM_TESTS:
                if not test.vs_reference:
                    task_rows.append(test.row(r, ref, reference, n_boot, rng))
                elif arm != reference:
                    missing = _missing(r, ref, reference, test.name)
                    task_rows.append(missing or test.row(r, ref, reference, n_boot, rng))
        for test in ARM_TESTS:
            if test.holm:
                _holm([row for row in task_rows if row.test == test.name])
        rows += task_rows
    return rows


def _rng(seed: int, task: int, arm: str) -> np.random.Generator:
    return np.random.default_rng([seed, task, zlib.crc32(arm.encode())])


def episodes_text(value: float) -> str:
    """An episode count or bound for ``reported``: ``12``, ``12.5`` or ``not reached``."""
    if not math.isfinite(value):
        return "not reached"
    return f"{value:.0f}" if float(value).is_integer() else f"{value:.1f}"


def median_text(km: survival.KmMedian) -> str:
    """A KM median for text: ``12``, or ``not reached (> 60)`` with the last observed episode."""
    return episodes_text(km.median) if km.reached else f"not reached (> {episodes_text(km.followed_to)})"


def _km_row(r: ArmRuns, ref: ArmRuns | None, reference: str, n_boot: int, rng: Generator) -> StatsRow:
    km = survival.km_median(r.durations, r.events)
    row = StatsRow(r.task, r.arm, reference, KM_MEDIAN, r.n, r.successes)
    row.estimate = km.median if km.reached else math.nan
    row.ci_low = km.ci_low if math.isfinite(km.ci_low) else math.nan
    row.ci_high = km.ci_high if math.isfinite(km.ci_high) else math.nan
    row.reported = f"{median_text(km)} [{episodes_text(km.ci_low)}, {episodes_text(km.ci_high)}]"
    if not km.reached:
        row.note = (
            f"median not reached: {r.n - r.successes} of {r.n} units had not succeeded when last observed "
            f"(cap {r.cap})"
        )
    return row


def _iqm_row(r: ArmRuns, ref: ArmRuns | None, reference: str, n_boot: int, rng: Generator) -> StatsRow:
    scores = r.at_cap(r.cap)
    row = StatsRow(r.task, r.arm, reference, IQM, r.n, r.successes, estimate=float(aggregates.iqm(scores)))
    if r.n < MIN_UNITS:
        row.reported = f"{row.estimate:.1f}"
        row.note = f"CI not computed: fewer than {MIN_UNITS} units"
        return row
    row.ci_low, row.ci_high = aggregates.bootstrap_ci(scores, r.conditions, aggregates.iqm, n_boot, rng)
    row.reported = f"{row.estimate:.1f} [{row.ci_low:.1f}, {row.ci_high:.1f}]"
    if r.successes < r.n:
        row.note = f"{r.n - r.successes} of {r.n} units never succeeded and count as the cap {r.cap}"
    return row


def _missing(r: ArmRuns, ref: ArmRuns | None, reference: str, test: str) -> StatsRow | None:
    """The not-run row of ``test`` when the reference is absent or an arm has too few units."""
    row = StatsRow(r.task, r.arm, reference, test, r.n, r.successes)
    if ref is None:
        row.note = f"not run: the reference arm {reference!r} has no runs in task {r.task}"
    elif min(r.n, ref.n) < MIN_UNITS:
        row.note = f"not run: fewer than {MIN_UNITS} units (arm {r.n}, reference {ref.n})"
    else:
        return None
    return row


def _logrank_row(r: ArmRuns, ref: ArmRuns, reference: str, n_boot: int, rng: Generator) -> StatsRow:
    row = StatsRow(r.task, r.arm, reference, LOGRANK, r.n, r.successes)
    if r.successes + ref.successes == 0:
        row.note = "not run: no unit succeeded in either arm"
        return row
    res = survival.logrank(r.durations, r.events, ref.durations, ref.events)
    row.statistic, row.p = res.statistic, res.p
    row.reported = f"chi² = {res.statistic:.2f}, p = {format_p(res.p)}"
    return row


def _poi_row(r: ArmRuns, ref: ArmRuns, reference: str, n_boot: int, rng: Generator) -> StatsRow:
    cap = min(r.cap, ref.cap)
    x, y = r.at_cap(cap), ref.at_cap(cap)
    row = StatsRow(r.task, r.arm, reference, POI, r.n, r.successes)
    row.estimate = float(aggregates.probability_of_improvement(x, y))
    row.ci_low, row.ci_high = aggregates.poi_ci(x, r.conditions, y, ref.conditions, n_boot, rng)
    row.reported = f"{row.estimate:.2f} [{row.ci_low:.2f}, {row.ci_high:.2f}]"
    row.note = f"both arms at the common cap {cap}"
    return row


def _paired_row(r: ArmRuns, reference: str, test: str, pairs: int) -> tuple[StatsRow, bool]:
    """The row of a paired test on ``pairs`` units in common with the reference, and whether it runs:
    with fewer than :data:`MIN_UNITS` pairs the row is a not-run row that says so."""
    row = StatsRow(r.task, r.arm, reference, test, r.n, r.successes)
    if pairs < MIN_UNITS:
        row.note = f"not run: {pairs} unit(s) in common with the reference (needs ≥ {MIN_UNITS})"
    return row, pairs >= MIN_UNITS


def _counts(row: StatsRow, res: PairedCounts) -> str:
    """The paired units' wins, losses and ties from the arm's side, into ``row``; the same in words."""
    row.wins, row.losses, row.ties = res.wins, res.losses, res.ties
    return f"first in {res.wins}, later in {res.losses}, tied in {res.ties} of {res.pairs} paired units"


def _sign_row(r: ArmRuns, ref: ArmRuns, reference: str, n_boot: int, rng: Generator) -> StatsRow:
    row, runs = _paired_row(r, reference, SIGN_TEST, paired(r, ref)[0].size)
    if not runs:
        return row
    res = sign_test(r, ref)
    counts = _counts(row, res)
    row.statistic, row.p = res.statistic, res.p
    if res.wins + res.losses == 0:
        row.note = f"not run: every paired unit is tied at the common cap {res.common_cap}"
        row.reported = counts
        return row
    row.reported = f"{counts}; p = {format_p(res.p)}"
    row.note = f"common cap {res.common_cap}"
    return row


def _paired_poi_row(r: ArmRuns, ref: ArmRuns, reference: str, n_boot: int, rng: Generator) -> StatsRow:
    res = paired_improvement(r, ref, n_boot, rng)
    row, runs = _paired_row(r, reference, PAIRED_POI, res.pairs)
    if not runs:
        return row
    counts = _counts(row, res)
    row.estimate, row.ci_low, row.ci_high = res.estimate, res.ci_low, res.ci_high
    row.reported = f"{res.estimate:.2f} [{res.ci_low:.2f}, {res.ci_high:.2f}]"
    row.note = f"{counts} (a tie counts 1/2), common cap {res.common_cap}"
    return row


#: The tests of each arm, in row order: the reference arm has those not ``vs_reference`` only.
ARM_TESTS: tuple[ArmTest, ...] = (
    ArmTest(
        KM_MEDIAN,
        "Kaplan–Meier median, failures censored at the cap; 95 % CI from lifelines' Greenwood band",
        _km_row,
        vs_reference=False,
    ),
    ArmTest(
        IQM,
        "interquartile mean, failures counted at the cap; stratified percentile bootstrap 95 % CI",
        _iqm_row,
        vs_reference=False,
    ),
    ArmTest(
        LOGRANK,
        "log-rank test vs the reference (lifelines; chi-square, 1 dof, two-sided)",
        _logrank_row,
        holm=True,
    ),
    ArmTest(
        POI,
        "unpaired: P(fewer episodes than the reference) + 0.5 P(tie) over all pairs of runs, at the "
        "common cap; percentile bootstrap 95 % CI, arms resampled independently",
        _poi_row,
    ),
    ArmTest(
        SIGN_TEST,
        "paired sign test of which arm succeeded first (exact binomial, two-sided), at the common cap",
        _sign_row,
        holm=True,
    ),
    ArmTest(
        PAIRED_POI,
        "share of paired units where the arm succeeded first, ties count 1/2, at the common "
        "cap; paired percentile bootstrap 95 % CI over the units",
        _paired_poi_row,
    ),
)
#: The tests by name.
TESTS: dict[str, ArmTest] = {test.name: test for test in ARM_TESTS}


def _holm(rows: Sequence[StatsRow]) -> None:
    """Holm-adjusted p (pingouin) across the rows that ran, in place."""
    ran = [r for r in rows if math.isfinite(r.p)]
    if not ran:
        return
    _, adjusted = multicomp(np.array([r.p for r in ran]), alpha=ALPHA, method="holm")
    for r, p_adj in zip(ran, adjusted, strict=True):
        r.p_holm = float(p_adj)
        r.reported += f" (Holm {format_p(r.p_holm)}, {len(ran)} arm{'s' if len(ran) > 1 else ''})"


def format_p(p: float) -> str:
    """A p value for text: 3 significant digits, ``< 0.0001`` below that."""
    if not math.isfinite(p):
        return "–"
    return "< 0.0001" if p < 1e-4 else f"{p:.3g}"
