"""Inferential statistics of the study: the planned tests, their effect sizes and confidence intervals.

Every test comes from scipy.stats (Holm's correction from pingouin); nothing here re-implements a
test. The two arms are the protocol's conditions with ``vibrotactile: true`` and ``vibrotactile: false``.

Planned tests (one row each in ``stats.csv``, :data:`STATS_COLUMNS`):

* ``success_rate`` (per task): Fisher's exact test on the 2 x 2 table arm x test success; effect: the
  conditional maximum-likelihood odds ratio with its exact 95 % CI (``scipy.stats.contingency.
  odds_ratio``); ``statistic`` is the sample odds ratio ``fisher_exact`` returns.
* ``episodes_to_first_success`` and ``episodes_to_sustained_success`` (per task; the two endpoints of
  :mod:`coadapt_study.learning.success`): Mann-Whitney U on the participants' human episodes to the
  endpoint (the outcomes' columns of the same names: from the probe tests in silico, else the episodes
  used) of those who reached it (the others are left out).
* ``likert`` (per item): Mann-Whitney U on the 1..5 answers, Holm-corrected across the items.
  For both Mann-Whitney families the p is exact for small samples: scipy's exact null distribution
  without ties, an exact permutation distribution (every split enumerated) with ties while there are
  at most :data:`EXACT_SPLITS_LIMIT` splits, the tie-corrected normal approximation beyond. Effect:
  the rank-biserial correlation r = 2 U / (n1 n2) - 1, equal to Cliff's delta (positive: higher with
  vibrotactile feedback), with a percentile-bootstrap 95 % CI.
* ``dominance`` (per task): Wilcoxon signed-rank test on each participant's first vs last human-phase
  dominance (eq. 14); effect: the matched-pairs rank-biserial correlation (positive: last > first),
  bootstrap 95 % CI.
* ``median``: the median per arm of episodes to each endpoint, last dominance and every Likert item, with a
  percentile-bootstrap 95 % CI (:data:`BOOTSTRAP_RESAMPLES` resamples, fixed seed).

``p_adj`` equals ``p`` outside the Likert family (one test per outcome). A test that cannot run
(an arm without participants, fewer than :data:`MIN_PER_GROUP` per arm, all differences zero) gives a
row whose ``test`` says why and whose numbers are empty.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from pingouin import multicomp
from scipy import stats
from scipy.stats.contingency import odds_ratio

from coadapt_study.learning.success import FIRST_SUCCESS, SUSTAINED_SUCCESS

STATS_COLUMNS = [
    "family",
    "outcome",
    "test",
    "groups",
    "n",
    "statistic",
    "p",
    "p_adj",
    "effect",
    "effect_name",
    "ci_low",
    "ci_high",
]
MEASURE_COLUMNS = ["participant", "arm", "task", "outcome", "value"]

VIBROTACTILE = "vibrotactile"
VISUAL_ONLY = "visual-only"
ARMS = (VIBROTACTILE, VISUAL_ONLY)
ALPHA = 0.05
MIN_PER_GROUP = 2  # per arm (or pairs, for the signed-rank test)
EXACT_SPLITS_LIMIT = 50_000  # exact permutation p with ties up to this many group splits
BOOTSTRAP_RESAMPLES = 9999
BOOTSTRAP_SEED = 20250301

SUCCESS = "success"
#: The measures (and test families) of the two endpoints, with their words.
ENDPOINT_MEASURES = {
    FIRST_SUCCESS: "human episodes to first success",
    SUSTAINED_SUCCESS: "human episodes to sustained success",
}
DOMINANCE_FIRST = "dominance_first"
DOMINANCE_LAST = "dominance_last"
LIKERT_PREFIX = "likert:"

_RBC = "rank-biserial r (= Cliff's δ; > 0: higher with vibrotactile)"
_RBC_PAIRED = "matched-pairs rank-biserial r (> 0: last > first)"
_OR = "odds ratio of success, vibrotactile vs visual-only (conditional MLE, exact CI)"


def arm_of_conditions(vibrotactile: Mapping[str, bool | None]) -> dict[str, str]:
    """Condition id -> arm (``vibrotactile`` / ``visual-only``); conditions without the flag are left out."""
    return {c: VIBROTACTILE if v else VISUAL_ONLY for c, v in vibrotactile.items() if v is not None}


def participant_measures(
    outcomes: pd.DataFrame,
    dominance: pd.DataFrame,
    likert_answers: pd.DataFrame,
    arm_of: Mapping[str, str],
) -> pd.DataFrame:
    """One row per participant, task and outcome (:data:`MEASURE_COLUMNS`); the input of every test.

    ``outcomes`` is the outcomes table, ``dominance`` the human-phase dominance table (participant,
    condition, task, episode, dominance), ``likert_answers`` the valid Likert answers (participant,
    condition, item, value). Participants whose condition has no arm are left out; Likert rows have
    task 0.
    """
    rows: list[tuple] = []
    for r in outcomes.itertuples(index=False):
        arm = arm_of.get(r.condition)
        if arm is None:
            continue
        if r.tested and r.success is not None and not pd.isna(r.success):
            rows.append((r.participant, arm, int(r.task), SUCCESS, float(bool(r.success))))
            for endpoint in ENDPOINT_MEASURES:
                value = getattr(r, endpoint)
                if not pd.isna(value):
                    rows.append((r.participant, arm, int(r.task), endpoint, float(value)))
    if len(dominance):
        ordered = dominance.sort_values("episode", kind="stable")
        for (pid, task), g in ordered.groupby(["participant", "task"], sort=True):
            arm = arm_of.get(g["condition"].iloc[0])
            values = g["dominance"].to_numpy(dtype=float)
            values = values[np.isfinite(values)]
            if arm is None or values.size < 2:
                continue
            rows.append((pid, arm, int(task), DOMINANCE_FIRST, float(values[0])))
            rows.append((pid, arm, int(task), DOMINANCE_LAST, float(values[-1])))
    for r in likert_answers.itertuples(index=False):
        arm = arm_of.get(r.condition)
        if arm is not None:
            rows.append((r.participant, arm, 0, f"{LIKERT_PREFIX}{r.item}", float(r.value)))
    return pd.DataFrame(rows, columns=MEASURE_COLUMNS)


@dataclass(frozen=True, slots=True)
class StatRow:
    """One line of ``stats.csv``."""

    family: str
    outcome: str
    test: str
    groups: str
    n: int
    statistic: float = math.nan
    p: float = math.nan
    p_adj: float = math.nan
    effect: float = math.nan
    effect_name: str = ""
    ci_low: float = math.nan
    ci_high: float = math.nan


def planned_tests(
    measures: pd.DataFrame,
    tasks: Sequence[int],
    likert_items: Sequence[tuple[str, str]],
    *,
    bootstrap: bool = True,
    seed: int = BOOTSTRAP_SEED,
) -> pd.DataFrame:
    """Every planned test on ``measures`` (:func:`participant_measures`) as a :data:`STATS_COLUMNS` frame.

    ``likert_items`` are (item id, text) pairs in questionnaire order. Without ``bootstrap`` the CIs of
    the rank-biserial correlations and the median rows are left out (the power analysis needs p only).
    """
    rng = np.random.default_rng(seed)
    measures = _Values(measures)  # type: ignore[assignment]
    rows: list[StatRow] = []
    for task in tasks:
        rows.append(fisher_success(measures, task))
    for endpoint, words in ENDPOINT_MEASURES.items():
        for task in tasks:
            x, y = _arm_values(measures, task, endpoint)
            rows.append(
                mann_whitney(
                    endpoint, f"task {task}: {words}", x, y, rng, bootstrap, who="successful participant"
                )
            )
    likert_rows = []
    for item, text in likert_items:
        x, y = _arm_values(measures, 0, f"{LIKERT_PREFIX}{item}")
        likert_rows.append(mann_whitney("likert", f"{item} “{text}”", x, y, rng, bootstrap))
    rows += holm(likert_rows)
    for task in tasks:
        rows.append(dominance_change(measures, task, rng, bootstrap))
    if bootstrap:
        for task in tasks:
            for outcome, label in (
                *ENDPOINT_MEASURES.items(),
                (DOMINANCE_LAST, "last human-phase dominance"),
            ):
                for arm, values in zip(ARMS, _arm_values(measures, task, outcome), strict=True):
                    rows.append(median_ci(f"task {task}: {label}", arm, values, rng))
        for item, text in likert_items:
            for arm, values in zip(ARMS, _arm_values(measures, 0, f"{LIKERT_PREFIX}{item}"), strict=True):
                rows.append(median_ci(f"{item} “{text}”", arm, values, rng))
    frame = pd.DataFrame([_as_dict(r) for r in rows], columns=STATS_COLUMNS)
    return frame


def _as_dict(row: StatRow) -> dict:
    return {c: getattr(row, c) for c in STATS_COLUMNS}


class _Values:
    """The measures grouped once: (task, outcome, arm) -> values, (task, outcome) -> {participant: value}."""

    def __init__(self, measures: pd.DataFrame) -> None:
        self.by_arm: dict[tuple, np.ndarray] = {}
        self.by_participant: dict[tuple, dict[str, float]] = {}
        if measures.empty:
            return
        keys = list(zip(measures["task"], measures["outcome"], measures["arm"], strict=True))
        values = measures["value"].to_numpy(dtype=float)
        lists: dict[tuple, list[float]] = {}
        for key, pid, v in zip(keys, measures["participant"], values, strict=True):
            lists.setdefault(key, []).append(v)
            self.by_participant.setdefault(key[:2], {})[pid] = v
        self.by_arm = {k: np.asarray(v, dtype=float) for k, v in lists.items()}


_EMPTY = np.array([], dtype=float)


def _arm_values(measures: pd.DataFrame | _Values, task: int, outcome: str) -> tuple[np.ndarray, np.ndarray]:
    index = measures if isinstance(measures, _Values) else _Values(measures)
    return tuple(index.by_arm.get((task, outcome, arm), _EMPTY) for arm in ARMS)  # type: ignore[return-value]


def _groups(x: np.ndarray, y: np.ndarray) -> str:
    return f"{VIBROTACTILE} (n = {x.size}) vs {VISUAL_ONLY} (n = {y.size})"


def _too_few(x: np.ndarray, y: np.ndarray, who: str = "participant") -> str | None:
    empty = [arm for arm, v in zip(ARMS, (x, y), strict=True) if v.size == 0]
    if empty:
        return f"not run: no {who} in the {' nor the '.join(empty)} arm"
    if min(x.size, y.size) < MIN_PER_GROUP:
        return f"not run: too few values (needs ≥ {MIN_PER_GROUP} {who}s per arm)"
    return None


# --- the tests ------------------------------------------------------------------------------------------


def fisher_success(measures: pd.DataFrame | _Values, task: int) -> StatRow:
    """Fisher's exact test of test success, vibrotactile vs visual-only, in ``task``."""
    x, y = _arm_values(measures, task, SUCCESS)
    outcome = f"task {task}: test success"
    why = _too_few(x, y, "tested participant")
    name = "Fisher's exact test (two-sided)"
    if why:
        return StatRow("success_rate", outcome, f"{name}: {why}", _groups(x, y), x.size + y.size)
    table = np.array([[x.sum(), x.size - x.sum()], [y.sum(), y.size - y.sum()]], dtype=int)
    res = stats.fisher_exact(table, alternative="two-sided")
    orr = odds_ratio(table, kind="conditional")
    ci = orr.confidence_interval(confidence_level=0.95)
    groups = f"{VIBROTACTILE} {table[0, 0]}/{x.size} vs {VISUAL_ONLY} {table[1, 0]}/{y.size} successful"
    return StatRow(
        "success_rate",
        outcome,
        name,
        groups,
        x.size + y.size,
        float(res.statistic),
        float(res.pvalue),
        float(res.pvalue),
        float(orr.statistic),
        _OR,
        float(ci.low),
        float(ci.high),
    )


