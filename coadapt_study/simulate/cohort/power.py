"""``coadapt power``: simulate (or reuse) a pool of synthetic participants, then resample cohorts of each
size and apply the planned tests (see :mod:`coadapt_study.analysis.power`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from coadapt_study.analysis.dominance import dominance_table
from coadapt_study.analysis.inference import arm_of_conditions, participant_measures
from coadapt_study.analysis.likert import likert_answers
from coadapt_study.analysis.loading import load_study
from coadapt_study.analysis.outcomes import outcomes_table
from coadapt_study.analysis.power import POOL_FACTOR, pool_sizes, simulate_power, write_power_outputs
from coadapt_study.errors import CoadaptError
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.simulate.cohort.pool import PoolResult, simulate_pool


class PowerError(CoadaptError):
    """The power analysis cannot run (bad cohort sizes, a pool without usable participants)."""


@dataclass(frozen=True, slots=True)
class PowerResult:
    """The pool used and the files written."""

    pool: PoolResult
    table: pd.DataFrame
    paths: dict[str, Path]
    pool_sizes: dict[str, int]
    warnings: list[str]  # what the power rests on where it is thin (participants left out of the pools)


def pool_measures(data: Path) -> tuple[pd.DataFrame, list[int], list[tuple[str, str]]]:
    """The planned tests' inputs from a participants folder: measures, tasks, Likert (id, text)."""

    study = load_study(data, None, check_step_schemas=False)
    outcomes = outcomes_table(study)
    arm_of = arm_of_conditions({c: info.vibrotactile for c, info in study.conditions.items()})
    measures = participant_measures(
        outcomes, dominance_table(study.episodes), likert_answers(study.post_answers, study.items), arm_of
    )
    tasks = sorted({int(t) for t in outcomes["task"]})
    items = [(i.id, i.text) for i in study.items if i.type == "likert"]
    return measures, tasks, items


def run_power(
    pool: int,
    ns: list[int],
    resamples: int,
    out: Path,
    *,
    protocol: ProtocolSource | None = None,
    seed: int = 0,
    workers: int = 1,
    ray: str | None = None,
    progress: bool = False,
    pools: int = 2,
) -> PowerResult:
    """The whole power analysis; writes ``power.csv``, ``power_pools.csv``, ``power.png``/``.pdf`` and
    ``power.md`` in ``out``.

    The ``pool`` participants per condition are split into ``pools`` disjoint pools of ``pool // pools``
    (:func:`coadapt_study.analysis.power.split_pools`); each cohort size must fit in one of them. Where a
    pool holds fewer than :data:`~coadapt_study.analysis.power.POOL_FACTOR` x n per condition, its cohorts
    of n are fresh (disjoint) instead of resampled.
    """

    if not ns or any(n < 2 for n in ns):
        raise PowerError(f"--n: cohort sizes must be integers >= 2, got {ns}")
    if resamples < 1:
        raise PowerError(f"--resamples must be >= 1, got {resamples}")
    if pools < 1:
        raise PowerError(f"--pools must be >= 1, got {pools}")
    per_pool, largest = pool // pools, max(ns)
    if per_pool < largest:
        raise PowerError(
            f"--n {largest}: --pool {pool} split into --pools {pools} leaves {per_pool} per condition in a "
            f"pool, fewer than the cohort; use --pool {pools * largest} or more "
            f"({pools * POOL_FACTOR * largest} for resampled cohorts)"
        )
    out = Path(out)
    result = simulate_pool(
        pool, out, protocol=protocol, seed=seed, workers=workers, ray=ray, progress=progress
    )
    if result.failed:
        names = ", ".join(f"{r.name} ({r.error})" for r in result.failed[:3])
        raise PowerError(f"{len(result.failed)} pool participant(s) failed: {names}; run again to resume")
    measures, tasks, items = pool_measures(result.data)
    sizes = pool_sizes(measures)
    if not tasks or min(sizes.values()) == 0:
        raise PowerError(f"{result.data}: the pool has no usable participants in both arms ({sizes})")
    warnings = []
    if min(sizes.values()) // pools < max(ns):
        raise PowerError(
            f"{result.data}: the pool has {sizes} usable participants; {pools} pools of them cannot hold "
            f"cohorts of {max(ns)}"
        )
    if max(sizes.values()) % pools or min(sizes.values()) != max(sizes.values()):
        warnings.append(
            f"the arms hold {sizes} participants; each pool takes {min(sizes.values()) // pools} of the "
            "smallest arm's share and the rest are left out"
        )
    rule = load_protocol(result.protocol).learning.coadaptive.importance
    table, draws = simulate_power(
        measures, ns, resamples, tasks, items, seed=seed, workers=workers, pools=pools, rule=rule
    )
    info = {
        "participants": result.participants,
        "per_arm": ", ".join(f"{k}: {v}" for k, v in sizes.items()),
        "folder": result.folder,
        "pool_size": min(sizes.values()) // pools,
        "rule": rule,
        "warnings": warnings,
    }
    paths = write_power_outputs(out, table, draws, info, resamples)
    return PowerResult(result, table, paths, sizes, info["warnings"])
