"""The ``coadapt`` command: a thin Typer layer over the library.

Each command lives in its own module with a ``register(app)`` function; this module assembles them
and is the only place (with :func:`coadapt_study.cli.common.run_or_exit`) that turns errors into exit
codes.
"""

from __future__ import annotations

import typer

from coadapt_study.cli import analyze, baseline, bench, demo, devices, power, protocol, retrain, run, simulate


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
    power.register(app)
    demo.register(app)
    return app


app = build_app()


def main() -> None:
    """Console-script entry point."""
    app()
