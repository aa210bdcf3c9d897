"""``coadapt power``: in-silico power of the planned tests from a pool of synthetic participants."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import (
    MAX_RESAMPLES,
    ProtocolOpt,
    RayOpt,
    SetOpt,
    WorkersOpt,
    protocol_source,
    run_locked,
    run_or_exit,
)
from coadapt_study.recording.folders import check_output_path
from coadapt_study.seeds import MAX_COHORT, SIMULATION_SEED_MAX


def parse_sizes(text: str) -> list[int]:
    """``"5,10,20"`` -> ``[5, 10, 20]``; a bad value is a one-line error naming it."""
    try:
        sizes = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise typer.BadParameter(f"{text[:60]!r}: expected comma-separated integers, e.g. 5,10,20") from None
    if not sizes:
        raise typer.BadParameter(f"{text!r}: give at least one cohort size")
    if any(not 2 <= n <= MAX_COHORT for n in sizes):
        raise typer.BadParameter(f"{text[:60]!r}: cohort sizes must be within 2..{MAX_COHORT}")
    return sizes


def register(app: typer.Typer) -> None:
    """Add ``power`` to ``app``."""

    @app.command(
        "power", epilog="Example: coadapt power --pool 400 --pools 2 --n 5,10,20 --resamples 1000 --out power"
    )
    def power_cmd(
        pool: Annotated[
            int, typer.Option(min=1, max=MAX_COHORT, help="Synthetic participants per condition in the pool.")
        ],
        n: Annotated[str, typer.Option("--n", help="Cohort sizes per condition, e.g. 5,10,20.")],
        resamples: Annotated[
            int, typer.Option(min=1, max=MAX_RESAMPLES, help="Cohorts drawn per size.")
        ] = 1000,
        out: Annotated[Path, typer.Option(help="Output folder (the pool is kept in it and reused).")] = Path(
            "power"
        ),
        protocol: ProtocolOpt = None,
        seed: Annotated[
            int, typer.Option(min=0, max=SIMULATION_SEED_MAX, help="Pool and resampling seed.")
        ] = 0,
        workers: WorkersOpt = None,
        ray: RayOpt = None,
        sets: SetOpt = None,
        pools: Annotated[
            int,
            typer.Option(
                min=1,
                max=MAX_COHORT,
                help="Disjoint pools the participants are split into; power.md shows their spread.",
            ),
        ] = 2,
    ) -> None:
        """Simulate synthetic participants once, split them into independent pools, draw cohorts of n per
        condition from each (resampled from a pool of at least 10 x n, else disjoint), and report how often
        each planned test of `coadapt analyze` finds the difference (power.csv, power_pools.csv, power.md)."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.simulate.cohort.power import run_power

        sizes = parse_sizes(n)
        run_or_exit(lambda: check_output_path("--out", out, None))
        source = protocol_source(protocol, sets)
        result = run_locked(
            out,
            lambda: run_power(
                pool,
                sizes,
                resamples,
                out,
                protocol=source,
                seed=seed,
                workers=workers or os.cpu_count() or 1,
                ray=ray,
                progress=True,
                pools=pools,
            ),
        )
        p = result.pool
        reused = "reused" if p.simulated == 0 else f"{p.simulated} simulated in {p.seconds / 60:.1f} min"
        typer.echo(f"pool: {p.participants} participants ({reused}) in {p.folder}")
        typer.echo(
            f"power: {result.paths['csv']}  pools: {result.paths['pools']}  report: {result.paths['report']}"
        )
        for warning in result.warnings:
            typer.echo(f"warning: {warning}", err=True)
        typer.echo("note: power is only as good as the synthetic participant model")
