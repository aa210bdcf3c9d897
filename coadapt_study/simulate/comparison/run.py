"""One arm run: an arm of :data:`~coadapt_study.arms.ARM_SPECS` on one task for one unit.

A unit is a paired sampling unit of a comparison: the same synthetic participant (for the arms a
participant pushes in) and the same PPO seed in every arm. An arm run trains the protocol's PPO one
episode at a time, with the arm's pusher during the human phase (the task block's ``max_episodes``),
tests on the protocol's schedule (``learning.evaluation``), and records both endpoints of
:mod:`coadapt_study.learning.success`: ``episodes_to_first_success`` (the first passing test) and
``episodes_to_sustained_success`` (the first test of a run of ``learning.evaluation.sustain_tests + 1``
consecutive passes). It trains on after its first pass and stops when the sustained endpoint is reached
or at the cap (None: that endpoint was not reached within the cap). Each run is a
picklable :class:`ArmJob`, run like every other simulation job by
:func:`coadapt_study.simulate.jobs.run_job` (local worker processes or Ray tasks), which calls its
``run``. With a folder, a run
appends a curve row per episode as it ends and writes its outcome last (its presence marks the run
finished); a run folder is never overwritten.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coadapt_study.arms import ARMS, ArmSpec
from coadapt_study.errors import RecordingError
from coadapt_study.human.channel import HumanChannel
from coadapt_study.human.cohort_device import make_cohort_device
from coadapt_study.human.feedback import vibrotactile_intensity
from coadapt_study.learning.success import (
    check_not_retired,
    episodes_to_first_success,
    episodes_to_sustained_success,
)
from coadapt_study.learning.trace import EpisodeSummary
from coadapt_study.ppo.algorithm import LearningRule
from coadapt_study.ppo.diagnostics import append_diagnostics_row
from coadapt_study.ppo.evaluation import TestResult, is_test_episode
from coadapt_study.ppo.tensorboard import training_logger
from coadapt_study.ppo.training import EpisodeTrainer, protocol_rule
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.atomic import append_line, atomic_write_text
from coadapt_study.recording.readers import read_json_object
from coadapt_study.recording.recorder import csv_line
from coadapt_study.recording.records import ARM_CURVE_COLUMNS, ARM_CURVE_FILE, ARM_OUTCOME_FILE
from coadapt_study.recording.run_folders import curve_row, prepare_run_folder
from coadapt_study.simulate.jobs import set_aside_partial


@dataclass(frozen=True, slots=True)
class ArmJob:
    """One arm on one task for one unit.

    Attributes:
        arm: a name of :data:`~coadapt_study.arms.ARMS`.
        task: 1, 2 or 3.
        unit: the unit's id (its participant's, ``P03``), the same in every arm.
        seed: PPO's seed (the unit's).
        episodes: the cap on training episodes (human phase included).
        protocol: the protocol file and its ``--set`` overrides.
        cohort_seed / index: the unit's participant is ``sample_cohort(..., cohort_seed)[index]``.
        vibrotactile: the participant's condition has rumble.
        condition: the participant's condition id (``none`` for an arm without a participant).
        tensorboard: ``--tensorboard`` folder, or None.
        out: the run folder (``<out>/arms/T1-coadaptive-P03``), or None: nothing is written.
        group: the sweep cell the run belongs to (``""`` outside a sweep).
    """

    arm: str
    task: int
    unit: str
    seed: int
    episodes: int
    protocol: ProtocolSource
    cohort_seed: int = 0
    index: int = 0
    vibrotactile: bool = True
    condition: str = "none"
    tensorboard: Path | None = None
    out: Path | None = None
    group: str = ""

    @property
    def name(self) -> str:
        """Label for progress and reports (with the sweep cell it belongs to, if any)."""
        return f"arm {self.arm} T{self.task} {self.unit}" + (f" in {self.group}" if self.group else "")

    @property
    def spec(self) -> ArmSpec:
        """The arm's record."""
        return ARMS[self.arm]

    def run(self) -> dict[str, Any]:
        """The job (:func:`~coadapt_study.simulate.jobs.run_job`): the outcome of a run finished in an
        earlier run of the same command is kept; an unfinished run's folder is set aside and the run
        trained again (:func:`run_arm`)."""
        if self.out is not None:
            done = load_arm_outcome(self.out)
            if done is not None:
                return dataclasses.asdict(done)
            set_aside_partial(self.out)
        return dataclasses.asdict(run_arm(self))


