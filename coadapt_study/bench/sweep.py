"""``coadapt bench sweep``: the projected wall time of the two shipped sweep maps on this machine.

The maps of ``docs/sweeps.md`` (:data:`SHIPPED_MAPS`): ``regime.human_share`` and
``learning.ppo.log_std_init``, each over the arms of the shipped maps (``shipped_maps`` in
:mod:`coadapt_study.arms`), Tasks 1 and 2, 10 paired units per cell, a cap of 200 episodes. A cell's cost
is its arm runs' episodes and test episodes at this machine's measured costs (``bench_train``: CPU
seconds of a training and of a test episode per task, one torch thread as the jobs run). At the cap every
run is costed as running to it (an upper bound: a run stops at its first successful test); with
``from_dirs`` (finished ``compare`` or ``sweep`` folders) each (arm, task) is costed at the mean episodes
and tests its finished runs there took. The wall time divides the total by the workers;
``cells_per_hour`` is for ``workers`` local workers; ``ray_workers_for_15_min`` is the number of one-CPU
Ray workers that bring both maps under 15 minutes (the total CPU time over 15 min, and at least enough
that the longest single run fits: a run cannot be split).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from coadapt_study.arms import SHIPPED_MAP_ARMS
from coadapt_study.bench.train import bench_train
from coadapt_study.errors import AnalysisError
from coadapt_study.ppo.evaluation import count_test_episodes
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.records import ARM_OUTCOME_FILE
from coadapt_study.simulate.comparison.run import ArmOutcome, load_arm_outcome

#: The shipped maps: (grid key, values); every map runs :data:`MAP_ARMS` on :data:`MAP_TASKS`.
SHIPPED_MAPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("regime.human_share", ("0.3", "0.5", "0.8")),
    ("learning.ppo.log_std_init", ("-1", "0")),
)
MAP_ARMS = SHIPPED_MAP_ARMS
MAP_TASKS = (1, 2)
MAP_UNITS, MAP_CAP = 10, 200


def finished_runs(folders: Sequence[Path]) -> list[ArmOutcome]:
    """The finished arm runs under ``folders`` (``arms/*/outcome.json`` of compare folders and of a sweep's
    cells; set-aside ``.incomplete-*`` runs have no outcome)."""
    runs = []
    for folder in folders:
        for path in sorted(Path(folder).rglob(ARM_OUTCOME_FILE)):
            outcome = load_arm_outcome(path.parent)
            if outcome is not None:
                runs.append(outcome)
    if not runs:
        shown = ", ".join(str(f) for f in folders)
        raise AnalysisError(
            f"{shown}: no finished arm run (no arms/*/{ARM_OUTCOME_FILE}); run compare or sweep"
        )
    return runs


def bench_sweep(
    protocol_path: Path | None = None, workers: int = 2, from_dirs: Sequence[Path] = (), episodes: int = 5
) -> dict[str, Any]:
    """Time a training and a test episode per task and project the shipped maps (module docstring)."""
    protocol = ProtocolSource.of(protocol_path).load()
    timed = {t: bench_train(protocol, t, episodes=episodes) for t in MAP_TASKS}
    ev = protocol.learning.evaluation

    def cost_min(task: int, episodes_run: float, tests: float) -> float:
        t = timed[task]
        return (episodes_run * t["episode_cpu_s_median"] + tests * t["test_episode_cpu_s"]) / 60.0

    at_cap = cost_min(1, MAP_CAP, count_test_episodes(MAP_CAP, ev)) + cost_min(
        2, MAP_CAP, count_test_episodes(MAP_CAP, ev)
    )
    cell_at_cap = len(MAP_ARMS) * MAP_UNITS * at_cap  # CPU-min of one cell, every run to its cap
    cell = cell_at_cap
    longest = max(cost_min(t, MAP_CAP, count_test_episodes(MAP_CAP, ev)) for t in MAP_TASKS)
    measured: dict[str, Any] = {"from": [str(f) for f in from_dirs]}
    if from_dirs:
        runs = finished_runs(from_dirs)
        groups: dict[tuple[str, int], list[float]] = {}
        for o in runs:
            if o.arm in MAP_ARMS and o.task in MAP_TASKS:
                groups.setdefault((o.arm, o.task), []).append(cost_min(o.task, o.episodes_run, len(o.tests)))
        missing = [f"{a} T{t}" for a in MAP_ARMS for t in MAP_TASKS if (a, t) not in groups]
        cell = sum(
            MAP_UNITS * (statistics.fmean(groups[(a, t)]) if (a, t) in groups else at_cap / len(MAP_TASKS))
            for a in MAP_ARMS
            for t in MAP_TASKS
        )
        measured |= {"runs_from": len(runs), "groups_at_cap": missing}
    cells = sum(len(values) for _, values in SHIPPED_MAPS)
    total_cpu = cells * cell
    return {
        "maps": [{"grid": key, "values": list(values)} for key, values in SHIPPED_MAPS],
        "arms": list(MAP_ARMS),
        "tasks": list(MAP_TASKS),
        "units": MAP_UNITS,
        "cap": MAP_CAP,
        "cells": cells,
        "episode_cpu_s": {str(t): timed[t]["episode_cpu_s_median"] for t in MAP_TASKS},
        "test_episode_cpu_s": {str(t): timed[t]["test_episode_cpu_s"] for t in MAP_TASKS},
        "cell_cpu_min": round(cell, 2),
        "cell_cpu_min_at_cap": round(cell_at_cap, 2),
        "workers": workers,
        "projected_min": round(total_cpu / workers, 1),
        "projected_min_at_cap": round(cells * cell_at_cap / workers, 1),
        "cells_per_hour": round(60.0 / (cell / workers), 2),
        "ray_workers_for_15_min": max(math.ceil(total_cpu / 15.0), 1) if longest <= 15.0 else None,
        "longest_run_cpu_min_at_cap": round(longest, 2),
    } | measured