def mann_whitney(
    family: str,
    outcome: str,
    x: np.ndarray,
    y: np.ndarray,
    rng: np.random.Generator | None = None,
    bootstrap: bool = True,
    who: str = "participant",
) -> StatRow:
    """Two-sided Mann-Whitney U of ``x`` (vibrotactile) vs ``y`` (visual-only), exact p where feasible."""
    why = _too_few(x, y, who)
    if why:
        return StatRow(family, outcome, f"Mann-Whitney U: {why}", _groups(x, y), x.size + y.size)
    ties = np.unique(np.concatenate([x, y])).size < x.size + y.size
    if not ties:
        method, label = "exact", "Mann-Whitney U (two-sided, exact)"
    elif math.comb(x.size + y.size, x.size) <= EXACT_SPLITS_LIMIT:
        method = stats.PermutationMethod(n_resamples=np.inf)
        label = "Mann-Whitney U (two-sided, exact permutation; ties)"
    else:
        method, label = "asymptotic", "Mann-Whitney U (two-sided, normal approx., tie-corrected)"
    res = stats.mannwhitneyu(x, y, alternative="two-sided", method=method)
    r = 2.0 * float(res.statistic) / (x.size * y.size) - 1.0
    lo = hi = math.nan
    if bootstrap and rng is not None:
        lo, hi = _bootstrap((x, y), cliffs_delta, rng, paired=False)
    return StatRow(
        family,
        outcome,
        label,
        _groups(x, y),
        x.size + y.size,
        float(res.statistic),
        float(res.pvalue),
        float(res.pvalue),
        r,
        _RBC,
        lo,
        hi,
    )


