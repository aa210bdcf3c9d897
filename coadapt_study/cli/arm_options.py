"""The options ``compare`` and ``sweep`` share: the tasks, the arms, the paired units, the cap on a run's
episodes, the cohort seed, the output folder and the progress bar; the shared fields of their options
(:func:`arm_run_fields`) and the shared end of both commands (:func:`report_runs`)."""

from __future__ import annotations

import functools
import inspect
import os
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Protocol

import typer

from coadapt_study.arms import arm_names_help, parse_arms
from coadapt_study.cli.common import (
    MAX_EPISODES,
    ProtocolOpt,
    RayOpt,
    SetOpt,
    WorkersOpt,
    run_or_exit,
)
from coadapt_study.errors import ProtocolError
from coadapt_study.seeds import SIMULATION_SEED_MAX


def parse_tasks(text: str) -> tuple[int, ...]:
    """``--task``: one task or a comma-separated list (1, 2, 3), in the order given, without repeats.

    Raises:
        ProtocolError: a value that is not 1, 2 or 3.
    """
    tasks = []
    for part in (p.strip() for p in text.split(",")):
        if part not in ("1", "2", "3"):
            raise ProtocolError(f"--task: {part!r} is not a task (1, 2 or 3)")
        tasks.append(int(part))
    return tuple(dict.fromkeys(tasks))


#: ``--task``: parsed by :func:`parse_tasks`.
TasksOpt = Annotated[str, typer.Option(help="Task, or tasks comma-separated (1, 2, 3).")]

#: ``--arms``: parsed by :func:`coadapt_study.arms.parse_arms`.
ArmsOpt = Annotated[str, typer.Option(help=f"Arms, comma-separated, or 'all'. {arm_names_help()}.")]

#: ``--units``: paired units (a synthetic participant and a PPO seed), each trained by every arm.
UnitsOpt = Annotated[
    int, typer.Option(help="Paired units (participant + PPO seed) per arm (in a sweep: per arm and cell).")
]

#: ``--cap``: the most training episodes an arm run gets; a run not successful by then is censored.
CapOpt = Annotated[
    int,
    typer.Option(
        min=1, max=MAX_EPISODES, help="Cap on training episodes per arm run (the human phase included)."
    ),
]

#: ``--out``: the output folder; the same command run again resumes there.
ResumableOutOpt = Annotated[Path, typer.Option(help="Output folder (a rerun of the same command resumes).")]

#: ``--seed``: the cohort seed, from which each unit's participant and PPO seed follow.
CohortSeedOpt = Annotated[
    int, typer.Option(min=0, max=SIMULATION_SEED_MAX, help="Cohort seed: participants and PPO seeds.")
]

#: ``--progress/--no-progress``: a progress bar counting episodes against the budget.
ProgressOpt = Annotated[
    bool, typer.Option("--progress/--no-progress", help="Show a progress bar of episodes against the budget.")
]


#: The options ``compare`` and ``sweep`` share, declared once: (parameter, its option, its default);
#: :func:`arm_run_command` adds them to both commands.
ARM_RUN_OPTIONS: tuple[tuple[str, Any, Any], ...] = (
    ("task", TasksOpt, inspect.Parameter.empty),
    ("arms", ArmsOpt, inspect.Parameter.empty),
    ("units", UnitsOpt, inspect.Parameter.empty),
    ("cap", CapOpt, inspect.Parameter.empty),
    ("out", ResumableOutOpt, inspect.Parameter.empty),
    ("protocol", ProtocolOpt, None),
    ("sets", SetOpt, None),
    ("seed", CohortSeedOpt, 0),
    ("workers", WorkersOpt, None),
    ("ray", RayOpt, None),
    ("progress", ProgressOpt, True),
)


def arm_run_command(command: Callable[..., None]) -> Callable[..., None]:
    """A ``compare`` or ``sweep`` command with the shared options of :data:`ARM_RUN_OPTIONS`.

    ``command`` declares only its own options and takes ``shared``: the fields of ``ArmRunOptions``
    (``simulate/comparison/compare.py``), parsed by :func:`arm_run_fields`. Typer reads the returned
    function's signature: the command's options without a default, the shared options, then the command's
    options with a default.
    """
    own = [p for p in inspect.signature(command, eval_str=True).parameters.values() if p.name != "shared"]
    keyword = inspect.Parameter.KEYWORD_ONLY
    shared = [inspect.Parameter(n, keyword, annotation=a, default=d) for n, a, d in ARM_RUN_OPTIONS]
    required = [p.replace(kind=keyword) for p in own if p.default is inspect.Parameter.empty]
    optional = [p.replace(kind=keyword) for p in own if p.default is not inspect.Parameter.empty]
    params = [*required, *shared, *optional]

    @functools.wraps(command)
    def with_shared(**options: Any) -> None:
        fields = arm_run_fields(**{name: options.pop(name) for name, _, _ in ARM_RUN_OPTIONS})
        command(shared=fields, **options)

    del with_shared.__wrapped__  # Typer reads the signature below, not the command's own
    with_shared.__signature__ = inspect.Signature(params, return_annotation=None)  # type: ignore[attr-defined]
    with_shared.__annotations__ = {p.name: p.annotation for p in params} | {"return": None}
    return with_shared


def arm_run_fields(
    task: str,
    arms: str,
    units: int,
    cap: int,
    out: Path,
    protocol: Path | None,
    sets: list[str] | None,
    seed: int,
    workers: int | None,
    ray: str | None,
    progress: bool,
) -> dict[str, Any]:
    """The fields of ``ArmRunOptions`` (``simulate/comparison/compare.py``) from the shared options, with
    ``--task`` and ``--arms`` parsed (a bad value exits with its one-line error) and the workers defaulting
    to the CPU count."""
    return {
        "tasks": run_or_exit(lambda: parse_tasks(task)),
        "arms": run_or_exit(lambda: parse_arms(arms)),
        "units": units,
        "cap": cap,
        "out": out,
        "protocol_path": protocol,
        "sets": tuple(sets or ()),
        "cohort_seed": seed,
        "workers": workers or os.cpu_count() or 1,
        "ray": ray,
        "progress": progress,
    }


class ArmRunsResult(Protocol):
    """What ``report_runs`` reads of a comparison's or a sweep's result."""

    files: list[Path]
    failed: list[Any]  # JobResult: name, error


def report_runs(result: ArmRunsResult, summary: str) -> None:
    """Print ``summary``, the files written and each failed run; exit 1 if a run failed."""
    typer.echo(summary)
    for path in result.files:
        typer.echo(f"  {path}")
    for r in result.failed:
        typer.echo(f"FAILED {r.name}: {r.error}", err=True)
    if result.failed:
        raise typer.Exit(1)
