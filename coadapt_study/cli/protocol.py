"""``coadapt protocol check FILE``: validate a protocol file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import EXIT_ERROR
from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.loader import load_protocol


def register(app: typer.Typer) -> None:
    """Add the ``protocol`` command group to ``app``."""
    group = typer.Typer(
        no_args_is_help=True,
        help="Protocol files: validate them.",
        epilog="Example: coadapt protocol check protocols/coadaptation.yaml",
    )

    @group.command("check", epilog="Example: coadapt protocol check protocols/coadaptation.yaml")
    def check(file: Annotated[Path, typer.Argument(help="Protocol YAML file.")]) -> None:
        """Print "ok", or one line per error with the field's location and the bad value."""
        try:
            load_protocol(file)
        except ProtocolError as exc:
            for line in str(exc).splitlines():
                typer.echo(line, err=True)
            raise typer.Exit(EXIT_ERROR) from None
        typer.echo("ok")

    app.add_typer(group, name="protocol")
