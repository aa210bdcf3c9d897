"""``coadapt baseline``: the PPO-only comparison runs."""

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
from coadapt_study.errors import ProtocolError
from coadapt_study.recording.folders import output_lock, set_aside_unfinished_run
from coadapt_study.seeds import SEED_MAX


def parse_seeds(seed: int | None, seeds: str | None) -> list[int]:
    """``--seed 0`` or ``--seeds 0,1,2`` (one of them) as a list, each within 0..SEED_MAX."""
    if seeds is None:
        return [0 if seed is None else seed]
    if seed is not None:
        raise ProtocolError("--seed and --seeds: give one of them")
    try:
        out = [int(s) for s in seeds.split(",") if s.strip()]
    except ValueError:
        raise ProtocolError(f"--seeds: expected comma-separated integers, got {seeds[:60]!r}") from None
    if not out:
        raise ProtocolError(f"--seeds: no seed in {seeds!r}")
    bad = [s for s in out if not 0 <= s <= SEED_MAX]
    if bad:
        raise ProtocolError(f"--seeds: {bad[0]} is not within 0..{SEED_MAX} (stable-baselines3's seed range)")
    if len(set(out)) != len(out):
        raise ProtocolError(f"--seeds: a seed is given twice in {seeds!r}")
    return out


def register(app: typer.Typer) -> None:
    """Add ``baseline`` to ``app``."""

    @app.command("baseline", epilog="Example: coadapt baseline --task 1 --episodes 600 --seeds 0,1,2")
    def baseline(
        task: Annotated[int, typer.Option(min=1, max=3, help="Task 1, 2 or 3.")] = 1,
        episodes: Annotated[
            int | None, typer.Option(min=1, max=MAX_EPISODES, help="Episodes (default: the protocol's).")
        ] = None,
        seed: Annotated[int | None, typer.Option(min=0, max=SEED_MAX, help="Random seed (one run).")] = None,
        seeds: Annotated[str | None, typer.Option(help="Several runs, e.g. 0,1,2.")] = None,
        out: Annotated[
            Path | None,
            typer.Option(
                help="With --seed: the run folder; with --seeds: the parent of T{task}-s{seed}/ folders."
            ),
        ] = None,
        protocol: ProtocolOpt = None,
        json_out: Annotated[bool, typer.Option("--json", help="Print the summaries as JSON.")] = False,
        tensorboard: TensorboardOpt = None,
        sets: SetOpt = None,
    ) -> None:
        """Train PPO alone, one update per episode, with a test episode every N episodes."""
        # imports torch: --help stays fast
        from coadapt_study.ppo.baseline import run_baseline

        source = protocol_source(protocol, sets)

        def go() -> list[dict]:
            proto = source.load()
            seed_list = parse_seeds(seed, seeds)
            n = episodes or proto.learning.baseline.episodes[task]
            summaries = []
            for s in seed_list:
                if out is None:
                    folder = Path("runs") / f"T{task}-s{s}"
                elif seeds is None:  # --seed: --out is the run folder itself
                    folder = out
                else:
                    folder = out / f"T{task}-s{s}"
                bars: list[tqdm] = []  # the bar appears with the first episode, after the checks passed

                def tick(ep: int, row: dict, bars: list[tqdm] = bars, s: int = s) -> None:
                    if not bars:
                        bars.append(tqdm(total=n, desc=f"T{task} seed {s}", unit="ep", disable=json_out))
                    bars[0].update(1)
                    if row["test_mae_ratio"] != "":
                        bars[0].set_postfix(test_ratio=f"{row['test_mae_ratio']:.3f}", success=row["success"])

                with output_lock(folder):
                    aside = set_aside_unfinished_run(folder)
                    if aside is not None:
                        typer.echo(f"warning: {folder}: an unfinished run moved to {aside.name}", err=True)
                    try:
                        summary = run_baseline(
                            proto, task, n, s, folder, on_episode=tick, tensorboard=tensorboard
                        )
                    finally:
                        for bar in bars:
                            bar.close()  # the bar ends its line before any error is printed
                d = summary.as_dict() | {"out": str(folder)}
                summaries.append(d)
                if not json_out:
                    typer.echo(
                        f"{folder}: episodes_to_first_success = {d['episodes_to_first_success']}, "
                        f"episodes_to_sustained_success = {d['episodes_to_sustained_success']} "
                        f"(k = {d['sustain_tests']}), "
                        f"final test MAE {d['final_test_mae_n']:.2f} N "
                        f"({100 * d['final_test_mae_ratio']:.1f} %)"
                    )
            return summaries

        result = run_or_exit(go)
        if json_out:
            print_json({"runs": result})
