"""``coadapt bench analyze``: time :func:`~coadapt_study.analysis.api.analyze` on a synthetic cohort.

The cohort is written as real files by the recorder, built from the shipped protocol (see
:mod:`coadapt_study.testing.fake_cohort`), into a temporary folder that is removed afterwards: on a RAM
disk when there is one, because the recorder fsyncs every appended line (milliseconds each on a disk,
nothing on tmpfs) and only the analysis is timed.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from coadapt_study.analysis.api import analyze
from coadapt_study.testing.fake_cohort import generate_cohort

REPEATS = 3
#: Scratch space for the generated cohort when it exists and is writable (Linux's tmpfs).
RAM_DISK = Path("/dev/shm")


def scratch_dir() -> str | None:
    """The RAM disk, or None (the system's temporary folder)."""
    return str(RAM_DISK) if RAM_DISK.is_dir() and os.access(RAM_DISK, os.W_OK) else None


def bench_analyze(participants: int = 10, tasks: int = 3, episodes: int = 50, seed: int = 0) -> dict:
    """Median wall time (s) of ``analyze`` over REPEATS runs on a cohort of the given size."""

    with tempfile.TemporaryDirectory(prefix="coadapt-bench-", dir=scratch_dir()) as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        cohort = generate_cohort(
            root, participants=participants, tasks=tasks, episodes=episodes, seed=seed, end_early=False
        )
        generate_s = time.perf_counter() - t0
        times = []
        for i in range(REPEATS):
            t0 = time.perf_counter()
            result = analyze(cohort.data, cohort.baseline, root / f"analysis{i}")
            times.append(time.perf_counter() - t0)
        return {
            "seconds": statistics.median(times),
            "runs": [round(t, 4) for t in times],
            "participants": participants,
            "tasks": tasks,
            "episodes_per_task": episodes,
            "files": cohort.files,
            "figures": len(result.figures),
            "issues": len(result.issues),
            "generate_seconds": round(generate_s, 3),
        }
