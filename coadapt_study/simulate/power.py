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
from coadapt_study.analysis.power import pool_sizes, simulate_power, size_warnings, write_power_outputs
from coadapt_study.errors import CoadaptError
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.simulate.pool import PoolResult, simulate_pool


class PowerError(CoadaptError):
    """The power analysis cannot run (bad cohort sizes, a pool without usable participants)."""


@dataclass(frozen=True, slots=True)
class PowerResult:
    """The pool used and the files written."""

    pool: PoolResult
    table: pd.DataFrame
    paths: dict[str, Path]
    pool_sizes: dict[str, int]
    warnings: list[str]  # cohort sizes whose power is not an estimate (see analysis.power.size_warnings)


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
) -> PowerResult:
    """The whole power analysis; writes ``power.csv``, ``power.png``/``.pdf`` and ``power.md`` in ``out``."""

    if not ns or any(n < 2 for n in ns):
        raise PowerError(f"--n: cohort sizes must be integers >= 2, got {ns}")
    if resamples < 1:
        raise PowerError(f"--resamples must be >= 1, got {resamples}")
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
    table, draws = simulate_power(measures, ns, resamples, tasks, items, seed=seed, workers=workers)
    info = {
        "participants": result.participants,
        "per_arm": ", ".join(f"{k}: {v}" for k, v in sizes.items()),
        "folder": result.folder,
        "warnings": size_warnings(ns, sizes),
    }
    paths = write_power_outputs(out, table, draws, info, resamples)
    return PowerResult(result, table, paths, sizes, info["warnings"])
