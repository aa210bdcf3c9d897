"""``coadapt export``: recorded sessions in other tools' formats (Minari datasets for offline RL)."""

from __future__ import annotations

import importlib.util
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import run_locked
from coadapt_study.errors import ExportError

#: The extra that installs what ``--format minari`` needs.
MINARI_EXTRA = "coadapt-study[export]"


class ExportFormat(StrEnum):
    """Formats ``coadapt export`` writes."""

    MINARI = "minari"


def _require(package: str, extra: str) -> None:
    if importlib.util.find_spec(package) is None:
        raise ExportError(
            f"--format {package}: the {package!r} package is not installed (pip install '{extra}')"
        )


def export_command(
    out: Annotated[
        Path, typer.Option("--out", help="New or empty folder: the Minari datasets root written.")
    ],
    fmt: Annotated[ExportFormat, typer.Option("--format", help="Dataset format.")] = ExportFormat.MINARI,
    data: Annotated[
        Path, typer.Option("--data", help="Participants data root (one folder per participant).")
    ] = Path("participants"),
    participants: Annotated[
        str | None, typer.Option("--participants", help="Participant ids, e.g. P01,P02 (default: all).")
    ] = None,
    phases: Annotated[
        str, typer.Option("--phases", help="Episode phases, e.g. human,test (human: the training episodes).")
    ] = "human",
) -> None:
    """Write recorded episodes as one Minari dataset per task (coadapt/Task<T>/<phases>-v0): executed
    actions, the AI's action and the human's force in infos, participant and condition in the episode
    metadata, and an env_spec from which dataset.recover_environment() builds the env."""

    def run():
        _require(fmt.value, MINARI_EXTRA)
        # imports pandas and pyarrow: --help stays fast
        from coadapt_study.export.episodes import (
            parse_participants,
            parse_phases,
        )

        # imports minari and gymnasium: --help stays fast
        from coadapt_study.export.minari_dataset import export_minari, remove_stale_staging

        for folder in remove_stale_staging(out):  # the output lock is held: no export is writing it
            typer.echo(f"warning: removed {folder}, left by an export that was killed", err=True)
        return export_minari(data, out, parse_participants(participants), parse_phases(phases))

    result = run_locked(out, run)
    for message in result.skipped:
        typer.echo(f"warning: {message}", err=True)
    for d in result.datasets:
        typer.echo(f"{d.dataset_id}: {d.episodes} episodes, {d.steps} steps")
    typer.echo(
        f"{result.episodes} episodes in {len(result.datasets)} dataset(s), "
        f"{result.bytes_on_disk / 1e6:.2f} MB, {result.seconds:.1f} s: {result.out} "
        f"(load with MINARI_DATASETS_PATH={result.out})"
    )


def register(app: typer.Typer) -> None:
    """Add the ``export`` command to ``app``."""
    app.command(
        "export",
        epilog="Example: coadapt export --format minari --data participants --phases human --out datasets",
    )(export_command)
