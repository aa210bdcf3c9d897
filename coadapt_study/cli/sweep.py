"""``coadapt sweep``: the arm comparison in every cell of a grid of protocol settings."""

from __future__ import annotations

import os
from typing import Annotated

import typer

from coadapt_study.arms import parse_arms
from coadapt_study.cli.arm_options import (
    ArmsOpt,
    CapOpt,
    CohortSeedOpt,
    ProgressOpt,
    ResumableOutOpt,
    TasksOpt,
    UnitsOpt,
    parse_tasks,
)
from coadapt_study.cli.common import ProtocolOpt, RayOpt, SetOpt, WorkersOpt, run_locked, run_or_exit


def register(app: typer.Typer) -> None:
    """Add ``sweep`` to ``app``."""

    @app.command(
        "sweep",
        epilog="Example: coadapt sweep --grid regime.human_share=0.3,0.5,0.8 --task 1,2 "
        "--arms ppo_only,coadaptive,coadaptive_recomputed,disturbance --units 10 --cap 200 --out runs/share",
    )
    def sweep_cmd(
        grid: Annotated[
            list[str],
            typer.Option(
                metavar="KEY=V1,V2",
                help="A grid axis: a protocol field's dotted path (as --set) or regime.human_share, and its "
                "values; repeatable (the cells are every combination).",
            ),
        ],
        task: TasksOpt,
        arms: ArmsOpt,
        units: UnitsOpt,
        cap: CapOpt,
        out: ResumableOutOpt,
        protocol: ProtocolOpt = None,
        sets: SetOpt = None,
        seed: CohortSeedOpt = 0,
        workers: WorkersOpt = None,
        ray: RayOpt = None,
        progress: ProgressOpt = True,
    ) -> None:
        """Run the comparison of `coadapt compare` in every cell of the grid: sweep.csv, sweep_stats.csv
        (each arm's ratio to ppo_only per cell), figures/ and sweep.md."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.simulate.comparison.sweep import (
            SweepOptions,
            run_sweep,
        )

        tasks = run_or_exit(lambda: parse_tasks(task))
        chosen = run_or_exit(lambda: parse_arms(arms))
        opts = SweepOptions(
            grid=tuple(grid), tasks=tasks, arms=chosen, units=units, cap=cap, out=out, protocol_path=protocol,
            sets=tuple(sets or ()), cohort_seed=seed, workers=workers or os.cpu_count() or 1, ray=ray,
            progress=progress,
        )  # fmt: skip
        result = run_locked(out, lambda: run_sweep(opts))
        runs = sum(len(v) for v in result.outcomes.values())
        typer.echo(f"{len(result.cells)} cells, {runs} arm runs finished; sweep in {result.out}")
        for path in result.files:
            typer.echo(f"  {path}")
        for r in result.failed:
            typer.echo(f"FAILED {r.name}: {r.error}", err=True)
        if result.failed:
            raise typer.Exit(1)
