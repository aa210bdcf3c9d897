"""``coadapt bench export``: the Minari export's speed and size on a 10-participant synthetic cohort.

The cohort is written by the real recorder (:mod:`coadapt_study.testing.fake_cohort`) with the shipped
protocol's block limits and episode lengths, into a temporary folder (on the RAM disk when there is one,
see :func:`~coadapt_study.bench.analyze.scratch_dir`); only :func:`export_minari` is timed.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from coadapt_study.bench.analyze import scratch_dir
from coadapt_study.export.minari_dataset import export_minari
from coadapt_study.testing.fake_cohort import generate_cohort


def bench_export(
    participants: int = 10,
    tasks: int = 3,
    phases: tuple[str, ...] = ("human",),
    seed: int = 0,
    *,
    episodes: int | None = None,
    steps: int | None = None,
) -> dict:
    """Export episodes/s and steps/s, and the datasets' size on disk beside the recorded steps files'.
    ``episodes`` and ``steps`` (human episodes per task, ticks per episode) default to the protocol's."""
    with tempfile.TemporaryDirectory(prefix="coadapt-bench-", dir=scratch_dir()) as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        cohort = generate_cohort(
            root,
            participants=participants,
            tasks=tasks,
            episodes=episodes,
            seed=seed,
            steps=steps,
            end_early=False,
            retrain=False,
            baseline_seeds=0,
        )
        generate_s = time.perf_counter() - t0
        result = export_minari(cohort.data, root / "datasets", phases=phases)
        ticks = sum(d.steps for d in result.datasets)
        recorded = sum(
            p.stat().st_size
            for phase in phases
            for p in cohort.data.glob(f"*/steps/task*_{phase}_ep*.parquet")
        )
        return {
            "participants": participants,
            "tasks": tasks,
            "phases": list(phases),
            "datasets": len(result.datasets),
            "episodes": result.episodes,
            "steps": ticks,
            "seconds": round(result.seconds, 3),
            "episodes_per_s": round(result.episodes / result.seconds, 1),
            "steps_per_s": round(ticks / result.seconds),
            "dataset_mb": round(result.bytes_on_disk / 1e6, 2),
            "bytes_per_step": round(result.bytes_on_disk / ticks, 1),
            "recorded_steps_mb": round(recorded / 1e6, 2),
            "generate_seconds": round(generate_s, 2),
        }