def dominance_change(
    measures: pd.DataFrame | _Values,
    task: int,
    rng: np.random.Generator | None = None,
    bootstrap: bool = True,
) -> StatRow:
    """Wilcoxon signed-rank test of each participant's first vs last human-phase dominance in ``task``."""
    index = measures if isinstance(measures, _Values) else _Values(measures)
    first_of = index.by_participant.get((task, DOMINANCE_FIRST), {})
    last_of = index.by_participant.get((task, DOMINANCE_LAST), {})
    pids = sorted(set(first_of) & set(last_of))
    outcome = f"task {task}: dominance, first vs last human episode"
    if not pids:
        return StatRow(
            "dominance",
            outcome,
            "Wilcoxon signed-rank: not run: no participant has 2+ episodes",
            "all participants (pairs n = 0)",
            0,
        )
    first = np.array([first_of[p] for p in pids], dtype=float)
    last = np.array([last_of[p] for p in pids], dtype=float)
    return wilcoxon_paired("dominance", outcome, first, last, rng, bootstrap)


def wilcoxon_paired(
    family: str,
    outcome: str,
    first: np.ndarray,
    last: np.ndarray,
    rng: np.random.Generator | None = None,
    bootstrap: bool = True,
) -> StatRow:
    """Two-sided Wilcoxon signed-rank test of ``last - first`` (zero differences dropped, exact p when
    there are no ties or zeros and few pairs, else scipy's normal approximation)."""
    d = last - first
    groups = f"all participants (pairs n = {d.size})"
    name = "Wilcoxon signed-rank (two-sided"
    if d.size < MIN_PER_GROUP:
        return StatRow(family, outcome, f"{name}): not run: fewer than {MIN_PER_GROUP} pairs", groups, d.size)
    nonzero = d[d != 0]
    if nonzero.size == 0:
        return StatRow(family, outcome, f"{name}): not run: every difference is zero", groups, d.size)
    exact = nonzero.size == d.size and np.unique(np.abs(nonzero)).size == nonzero.size and d.size <= 50
    res = stats.wilcoxon(last, first, zero_method="wilcox", method="exact" if exact else "approx")
    label = f"{name}, {'exact' if exact else 'normal approx.'})"
    lo = hi = math.nan
    if bootstrap and rng is not None:
        lo, hi = _bootstrap((d,), paired_rank_biserial, rng, paired=False)
    return StatRow(
        family,
        outcome,
        label,
        groups,
        d.size,
        float(res.statistic),
        float(res.pvalue),
        float(res.pvalue),
        float(paired_rank_biserial(d)),
        _RBC_PAIRED,
        lo,
        hi,
    )


