"""``coadapt simulate``: sample a synthetic cohort and run the whole study, baselines and retraining.

Phases (each phase's jobs run in parallel, queued longest first, on one pool of workers for all phases):

1. every participant's session of the protocol's regular blocks (Tasks 1-2, questionnaires answered
   by the persona), every PPO-only baseline (tasks of the protocol, seeds from the protocol) and the
   ablation arms (``--arms``: they depend on nothing the study produces);
2. the ``selected_only`` blocks (Task 3) for the participants the protocol's selection picks (best and
   worst of the Task-2 test episode), and the retraining plans of the regular tasks (the worst failed
   Task-2 model, 150 episodes). The arm that is PPO alone (``from_baseline``) of a (task, seed) whose
   baseline finished (in this run or an earlier one) is read from that baseline run instead of trained again
   (:mod:`coadapt_study.simulate.comparison.from_baseline`: it is the baseline run up to its sustained
   success); such a run whose baseline failed is trained here;
3. the retraining plans of the selected tasks (Task 3's human-initialised fine-tuning);
4. ``coadapt analyze`` on the result and the reproduction report (paper beside ours).

Conditions are assigned by the protocol's counterbalancing in participant order before any session
starts, so the assignment does not depend on which worker finishes first. A failed job is reported and
the others finish; running the same command again resumes (finished jobs are kept, interrupted
sessions resume from their last completed episode).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from coadapt_study.analysis.api import analyze
from coadapt_study.arms import ARMS
from coadapt_study.errors import ProtocolError, SimulationInterruptedError
from coadapt_study.human.personas import PersonaDraw, sample_cohort
from coadapt_study.protocol.loader import default_protocol_path
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.atomic import atomic_write_text
from coadapt_study.recording.folders import output_folder
from coadapt_study.recording.readers import read_episodes
from coadapt_study.recording.recorder import participant_folder
from coadapt_study.recording.records import (
    ARM_RUNS_DIR,
    EPISODES_FILE,
    SIMULATION_ANALYSIS_DIR,
    SIMULATION_JOBS_FILE,
    Phase,
)
from coadapt_study.seeds import MAX_COHORT, SIMULATION_SEED_MAX, SIMULATION_SEED_STRIDE
from coadapt_study.simulate.cohort.reproduction import write_reproduction
from coadapt_study.simulate.comparison.compare import WORDS_FILE, write_comparison
from coadapt_study.simulate.comparison.from_baseline import arm_from_baseline
from coadapt_study.simulate.comparison.plan import Unit, plan_arm_jobs
from coadapt_study.simulate.comparison.run import ArmJob, ArmOutcome
from coadapt_study.simulate.executors import LocalExecutor, RayExecutor
from coadapt_study.simulate.jobs import BaselineJob, JobResult, ParticipantJob, RetrainJob
from coadapt_study.simulate.progress import EpisodeProgress
from coadapt_study.simulate.units import participant_id, participant_index, unit_seed
from coadapt_study.study.block import block_rows_at_most
from coadapt_study.study.participants import Registry, assign_condition
from coadapt_study.study.session.startup import check_protocol


@dataclass
class SimulationOptions:
    """What ``coadapt simulate`` was asked to do."""

    cohort: int
    protocol_path: Path | None = None
    overrides: tuple[str, ...] = ()  # ``--set KEY=VALUE`` items: every job loads the protocol with them
    seed: int = 0
    out: Path = Path("simulation")
    workers: int = 2
    ray: str | None = None
    baselines: bool = True
    analyze: bool = True
    fail_participants: tuple[str, ...] = ()  # test seam: these participants' jobs raise
    progress: bool = True
    arms: tuple[str, ...] = ()  # ablation arms (coadapt_study/arms.py), queued with phase 1; () = none
    seeds: int | None = None  # baseline seeds 0..K-1 (default: the protocol's)
    baseline_episodes: int | None = None  # cap per baseline and per arm run (default: the protocol's)
    tensorboard: Path | None = None  # PPO's statistics of the baseline, retrain and arm runs (SB3 logger)


@dataclass
class SimulationResult:
    """Every job's result and where things were written."""

    out: Path
    participants: list[PersonaDraw]
    results: list[JobResult] = field(default_factory=list)
    selected: dict[int, list[str]] = field(default_factory=dict)
    report: Path | None = None
    reproduction: Path | None = None
    comparison: Path | None = None
    #: The arm runs read from the baselines instead of trained (their job names, as ``arm <name> T1 P01``).
    arms_from_baselines: list[str] = field(default_factory=list)

    @property
    def failed(self) -> list[JobResult]:
        """The jobs that failed."""
        return [r for r in self.results if not r.ok]