@dataclass(frozen=True, slots=True)
class ArmOutcome:
    """What one arm run gave (episodes are 1-based; an endpoint is None where it was not reached within
    the cap; ``sustain_tests`` is the ``k`` of the sustained endpoint)."""

    arm: str
    task: int
    unit: str
    seed: int
    condition: str
    episodes_to_first_success: int | None
    episodes_to_sustained_success: int | None
    sustain_tests: int
    episodes_run: int
    human_episodes: int
    success_in_human_phase: bool
    tests: list[tuple[int, float]] = field(default_factory=list)  # (episode, test MAE ratio)
    diagnostics: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0
    #: ``run``: this arm was trained; ``baseline``: read from the PPO-only baseline run of the same
    #: task and seed (:mod:`coadapt_study.simulate.comparison.from_baseline`).
    source: str = "run"

    @property
    def success(self) -> bool:
        """Some test passed within the cap."""
        return self.episodes_to_first_success is not None

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ArmOutcome:
        """Back from :func:`dataclasses.asdict` (a job result's ``detail``, an ``outcome.json``)."""
        data = dict(data)
        data["tests"] = [tuple(t) for t in data.get("tests", [])]
        return cls(**data)


class TeacherForce:
    """The scripted teacher as a human force source: a constant press per episode (N)."""

    def __init__(self) -> None:
        self.press_n = 0.0

    def reset(self) -> None:
        """Nothing to forget."""

    def after_step(self, info: Any) -> float:
        """The episode's press."""
        return self.press_n


def teacher_press_n(episode: int, human_episodes: int, force_max_n: float) -> float:
    """The scripted teacher's press in (1-based) ``episode``: full, fading linearly, 0 after the phase."""
    if episode > human_episodes or human_episodes <= 0:
        return 0.0
    return force_max_n * (1.0 - (episode - 1) / human_episodes)


def participant_channel(job: ArmJob, protocol: Protocol) -> HumanChannel:
    """The unit's cohort participant on its channel, after the training demonstration of its condition."""
    tick_s = protocol.learning.tick_s
    arg = f"{job.cohort_seed}:{job.index}"  # the participant of cohort_spec(job.cohort_seed, job.index)
    device = make_cohort_device(arg, protocol.human.device, tick_s, job.protocol.personas()).open()
    if job.vibrotactile and protocol.study is not None:  # the session's feedback demonstration
        for err in protocol.study.training.rumble_sweep_errors_n:
            device.send_feedback(vibrotactile_intensity(err, protocol.human.feedback))
        device.send_feedback(0.0)
    device.begin_task(job.task)
    return HumanChannel(device, protocol.human.feedback, job.vibrotactile, tick_s)


def human_phase_episodes(protocol: Protocol, task: int) -> int:
    """The human phase of ``task``: its block's ``max_episodes`` (0 without a study section)."""
    if protocol.study is None:
        return 0
    for block in protocol.study.blocks:
        if block.task == task:
            return block.max_episodes
    return 0


def arm_rule(spec: ArmSpec, protocol: Protocol, in_human_phase: bool) -> LearningRule:
    """PPO's :class:`~coadapt_study.ppo.algorithm.LearningRule` for an episode of arm ``spec``."""
    base = protocol_rule(protocol)
    bc_phase = spec.demonstrations == "bc" and in_human_phase
    demonstrations = "dapg" if spec.demonstrations == "dapg" else ("bc" if bc_phase else "none")
    return dataclasses.replace(
        base,
        store_executed=spec.store_executed,
        importance=base.importance if spec.importance == "protocol" else spec.importance,
        demonstrations=demonstrations,
        policy_gradient=not bc_phase,
    )


