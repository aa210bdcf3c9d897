"""The units of work of a simulation, as plain picklable descriptions, and the one function that runs any
of them (:func:`run_job`: a job is anything with a ``name`` and a ``run()`` giving its result's detail).

The study's jobs are here; an arm run, :class:`~coadapt_study.simulate.comparison.run.ArmJob`, is the
comparison's. Every job runs through the same library code as the interactive commands: a participant job is
``coadapt run --device synthetic:<persona>:<seed>``, a baseline job is ``coadapt baseline``, a retrain
job is ``coadapt retrain``. Each job writes only its own folder. Jobs never raise: a failure is
returned as a :class:`JobResult` with the error, so one crash cannot stop the others. Each job pins
torch to one thread, so results do not depend on how many jobs share the machine (and are identical
between local worker processes and Ray tasks).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from coadapt_study.errors import CoadaptError, one_line
from coadapt_study.human.cohort_device import cohort_spec
from coadapt_study.ppo.baseline import run_baseline
from coadapt_study.ppo.training import single_thread
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.readers import read_json_object
from coadapt_study.recording.records import MANIFEST_FILE, RUN_SUMMARY_FILE
from coadapt_study.recording.repair import utc_stamp
from coadapt_study.study.retrain import retrain_folder, retrain_participant
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal


@dataclass(frozen=True, slots=True)
class ParticipantJob:
    """One synthetic participant's session (the non-selected blocks, or one ``task``)."""

    participant: str
    persona: str
    seed: int  # the session's base seed (PPO)
    cohort_seed: int  # the participant is sample_cohort(..., cohort_seed)[index]
    index: int
    protocol: ProtocolSource
    data: Path
    task: int | None = None
    fail: bool = False  # test seam: raise inside the job (to check that the others finish)

    @property
    def name(self) -> str:
        """Label for progress and reports."""
        return f"{self.participant}" + (f" task {self.task}" if self.task else "")

    def run(self) -> dict[str, Any]:
        """Run the job; its result's detail."""
        return _participant(self)


@dataclass(frozen=True, slots=True)
class BaselineJob:
    """One PPO-only baseline run."""

    task: int
    seed: int
    episodes: int
    protocol: ProtocolSource
    out: Path
    tensorboard: Path | None = None  # ``--tensorboard`` folder (ppo/tensorboard.py)

    @property
    def name(self) -> str:
        """Label for progress and reports."""
        return f"baseline T{self.task} s{self.seed}"

    def run(self) -> dict[str, Any]:
        """Run the job; its result's detail."""
        return _baseline(self)


@dataclass(frozen=True, slots=True)
class RetrainJob:
    """Autonomous fine-tuning of a participant's model."""

    participant: str
    task: int
    episodes: int
    seed: int
    protocol: ProtocolSource
    data: Path
    tensorboard: Path | None = None  # ``--tensorboard`` folder (ppo/tensorboard.py)

    @property
    def name(self) -> str:
        """Label for progress and reports."""
        return f"retrain {self.participant} T{self.task}"

    def run(self) -> dict[str, Any]:
        """Run the job; its result's detail."""
        return _retrain(self)


class Job(Protocol):
    """What :func:`run_job` runs: a picklable description with a label and a ``run``."""

    @property
    def name(self) -> str:
        """Label for progress and reports."""
        ...

    def run(self) -> dict[str, Any]:
        """Do the work; the JSON-ready detail of its :class:`JobResult`."""
        ...


@dataclass(frozen=True, slots=True)
class JobResult:
    """What a job did."""

    name: str
    ok: bool
    seconds: float
    error: str | None = None
    detail: dict[str, Any] = field(default_factory=dict)


def run_job(job: Job) -> JobResult:
    """Run one job (in whatever process or Ray worker calls it) and report its failure as a result.

    Only errors are caught: Ctrl-C (KeyboardInterrupt) and SystemExit propagate, so an interrupted
    simulation stops instead of recording the interruption as a failed job.
    """
    t0 = time.perf_counter()
    try:
        single_thread()
        detail = job.run()
        return JobResult(job.name, True, time.perf_counter() - t0, detail=detail)
    except Exception as exc:
        return JobResult(job.name, False, time.perf_counter() - t0, error=job_error(exc))


def job_error(exc: BaseException) -> str:
    """What a failed job reports: a refusal's own one-line message (its class is no news to the user),
    an unexpected error's class name and message."""
    message = one_line(exc) or type(exc).__name__
    return message if isinstance(exc, CoadaptError) else f"{type(exc).__name__}: {message}"


def _participant(job: ParticipantJob) -> dict[str, Any]:

    if job.fail:
        raise RuntimeError(f"injected failure of {job.participant}")
    resume = (job.data / job.participant / MANIFEST_FILE).exists()
    opts = SessionOptions(
        participant=job.participant,
        task=job.task,
        protocol_path=job.protocol.path,
        overrides=tuple(job.protocol.override_texts),
        device=cohort_spec(job.cohort_seed, job.index),
        data=job.data,
        resume=resume,
        display=False,
        seed=job.seed,
        probe_tests=True,
    )
    result = run_session(opts, Terminal(echo=False))
    return {
        "condition": result.condition,
        "blocks": [
            {
                "task": b.task,
                "episodes": b.episodes,
                "ended_early": b.ended_early,
                "test_ratio": None if b.test is None else b.test.ratio,
            }
            for b in result.blocks
        ],
    }


def _baseline(job: BaselineJob) -> dict[str, Any]:

    done = job.out / RUN_SUMMARY_FILE
    if done.is_file():  # finished in an earlier run of the simulation: keep it
        return read_json_object(done, "run summary") | {"reused": True}
    set_aside_partial(job.out)
    proto = job.protocol.load()
    return run_baseline(
        proto, job.task, job.episodes, job.seed, job.out, tensorboard=job.tensorboard
    ).as_dict()


def _retrain(job: RetrainJob) -> dict[str, Any]:

    out = retrain_folder(job.data, job.participant, job.task, job.seed)
    if (out / RUN_SUMMARY_FILE).is_file():
        return read_json_object(out / RUN_SUMMARY_FILE, "run summary") | {"reused": True}
    set_aside_partial(out)
    return retrain_participant(
        job.participant,
        job.task,
        job.episodes,
        seed=job.seed,
        data=job.data,
        protocol=job.protocol,
        tensorboard=job.tensorboard,
    ).as_dict()


def set_aside_partial(folder: Path) -> None:
    """A run folder left incomplete by a crash is renamed (never deleted) so the run can start again."""
    if folder.exists() and any(folder.iterdir()):
        folder.rename(folder.with_name(f"{folder.name}.incomplete-{utc_stamp()}"))
