"""In-silico power of the planned tests: cohorts drawn from independent pools of simulated participants.

The simulated participants are split into ``pools`` disjoint pools (:func:`split_pools`: each arm's
participants in a seeded random order, dealt into equal parts), so that the spread of the power between
pools shows how much the estimate owes to the one set of participants it was made from. In each pool
and for each cohort size ``n`` (participants per condition) the cohorts are:

* ``resampled``: where every arm of the pool holds at least :data:`POOL_FACTOR` x ``n`` participants,
  ``resamples`` cohorts of ``n`` per arm, each drawn without replacement from the pool (two cohorts may
  share participants, but a pool ten times the cohort keeps that overlap small);
* ``fresh``: otherwise, the pool's participants dealt into disjoint cohorts of ``n`` per arm (at most
  ``resamples`` of them): no participant is in two cohorts, so each cohort is as if simulated anew, and
  there are only as many cohorts as the pool holds.

Every planned test of :mod:`coadapt_study.analysis.inference` runs on each cohort. A test's power in a
pool is the share of its cohorts in which it rejected at ``p_adj < alpha`` (a cohort in which the test
could not run counts as not rejected). ``power.csv`` (:data:`POWER_COLUMNS`) gives, per (n, outcome), the
power over all cohorts of all pools with its Clopper-Pearson 95 % CI (``scipy.stats.binomtest``), which
holds the resampling error only, and the spread between the pools (``pool_power_min``, ``_max``,
``_sd``), which holds the pool's own variability; ``reported`` and ``pool_spread`` are the same numbers
as text, to two decimals (``0.68 [0.55, 0.79]``, ``0.60–0.75``), for the docs' rendered tables;
``power_pools.csv`` has each pool's power.

``source`` says where an outcome's difference between the conditions comes from: ``simulation`` for the
outcomes the simulated sessions produce (test success, episodes to success, dominance), and
``persona_model`` for the Likert items, whose answers the persona model writes from its own rules
(:mod:`coadapt_study.human.synthetic.answers`): their power is a property of that model, not of a
simulated effect. Every number here is a property of the synthetic participant model, not of people.
``rule`` names the importance rule of the pool's protocol (``learning.coadaptive.importance``) the
sessions trained with.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from coadapt_study.analysis.figures import power_figure
from coadapt_study.analysis.inference import ALPHA, ARMS, planned_tests
from coadapt_study.errors import AnalysisError
from coadapt_study.recording.atomic import atomic_write_text, atomic_write_with

POWER_COLUMNS = [
    "n",
    "outcome",
    "test",
    "source",
    "draw",
    "cohorts",
    "power",
    "ci_low",
    "ci_high",
    "pools",
    "pool_power_min",
    "pool_power_max",
    "pool_power_sd",
    "rule",
    "reported",
    "pool_spread",
]
POOLS_COLUMNS = ["pool", "pool_size", "n", "outcome", "test", "source", "draw", "cohorts", "hits", "power"]
POWER_FILE, POOLS_FILE = "power.csv", "power_pools.csv"
#: A pool must hold this many times the cohort size per arm for cohorts to be resampled from it.
POOL_FACTOR = 10
RESAMPLED, FRESH = "resampled", "fresh"
SIMULATION, PERSONA_MODEL = "simulation", "persona_model"
#: Where each planned test's difference between the conditions comes from (module docstring).
SOURCES = {
    "success_rate": SIMULATION,
    "episodes_to_success": SIMULATION,
    "dominance": SIMULATION,
    "likert": PERSONA_MODEL,
}

#: Stable names of the planned tests in power.csv (the stats.csv ``test`` text varies with the data).
TEST_NAMES = {
    "success_rate": "Fisher's exact test",
    "episodes_to_first_success": "Mann-Whitney U",
    "episodes_to_sustained_success": "Mann-Whitney U",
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
    pool: int = 0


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

    @property
    def smallest(self) -> int:
        """Participants in the pool's smallest arm (0 when an arm is empty)."""
        return min((ids.size for ids in self.ids.values()), default=0)

    def draw(self, n: int, rng: np.random.Generator) -> pd.DataFrame:
        """``n`` participants per arm (without replacement while the arm has ``n``, with replacement
        beyond), relabelled so duplicates stay distinct."""
        return self._cohort(
            {arm: rng.choice(ids, size=n, replace=n > ids.size) for arm, ids in self.ids.items() if ids.size}
        )

    def fresh_cohorts(self, n: int, limit: int, rng: np.random.Generator) -> list[pd.DataFrame]:
        """Up to ``limit`` disjoint cohorts of ``n`` per arm: each arm's participants in a random order,
        dealt into consecutive groups of ``n``; as many cohorts as the smallest arm fills."""
        order = {arm: rng.permutation(ids) for arm, ids in self.ids.items()}
        count = min(self.smallest // n, limit)
        return [
            self._cohort({arm: ids[k * n : (k + 1) * n] for arm, ids in order.items()}) for k in range(count)
        ]

    def _cohort(self, chosen: dict[str, np.ndarray]) -> pd.DataFrame:
        idx, labels = [], []
        for arm in ARMS:
            for k, pid in enumerate(chosen.get(arm, ())):
                rows = self.rows[pid]
                idx.append(rows)
                labels.append(np.full(rows.size, f"{pid}#{arm[:3]}{k}", dtype=object))
        if not idx:
            return self.measures.iloc[0:0]
        cohort = self.measures.iloc[np.concatenate(idx)].copy()
        cohort["participant"] = np.concatenate(labels)
        return cohort


def split_pools(measures: pd.DataFrame, pools: int, seed: int = 0) -> list[pd.DataFrame]:
    """``pools`` disjoint pools of equal size per arm: each arm's participants in a random order (seeded
    by ``seed``), dealt into ``pools`` consecutive parts; the remainder of an uneven split is left out."""
    if pools < 1:
        raise AnalysisError(f"the number of pools must be >= 1, got {pools}")
    rng = np.random.default_rng([seed, pools])
    parts: list[list[np.ndarray]] = [[] for _ in range(pools)]
    for arm in ARMS:
        ids = np.array(sorted(measures.loc[measures["arm"] == arm, "participant"].unique()))
        ids = rng.permutation(ids)
        size = ids.size // pools
        for k in range(pools):
            parts[k].append(ids[k * size : (k + 1) * size])
    return [measures[measures["participant"].isin(np.concatenate(p))].reset_index(drop=True) for p in parts]


def draw_kind(n: int, pool_size: int) -> str:
    """``resampled`` where the pool's smallest arm holds :data:`POOL_FACTOR` x ``n``, else ``fresh``."""
    return RESAMPLED if pool_size >= POOL_FACTOR * n else FRESH


def draw_cohort(measures: pd.DataFrame, n: int, rng: np.random.Generator) -> pd.DataFrame:
    """``n`` participants per arm of ``measures`` (see :class:`Pool`)."""
    return Pool(measures).draw(n, rng)


DRAW_COLUMNS = ["pool", "pool_size", "n", "kind", "draw", "family", "outcome", "ran", "hit"]


def _run_job(job: PowerJob) -> pd.DataFrame:
    """Every planned test in each cohort of one pool and cohort size: :data:`DRAW_COLUMNS`."""
    rng = np.random.default_rng([job.seed, job.n, job.pool])
    pool = Pool(job.measures)
    kind = draw_kind(job.n, pool.smallest)
    if kind == RESAMPLED:
        cohorts = [pool.draw(job.n, rng) for _ in range(job.resamples)]
    else:
        cohorts = pool.fresh_cohorts(job.n, job.resamples, rng)
    rows = []
    for draw, cohort in enumerate(cohorts):
        frame = planned_tests(cohort, list(job.tasks), list(job.likert_items), bootstrap=False)
        for r in frame.itertuples(index=False):
            ran = bool(np.isfinite(r.p_adj))
            rows.append(
                (
                    job.pool,
                    pool.smallest,
                    job.n,
                    kind,
                    draw,
                    r.family,
                    r.outcome,
                    ran,
                    ran and r.p_adj < ALPHA,
                )
            )
    return pd.DataFrame(rows, columns=DRAW_COLUMNS)


def simulate_power(
    measures: pd.DataFrame,
    ns: Sequence[int],
    resamples: int,
    tasks: Sequence[int],
    likert_items: Sequence[tuple[str, str]],
    *,
    seed: int = 0,
    workers: int = 1,
    pools: int = 1,
    rule: str = "",
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(power table with :data:`POWER_COLUMNS`, per-cohort hits with :data:`DRAW_COLUMNS`) for each
    cohort size in ``ns``, from ``pools`` disjoint pools of ``measures`` (:func:`split_pools`)."""
    parts_of = split_pools(measures, pools, seed)
    smallest = min(Pool(part).smallest for part in parts_of)
    if ns and smallest < max(ns):
        raise AnalysisError(
            f"cohorts of {max(ns)} per arm: the {pools} pool(s) hold {smallest} participants in their "
            "smallest arm; simulate more participants or use fewer pools"
        )
    jobs = [
        PowerJob(part, int(n), int(resamples), tuple(tasks), tuple(likert_items), seed, k)
        for k, part in enumerate(parts_of)
        for n in ns
    ]
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            parts = list(pool.map(_run_job, jobs))
    else:
        parts = [_run_job(j) for j in jobs]
    draws = pd.concat(parts, ignore_index=True)
    return power_table(draws, rule), draws


def pool_power(draws: pd.DataFrame) -> pd.DataFrame:
    """Each pool's power per (n, outcome): ``power_pools.csv`` (:data:`POOLS_COLUMNS`)."""
    rows = []
    keys = ["pool", "pool_size", "n", "kind", "family", "outcome"]
    for (pool, size, n, kind, family, outcome), g in draws.groupby(keys, sort=False):
        cohorts, hits = int(g["draw"].nunique()), int(g["hit"].sum())
        test, source = TEST_NAMES.get(str(family), str(family)), SOURCES.get(str(family), SIMULATION)
        rows.append(
            {
                "pool": int(pool),
                "pool_size": int(size),
                "n": int(n),
                "outcome": outcome,
                "test": test,
                "source": source,
                "draw": kind,
                "cohorts": cohorts,
                "hits": hits,
                "power": hits / cohorts,
            }
        )
    return pd.DataFrame(rows, columns=POOLS_COLUMNS)


def power_table(draws: pd.DataFrame, rule: str = "") -> pd.DataFrame:
    """Per (n, outcome): the share of all cohorts with p_adj < alpha and its Clopper-Pearson 95 % CI, and
    the spread of that share between the pools (module docstring)."""
    per_pool = pool_power(draws)
    rows = []
    for (n, outcome), g in per_pool.groupby(["n", "outcome"], sort=False):
        cohorts, hits = int(g["cohorts"].sum()), int(g["hits"].sum())
        ci = stats.binomtest(hits, cohorts).proportion_ci(confidence_level=0.95, method="exact")
        kinds = sorted(set(g["draw"]))
        rows.append(
            {
                "n": int(n),
                "outcome": outcome,
                "test": g["test"].iloc[0],
                "source": g["source"].iloc[0],
                "draw": "+".join(kinds),
                "cohorts": cohorts,
                "power": hits / cohorts,
                "ci_low": float(ci.low),
                "ci_high": float(ci.high),
                "pools": int(g["pool"].nunique()),
                "pool_power_min": float(g["power"].min()),
                "pool_power_max": float(g["power"].max()),
                "pool_power_sd": float(g["power"].std(ddof=1)) if len(g) > 1 else math.nan,
                "rule": rule,
                "reported": f"{hits / cohorts:.2f} [{ci.low:.2f}, {ci.high:.2f}]",
                "pool_spread": f"{g['power'].min():.2f}–{g['power'].max():.2f}",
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


def draw_notes(table: pd.DataFrame) -> list[str]:
    """Per cohort size whose cohorts are fresh (the pools hold fewer than :data:`POOL_FACTOR` x n per arm):
    how few cohorts its power rests on."""
    out = []
    for n, g in table.groupby("n", sort=True):
        if FRESH in "+".join(g["draw"]):
            cohorts = int(g["cohorts"].max())
            out.append(
                f"n = {n}: the pools hold fewer than {POOL_FACTOR} x {n} participants per arm, so its "
                f"cohorts are fresh (disjoint participants), {cohorts} in all; its power rests on those few."
            )
    return out


def _spread(r) -> str:
    if r.pools < 2:
        return "one pool"
    return f"{r.pool_spread} (SD {r.pool_power_sd:.2f})"


def write_power_outputs(
    out: Path, table: pd.DataFrame, draws: pd.DataFrame, pool: dict, resamples: int
) -> dict[str, Path]:
    """``power.csv``, ``power_pools.csv``, the power-curve figure (PDF + PNG) and ``power.md`` in ``out``."""

    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / POWER_FILE, "pools": out / POOLS_FILE}
    atomic_write_with(paths["csv"], lambda tmp: table.to_csv(tmp, index=False), replace=True)
    pools = pool_power(draws)
    atomic_write_with(paths["pools"], lambda tmp: pools.to_csv(tmp, index=False), replace=True)
    if len(table):
        paths["figure"] = power_figure(table, out / "power.png")
    shares = not_run_shares(draws)
    pools = int(draws["pool"].nunique()) if len(draws) else 0
    lines = [
        "# In-silico power analysis",
        "",
        f"Participants: {pool['participants']} synthetic participants ({pool['per_arm']}) simulated through "
        f"the session path, `{pool['folder']}`, split into {pools} disjoint pool(s) of "
        f"{pool.get('pool_size', '?')} per arm. Per pool and cohort size n (participants per arm): "
        f"{resamples} cohorts resampled where the pool holds at least {POOL_FACTOR} x n per arm, else the "
        "pool dealt into disjoint (fresh) cohorts. Power = share of cohorts with p_adj < 0.05 for the "
        "planned tests of `coadapt analyze` (stats.csv); a cohort in which a test could not run counts as "
        "not significant. CI: Clopper–Pearson 95 % over all cohorts (resampling error only); 'between "
        "pools': the range and SD of the pools' powers (the pool's own variability; `power_pools.csv`).",
        "",
        f"Importance rule of the sessions (`learning.coadaptive.importance`): `{pool.get('rule', '?')}`; "
        "episodes to success as `coadapt analyze` defines it (`coadapt_study.learning.success`).",
        "",
        f"**Caveat.** {CAVEAT} The rows with source `{PERSONA_MODEL}` (the Likert items) are a property "
        "of the persona model's answer rules, not of a simulated effect: see docs/power.md.",
        "",
        *(f"- **Note:** {w}" for w in [*pool.get("warnings", []), *draw_notes(table)]),
        "",
    ]
    if "figure" in paths:
        lines += ["![power curves](power.png)", "", "(Vector version: [power.pdf](power.pdf).)", ""]
    else:
        lines += ["No power figure: no test could be set up on this pool.", ""]
    merged = table.merge(shares, on=["n", "outcome"], how="left")
    lines += [
        "| n | outcome | test | source | cohorts | power | 95 % CI | between pools | not run |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in merged.itertuples(index=False):
        lines.append(
            f"| {r.n} | {r.outcome} | {r.test} | {r.source} | {r.cohorts} ({r.draw}) | {r.power:.2f} | "
            f"{r.ci_low:.2f}–{r.ci_high:.2f} | {_spread(r)} | {100 * r.not_run_share:.0f} % |"
        )
    paths["report"] = out / POWER_REPORT
    atomic_write_text(paths["report"], "\n".join(lines) + "\n", replace=True)
    return paths
