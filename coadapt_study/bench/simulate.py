"""``coadapt bench simulate``: minutes per synthetic participant and the projected 10-participant cohort.

Runs a small cohort (participants only, all regular tasks) in this process, one after the other, and
times each participant. The baselines are projected from a short timed training run per task
(``bench_train``) times the protocol's episodes and seeds; Task 3 (two selected participants) and
the retraining plans are projected from the measured per-episode costs, and so are the ablation arms
(``arms``: 10 participants for the participant arms, the protocol's seeds for the others, each at its
episode cap with the protocol's test schedule: an upper bound, since an arm stops at its first
successful test). The projection divides the total CPU time by the worker count (jobs are independent
and each uses one thread).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from coadapt_study.bench.train import bench_train
from coadapt_study.learning.evaluation import count_test_episodes
from coadapt_study.protocol.loader import default_protocol_path, load_protocol
from coadapt_study.simulate.arms import ARMS, PARTICIPANT_ARMS
from coadapt_study.simulate.jobs import ParticipantJob, run_job
from coadapt_study.simulate.runner import Simulation, SimulationOptions, participant_id


def bench_simulate(cohort: int = 2, protocol_path: Path | None = None, workers: int = 2) -> dict[str, Any]:
    """Time ``cohort`` participants and project a 10-participant cohort with its baselines."""
    path = Path(protocol_path or default_protocol_path()).resolve()
    proto = load_protocol(path)
    with tempfile.TemporaryDirectory() as tmp:
        sim = Simulation(SimulationOptions(cohort=cohort, protocol_path=path, out=Path(tmp), progress=False))
        sim.data.mkdir(parents=True)
        sim._assign_conditions()
        minutes = []
        for d in sim.draws:
            job: ParticipantJob = sim._pjob(participant_id(d.index))
            t0 = time.perf_counter()
            r = run_job(job)
            if not r.ok:
                raise RuntimeError(f"benchmark participant failed: {r.error}")
            minutes.append((time.perf_counter() - t0) / 60.0)
    timed = {t: bench_train(proto, t, episodes=5) for t in (1, 2, 3)}
    per_episode = {t: r["episode_s_median"] for t, r in timed.items()}
    test_s = {t: r["test_episode_s"] for t, r in timed.items()}  # measured, not estimated
    base = proto.learning.baseline
    ev = proto.learning.evaluation

    def run_min(task: int, episodes: int) -> float:  # one autonomous run on the protocol's test schedule
        return (episodes * per_episode[task] + count_test_episodes(episodes, ev) * test_s[task]) / 60.0

    baseline_min = sum(len(base.seeds) * run_min(t, base.episodes[t]) for t in (1, 2, 3))
    study = proto.study
    task3 = next((b for b in study.blocks if b.selected_only), None) if study else None
    task3_min = 0.0 if task3 is None else 2 * task3.max_episodes * per_episode[task3.task] / 60.0
    retrain_min = 0.0
    for plan in study.retrain if study else []:
        n = 2 if plan.select == "all" else 1
        retrain_min += n * run_min(plan.task, plan.episodes)
    # the ablation arms at their cap (an arm stops at its first successful test: an upper bound)
    arm_tasks = sorted({b.task for b in study.blocks if not b.selected_only}) if study else []
    arms_min = 0.0
    for arm in ARMS:
        units = 10 if arm in PARTICIPANT_ARMS else len(base.seeds)
        arms_min += sum(units * run_min(t, base.episodes[t]) for t in arm_tasks)
    participant_min = statistics.median(minutes)
    total_cpu = 10 * participant_min + baseline_min + task3_min + retrain_min + arms_min
    return {
        "cohort": cohort,
        "participant_minutes": round(participant_min, 3),
        "participant_minutes_all": [round(m, 3) for m in minutes],
        "baseline_cpu_minutes": round(baseline_min, 2),
        "task3_and_retrain_cpu_minutes": round(task3_min + retrain_min, 2),
        "arms": list(ARMS),
        "arms_cpu_minutes_at_cap": round(arms_min, 2),
        "baseline_seeds": len(base.seeds),
        "workers": workers,
        "projected_min_10": round(total_cpu / max(workers, 1), 2),
        "projected_min_10_without_arms": round((total_cpu - arms_min) / max(workers, 1), 2),
        "episode_s": {str(t): round(v, 4) for t, v in per_episode.items()},
    }