class Simulation:
    """One ``coadapt simulate`` invocation."""

    def __init__(self, opts: SimulationOptions) -> None:
        self.opts = opts
        self.protocol_path = Path(opts.protocol_path or default_protocol_path()).resolve()
        #: the protocol every job loads (the file and the overrides; picklable for workers and Ray)
        self.source = ProtocolSource.of(self.protocol_path, opts.overrides)
        self.protocol = check_protocol(self.source).protocol
        self.study = self.protocol.study
        if not 1 <= opts.cohort <= MAX_COHORT:
            raise ProtocolError(f"--cohort must be within 1..{MAX_COHORT} (ids P01..P999), got {opts.cohort}")
        if not 0 <= opts.seed <= SIMULATION_SEED_MAX:
            raise ProtocolError(
                f"--seed must be within 0..{SIMULATION_SEED_MAX} (participant i's sessions are seeded "
                f"seed * {SIMULATION_SEED_STRIDE} + i), got {opts.seed}"
            )
        self.out = Path(opts.out).resolve()
        self.data = self.out / "participants"
        self.runs = self.out / "runs"
        self.draws = sample_cohort(opts.cohort, opts.seed)
        self._progress: EpisodeProgress | None = None

    # -- execution ---------------------------------------------------------------------------------
    def _execute(self, jobs: list, executor: LocalExecutor | RayExecutor) -> list[JobResult]:
        if not jobs:
            return []
        progress = self._progress

        def done(r: JobResult) -> None:
            if progress is not None:
                progress.note(("ok " if r.ok else "FAILED ") + r.name)

        # longest first (the classic LPT rule): the last jobs to start are short, so the workers finish
        # together instead of one working alone through a long job started last
        jobs = sorted(jobs, key=self._cost, reverse=True)
        return executor.run(jobs, done)

    def _cost(self, job: Any) -> float:
        """A job's work in agent ticks at most (episodes x ticks per episode; tests not counted): the
        order of the queue only, never a reported figure."""
        tasks = self.protocol.tasks
        rate = self.protocol.learning.agent_rate_hz

        def ticks(task: int) -> float:
            return tasks.get(task).duration_s * rate

        if isinstance(job, ParticipantJob):
            blocks = self._blocks_of(job)
            return sum(block_rows_at_most(b.max_episodes, probe=True) * ticks(b.task) for b in blocks)
        return job.episodes * ticks(job.task)

    def _blocks_of(self, job: ParticipantJob) -> list:
        """The blocks a participant job runs: the regular ones, or its one ``task``'s."""
        if job.task is not None:
            return [self.study.block(job.task)]
        return [b for b in self.study.blocks if not b.selected_only]

    def run(self) -> SimulationResult:
        """All phases (see the module docstring)."""
        output_folder(self.out)
        self.data.mkdir(parents=True, exist_ok=True)
        self.runs.mkdir(parents=True, exist_ok=True)
        self._assign_conditions()
        result = SimulationResult(self.out, self.draws)
        # one pool of local workers (or one Ray connection) for every phase
        executor = (
            RayExecutor(self.opts.ray, self.opts.workers)
            if self.opts.ray
            else LocalExecutor(self.opts.workers)
        )
        # the arms need nothing from the study, so they share phase 1's pool (one queue, longest job
        # first, instead of a phase of their own after the study's short phases); the PPO-alone runs
        # that the baselines will stand in for wait for them
        planned = self._arm_jobs()
        waiting = [j for j in planned if self._baseline_stands_in(j)]
        arms = [j for j in planned if not self._baseline_stands_in(j)]
        phase1 = self._participant_jobs() + self._baseline_jobs() + arms
        self._progress = EpisodeProgress(self.out, self._budget(phase1), enabled=self.opts.progress)
        arm_names = {j.name for j in planned}
        try:
            results1 = self._execute(phase1, executor)
            result.results += results1
            selected = self._select()
            result.selected = selected
            left, derived = self._arms_from_baselines(waiting, result.results)
            result.arms_from_baselines = list(derived)
            phase2 = [self._pjob(pid, task) for task, pids in selected.items() for pid in pids]
            phase2 += self._retrain_jobs(regular=True) + left  # left: PPO-alone runs without a baseline
            phase3 = self._retrain_jobs(regular=False, selected=selected, planned=True)
            self._progress.set_total(self._budget(phase1 + phase2 + phase3))
            results2 = self._execute(phase2, executor)
            result.results += results2
            phase3 = self._retrain_jobs(regular=False, selected=selected)
            self._progress.set_total(self._budget(phase1 + phase2 + phase3))
            result.results += self._execute(phase3, executor)
            arm_results = [r for r in results1 + results2 if r.name in arm_names]
        except KeyboardInterrupt:
            done = sum(r.ok for r in result.results)
            raise SimulationInterruptedError(
                f"interrupted after {done} finished jobs; run the same command again to resume "
                f"(finished jobs are kept in {self.out}, interrupted sessions resume)"
            ) from None
        finally:
            self._progress.close()
            executor.shutdown()
        atomic_write_text(
            self.out / SIMULATION_JOBS_FILE,
            json.dumps([dataclasses.asdict(r) for r in result.results], indent=2, default=str),
            replace=True,  # derived: each run's record of its jobs replaces the last one's
        )
        if self.opts.analyze:
            analysis = analyze(
                self.data, self.runs if self.opts.baselines else None, self.out / SIMULATION_ANALYSIS_DIR
            )
            result.report = analysis.report
            result.reproduction = write_reproduction(analysis, self.out / SIMULATION_ANALYSIS_DIR, result)
        if self.opts.arms:
            result.comparison = self._write_arms(planned, arm_results, derived, result.reproduction)
        return result

    def _arm_jobs(self) -> list[ArmJob]:
        """Every requested arm on every regular task for every participant's unit (paired,
        :mod:`coadapt_study.simulate.units`)."""
        if not self.opts.arms:
            return []
        registry = Registry(self.data)
        vib = {c.id: c.vibrotactile for c in self.study.conditions}
        units = []
        for d in self.draws:
            pid = participant_id(d.index)
            entry = registry.get(pid)
            condition = entry.condition if entry is not None else self.study.conditions[0].id
            units.append(Unit(pid, d.index, unit_seed(self.opts.seed, d.index), condition, vib[condition]))
        tasks = sorted({b.task for b in self.study.blocks if not b.selected_only})
        return plan_arm_jobs(
            self.source,
            tasks,
            self.opts.arms,
            units,
            self.opts.seed,
            {t: self._episodes(t) for t in tasks},
            tensorboard=self.opts.tensorboard,
            folder=self.out / ARM_RUNS_DIR,
        )

    def _baseline_stands_in(self, job: ArmJob) -> bool:
        """Whether arm ``job`` waits for the baseline of its (task, seed) to be read from it (baselines on
        and the arm is PPO alone); it runs anyway if that baseline then fails or does not exist."""
        return self.opts.baselines and ARMS[job.arm].from_baseline

    def _arms_from_baselines(self, jobs: list[ArmJob], results: list[JobResult]) -> tuple[list, dict]:
        """Split the planned arm jobs: the PPO-alone runs whose baseline (same task, seed and cap)
        finished are read from its run folder (job name -> :class:`ArmOutcome`); the rest still run.

        A baseline that failed in this run, that was not planned (a unit's seed outside the protocol's
        baseline seeds), or whose folder does not hold a finished run
        (:func:`~coadapt_study.simulate.comparison.from_baseline.arm_from_baseline` gives None), leaves
        its arm job planned.
        """
        failed = {r.name for r in results if not r.ok}
        baselines = {(b.task, b.seed): b for b in self._baseline_jobs()}
        evaluation = self.protocol.learning.evaluation
        run, derived = [], {}
        for job in jobs:
            outcome = None
            base = baselines.get((job.task, job.seed))
            if ARMS[job.arm].from_baseline and base is not None and base.name not in failed:
                outcome = arm_from_baseline(
                    job.arm, base.out, job.task, job.seed, job.episodes, evaluation, job.unit
                )
            if outcome is None:
                run.append(job)
            else:
                derived[job.name] = outcome
        return run, derived

    def _write_arms(
        self, planned: list[ArmJob], results: list[JobResult], derived: dict, reproduction: Path | None
    ) -> Path:
        """The comparison's files (:func:`~coadapt_study.simulate.comparison.compare.write_comparison`) into
        ``analysis/``, one row per planned arm run that has an outcome (trained or read from its baseline),
        in plan order whichever worker finished first; its words are appended to ``reproduction.md``."""
        ran = {r.name: ArmOutcome.from_dict(r.detail) for r in results if r.ok}
        outcomes = [o for job in planned if (o := derived.get(job.name) or ran.get(job.name)) is not None]
        folder = self.out / SIMULATION_ANALYSIS_DIR
        caps = {(o.arm, o.task): self._episodes(o.task) for o in outcomes}
        files = write_comparison(outcomes, caps, folder)
        words = folder / WORDS_FILE
        if reproduction is not None and words.is_file():
            text = reproduction.read_text() + "\n" + words.read_text()
            atomic_write_text(reproduction, text, replace=True)
        return files[0]

    def _seeds(self) -> list[int]:
        k = self.opts.seeds
        return list(self.protocol.learning.baseline.seeds) if k is None else list(range(k))

    def _episodes(self, task: int) -> int:
        cap = self.protocol.learning.baseline.episodes[task]
        e = self.opts.baseline_episodes
        return cap if e is None else min(cap, e)

    # -- planning ----------------------------------------------------------------------------------
    def _budget(self, jobs: list) -> int:
        """Episodes ``jobs`` may record: a participant block's rows (human episodes, probe tests, the test:
        :func:`~coadapt_study.study.block.block_rows_at_most`), a baseline's or a retrain's episodes (the
        progress bar's total)."""

        total = 0
        for job in jobs:
            if isinstance(job, ParticipantJob):
                total += sum(block_rows_at_most(b.max_episodes, probe=True) for b in self._blocks_of(job))
            else:
                total += job.episodes
        return total

    def _assign_conditions(self) -> None:
        registry = Registry(self.data)
        for d in self.draws:
            assign_condition(
                registry, self.study.conditions, participant_id(d.index), self.study.assignment.seed
            )

    def _pjob(self, pid: str, task: int | None = None) -> ParticipantJob:
        d = self.draws[int(pid[1:]) - 1]
        return ParticipantJob(
            participant=pid,
            persona=d.persona,
            seed=unit_seed(self.opts.seed, d.index),
            cohort_seed=self.opts.seed,
            index=d.index,
            protocol=self.source,
            data=self.data,
            task=task,
            fail=pid in self.opts.fail_participants,
        )

    def _participant_jobs(self) -> list[ParticipantJob]:
        return [self._pjob(participant_id(d.index)) for d in self.draws]

    def _baseline_jobs(self) -> list[BaselineJob]:
        if not self.opts.baselines:
            return []
        tasks = sorted({b.task for b in self.study.blocks})
        return [
            BaselineJob(
                task,
                seed,
                self._episodes(task),
                self.source,
                self.runs / f"T{task}-s{seed}",
                self.opts.tensorboard,
            )
            for task in tasks
            for seed in self._seeds()
        ]

    def _test_ratios(self, task: int) -> dict[str, float]:
        ratios = {}
        for d in self.draws:
            pid = participant_id(d.index)
            folder = participant_folder(self.data, pid)
            if not (folder / EPISODES_FILE).exists():
                continue
            eps = read_episodes(folder)
            test = eps[(eps["task"] == task) & (eps["phase"] == Phase.TEST)]
            if len(test):
                ratios[pid] = float(test["force_mae_ratio"].iloc[-1])
        return ratios

    def _select(self) -> dict[int, list[str]]:
        """Participants of each selected_only block: best and worst of the selection task's test."""
        sel = self.study.selection
        ratios = self._test_ratios(sel.by_task)
        out: dict[int, list[str]] = {}
        if not ratios:
            return out
        ranked = sorted(ratios, key=lambda p: (ratios[p], p))
        picks = list(dict.fromkeys([ranked[0], ranked[-1]]))
        for b in self.study.blocks:
            if b.selected_only:
                out[b.task] = picks
        return out

    def _retrain_jobs(
        self, regular: bool, selected: dict[int, list[str]] | None = None, *, planned: bool = False
    ) -> list[RetrainJob]:
        """The retraining jobs of the regular (or the selected) tasks. ``planned``: before the tasks'
        test results exist, assume every selected participant fails (an upper bound, for the budget)."""
        selected_tasks = {b.task for b in self.study.blocks if b.selected_only}
        threshold = self.protocol.learning.evaluation.success_threshold
        jobs = []
        for plan in self.study.retrain:
            if (plan.task in selected_tasks) == regular:
                continue
            ratios = self._test_ratios(plan.task)
            if planned and selected and plan.task in selected:
                ratios = dict.fromkeys(selected[plan.task], 1.0)
            if selected and plan.task in selected:
                ratios = {p: r for p, r in ratios.items() if p in selected[plan.task]}
            failed = {p: r for p, r in ratios.items() if r > threshold}
            if plan.select == "worst_failed":
                pids = [max(failed, key=lambda p: (failed[p], p))] if failed else []
            elif plan.select == "failed":
                pids = sorted(failed)
            else:
                pids = sorted(ratios)
            for pid in pids:
                seed = unit_seed(self.opts.seed, participant_index(pid))
                jobs.append(
                    RetrainJob(
                        pid,
                        plan.task,
                        plan.episodes,
                        seed,
                        self.source,
                        self.data,
                        self.opts.tensorboard,
                    )
                )
        return jobs


def simulate(opts: SimulationOptions) -> SimulationResult:
    """Run a simulated study (see :class:`Simulation`)."""
    return Simulation(opts).run()


def episodes_frame(data: Path) -> pd.DataFrame:
    """All participants' episodes rows (for comparisons between runs)."""
    frames = [read_episodes(p) for p in sorted(data.iterdir()) if (p / EPISODES_FILE).is_file()]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
