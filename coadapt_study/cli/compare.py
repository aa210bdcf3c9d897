"""``coadapt compare``: the ablation comparison alone, on paired units, with survival statistics."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import (
    MAX_EPISODES,
    ProtocolOpt,
    RayOpt,
    SetOpt,
    TensorboardOpt,
    WorkersOpt,
    run_or_exit,
)
from coadapt_study.errors import ProtocolError
from coadapt_study.seeds import SIMULATION_SEED_MAX
from coadapt_study.simulate.arm_specs import arm_names_help, parse_arms


def parse_tasks(text: str) -> tuple[int, ...]:
    """``--task``: one task or a comma-separated list (1, 2, 3).

    Raises:
        ProtocolError: a value that is not 1, 2 or 3.
    """
    tasks = []
    for part in (p.strip() for p in text.split(",")):
        if part not in ("1", "2", "3"):
            raise ProtocolError(f"--task: {part!r} is not a task (1, 2 or 3)")
        tasks.append(int(part))
    return tuple(dict.fromkeys(tasks))


def register(app: typer.Typer) -> None:
    """Add ``compare`` to ``app``."""

    @app.command(
        "compare",
        epilog="Example: coadapt compare --task 1,2 --arms ppo_only,coadaptive,coadaptive_recomputed "
        "--units 10 --cap 150 --workers 2 --out runs/compare",
    )
    def compare_cmd(
        task: Annotated[str, typer.Option(help="Task, or tasks comma-separated (1, 2, 3).")],
        arms: Annotated[str, typer.Option(help=f"Arms, comma-separated, or 'all'. {arm_names_help()}.")],
        units: Annotated[int, typer.Option(help="Paired units (participant + PPO seed) per arm.")],
        cap: Annotated[
            int,
            typer.Option(
                min=1, max=MAX_EPISODES, help="Cap on training episodes per arm run (with the human phase)."
            ),
        ],
        out: Annotated[Path, typer.Option(help="Output folder (a rerun of the same command resumes).")],
        protocol: ProtocolOpt = None,
        sets: SetOpt = None,
        seed: Annotated[
            int, typer.Option(min=0, max=SIMULATION_SEED_MAX, help="Cohort seed: participants and PPO seeds.")
        ] = 0,
        workers: WorkersOpt = None,
        ray: RayOpt = None,
        tensorboard: TensorboardOpt = None,
        progress: Annotated[
            bool, typer.Option("--progress/--no-progress", help="Show a progress bar.")
        ] = True,
    ) -> None:
        """Train the chosen arms on paired units and compare them: comparison.csv, comparison_stats.csv,
        Kaplan-Meier curves and comparison.md."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.simulate.compare import (
            ComparisonOptions,
            run_comparison,
        )

        tasks = run_or_exit(lambda: parse_tasks(task))
        chosen = run_or_exit(lambda: parse_arms(arms))
        opts = ComparisonOptions(
            tasks=tasks, arms=chosen, units=units, cap=cap, out=out, protocol_path=protocol,
            sets=tuple(sets or ()), cohort_seed=seed, workers=workers or os.cpu_count() or 1, ray=ray,
            tensorboard=tensorboard, progress=progress,
        )  # fmt: skip
        result = run_or_exit(lambda: run_comparison(opts))
        typer.echo(f"{len(result.outcomes)} arm runs finished; comparison in {result.out}")
        for path in result.files:
            typer.echo(f"  {path}")
        for r in result.failed:
            typer.echo(f"FAILED {r.name}: {r.error}", err=True)
        if result.failed:
            raise typer.Exit(1)
