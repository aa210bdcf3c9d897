"""``coadapt sweep``: the arm comparison in every cell of a grid of protocol settings."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from coadapt_study.arms import arms_example
from coadapt_study.cli.arm_options import arm_run_command, report_runs
from coadapt_study.cli.common import run_locked


def register(app: typer.Typer) -> None:
    """Add ``sweep`` to ``app``."""

    @app.command(
        "sweep",
        epilog="Example: coadapt sweep --grid regime.human_share=0.3,0.5,0.8 --task 1,2 "
        f"--arms {arms_example()} --units 10 --cap 200 --out runs/share",
    )
    @arm_run_command
    def sweep_cmd(
        shared: dict[str, Any],
        grid: Annotated[
            list[str],
            typer.Option(
                metavar="KEY=V1,V2",
                help="A grid axis: a protocol field's dotted path (as --set) or regime.human_share, and its "
                "values; repeatable (the cells are every combination).",
            ),
        ],
    ) -> None:
        """Run the comparison of `coadapt compare` in every cell of the grid: sweep.csv, sweep_stats.csv
        (each arm's ratio to the reference arm per cell), figures/ and sweep.md."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.simulate.comparison.sweep import SweepOptions, run_sweep

        opts = SweepOptions(**shared, grid=tuple(grid))
        result = run_locked(opts.out, lambda: run_sweep(opts))
        runs = sum(len(v) for v in result.outcomes.values())
        report_runs(result, f"{len(result.cells)} cells, {runs} arm runs finished; sweep in {result.out}")
