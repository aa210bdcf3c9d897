"""In-silico power of the planned tests: resample cohorts from a pool of recorded (synthetic) participants.

For each cohort size ``n`` (participants per condition) and each of ``resamples`` draws, ``n``
participants are drawn from each arm of the pool (without replacement while the arm has at least ``n``
participants, with replacement beyond: then the same participant may appear twice, which understates
the spread), and every planned test of :mod:`coadapt_study.analysis.inference` runs on that cohort.
The power of a test is the share of draws in which it rejected at ``p_adj < alpha`` (a draw in which the
test could not run counts as not rejected), with a Clopper-Pearson 95 % CI from ``scipy.stats.binomtest``.

The result is only as good as the participants in the pool: with synthetic participants, power is a
property of the synthetic participant model, not of people.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from coadapt_study.analysis.figures import power_figure
from coadapt_study.analysis.inference import ALPHA, ARMS, planned_tests
from coadapt_study.recording.atomic import atomic_write_text, atomic_write_with

POWER_COLUMNS = ["n", "outcome", "test", "power", "ci_low", "ci_high"]
POWER_FILE = "power.csv"

#: Stable names of the planned tests in power.csv (the stats.csv ``test`` text varies with the data).
TEST_NAMES = {
    "success_rate": "Fisher's exact test",
    "episodes_to_success": "Mann-Whitney U",
    "likert": "Mann-Whitney U, Holm-adjusted across the Likert items",
    "dominance": "Wilcoxon signed-rank (first vs last dominance)",
}


@dataclass(frozen=True, slots=True)
class PowerJob:
    """One cohort size's resamples (picklable, for worker processes)."""

    measures: pd.DataFrame
    n: int
    resamples: int
    tasks: tuple[int, ...]
    likert_items: tuple[tuple[str, str], ...]
    seed: int


def pool_sizes(measures: pd.DataFrame) -> dict[str, int]:
    """Participants per arm in the pool."""
    return {arm: int(measures.loc[measures["arm"] == arm, "participant"].nunique()) for arm in ARMS}


class Pool:
    """The measures of a pool, indexed by participant for fast cohort draws."""

    def __init__(self, measures: pd.DataFrame) -> None:
        self.measures = measures.reset_index(drop=True)
        self.rows = {
            pid: np.asarray(idx) for pid, idx in self.measures.groupby("participant").indices.items()
        }
        self.ids = {
            arm: np.array(sorted(self.measures.loc[self.measures["arm"] == arm, "participant"].unique()))
            for arm in ARMS
        }

    def draw(self, n: int, rng: np.random.Generator) -> pd.DataFrame:
        """``n`` participants per arm (see the module docstring), relabelled so duplicates stay distinct."""
        idx, labels = [], []
        for arm in ARMS:
            ids = self.ids[arm]
            if ids.size == 0:
                continue
            for k, pid in enumerate(rng.choice(ids, size=n, replace=n > ids.size)):
                rows = self.rows[pid]
                idx.append(rows)
                labels.append(np.full(rows.size, f"{pid}#{arm[:3]}{k}", dtype=object))
        if not idx:
            return self.measures.iloc[0:0]
        cohort = self.measures.iloc[np.concatenate(idx)].copy()
        cohort["participant"] = np.concatenate(labels)
        return cohort


def draw_cohort(measures: pd.DataFrame, n: int, rng: np.random.Generator) -> pd.DataFrame:
    """``n`` participants per arm of ``measures`` (see :class:`Pool`)."""
    return Pool(measures).draw(n, rng)


def _run_job(job: PowerJob) -> pd.DataFrame:
    """Every planned test in each resample of one cohort size: n, draw, family, outcome, ran, hit."""
    rng = np.random.default_rng([job.seed, job.n])
    pool = Pool(job.measures)
    rows = []
    for draw in range(job.resamples):
        cohort = pool.draw(job.n, rng)
        frame = planned_tests(cohort, list(job.tasks), list(job.likert_items), bootstrap=False)
        for r in frame.itertuples(index=False):
            ran = bool(np.isfinite(r.p_adj))
            rows.append((job.n, draw, r.family, r.outcome, ran, ran and r.p_adj < ALPHA))
    return pd.DataFrame(rows, columns=["n", "draw", "family", "outcome", "ran", "hit"])