def median_ci(outcome: str, arm: str, values: np.ndarray, rng: np.random.Generator) -> StatRow:
    """The median of ``values`` with a percentile-bootstrap 95 % CI."""
    name = f"bootstrap median ({BOOTSTRAP_RESAMPLES} resamples, percentile 95 % CI)"
    groups = f"{arm} (n = {values.size})"
    if values.size < MIN_PER_GROUP:
        return StatRow(
            "median", outcome, f"{name}: not run: fewer than {MIN_PER_GROUP} values", groups, values.size
        )
    lo, hi = _bootstrap((values,), np.median, rng, paired=False)
    return StatRow(
        "median",
        outcome,
        name,
        groups,
        values.size,
        effect=float(np.median(values)),
        effect_name="median",
        ci_low=lo,
        ci_high=hi,
    )


def holm(rows: list[StatRow]) -> list[StatRow]:
    """Holm-adjusted p (``pingouin.multicomp``) across the rows that ran."""

    ran = [i for i, r in enumerate(rows) if np.isfinite(r.p)]
    if not ran:
        return rows
    _, adjusted = multicomp(np.array([rows[i].p for i in ran]), alpha=ALPHA, method="holm")
    out = list(rows)
    for i, p_adj in zip(ran, adjusted, strict=True):
        r = rows[i]
        out[i] = StatRow(**{**_as_dict(r), "p_adj": float(p_adj), "test": f"{r.test}; Holm-adjusted"})
    return out


