"""``coadapt retrain``: continue a human-trained model autonomously."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from tqdm import tqdm

from coadapt_study.cli.common import (
    MAX_EPISODES,
    ProtocolOpt,
    SetOpt,
    TensorboardOpt,
    print_json,
    protocol_source,
    run_or_exit,
)
from coadapt_study.recording.folders import set_aside_unfinished_run
from coadapt_study.seeds import SEED_MAX


def register(app: typer.Typer) -> None:
    """Add ``retrain`` to ``app``."""

    @app.command("retrain", epilog="Example: coadapt retrain --participant P07 --task 2 --episodes 150")
    def retrain(
        participant: Annotated[str, typer.Option(help="Participant id, e.g. P07.")],
        task: Annotated[int, typer.Option(min=1, max=3)],
        episodes: Annotated[
            int, typer.Option(min=1, max=MAX_EPISODES, help="Autonomous episodes (the paper: 150).")
        ] = 150,
        seed: Annotated[
            int, typer.Option(min=0, max=SEED_MAX, help="Random seed of the autonomous run.")
        ] = 0,
        data: Annotated[Path, typer.Option(help="Data folder.")] = Path("participants"),
        protocol: ProtocolOpt = None,
        json_out: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
        tensorboard: TensorboardOpt = None,
        sets: SetOpt = None,
        other_protocol: Annotated[
            bool,
            typer.Option(
                "--other-protocol",
                help="Retrain under a --protocol/--set other than the one the participant was recorded "
                "with, on purpose (both hashes go into the run's manifest).",
            ),
        ] = False,
    ) -> None:
        """Continue the participant's final policy with PPO alone; the human-phase data is not touched."""
        # imports torch: --help stays fast
        from coadapt_study.study.retrain import (
            retrain_folder,
            retrain_participant,
        )

        source = protocol_source(protocol, sets)

        bars: list[tqdm] = []  # the bar appears with the first episode, after every check has passed

        def tick(ep: int, row: dict) -> None:
            if not bars:
                bars.append(
                    tqdm(total=episodes, desc=f"{participant} T{task} retrain", unit="ep", disable=json_out)
                )
            bars[0].update(1)
            if row["test_mae_ratio"] != "":
                bars[0].set_postfix(test_ratio=f"{row['test_mae_ratio']:.3f}")

        def run() -> object:
            aside = set_aside_unfinished_run(retrain_folder(data, participant, task, seed))
            if aside is not None:  # a run a crash or a full disk cut short: this one starts it again
                typer.echo(f"warning: an unfinished retrain moved to {aside}", err=True)
            try:
                return retrain_participant(
                    participant,
                    task,
                    episodes,
                    seed=seed,
                    data=data,
                    protocol=source,
                    on_episode=tick,
                    tensorboard=tensorboard,
                    other_protocol=other_protocol,
                    warn=lambda line: typer.echo(line, err=True),
                )
            finally:
                for bar in bars:
                    bar.close()  # the bar ends its line before any error is printed

        summary = run_or_exit(run)
        d = summary.as_dict() | {"out": str(retrain_folder(data, participant, task, seed))}
        if json_out:
            print_json(d)
        else:
            first, sustained = d["total_episodes_to_first_success"], d["total_episodes_to_sustained_success"]
            typer.echo(
                f"{participant} task {task}: {d['prior_episodes']} human + {episodes} autonomous episodes; "
                f"episodes (human + autonomous) to first success = "
                f"{first if first is not None else 'not reached'}, to sustained success "
                f"(k = {d['sustain_tests']}) = {sustained if sustained is not None else 'not reached'}; "
                f"final test MAE {d['final_test_mae_n']:.2f} N ({100 * d['final_test_mae_ratio']:.1f} %)"
            )