def run_arm(job: ArmJob, on_episode: Callable[[int], None] | None = None) -> ArmOutcome:
    """Train one arm run (module docstring) and return its outcome."""
    spec = job.spec
    t0 = time.perf_counter()
    protocol = job.protocol.load()
    log = (
        None
        if job.tensorboard is None
        else training_logger(job.tensorboard, f"arm-{job.arm}-T{job.task}-{job.unit}")
    )
    trainer = EpisodeTrainer(protocol, job.task, job.seed, log=log)
    model = trainer.model
    model.record_diagnostics = spec.pusher != "none"
    human_eps = 0 if spec.pusher == "none" else min(human_phase_episodes(protocol, job.task), job.episodes)
    teacher = TeacherForce()
    source: Any = None
    if spec.pusher == "participant":
        source = participant_channel(job, protocol)
    elif spec.pusher == "teacher":
        source = teacher
    curve = None if job.out is None else ArmCurve(job.out)
    evaluation = protocol.learning.evaluation
    k = evaluation.sustain_tests
    tests: list[tuple[int, float]] = []
    passes: list[tuple[int, bool]] = []
    episode = 0
    for episode in range(1, job.episodes + 1):
        in_phase = episode <= human_eps
        trainer.set_human(source if in_phase else None)
        model.rule = arm_rule(spec, protocol, in_phase)
        teacher.press_n = teacher_press_n(episode, human_eps, protocol.human.device.force_max_n)
        trained = trainer.train_episode()
        result = None
        if is_test_episode(episode, evaluation):
            result = trainer.test()
            tests.append((episode, float(result.ratio)))
            passes.append((episode, result.success))
        if curve is not None:
            curve.append(episode, trained.summary, result)
        if curve is not None and model.record_diagnostics:  # the update's rule diagnostics, as produced
            append_diagnostics_row(job.out, model.update_log[-1])
        if on_episode is not None:
            on_episode(episode)
        if result is not None and result.success and episodes_to_sustained_success(passes, k) is not None:
            break
    first, sustained = episodes_to_first_success(passes), episodes_to_sustained_success(passes, k)
    outcome = ArmOutcome(
        arm=job.arm,
        task=job.task,
        unit=job.unit,
        seed=job.seed,
        condition=job.condition,
        episodes_to_first_success=first,
        episodes_to_sustained_success=sustained,
        sustain_tests=k,
        episodes_run=episode,
        human_episodes=human_eps,
        success_in_human_phase=first is not None and first <= human_eps,
        tests=tests,
        diagnostics=[dataclasses.asdict(d) for d in model.update_log],
        seconds=time.perf_counter() - t0,
    )
    if curve is not None:
        curve.finish(outcome)
    return outcome


class ArmCurve:
    """An arm run's folder: a curve row appended (and fsynced) per episode, the outcome written last."""

    def __init__(self, out: Path) -> None:
        prepare_run_folder(out)  # refuses a folder that is not empty: a run is never overwritten
        self.out = out
        self.header = csv_line(ARM_CURVE_COLUMNS)

    def append(self, episode: int, summary: EpisodeSummary, test: TestResult | None) -> None:
        """One episode's row: a baseline run's row
        (:func:`~coadapt_study.recording.run_folders.curve_row`) plus the human's mean press."""
        row = curve_row(episode, summary, test) | {"f_human_mean_n": summary.f_human_mean_n}
        append_line(
            self.out / ARM_CURVE_FILE, csv_line([row[c] for c in ARM_CURVE_COLUMNS]), header=self.header
        )

    def finish(self, outcome: ArmOutcome) -> None:
        """Write the outcome (atomically; its presence marks the run finished)."""
        text = json.dumps(dataclasses.asdict(outcome), indent=2) + "\n"
        atomic_write_text(self.out / ARM_OUTCOME_FILE, text)


def load_arm_outcome(out: Path) -> ArmOutcome | None:
    """The outcome of the finished arm run in folder ``out``, or None (no outcome file: unfinished).

    Raises:
        RecordingError: an outcome with the retired field ``episodes_to_success``
            (:func:`~coadapt_study.learning.success.check_not_retired`): refused in one line, not mapped.
    """
    path = out / ARM_OUTCOME_FILE
    if not path.is_file():
        return None
    data = read_json_object(path, "arm outcome")
    check_not_retired(data, str(path), RecordingError)
    return ArmOutcome.from_dict(data)
