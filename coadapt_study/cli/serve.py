"""``coadapt serve``: a study session in each participant's own browser, with their own pad."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import ProtocolOpt, RayOpt, SetOpt, run_or_exit


def register(app: typer.Typer) -> None:
    """Add ``serve`` to ``app``."""

    @app.command("serve", epilog="Example: coadapt serve --data participants --port 8000")
    def serve(
        data: Annotated[Path, typer.Option(help="Data folder (one sub-folder per participant).")] = Path(
            "participants"
        ),
        protocol: ProtocolOpt = None,
        host: Annotated[
            str, typer.Option(help="Address to listen on (127.0.0.1: this machine only; see docs/online.md).")
        ] = "127.0.0.1",
        port: Annotated[int, typer.Option(min=1, max=65535, help="TCP port.")] = 8000,
        workers: Annotated[
            int | None, typer.Option(min=1, max=256, help="Most live sessions at once (one process each).")
        ] = None,
        origin: Annotated[
            list[str] | None,
            typer.Option(
                metavar="URL",
                help="A page origin allowed besides the server's own (the proxy's https://HOST).",
            ),
        ] = None,
        synthetic: Annotated[
            int,
            typer.Option(
                min=0, max=64, help="Demo: this many synthetic participants connect over the socket."
            ),
        ] = 0,
        ray: RayOpt = None,
        sets: SetOpt = None,
    ) -> None:
        """Serve the protocol to participants' browsers: consent, pad check, tasks and questionnaires.

        Each participant opens the link `coadapt invite` printed; their session runs in its own worker
        process on this machine (with --ray: a Ray actor on the cluster) with the same code and files as
        `coadapt run`. The admin dashboard's link (with its token) is printed at start.
        """
        # imports uvicorn and the app: --help stays fast
        from coadapt_study.serve.server import ServeOptions, run_server

        opts = ServeOptions(
            data=data,
            protocol_path=protocol,
            overrides=tuple(sets or ()),
            host=host,
            port=port,
            max_sessions=workers,
            allowed_origins=tuple(origin or ()),
            synthetic=synthetic,
            ray=ray,
        )
        try:
            run_or_exit(lambda: run_server(opts, typer.echo))
        except KeyboardInterrupt:
            typer.echo("coadapt serve: stopped; sessions in progress resume when their participants return")
