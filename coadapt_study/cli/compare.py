"""``coadapt compare``: the ablation comparison alone, on paired units, with survival statistics."""

from __future__ import annotations

from typing import Any

import typer

from coadapt_study.arms import arms_example
from coadapt_study.cli.arm_options import arm_run_command, report_runs
from coadapt_study.cli.common import TensorboardOpt, run_locked


def register(app: typer.Typer) -> None:
    """Add ``compare`` to ``app``."""

    @app.command(
        "compare",
        epilog=f"Example: coadapt compare --task 1,2 --arms {arms_example()} "
        "--units 10 --cap 150 --workers 2 --out runs/compare",
    )
    @arm_run_command
    def compare_cmd(shared: dict[str, Any], tensorboard: TensorboardOpt = None) -> None:
        """Train the chosen arms on paired units and compare them: comparison.csv, comparison_stats.csv,
        Kaplan-Meier curves and comparison.md."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.simulate.comparison.compare import ComparisonOptions, run_comparison

        opts = ComparisonOptions(**shared, tensorboard=tensorboard)
        result = run_locked(opts.out, lambda: run_comparison(opts))
        report_runs(result, f"{len(result.outcomes)} arm runs finished; comparison in {result.out}")
