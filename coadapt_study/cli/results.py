"""``coadapt results``: ship a result's tables under ``docs/results/<name>/`` and render the README's and
the docs' result tables from them (:mod:`coadapt_study.analysis.results_tables`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.analysis.results_tables import (
    documentation_pages,
    render_file,
    result_folder,
    ship_results,
    stale_tables,
)
from coadapt_study.cli.common import run_or_exit

RootOpt = Annotated[Path, typer.Option(help="Repository root: marker paths are relative to it.")]


def register(app: typer.Typer) -> None:
    """Add ``results render`` and ``results ship`` to ``app``."""
    results = typer.Typer(
        help="Shipped result tables and the docs' tables rendered from them.",
        epilog="Example: coadapt results render --check",
    )
    app.add_typer(results, name="results")

    @results.command("render", epilog="Example: coadapt results render --check")
    def render_cmd(
        pages: Annotated[
            list[Path] | None,
            typer.Option(
                "--page",
                metavar="PAGE",
                help="A page to render; repeatable (default: README.md and docs/**/*.md).",
            ),
        ] = None,
        root: RootOpt = Path("."),
        check: Annotated[
            bool, typer.Option("--check", help="Change nothing; exit 1 if a table differs from its CSV.")
        ] = False,
    ) -> None:
        """Rewrite every table between results-table markers from the CSV its marker names."""
        targets = list(pages) if pages else documentation_pages(root)
        if check:
            stale = run_or_exit(lambda: stale_tables(targets, root))
            for line in stale:
                typer.echo(line, err=True)
            if stale:
                raise typer.Exit(1)
            typer.echo(f"{len(targets)} page(s): every results table equals its CSV")
            return
        changed = run_or_exit(lambda: [p for p in targets if render_file(p, root)])
        typer.echo(
            f"{len(changed)} of {len(targets)} page(s) rewritten" + "".join(f"\n  {p}" for p in changed)
        )

    @results.command(
        "ship",
        epilog='Example: coadapt results ship runs/compare --name task1-task2 --command "coadapt compare '
        '--task 1,2 ..." --rule behaviour --endpoint episodes_to_sustained_success',
    )
    def ship_cmd(
        source: Annotated[
            Path, typer.Argument(help="The output folder of coadapt compare, sweep, power or simulate.")
        ],
        name: Annotated[str, typer.Option(help="The result's folder name under docs/results/.")],
        command: Annotated[str, typer.Option(help="The exact command that made the result.")],
        rule: Annotated[str, typer.Option(help="learning.coadaptive.importance of the run's protocol.")],
        endpoint: Annotated[str, typer.Option(help="The endpoint the docs quote from this result.")],
        root: RootOpt = Path("."),
        replace: Annotated[
            bool, typer.Option(help="Write over a result already shipped under name.")
        ] = False,
    ) -> None:
        """Copy a result's small tables and settings to docs/results/<name>/ with a README of its command;
        from a comparison's or sweep's arm runs, also forces.csv (per episode, the AI's and the human's
        press and the test error) and ratchet.csv (which runs ratcheted)."""
        files = run_or_exit(
            lambda: ship_results(
                source,
                result_folder(root, name),
                command=command,
                rule=rule,
                endpoint=endpoint,
                replace=replace,
            )
        )
        typer.echo("\n".join(str(f) for f in files))
