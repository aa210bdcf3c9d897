"""``coadapt run``: run a participant through the protocol (or one task of it)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import EXIT_ERROR, EXIT_INTERRUPTED, ProtocolOpt, SetOpt
from coadapt_study.errors import CoadaptError, ConsentError
from coadapt_study.human.device_registry import device_option_help
from coadapt_study.seeds import SESSION_SEED_MAX

#: Exit code when the participant does not consent (nothing recorded).
EXIT_NO_CONSENT = 3


def register(app: typer.Typer) -> None:
    """Add ``run`` to ``app``."""

    @app.command("run", epilog="Example: coadapt run --participant P01 --device synthetic")
    def run(
        participant: Annotated[
            str, typer.Option(help="Pseudonymous id, e.g. P03 (pattern in the protocol).")
        ],
        task: Annotated[int | None, typer.Option(min=1, max=3, help="Run only this task's block.")] = None,
        protocol: ProtocolOpt = None,
        device: Annotated[str, typer.Option(help=device_option_help())] = "synthetic",
        data: Annotated[Path, typer.Option(help="Data folder (one sub-folder per participant).")] = Path(
            "participants"
        ),
        resume: Annotated[bool, typer.Option(help="Continue a participant whose data exists.")] = False,
        answers: Annotated[
            Path | None, typer.Option(help="YAML/JSON answers: questionnaire id -> item id -> value.")
        ] = None,
        display: Annotated[
            bool | None,
            typer.Option("--display/--no-display", help="Participant window (default: on for ps4/keyboard)."),
        ] = None,
        seed: Annotated[
            int | None,
            typer.Option(
                min=0,
                max=SESSION_SEED_MAX,
                help="Base seed (default: derived from the id); block seeds add the task.",
            ),
        ] = None,
        screenshot: Annotated[
            Path | None, typer.Option(help="Save one display frame (after the first episode) as PNG.")
        ] = None,
        screenshot_dir: Annotated[
            Path | None,
            typer.Option(help="Save one PNG per distinct participant page (consent, items, breaks, task)."),
        ] = None,
        rerun: Annotated[
            bool, typer.Option("--rerun", help="Live experimenter view: spawn the Rerun viewer.")
        ] = False,
        rerun_save: Annotated[
            Path | None, typer.Option(help="Record the live experimenter view to this .rrd file.")
        ] = None,
        sets: SetOpt = None,
    ) -> None:
        """Consent, questionnaires, co-adaptive task blocks with test episodes; recorded crash-safely.

        Without --task the whole protocol runs in order and what is done is skipped; blocks the protocol
        marks selected_only (Task 3) run only when asked for with --task.
        """
        # imports torch: --help stays fast
        from coadapt_study.study.session.run import (
            SessionOptions,
            run_session,
        )

        opts = SessionOptions(
            participant=participant,
            task=task,
            protocol_path=protocol,
            overrides=tuple(sets or ()),
            device=device,
            data=data,
            resume=resume,
            answers=answers,
            display=display,
            seed=seed,
            screenshot=screenshot,
            screenshot_dir=screenshot_dir,
            rerun=rerun,
            rerun_save=rerun_save,
        )
        try:
            result = run_session(opts)
        except ConsentError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(EXIT_NO_CONSENT) from None
        except KeyboardInterrupt:
            typer.echo(
                f"error: interrupted (Ctrl-C); the completed episodes of {participant} are kept: "
                "run the same command with --resume to continue",
                err=True,
            )
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except CoadaptError as exc:
            for line in str(exc).splitlines():
                typer.echo(f"error: {line}", err=True)
            raise typer.Exit(EXIT_ERROR) from None
        for b in result.blocks:
            verdict = "n/a" if b.test is None else ("success" if b.test.success else "no success")
            typer.echo(
                f"{result.participant} task {b.task}: {b.episodes} episodes"
                + (" (ended early)" if b.ended_early else "")
                + f", test: {verdict}"
            )
        for s in result.skipped:
            typer.echo(f"{result.participant}: skipped {s}")
        if result.folder is not None:
            typer.echo(f"data: {result.folder}")
