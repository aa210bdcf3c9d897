"""``coadapt compare``: the ablation comparison alone, on paired units, with survival statistics."""

from __future__ import annotations

import os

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
from coadapt_study.cli.common import (
    ProtocolOpt,
    RayOpt,
    SetOpt,
    TensorboardOpt,
    WorkersOpt,
    run_locked,
    run_or_exit,
)


def register(app: typer.Typer) -> None:
    """Add ``compare`` to ``app``."""

    @app.command(
        "compare",
        epilog="Example: coadapt compare --task 1,2 --arms ppo_only,coadaptive,coadaptive_recomputed "
        "--units 10 --cap 150 --workers 2 --out runs/compare",
    )
    def compare_cmd(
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
        tensorboard: TensorboardOpt = None,
        progress: ProgressOpt = True,
    ) -> None:
        """Train the chosen arms on paired units and compare them: comparison.csv, comparison_stats.csv,
        Kaplan-Meier curves and comparison.md."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.simulate.comparison.compare import (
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
        result = run_locked(out, lambda: run_comparison(opts))
        typer.echo(f"{len(result.outcomes)} arm runs finished; comparison in {result.out}")
        for path in result.files:
            typer.echo(f"  {path}")
        for r in result.failed:
            typer.echo(f"FAILED {r.name}: {r.error}", err=True)
        if result.failed:
            raise typer.Exit(1)
