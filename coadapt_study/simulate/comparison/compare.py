"""``coadapt compare``: the ablation comparison alone, arm by arm on paired units, without the study.

For each task and arm, unit ``i`` (participant ``P{i+1:02d}`` of the cohort, PPO seed of
:func:`~coadapt_study.simulate.units.unit_seed`) is trained by
:func:`~coadapt_study.simulate.comparison.run.run_arm` up to its sustained success or the cap (both endpoints
are recorded: :mod:`coadapt_study.learning.success`), as local worker processes or Ray tasks. The
participants' conditions are assigned by the protocol's counterbalancing in participant order, as ``coadapt
simulate`` assigns them (a registry in ``<out>/participants``). Arm runs are written as they go
(``<out>/arms/T1-coadaptive-P03``) and a rerun of the same command resumes: finished runs are kept, an
unfinished one is set aside and run again. ``<out>/comparison.json`` records what was asked; an ``--out`` that
holds a comparison of other settings is refused. Then :func:`write_comparison` writes the tables, statistics,
figures and words.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

from coadapt_study.analysis.comparison import comparison_markdown, comparison_stats, km_figure
from coadapt_study.analysis.comparison.rule_diagnostics import read_rule_diagnostics
from coadapt_study.arms import check_arms
from coadapt_study.errors import ProtocolError, SimulationInterruptedError
from coadapt_study.learning.success import ENDPOINT_SLUGS, ENDPOINTS
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.atomic import atomic_write_text, atomic_write_with
from coadapt_study.recording.folders import output_folder
from coadapt_study.recording.readers import read_json_object
from coadapt_study.recording.records import ARM_RUNS_DIR
from coadapt_study.simulate.comparison.plan import Unit, plan_arm_jobs
from coadapt_study.simulate.comparison.run import ArmJob, ArmOutcome, human_phase_episodes
from coadapt_study.simulate.comparison.tables import comparison_frame, write_tables
from coadapt_study.simulate.executors import RayExecutor, run_local
from coadapt_study.simulate.jobs import JobResult
from coadapt_study.simulate.progress import EpisodeProgress
from coadapt_study.simulate.units import participant_id, unit_seed
from coadapt_study.study.participants import Registry, assign_condition

#: What ``<out>/comparison.json`` records of a comparison (a rerun must ask the same).
SETTINGS_FILE = "comparison.json"
#: The statistics and the words of a comparison.
STATS_FILE, WORDS_FILE = "comparison_stats.csv", "comparison.md"


@dataclass(frozen=True, kw_only=True)
class ArmRunOptions:
    """What ``coadapt compare`` and ``coadapt sweep`` are both asked: the tasks, the arms, the paired
    units, the cap on a run's episodes, the output folder, the protocol and its ``--set`` overrides, the
    cohort seed, the local workers or Ray cluster, and the progress bar."""

    tasks: tuple[int, ...]
    arms: tuple[str, ...]
    units: int
    cap: int
    out: Path
    protocol_path: Path | None = None
    sets: tuple[str, ...] = ()
    cohort_seed: int = 0
    workers: int = 2
    ray: str | None = None
    progress: bool = True


@dataclass(frozen=True, kw_only=True)
class ComparisonOptions(ArmRunOptions):
    """What ``coadapt compare`` was asked to do: the shared options and a ``--tensorboard`` folder."""

    tensorboard: Path | None = None


@dataclass
class ComparisonResult:
    """The arm runs' outcomes (plan order) and the failed jobs."""

    out: Path
    outcomes: list[ArmOutcome] = field(default_factory=list)
    failed: list[JobResult] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def check_options(opts: ComparisonOptions, protocol: Protocol, where: str) -> None:
    """One-line errors for what cannot be compared: no arm, an unknown arm, a task without a block, a cap
    below a task's human phase, no unit, more units than the conditions' caps hold."""
    if not opts.arms:
        raise ProtocolError("--arms: name at least one arm")
    check_arms(opts.arms)  # the command line's are parsed (parse_arms); a caller's may not be
    if opts.units < 1:
        raise ProtocolError(f"--units must be >= 1, got {opts.units}")
    if protocol.study is None:
        raise ProtocolError(f"{where}: has no study section; `coadapt compare` needs its task blocks")
    blocks = {b.task for b in protocol.study.blocks}
    for task in opts.tasks:
        if task not in blocks:
            raise ProtocolError(f"--task {task}: the protocol has no block of task {task} ({where})")
        phase = human_phase_episodes(protocol, task)
        if opts.cap < phase:
            raise ProtocolError(
                f"--cap {opts.cap} is below task {task}'s human phase of {phase} episodes "
                f"(study.blocks max_episodes, {where})"
            )
    room = sum(c.cap for c in protocol.study.conditions)
    if opts.units > room:
        raise ProtocolError(
            f"--units {opts.units} exceeds what the conditions hold ({room}, study.conditions[].cap)"
        )


def protocol_digest(protocol: Protocol) -> str:
    """SHA-256 of the validated protocol's values (canonical JSON): equal for two files, or a file and
    overrides, that define the same study, whatever their comments and layout."""
    return hashlib.sha256(protocol.model_dump_json().encode("utf-8")).hexdigest()


def settings(opts: ComparisonOptions, protocol: Protocol, source: ProtocolSource) -> dict:
    """The comparison's defining settings (``comparison.json``): what a rerun must repeat to resume (all
    but the protocol's path and overrides, which are recorded for the reader: the protocol's values are
    compared through their SHA-256)."""
    return {
        "tasks": list(opts.tasks),
        "arms": list(opts.arms),
        "units": opts.units,
        "cap": opts.cap,
        "cohort_seed": opts.cohort_seed,
        "protocol": str(source.path),
        "sets": source.override_texts,
        "protocol_values_sha256": protocol_digest(protocol),
    }


