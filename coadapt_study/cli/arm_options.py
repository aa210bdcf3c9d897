"""The options ``compare`` and ``sweep`` share: the tasks, the arms, the paired units, the cap on a run's
episodes, the cohort seed, the output folder and the progress bar."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.arms import arm_names_help
from coadapt_study.cli.common import MAX_EPISODES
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
