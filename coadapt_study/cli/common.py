"""Shared CLI helpers: the options several commands take (``--protocol``, ``--set``, seeds), the mapping
of errors to exit codes, and JSON output."""

from __future__ import annotations

import json
import os
import socket
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar
from urllib.parse import urlsplit

import typer

from coadapt_study.errors import CoadaptError, SimulationInterruptedError, one_line
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.folders import check_output_path, output_lock

T = TypeVar("T")

#: The ``--protocol`` option shared by the commands.
ProtocolOpt = Annotated[
    Path | None, typer.Option("--protocol", help="Protocol YAML (default: protocols/coadaptation.yaml).")
]

#: ``--set KEY=VALUE`` (repeatable): one protocol field changed for this run, validated like the file.
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="KEY=VALUE",
        help="Change one protocol field for this run, by its dotted path (e.g. "
        "tasks.task1.reference_force_n=60); the value is YAML; repeatable. Recorded in the manifest.",
    ),
]

#: Upper bounds of counts the commands take: far beyond a study's (the protocol bounds baseline runs
#: at 1e6 episodes), small enough that no count overflows what it sizes.
MAX_EPISODES = 1_000_000
MAX_WORKERS = 256
MAX_RESAMPLES = 1_000_000


def protocol_source(protocol: Path | None, sets: list[str] | None) -> ProtocolSource:
    """The run's protocol: ``--protocol`` (default: the shipped one) with its ``--set`` overrides parsed
    (a malformed item is a one-line error)."""
    return run_or_exit(lambda: ProtocolSource.of(protocol, sets or ()))


#: Seconds ``--ray HOST:PORT`` is given to accept a connection before the command is refused.
RAY_CONNECT_TIMEOUT_S = 5.0


def check_ray_address(address: str | None) -> str | None:
    """``--ray``'s callback: an address with a port (``HOST:PORT``, ``ray://HOST:PORT``) must accept a TCP
    connection within :data:`RAY_CONNECT_TIMEOUT_S`, checked before anything is written (Ray itself
    retries an unreachable address for minutes, after the command has made its output folders).
    ``auto`` needs a cluster started on this machine (``RAY_ADDRESS``, or the address file ``ray start``
    writes), else it is refused here, before anything is written; ``local`` and other forms are left to
    Ray."""
    if address == "auto" and not ray_cluster_known():
        raise typer.BadParameter(
            "no Ray cluster runs on this machine (start one with 'ray start --head', or use --ray local)"
        )
    if address is None or ":" not in address:
        return address
    try:
        parts = urlsplit(address if "://" in address else f"ray://{address}")
        host, port = parts.hostname, parts.port
    except ValueError as exc:
        raise typer.BadParameter(f"{address!r} is not HOST:PORT ({exc})") from None
    if not host or port is None:
        raise typer.BadParameter(f"{address!r} is not HOST:PORT")
    try:
        socket.create_connection((host, port), timeout=RAY_CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise typer.BadParameter(f"no Ray cluster answers at {host}:{port} ({reason})") from None
    return address


def ray_cluster_known() -> bool:
    """Whether ``ray.init(address="auto")`` has a cluster to find: ``RAY_ADDRESS`` set, or the file
    ``<RAY_TMPDIR or /tmp>/ray/ray_current_cluster`` that ``ray start`` writes (Ray's own lookup order)."""
    if os.environ.get("RAY_ADDRESS"):
        return True
    root = Path(os.environ.get("RAY_TMPDIR") or tempfile.gettempdir())
    return (root / "ray" / "ray_current_cluster").is_file()


#: ``--workers``: the local worker processes of the simulation commands.
WorkersOpt = Annotated[
    int | None, typer.Option(min=1, max=MAX_WORKERS, help="Worker processes (default: CPU count).")
]

#: ``--ray``: run a simulation command's jobs as Ray tasks; a ``HOST:PORT`` is checked when parsed.
RayOpt = Annotated[
    str | None,
    typer.Option(
        callback=check_ray_address, help="Run the jobs as Ray tasks: a cluster address, or 'local'."
    ),
]


def check_tensorboard(folder: Path | None) -> Path | None:
    """``--tensorboard``'s callback: the folder must be writable and the TensorBoard extra installed,
    checked when the option is parsed, before any run starts (a one-line error and exit code 2)."""
    if folder is None:
        return None
    # imports SB3 (torch), and only when the option is given: --help stays fast
    from coadapt_study.ppo.tensorboard import check_available

    run_or_exit(lambda: check_output_path("--tensorboard", folder, None))
    run_or_exit(lambda: check_available(folder))
    return folder


#: ``--tensorboard``: also log PPO's statistics, one subfolder per training run; checked when parsed.
TensorboardOpt = Annotated[
    Path | None,
    typer.Option(
        callback=check_tensorboard,
        help="Also log PPO's statistics here, a folder per run (SB3's TensorBoard logger; needs the extra).",
    ),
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
    except OSError as exc:  # the system refused a file operation no writer turned into a CoadaptError
        where = f"{exc.filename}: " if exc.filename else ""
        typer.echo(f"error: {where}{exc.strerror or one_line(exc)}", err=True)
        raise typer.Exit(EXIT_ERROR) from None


def run_locked(out: Path, fn: Callable[[], T], option: str = "--out") -> T:
    """:func:`run_or_exit` with the output folder ``out`` locked for the whole call: a second command on the
    same folder is refused at once in one line (:func:`~coadapt_study.recording.folders.output_lock`)."""

    def locked() -> T:
        check_output_path(option, out, None)
        with output_lock(out, option):
            return fn()

    return run_or_exit(locked)


def print_json(obj: dict[str, Any]) -> None:
    """One JSON object on stdout, nothing else."""
    sys.stdout.write(json.dumps(obj, sort_keys=False) + "\n")
    sys.stdout.flush()