#: Settings recorded for the reader, not compared on a rerun.
RECORDED_ONLY = ("protocol", "sets")


def claim(path: Path, wanted: dict, what: str = "comparison") -> None:
    """Write the settings file ``path``, or check that the one there asks for the same run (but
    :data:`RECORDED_ONLY`)."""
    if path.is_file():
        have = read_json_object(path, f"{what} settings file")
        diff = sorted(k for k in wanted if k not in RECORDED_ONLY and have.get(k) != wanted[k])
        if diff:
            shown = ", ".join(f"{k} {have.get(k)!r} (now {wanted[k]!r})" for k in diff)
            raise ProtocolError(
                f"{path.parent} holds a {what} with other settings: {shown}; use another --out"
            )
        return
    atomic_write_text(path, json.dumps(wanted, indent=2) + "\n")


def comparison_units(out: Path, protocol: Protocol, n: int, cohort_seed: int) -> list[Unit]:
    """Units 0..n-1 with their conditions, assigned as ``coadapt simulate`` assigns them."""
    assert protocol.study is not None
    registry = Registry(out / "participants")
    vib = {c.id: c.vibrotactile for c in protocol.study.conditions}
    units = []
    for index in range(n):
        pid = participant_id(index)
        condition = assign_condition(registry, protocol.study.conditions, pid, protocol.study.assignment.seed)
        units.append(Unit(pid, index, unit_seed(cohort_seed, index), condition.id, vib[condition.id]))
    return units


def plan(
    opts: ComparisonOptions, protocol: Protocol, source: ProtocolSource, out: Path, group: str = ""
) -> list[ArmJob]:
    """The arm runs of the comparison (after :func:`check_options`); ``group``: the sweep cell."""
    units = comparison_units(out, protocol, opts.units, opts.cohort_seed)
    return plan_arm_jobs(
        source,
        opts.tasks,
        opts.arms,
        units,
        opts.cohort_seed,
        dict.fromkeys(opts.tasks, opts.cap),
        tensorboard=opts.tensorboard,
        folder=out / ARM_RUNS_DIR,
        group=group,
    )


def execute(jobs: list[ArmJob], workers: int, ray: str | None, progress: EpisodeProgress | None) -> list:
    """Run the jobs, longest first (a cap times ticks per episode), locally or on Ray."""
    jobs = sorted(jobs, key=lambda j: j.episodes * (3 if j.task == 3 else 1), reverse=True)

    def done(r: JobResult) -> None:
        if progress is not None:
            progress.note(("ok " if r.ok else "FAILED ") + r.name)

    if ray:
        executor = RayExecutor(ray, workers)
        try:
            return executor.run(jobs, done)
        finally:
            executor.shutdown()
    return run_local(jobs, workers, done)


def run_comparison(opts: ComparisonOptions) -> ComparisonResult:
    """Run (or resume) the comparison and write its files (module docstring)."""
    path = None if opts.protocol_path is None else Path(opts.protocol_path).resolve()
    source = ProtocolSource.of(path, opts.sets)
    protocol = source.load()
    check_options(opts, protocol, source.describe())
    out = Path(opts.out).resolve()
    output_folder(out)
    claim(out / SETTINGS_FILE, settings(opts, protocol, source))
    jobs = plan(opts, protocol, source, out)
    progress = EpisodeProgress(out, sum(j.episodes for j in jobs), enabled=opts.progress)
    try:
        results = execute(jobs, opts.workers, opts.ray, progress)
    except KeyboardInterrupt:
        raise SimulationInterruptedError(
            f"interrupted; run the same command again to resume (finished arm runs are kept in {out})"
        ) from None
    finally:
        progress.close()
    ran = {r.name: ArmOutcome.from_dict(r.detail) for r in results if r.ok}
    result = ComparisonResult(
        out, [ran[j.name] for j in jobs if j.name in ran], [r for r in results if not r.ok]
    )
    result.files = write_comparison(
        result.outcomes, {(a, t): opts.cap for a in opts.arms for t in opts.tasks}, out
    )
    return result


def write_comparison(outcomes: list[ArmOutcome], caps: dict[tuple[str, int], int], out: Path) -> list[Path]:
    """Into ``out``: ``comparison.csv`` and its companions (:mod:`.tables`), ``comparison_stats.csv``
    (Kaplan-Meier medians, log-rank and sign tests, IQM and probability of improvement against
    the reference arm: :mod:`coadapt_study.analysis.comparison`), for both endpoints), ``km_taskT_first`` and
    ``km_taskT_sustained`` ``.png`` / ``.pdf`` per task and ``comparison.md``; the files written."""
    table = write_tables(outcomes, out)
    files = [table]
    if not outcomes:
        return files
    frame = comparison_frame(outcomes)
    stats = comparison_stats(frame, caps, source=str(table))
    atomic_write_with(out / STATS_FILE, lambda tmp: stats.to_csv(tmp, index=False), replace=True)
    files.append(out / STATS_FILE)
    k = outcomes[0].sustain_tests if len({o.sustain_tests for o in outcomes}) == 1 else None
    for task in sorted({o.task for o in outcomes}):
        for endpoint in ENDPOINTS:
            stem = out / f"km_task{task}_{ENDPOINT_SLUGS[endpoint]}"
            km_figure(frame, caps, task, stem, endpoint=endpoint, sustain_tests=k, source=str(table))
            files += [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    words = out / WORDS_FILE
    text = comparison_markdown(frame, stats, caps, diagnostics=read_rule_diagnostics(out))
    atomic_write_text(words, text, replace=True)  # derived: rewritten
    files.append(words)
    return files
