"""``coadapt bench simulate``: minutes per synthetic participant and the projected 10-participant cohort.

Runs a small cohort (participants only, all regular tasks) in this process, one after the other, and times
each participant. The baselines are projected from a short timed training run per task (``bench_train``) times
the protocol's episodes and seeds; Task 3 (two selected participants) and the retraining plans are projected
from the measured per-episode costs, and so are the ablation arms (``arms``: every arm on the 10 participants'
paired units, each at its episode cap with the protocol's test schedule: an upper bound, since an arm stops at
its first successful test). The arms in ``arms_from_baselines`` (those that are PPO alone, ``from_baseline``
in :mod:`coadapt_study.arms`) cost nothing: ``coadapt simulate`` reads them from the finished baseline runs of
the same tasks and seeds (:mod:`coadapt_study.simulate.comparison.from_baseline`), so
``arms_cpu_minutes_at_cap`` counts only the arms that are trained; ``arms`` still lists every arm the
reproduction includes. The projection divides the total CPU time by the worker count (jobs are independent and
each uses one thread). On a shared machine the wall-clock figures grow with the other load; the ``*_cpu``
projections repeat the computation from the process CPU time of the same measurements (each job is one thread,
so its CPU time is what it would take on an otherwise idle core).

``arms_from`` (``--arms-from DIR``, a finished ``coadapt simulate`` output of the same protocol) costs
the arms at the episodes and tests their runs there actually took (``DIR/arms/*/outcome.json``: each
run's ``episodes_run`` and its tests, at this machine's measured per-episode costs; a run's episodes
are costed as full episodes, although a policy that stops pressing ends some early) instead of at
their caps: per (arm, task), the mean of its finished runs times the reproduction's units (10
participants, the protocol's seeds), so another cohort size is scaled; an (arm, task) without a
finished run stays at its cap and is listed in ``arm_groups_at_cap``. ``projected_min_10`` then
projects that reproduction, and ``projected_min_10_arms_at_cap`` keeps the upper bound.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from coadapt_study.arms import ARMS
from coadapt_study.bench.train import bench_train
from coadapt_study.errors import AnalysisError
from coadapt_study.ppo.evaluation import count_test_episodes
from coadapt_study.protocol.loader import default_protocol_path, load_protocol
from coadapt_study.recording.records import ARM_OUTCOME_FILE, ARM_RUNS_DIR
from coadapt_study.simulate.cohort.runner import Simulation, SimulationOptions
from coadapt_study.simulate.comparison.run import ArmOutcome, load_arm_outcome
from coadapt_study.simulate.jobs import ParticipantJob, run_job
from coadapt_study.simulate.units import participant_id


def bench_simulate(
    cohort: int = 2, protocol_path: Path | None = None, workers: int = 2, arms_from: Path | None = None
) -> dict[str, Any]:
    """Time ``cohort`` participants and project a 10-participant cohort with its baselines (and the
    arms at their caps, or at the episodes of the finished run in ``arms_from``)."""
    path = Path(protocol_path or default_protocol_path()).resolve()
    proto = load_protocol(path)
    arm_runs = None if arms_from is None else finished_arm_runs(Path(arms_from))
    with tempfile.TemporaryDirectory() as tmp:
        sim = Simulation(SimulationOptions(cohort=cohort, protocol_path=path, out=Path(tmp), progress=False))
        sim.data.mkdir(parents=True)
        sim._assign_conditions()
        minutes, cpu_minutes = [], []
        for d in sim.draws:
            job: ParticipantJob = sim._pjob(participant_id(d.index))
            t0, c0 = time.perf_counter(), time.process_time()
            r = run_job(job)
            if not r.ok:
                raise RuntimeError(f"benchmark participant failed: {r.error}")
            minutes.append((time.perf_counter() - t0) / 60.0)
            cpu_minutes.append((time.process_time() - c0) / 60.0)
    timed = {t: bench_train(proto, t, episodes=5) for t in (1, 2, 3)}
    wall = _project(proto, timed, statistics.median(minutes), "episode_s_median", "test_episode_s")
    cpu = _project(proto, timed, statistics.median(cpu_minutes), "episode_cpu_s_median", "test_episode_cpu_s")
    w = max(workers, 1)
    at_cap = round(wall["total"] / w, 2)
    arms_at_cap = wall["arms"]
    extra: dict[str, Any] = {"arms_from": None, "projected_min_10_arms_at_cap": at_cap}
    if arm_runs is not None:
        arms, at_cap_groups = _arms_measured(proto, arm_runs, timed, "episode_s_median", "test_episode_s")
        arms_cpu, _ = _arms_measured(proto, arm_runs, timed, "episode_cpu_s_median", "test_episode_cpu_s")
        for costs, measured in ((wall, arms), (cpu, arms_cpu)):
            costs["total"] += measured - costs["arms"]
            costs["arms"] = measured
        extra = {
            "arms_from": str(arms_from),
            "arm_runs_from": len(arm_runs),
            "arm_episodes_from": sum(o.episodes_run for o in arm_runs),
            "arms_cpu_minutes_measured_episodes": round(arms, 2),
            "arm_groups_at_cap": at_cap_groups,
            "projected_min_10_arms_at_cap": at_cap,
        }
    return extra | {
        "cohort": cohort,
        "participant_minutes": round(statistics.median(minutes), 3),
        "participant_minutes_all": [round(m, 3) for m in minutes],
        "participant_cpu_minutes": round(statistics.median(cpu_minutes), 3),
        "baseline_cpu_minutes": round(wall["baseline"], 2),
        "task3_and_retrain_cpu_minutes": round(wall["task3_retrain"], 2),
        "arms": list(ARMS),
        "arms_from_baselines": [a for a, spec in ARMS.items() if spec.from_baseline],
        "arms_cpu_minutes_at_cap": round(arms_at_cap, 2),
        "baseline_seeds": len(proto.learning.baseline.seeds),
        "workers": workers,
        "projected_min_10": round(wall["total"] / w, 2),
        "projected_min_10_without_arms": round((wall["total"] - wall["arms"]) / w, 2),
        "projected_min_10_cpu": round(cpu["total"] / w, 2),
        "projected_min_10_without_arms_cpu": round((cpu["total"] - cpu["arms"]) / w, 2),
        "episode_s": {str(t): r["episode_s_median"] for t, r in timed.items()},
        "episode_cpu_s": {str(t): r["episode_cpu_s_median"] for t, r in timed.items()},
    }


def _project(
    proto: Any, timed: dict[int, dict[str, Any]], participant_min: float, episode_key: str, test_key: str
) -> dict[str, float]:
    """CPU minutes of the full reproduction from per-episode costs (``timed[task][episode_key]``, s)."""
    per_episode = {t: r[episode_key] for t, r in timed.items()}
    base = proto.learning.baseline

    def run_min(task: int, episodes: int) -> float:
        return _run_minutes(proto, timed, task, episodes, episode_key, test_key)

    baseline_min = sum(len(base.seeds) * run_min(t, base.episodes[t]) for t in (1, 2, 3))
    study = proto.study
    task3 = next((b for b in study.blocks if b.selected_only), None) if study else None
    task3_min = 0.0 if task3 is None else 2 * task3.max_episodes * per_episode[task3.task] / 60.0
    retrain_min = 0.0
    for plan in study.retrain if study else []:
        n = 2 if plan.select == "all" else 1
        retrain_min += n * run_min(plan.task, plan.episodes)
    # the ablation arms at their cap (an arm stops at its first successful test: an upper bound); the
    # ones read from the baselines (PPO alone: the baseline run up to its first success) cost nothing
    arms_min = sum(units * run_min(t, base.episodes[t]) for _, t, units in arm_groups(proto))
    total = 10 * participant_min + baseline_min + task3_min + retrain_min + arms_min
    return {
        "baseline": baseline_min,
        "task3_retrain": task3_min + retrain_min,
        "arms": arms_min,
        "total": total,
    }


def _run_minutes(
    proto: Any, timed: dict[int, dict[str, Any]], task: int, episodes: int, episode_key: str, test_key: str
) -> float:
    """CPU minutes of one autonomous run of ``episodes`` episodes on the protocol's test schedule, at the
    measured costs ``timed[task][episode_key]`` and ``timed[task][test_key]`` (s)."""
    tests = count_test_episodes(episodes, proto.learning.evaluation)
    return (episodes * timed[task][episode_key] + tests * timed[task][test_key]) / 60.0


def arm_groups(proto: Any) -> list[tuple[str, int, int]]:
    """The trained arm runs of the full reproduction: (arm, task, units) for every arm not read from the
    baselines and every regular task, on the 10 participants' paired units."""
    study = proto.study
    tasks = sorted({b.task for b in study.blocks if not b.selected_only}) if study else []
    return [(arm, t, 10) for arm, spec in ARMS.items() if not spec.from_baseline for t in tasks]


