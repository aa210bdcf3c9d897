"""The ``coadapt`` command: a thin Typer layer over the library.

Each command lives in its own module with a ``register(app)`` function; this module assembles them
and is the only place (with :func:`coadapt_study.cli.common.run_or_exit`) that turns errors into exit
codes.
"""

from __future__ import annotations

import sys
from typing import Annotated, NoReturn

import typer
from pydantic import ValidationError

# Typer >= 0.22 vendors Click: its usage errors are these classes, not the click package's.
from typer._click import exceptions as click_exc

from coadapt_study import __version__
from coadapt_study.cli import (
    analyze,
    baseline,
    bench,
    compare,
    demo,
    devices,
    export,
    invite,
    power,
    protocol,
    regime,
    results,
    retrain,
    run,
    serve,
    simulate,
    sweep,
)
from coadapt_study.cli.common import EXIT_ERROR


def _print_version(value: bool) -> None:
    """``--version``: print the package version and exit 0."""
    if value:
        typer.echo(f"coadapt-study {__version__}")
        raise typer.Exit(0)


#: The root's ``--version`` option (eager: handled before any command is parsed). A flag takes no value:
#: the empty metavar keeps Typer's help from showing it a ``<bool>`` type.
VersionOpt = Annotated[
    bool,
    typer.Option(
        "--version", help="Print the version and exit.", is_eager=True, callback=_print_version, metavar=""
    ),
]


def build_app() -> typer.Typer:
    """The assembled Typer application."""
    app = typer.Typer(
        name="coadapt",
        no_args_is_help=True,
        add_completion=True,  # --install-completion / --show-completion (Typer's shell completion)
        help="Run, simulate and analyse a human-robot co-adaptation study for contact-rich tasks.",
    )

    @app.callback()
    def _root(version: VersionOpt = False) -> None:
        """Run, simulate and analyse a human-robot co-adaptation study for contact-rich tasks."""

    run.register(app)
    retrain.register(app)
    simulate.register(app)
    compare.register(app)
    sweep.register(app)
    regime.register(app)
    protocol.register(app)
    baseline.register(app)
    bench.register(app)
    devices.register(app)
    analyze.register(app)
    export.register(app)
    power.register(app)
    results.register(app)
    demo.register(app)
    serve.register(app)
    invite.register(app)
    return app


app = build_app()


def one_line_usage_error(exc: click_exc.UsageError) -> str:
    """A usage error (bad option value, unknown option, missing option) as one line naming the command,
    the option and the value given, e.g.
    ``error: coadapt run: Invalid value for '--task': Input should be less than or equal to 3 (got '7')``."""
    command = exc.ctx.command_path if exc.ctx is not None else "coadapt"
    message = " ".join(exc.format_message().split()).rstrip(".")
    cause = exc.__cause__
    if isinstance(cause, ValidationError) and cause.errors():
        message += f" (got {cause.errors()[0].get('input')!r})"
    return f"error: {command}: {message}"


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point; returns the exit code (``python -m coadapt_study`` exits with it).

    The program is named ``coadapt`` however it was started (``python -m coadapt_study`` too), in the
    usage line and the errors. Click's own usage errors are printed as one line
    (:func:`one_line_usage_error`) with exit code 2, instead of Typer's boxed help; ``--help`` and the
    commands themselves behave as usual.
    """
    try:
        code = app(args=argv, prog_name="coadapt", standalone_mode=False)
    except click_exc.NoArgsIsHelpError as exc:
        typer.echo(exc.ctx.get_help() if exc.ctx is not None else str(exc))
        return 0
    except click_exc.UsageError as exc:
        typer.echo(one_line_usage_error(exc), err=True)
        return EXIT_ERROR
    except typer.Abort:
        typer.echo("error: aborted", err=True)
        return 130
    except typer.Exit as exc:
        return exc.exit_code
    return code if isinstance(code, int) else 0


def exit_with_main() -> NoReturn:
    """``python -m coadapt_study``: run :func:`main` and exit with its code (the CLI layer owns the exit)."""
    sys.exit(main())
