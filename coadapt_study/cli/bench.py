"""``coadapt bench ...``: benchmarks printing one JSON object each."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.cli.common import ProtocolOpt, print_json, run_or_exit
from coadapt_study.protocol.loader import load_protocol

JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object (default: a table).")]


def _emit(result: dict, json_out: bool) -> None:
    if json_out:
        print_json(result)
    else:
        for k, v in result.items():
            typer.echo(f"{k:>22}: {v}")


def register(app: typer.Typer) -> None:
    """Add the ``bench`` command group to ``app``."""
    bench = typer.Typer(
        no_args_is_help=True,
        help="Benchmarks (JSON on stdout).",
        epilog="Example: coadapt bench control --json",
    )

    @bench.command("control", epilog="Example: coadapt bench control --json --first-step-runs 0")
    def control(
        json_out: JsonOpt = False,
        protocol: ProtocolOpt = None,
        batches: Annotated[int, typer.Option(min=3, help="Interleaved batches per measurement.")] = 15,
        first_step_runs: Annotated[
            int,
            typer.Option(min=0, help="Fresh-process pairs timing the first step, cold/warm cache (0: skip)."),
        ] = 3,
    ) -> None:
        """Median cost of one control tick (controller + mj_step) against a bare mj_step, and the first
        step's latency in a fresh process with a cold and a warm kernel cache."""
        # imports mujoco and pinocchio: --help stays fast
        from coadapt_study.bench.control import bench_control

        _emit(
            run_or_exit(
                lambda: bench_control(
                    load_protocol(protocol), batches=batches, first_step_runs=first_step_runs
                )
            ),
            json_out,
        )

    @bench.command("train", epilog="Example: coadapt bench train --task 2 --episodes 20 --json")
    def train(
        task: Annotated[int, typer.Option(min=1, max=3)] = 1,
        episodes: Annotated[int, typer.Option(min=2, help="Timed episodes.")] = 20,
        json_out: JsonOpt = False,
        protocol: ProtocolOpt = None,
    ) -> None:
        """PPO training throughput: agent steps/s, episodes/min, projected minutes for 600 episodes."""
        # imports torch: --help stays fast
        from coadapt_study.bench.train import bench_train

        _emit(run_or_exit(lambda: bench_train(load_protocol(protocol), task, episodes)), json_out)

    @bench.command("serve", epilog="Example: coadapt bench serve --sessions 2 --json")
    def serve_bench(
        sessions: Annotated[int, typer.Option(min=1, max=64, help="Concurrent synthetic participants.")] = 2,
        episodes: Annotated[int, typer.Option(min=1, max=50, help="Task 1 trials per session.")] = 2,
        data: Annotated[Path | None, typer.Option(help="Data folder (default: a new temporary one).")] = None,
        uplink_delay_ms: Annotated[
            float, typer.Option(min=0.0, max=2000.0, help="Delay every client message by this much, ms.")
        ] = 0.0,
        json_out: JsonOpt = False,
        protocol: ProtocolOpt = None,
    ) -> None:
        """N synthetic participants at once through coadapt serve over loopback: real-time factor,
        input-to-force latency and round-trip time per session, scene states per second, CPU per session."""
        # imports uvicorn, the app and the synthetic participant: --help stays fast
        from coadapt_study.bench.serve import bench_serve

        _emit(run_or_exit(lambda: bench_serve(sessions, episodes, protocol, data, uplink_delay_ms)), json_out)

    @bench.command("loop", epilog="Example: coadapt bench loop --episodes 3 --json")
    def loop(
        episodes: Annotated[int, typer.Option(min=1, help="Timed episodes (Task 1).")] = 1,
        json_out: JsonOpt = False,
        protocol: ProtocolOpt = None,
    ) -> None:
        """The whole agent loop with the display on: display fps, real-time factor, input-to-force latency."""
        # imports mujoco and pinocchio: --help stays fast
        from coadapt_study.bench.loop import bench_loop

        _emit(run_or_exit(lambda: bench_loop(load_protocol(protocol), episodes=episodes)), json_out)

    @bench.command("simulate", epilog="Example: coadapt bench simulate --cohort 2 --json")
    def simulate_bench(
        cohort: Annotated[int, typer.Option(min=1, help="Participants to time.")] = 2,
        workers: Annotated[int, typer.Option(min=1, help="Workers the projection assumes.")] = 2,
        json_out: JsonOpt = False,
        protocol: ProtocolOpt = None,
        arms_from: Annotated[
            Path | None,
            typer.Option(
                "--arms-from",
                help="A finished `coadapt simulate` output: cost the arms at the episodes its runs took "
                "(default: at their caps, an upper bound).",
            ),
        ] = None,
    ) -> None:
        """Median minutes per synthetic participant and the projected 10-participant cohort with baselines."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.bench.simulate import bench_simulate

        _emit(run_or_exit(lambda: bench_simulate(cohort, protocol, workers, arms_from)), json_out)

    @bench.command("sweep", epilog="Example: coadapt bench sweep --json --from runs/sweep-sigma")
    def sweep_bench(
        workers: Annotated[int, typer.Option(min=1, help="Workers the projection assumes.")] = 2,
        json_out: JsonOpt = False,
        protocol: ProtocolOpt = None,
        from_dirs: Annotated[
            list[Path] | None,
            typer.Option(
                "--from",
                metavar="DIR",
                help="Finished compare or sweep folders: cost each arm at the episodes its runs there took "
                "(default: at the cap, an upper bound); repeatable.",
            ),
        ] = None,
    ) -> None:
        """Projected minutes of the two shipped sweep maps (docs/sweeps.md), cells per hour, Ray workers
        for 15 minutes."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.bench.sweep import bench_sweep

        _emit(run_or_exit(lambda: bench_sweep(protocol, workers, tuple(from_dirs or ()))), json_out)

    @bench.command("power", epilog="Example: coadapt bench power --workers 2 --json")
    def power_bench(
        workers: Annotated[int, typer.Option(min=1, help="Workers the projection assumes.")] = 2,
        json_out: JsonOpt = False,
        protocol: ProtocolOpt = None,
    ) -> None:
        """Minutes to simulate a power-analysis pool of 40 synthetic participants per condition."""
        # imports torch and the analysis: --help stays fast
        from coadapt_study.bench.power import bench_power

        _emit(run_or_exit(lambda: bench_power(protocol, workers)), json_out)

    @bench.command("export", epilog="Example: coadapt bench export --participants 10 --json")
    def export_bench(
        participants: Annotated[int, typer.Option(min=1, help="Synthetic participants.")] = 10,
        tasks: Annotated[int, typer.Option(min=1, max=3, help="Tasks per participant.")] = 3,
        json_out: JsonOpt = False,
    ) -> None:
        """Minari export speed (episodes/s) and dataset size on disk, a synthetic cohort's human episodes."""
        # imports torch and minari: --help stays fast
        from coadapt_study.bench.export import bench_export

        _emit(run_or_exit(lambda: bench_export(participants, tasks)), json_out)

    @bench.command("analyze", epilog="Example: coadapt bench analyze --participants 10 --json")
    def analyze_bench(
        participants: Annotated[int, typer.Option(min=1, help="Synthetic participants.")] = 10,
        tasks: Annotated[int, typer.Option(min=1, help="Tasks per participant.")] = 3,
        episodes: Annotated[int, typer.Option(min=1, help="Human-phase episodes per task.")] = 50,
        seed: Annotated[int, typer.Option(help="Seed of the synthetic cohort.")] = 0,
        as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    ) -> None:
        """Time the analysis of a synthetic cohort (median of 3 runs)."""
        # imports pandas, matplotlib and pingouin: --help stays fast
        from coadapt_study.bench.analyze import (
            REPEATS,
            bench_analyze,
        )

        result = bench_analyze(participants=participants, tasks=tasks, episodes=episodes, seed=seed)
        if as_json:
            print_json(result)
        else:
            typer.echo(
                f"analyze: {result['seconds']:.2f} s (median of {REPEATS}) for {participants} participants x "
                f"{tasks} tasks x {episodes} episodes ({result['files']} files)"
            )

    app.add_typer(bench, name="bench")
