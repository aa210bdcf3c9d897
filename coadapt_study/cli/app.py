"""The ``coadapt`` command: a thin Typer layer over the library.

Each command lives in its own module with a ``register(app)`` function; this module assembles them
and is the only place (with :func:`coadapt_study.cli.common.run_or_exit`) that turns errors into exit
codes.
"""

from __future__ import annotations

import click
import typer

from coadapt_study.cli import analyze, baseline, bench, demo, devices, protocol, retrain, run, simulate
from coadapt_study.cli.common import EXIT_ERROR


def build_app() -> typer.Typer:
    """The assembled Typer application."""
    app = typer.Typer(
        name="coadapt",
        no_args_is_help=True,
        add_completion=False,
        help="Run, simulate and analyse a human-robot co-adaptation study for contact-rich tasks.",
    )
    run.register(app)
    retrain.register(app)
    simulate.register(app)
    protocol.register(app)
    baseline.register(app)
    bench.register(app)
    devices.register(app)
    analyze.register(app)
    demo.register(app)
    return app


app = build_app()


def one_line_usage_error(exc: click.UsageError) -> str:
    """A usage error (bad option value, unknown option, missing option) as one line naming the option
    and the value given, e.g. ``coadapt run: Invalid value for '--task': 7 is not in the range 1<=x<=3.``"""
    command = exc.ctx.command_path if exc.ctx is not None else "coadapt"
    message = " ".join(exc.format_message().split())
    return f"error: {command}: {message}"


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point; returns the exit code (``python -m coadapt_study`` exits with it).

    Click's own usage errors are printed as one line (:func:`one_line_usage_error`) with exit code 2,
    instead of Typer's boxed help; ``--help`` and the commands themselves behave as usual.
    """
    try:
        code = app(args=argv, standalone_mode=False)
    except click.exceptions.NoArgsIsHelpError as exc:
        typer.echo(exc.ctx.get_help() if exc.ctx is not None else str(exc))
        return 0
    except click.UsageError as exc:
        typer.echo(one_line_usage_error(exc), err=True)
        return EXIT_ERROR
    except click.exceptions.Abort:
        typer.echo("error: aborted", err=True)
        return 130
    except click.exceptions.Exit as exc:
        return exc.exit_code
    return code if isinstance(code, int) else 0