def finished_arm_runs(out: Path) -> list[ArmOutcome]:
    """The trained arm runs of the finished ``coadapt simulate`` output ``out`` (``out/arms/*/``, set-aside
    ``.incomplete-*`` folders and runs read from the baselines excluded).

    Raises:
        AnalysisError: ``out`` has no finished arm run (one line naming the folder).
    """
    folder = out / ARM_RUNS_DIR
    runs = []
    if folder.is_dir():
        for run in sorted(folder.iterdir()):
            # a run set aside unfinished (``.incomplete-*``) has no outcome, as an unfinished one
            outcome = load_arm_outcome(run) if run.is_dir() else None
            if outcome is not None and outcome.source == "run" and not ARMS[outcome.arm].from_baseline:
                runs.append(outcome)
    if not runs:
        raise AnalysisError(
            f"{folder}: no finished arm run (no */{ARM_OUTCOME_FILE}); run coadapt simulate first"
        )
    return runs


def _arms_measured(
    proto: Any, runs: list[ArmOutcome], timed: dict[int, dict[str, Any]], episode_key: str, test_key: str
) -> tuple[float, list[str]]:
    """CPU minutes of the full reproduction's arm runs from finished ones: per (arm, task), the mean cost
    of its finished runs (their episodes and tests at the measured costs ``timed[task][key]``, s) times
    the reproduction's units (a finished run of another cohort size is scaled to 10 participants); a
    group without a finished run at its cap. Also returns those groups ("arm T<task>")."""
    costs: dict[tuple[str, int], list[float]] = {}
    for o in runs:
        cost = o.episodes_run * timed[o.task][episode_key] + len(o.tests) * timed[o.task][test_key]
        costs.setdefault((o.arm, o.task), []).append(cost / 60.0)
    total, at_cap = 0.0, []
    for arm, task, units in arm_groups(proto):
        done = costs.get((arm, task))
        if done:
            total += units * statistics.fmean(done)
        else:
            cap = proto.learning.baseline.episodes[task]
            total += units * _run_minutes(proto, timed, task, cap, episode_key, test_key)
            at_cap.append(f"{arm} T{task}")
    return total, at_cap
