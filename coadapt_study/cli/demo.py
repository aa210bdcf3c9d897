"""``coadapt demo``: one episode with the display and the rumble, on the session's path, no training.

The episode itself is :func:`coadapt_study.study.demo_episode.run_demo`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import ProtocolOpt, run_or_exit
from coadapt_study.human.device_registry import device_option_help


def register(app: typer.Typer) -> None:
    """Add ``demo`` to ``app``."""

    @app.command("demo", epilog="Example: coadapt demo --device keyboard")
    def demo(
        device: Annotated[str, typer.Option(help=device_option_help())] = "synthetic",
        protocol: ProtocolOpt = None,
        task: Annotated[int, typer.Option(min=1, max=3, help="The task of the episode.")] = 1,
        screenshot: Annotated[
            Path | None, typer.Option(help="Save one display frame (in contact, mid-episode) as PNG.")
        ] = None,
        display: Annotated[
            bool | None,
            typer.Option("--display/--no-display", help="Participant window (default: on for ps4/keyboard)."),
        ] = None,
        vibrotactile: Annotated[
            bool, typer.Option("--vibrotactile/--visual-only", help="Rumble feedback (eq. 13) or none.")
        ] = True,
    ) -> None:
        """One episode with the display and the rumble; a fixed, untrained AI presses, the human adds."""

        # imports mujoco and pinocchio: --help stays fast
        from coadapt_study.study.demo_episode import (
            DemoResult,
            format_summary,
            run_demo,
        )

        def go() -> DemoResult:
            return run_demo(
                device,
                protocol_path=protocol,
                task=task,
                screenshot=screenshot,
                display=display,
                vibrotactile=vibrotactile,
            )

        result = run_or_exit(go)
        for line in format_summary(result):
            typer.echo(line)