def simulate_power(
    measures: pd.DataFrame,
    ns: Sequence[int],
    resamples: int,
    tasks: Sequence[int],
    likert_items: Sequence[tuple[str, str]],
    *,
    seed: int = 0,
    workers: int = 1,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(power table with :data:`POWER_COLUMNS`, per-draw hits) for each cohort size in ``ns``."""
    jobs = [PowerJob(measures, int(n), int(resamples), tuple(tasks), tuple(likert_items), seed) for n in ns]
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            parts = list(pool.map(_run_job, jobs))
    else:
        parts = [_run_job(j) for j in jobs]
    draws = pd.concat(parts, ignore_index=True)
    return power_table(draws, resamples), draws


def power_table(draws: pd.DataFrame, resamples: int) -> pd.DataFrame:
    """Share of draws with p_adj < alpha per (n, outcome), with its Clopper-Pearson 95 % CI."""
    rows = []
    for (n, family, outcome), g in draws.groupby(["n", "family", "outcome"], sort=False):
        hits = int(g["hit"].sum())
        ci = stats.binomtest(hits, resamples).proportion_ci(confidence_level=0.95, method="exact")
        rows.append(
            {
                "n": int(n),
                "outcome": outcome,
                "test": TEST_NAMES.get(str(family), str(family)),
                "power": hits / resamples,
                "ci_low": float(ci.low),
                "ci_high": float(ci.high),
            }
        )
    return pd.DataFrame(rows, columns=POWER_COLUMNS)


def not_run_shares(draws: pd.DataFrame) -> pd.DataFrame:
    """Per (n, outcome) the share of draws in which the test could not run."""
    g = draws.groupby(["n", "outcome"], sort=False)["ran"]
    return (1.0 - g.mean()).rename("not_run_share").reset_index()


POWER_REPORT = "power.md"
CAVEAT = (
    "Power here is a property of the synthetic participant model (coadapt_study.human): the pool's "
    "participants are simulated, so these numbers are only as good as that model's account of how "
    "people differ between the feedback conditions. They say nothing about real participants until the "
    "model is validated against real data."
)


def size_warnings(ns: Sequence[int], sizes: dict[str, int]) -> list[str]:
    """Why power at a cohort size is not an estimate: n equal to an arm's pool (every cohort is the whole
    arm, so the power is 0 or 1) or larger (drawn with replacement: duplicates make it optimistic)."""
    smallest = min(sizes.values()) if sizes else 0
    out = []
    for n in sorted(set(ns)):
        where = f"n = {n} {{}} the smallest arm of the pool ({smallest}): "
        if n == smallest:
            text = (
                "every cohort is that whole arm, so its power can only be 0 or 1; it is not a power estimate."
            )
            out.append(where.format("equals") + text + " Use a larger pool.")
        elif n > smallest:
            text = "cohorts are drawn with replacement; duplicates shrink the spread, so power is optimistic."
            out.append(where.format("exceeds") + text + " Use a pool several times larger than n.")
    return out


def write_power_outputs(
    out: Path, table: pd.DataFrame, draws: pd.DataFrame, pool: dict, resamples: int
) -> dict[str, Path]:
    """``power.csv``, the power-curve figure (PDF + PNG) and ``power.md`` in ``out``."""

    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / POWER_FILE}
    atomic_write_with(paths["csv"], lambda tmp: table.to_csv(tmp, index=False), replace=True)
    if len(table):
        paths["figure"] = power_figure(table, out / "power.png")
    shares = not_run_shares(draws)
    lines = [
        "# In-silico power analysis",
        "",
        f"Pool: {pool['participants']} synthetic participants ({pool['per_arm']}) simulated through the "
        f"session path, `{pool['folder']}`. {resamples} cohorts drawn per size n (participants per arm; "
        "without replacement while the arm has n participants, with replacement beyond). Power = share of "
        "cohorts with p_adj < 0.05 for the planned tests of `coadapt analyze` (stats.csv); a cohort in "
        "which a test could not run counts as not significant. CIs: Clopper–Pearson 95 %.",
        "",
        f"**Caveat.** {CAVEAT}",
        "",
        *(f"- **Warning:** {w}" for w in pool.get("warnings", [])),
        "",
    ]
    if "figure" in paths:
        lines += ["![power curves](power.png)", "", "(Vector version: [power.pdf](power.pdf).)", ""]
    else:
        lines += ["No power figure: no test could be set up on this pool.", ""]
    merged = table.merge(shares, on=["n", "outcome"], how="left")
    lines += ["| n | outcome | test | power | 95 % CI | not run |", "| --- | --- | --- | --- | --- | --- |"]
    for r in merged.itertuples(index=False):
        lines.append(
            f"| {r.n} | {r.outcome} | {r.test} | {r.power:.2f} | {r.ci_low:.2f}–{r.ci_high:.2f} | "
            f"{100 * r.not_run_share:.0f} % |"
        )
    paths["report"] = out / POWER_REPORT
    atomic_write_text(paths["report"], "\n".join(lines) + "\n", replace=True)
    return paths
