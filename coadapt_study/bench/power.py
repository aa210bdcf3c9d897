"""``coadapt bench power``: minutes to simulate a power-analysis pool of 40 participants per condition.

Simulates a pool of one participant per condition (the real session path,
:mod:`coadapt_study.simulate.cohort.pool`) in this process, one after the other, in a temporary folder, and
projects the wall time of a pool of 40 per condition on ``workers`` worker processes (jobs are independent and
single-threaded). The cost of the resampling itself is measured on the same small pool (cohorts of 10 per
condition drawn with replacement) and reported per 1000 cohorts.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from coadapt_study.analysis.inference import planned_tests
from coadapt_study.analysis.power import Pool
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.simulate.cohort.pool import simulate_pool
from coadapt_study.simulate.cohort.power import pool_measures

POOL_TARGET = 40  # participants per condition of the projected pool
GOAL_MIN = 30.0


def bench_power(protocol_path: Path | None = None, workers: int = 2, resamples: int = 20) -> dict[str, Any]:
    """Time one participant per condition and project a 40-per-condition pool."""

    with tempfile.TemporaryDirectory(prefix="coadapt-bench-power-") as tmp:
        result = simulate_pool(1, Path(tmp), protocol=ProtocolSource.of(protocol_path), workers=1)
        if result.failed:
            raise RuntimeError(f"benchmark participant failed: {result.failed[0].error}")
        per_participant_min = result.seconds / 60.0 / result.participants
        conditions = result.participants
        measures, tasks, items = pool_measures(result.data)
        pool, rng = Pool(measures), np.random.default_rng(0)
        t0 = time.perf_counter()
        for _ in range(resamples):  # the work of one resampled cohort in coadapt power
            planned_tests(pool.draw(10, rng), tasks, items, bootstrap=False)
        resample_s = (time.perf_counter() - t0) / resamples
    projected = POOL_TARGET * conditions * per_participant_min / max(workers, 1)
    return {
        "participant_minutes": round(per_participant_min, 5),  # enough digits to recompute the projection
        "conditions": conditions,
        "workers": workers,
        "projected_min_pool40": round(projected, 2),
        "goal_min": GOAL_MIN,
        "met": projected <= GOAL_MIN,
        "resample_s_per_1000_cohorts_n10": round(1000 * resample_s, 1),
    }
