"""Shared CLI helpers: error-to-exit-code mapping and JSON output."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from coadapt_study.errors import CoadaptError, SimulationInterruptedError

T = TypeVar("T")

#: The ``--protocol`` option shared by the commands.
ProtocolOpt = Annotated[
    Path | None, typer.Option("--protocol", help="Protocol YAML (default: protocols/coadaptation.yaml).")
]

#: Exit code for a refused request (bad input, missing file, invalid protocol).
EXIT_ERROR = 2
#: Exit code of a run stopped by Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130


def run_or_exit(fn: Callable[[], T]) -> T:
    """Call ``fn``; a CoadaptError becomes its message on stderr and exit code 2 (130 for an
    interrupted simulation, as for Ctrl-C)."""
    try:
        return fn()
    except CoadaptError as exc:
        for line in str(exc).splitlines() or [type(exc).__name__]:
            typer.echo(f"error: {line}", err=True)
        code = EXIT_INTERRUPTED if isinstance(exc, SimulationInterruptedError) else EXIT_ERROR
        raise typer.Exit(code) from None


def print_json(obj: dict[str, Any]) -> None:
    """One JSON object on stdout, nothing else."""
    sys.stdout.write(json.dumps(obj, sort_keys=False) + "\n")
    sys.stdout.flush()
