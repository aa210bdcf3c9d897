"""``coadapt regime``: the human's share of each task and the geometry each target share sets."""

from __future__ import annotations

from typing import Annotated

import typer

from coadapt_study.cli.arm_options import parse_tasks
from coadapt_study.cli.common import ProtocolOpt, SetOpt, protocol_source, run_or_exit


def register(app: typer.Typer) -> None:
    """Add ``regime`` to ``app``."""

    @app.command("regime", epilog="Example: coadapt regime --task 1 --share 0.3,0.5,0.8")
    def regime_cmd(
        protocol: ProtocolOpt = None,
        sets: SetOpt = None,
        task: Annotated[str, typer.Option(help="Task, or tasks comma-separated (1, 2, 3).")] = "1,2,3",
        share: Annotated[
            str, typer.Option(help="Target values of regime.human_share, comma-separated.")
        ] = "0.2,0.3,0.5,0.8,1,1.5",
    ) -> None:
        """Measure each task's regime.human_share, the smallest share it can be set to, and the z offset
        and error bound each target share sets (held-action episodes; about a minute of CPU for the
        defaults). Prints the Markdown tables of the regime page."""
        # imports the simulator: --help stays fast
        from coadapt_study.regime.share_table import parse_shares, share_markdown

        source = protocol_source(protocol, sets)
        tasks = run_or_exit(lambda: parse_tasks(task))
        shares = run_or_exit(lambda: parse_shares(share))
        typer.echo(run_or_exit(lambda: share_markdown(source.load(), tasks, shares)), nl=False)
