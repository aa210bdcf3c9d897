"""``coadapt simulate``: the whole study in silico with a synthetic cohort."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.arms import BASELINE_ARM, arm_names_help, parse_arms
from coadapt_study.cli.common import (
    MAX_EPISODES,
    ProtocolOpt,
    RayOpt,
    SetOpt,
    TensorboardOpt,
    WorkersOpt,
    run_locked,
    run_or_exit,
)
from coadapt_study.seeds import MAX_COHORT, SIMULATION_SEED_MAX


def register(app: typer.Typer) -> None:
    """Add ``simulate`` to ``app``."""

    @app.command("simulate", epilog="Example: coadapt simulate --cohort 10 --seed 0 --workers 2")
    def simulate_cmd(
        cohort: Annotated[
            int, typer.Option(min=1, max=MAX_COHORT, help="Number of synthetic participants.")
        ] = 10,
        protocol: ProtocolOpt = None,
        seed: Annotated[
            int,
            typer.Option(min=0, max=SIMULATION_SEED_MAX, help="Cohort seed (personas, sessions, baselines)."),
        ] = 0,
        out: Annotated[Path, typer.Option(help="Output folder: participants/, runs/, analysis/.")] = Path(
            "simulation"
        ),
        workers: WorkersOpt = None,
        ray: RayOpt = None,
        baselines: Annotated[
            bool, typer.Option("--baselines/--no-baselines", help="Run the PPO-only runs.")
        ] = True,
        arms: Annotated[
            str,
            typer.Option(help=f"Ablation arms, comma-separated, 'all' or 'none'. {arm_names_help()}."),
        ] = "all",
        seeds: Annotated[
            int | None, typer.Option(min=1, max=1000, help="Baseline seeds 0..K-1 (default: the protocol's).")
        ] = None,
        baseline_episodes: Annotated[
            int | None,
            typer.Option(
                min=1,
                max=MAX_EPISODES,
                help="Cap on episodes per baseline and arm run (default: the protocol's).",
            ),
        ] = None,
        tensorboard: TensorboardOpt = None,
        sets: SetOpt = None,
    ) -> None:
        """Sample a cohort, run every participant's protocol, the baselines and the retraining; analyse."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.simulate.cohort.runner import (
            SimulationOptions,
            simulate,
        )

        chosen = run_or_exit(lambda: parse_arms(arms))
        opts = SimulationOptions(
            cohort=cohort,
            protocol_path=protocol,
            overrides=tuple(sets or ()),
            seed=seed,
            out=out,
            workers=workers or os.cpu_count() or 1,
            ray=ray,
            baselines=baselines,
            arms=chosen,
            seeds=seeds,
            baseline_episodes=baseline_episodes,
            tensorboard=tensorboard,
        )
        result = run_locked(out, lambda: simulate(opts))
        ok = [r for r in result.results if r.ok]
        typer.echo(f"{len(ok)}/{len(result.results)} jobs finished; data in {result.out}")
        if result.arms_from_baselines:
            n = len(result.arms_from_baselines)
            typer.echo(f"{n} {BASELINE_ARM} arm runs read from the finished baselines (not trained again)")
        for r in result.failed:
            typer.echo(f"FAILED {r.name}: {r.error}", err=True)
        if result.report is not None:
            typer.echo(f"report: {result.report}")
        if result.reproduction is not None:
            typer.echo(f"reproduction: {result.reproduction}")
        if result.comparison is not None:
            typer.echo(f"comparison: {result.comparison}")
        if result.failed:
            raise typer.Exit(1)
