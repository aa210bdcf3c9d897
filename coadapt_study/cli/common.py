"""Shared CLI helpers: error-to-exit-code mapping and JSON output."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from coadapt_study.errors import CoadaptError

T = TypeVar("T")

#: The ``--protocol`` option shared by the commands.
ProtocolOpt = Annotated[
    Path | None, typer.Option("--protocol", help="Protocol YAML (default: protocols/coadaptation.yaml).")
]

#: Exit code for a refused request (bad input, missing file, invalid protocol).
EXIT_ERROR = 2


def run_or_exit(fn: Callable[[], T]) -> T:
    """Call ``fn``; a CoadaptError becomes its message on stderr and exit code 2."""
    try:
        return fn()
    except CoadaptError as exc:
        for line in str(exc).splitlines() or [type(exc).__name__]:
            typer.echo(f"error: {line}", err=True)
        raise typer.Exit(EXIT_ERROR) from None


def print_json(obj: dict[str, Any]) -> None:
    """One JSON object on stdout, nothing else."""
    sys.stdout.write(json.dumps(obj, sort_keys=False) + "\n")
    sys.stdout.flush()
