"""``coadapt invite``: a participant's link to their online session."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import ProtocolOpt, SetOpt, run_or_exit


def register(app: typer.Typer) -> None:
    """Add ``invite`` to ``app``."""

    @app.command("invite", epilog="Example: coadapt invite --participant P21 --data participants")
    def invite(
        participant: Annotated[
            str, typer.Option(help="Pseudonymous id, e.g. P21 (pattern in the protocol).")
        ],
        data: Annotated[Path, typer.Option(help="Data folder the server serves.")] = Path("participants"),
        base_url: Annotated[
            str, typer.Option(help="The address participants open (the reverse proxy's https://HOST).")
        ] = "http://127.0.0.1:8000",
        protocol: ProtocolOpt = None,
        sets: SetOpt = None,
    ) -> None:
        """Print the participant's link, BASE/s/<token>. The token is stored only hashed: keep the link
        for the participant; inviting them again makes a new link and retires the old one."""
        from coadapt_study.serve.server import invite as make_link

        link = run_or_exit(lambda: make_link(data, participant, protocol, tuple(sets or ()), base_url))
        typer.echo(link)
