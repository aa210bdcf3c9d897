"""``coadapt analyze``: recorded data in, tables, figures and report.md out."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import EXIT_ERROR
from coadapt_study.errors import CoadaptError
from coadapt_study.recording.folders import output_lock


def analyze_command(
    data: Annotated[
        Path, typer.Option("--data", help="Participants data root (participants.csv + one folder each).")
    ] = Path("participants"),
    baseline: Annotated[
        Path | None, typer.Option("--baseline", help="PPO-only baseline runs folder (e.g. runs/); optional.")
    ] = None,
    out: Annotated[
        Path, typer.Option("--out", help="Output folder for CSV tables, PNG figures and report.md.")
    ] = Path("analysis"),
) -> None:
    """Analyse recorded sessions: Likert shares, dominance, learning curves, test force error, outcomes."""
    # imports pandas, matplotlib and pingouin: --help stays fast
    from coadapt_study.analysis.api import analyze

    new = not out.exists()
    try:
        with output_lock(out):
            try:
                result = analyze(data, baseline, out)
            except CoadaptError:
                if new:  # every file in it is this failed run's (derived, never data): none is left
                    shutil.rmtree(out, ignore_errors=True)
                raise
    except CoadaptError as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        typer.echo(f"error: {message}", err=True)
        raise typer.Exit(EXIT_ERROR) from None
    ok = result.success_rates.loc[result.success_rates["condition"] == "all"]
    rates = (
        ", ".join(f"task {r.task} {r.successful}/{r.tested}" for r in ok.itertuples(index=False) if r.tested)
        or "no test episodes"
    )
    typer.echo(f"report: {result.report}")
    typer.echo(
        f"{result.n_participants} participant(s), tasks {', '.join(map(str, result.tasks)) or 'none'}; "
        f"success {rates}; {len(result.figures)} figure(s), {len(result.tables)} table(s); "
        f"{len(result.issues)} data issue(s)"
    )


def register(app: typer.Typer) -> None:
    """Add the ``analyze`` command to ``app``."""
    app.command(
        "analyze", epilog="Example: coadapt analyze --data participants --baseline runs --out analysis"
    )(analyze_command)