# --- effect sizes (vectorised over bootstrap resamples on the last axis) --------------------------------


def cliffs_delta(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    """P(X > Y) - P(X < Y) over all pairs; equals the rank-biserial r = 2 U / (n1 n2) - 1."""
    x, y = np.moveaxis(np.asarray(x), axis, -1), np.moveaxis(np.asarray(y), axis, -1)
    return np.sign(x[..., :, None] - y[..., None, :]).mean(axis=(-2, -1))


def paired_rank_biserial(d: np.ndarray, axis: int = -1) -> np.ndarray:
    """(T+ - T-) / (T+ + T-) of the signed ranks of the non-zero differences ``d`` (0 if all are 0)."""
    d = np.moveaxis(np.asarray(d, dtype=float), axis, -1)
    a = np.abs(d)
    masked = np.where(d == 0, np.nan, a)
    ranks = stats.rankdata(masked, axis=-1, nan_policy="omit")
    ranks = np.where(d == 0, 0.0, ranks)
    t_plus = np.sum(np.where(d > 0, ranks, 0.0), axis=-1)
    t_minus = np.sum(np.where(d < 0, ranks, 0.0), axis=-1)
    total = t_plus + t_minus
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, (t_plus - t_minus) / np.where(total > 0, total, 1.0), 0.0)


def _bootstrap(samples: tuple, statistic, rng: np.random.Generator, paired: bool) -> tuple[float, float]:
    res = stats.bootstrap(
        samples,
        statistic,
        n_resamples=BOOTSTRAP_RESAMPLES,
        confidence_level=0.95,
        method="percentile",
        paired=paired,
        vectorized=True,
        axis=-1,
        rng=rng,
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)
