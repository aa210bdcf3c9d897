"""The PPO-only baseline: autonomous training with one update per episode and periodic test episodes.

Also used by ``coadapt retrain`` (continuing a participant's policy autonomously): both write a *run
folder* (``RUN_*`` files of :mod:`coadapt_study.recording.records`):

- ``learning_curve.csv``: one row per training episode, appended and flushed as it happens
- ``model.zip``: the final SB3 model (loadable with ``PPO.load``)
- ``test_trace.parquet``: the final test episode's agent ticks (STEP_COLUMNS)
- ``summary.json``: ``episodes_to_first_success`` and ``episodes_to_sustained_success``
  (:mod:`coadapt_study.learning.success`) etc.

A run folder is never overwritten: an existing, non-empty folder is refused
(:mod:`coadapt_study.recording.run_folders`).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coadapt_study.learning.success import episodes_to_first_success, episodes_to_sustained_success
from coadapt_study.ppo.evaluation import TestResult, is_test_episode
from coadapt_study.ppo.tensorboard import training_logger
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.schema import Protocol
from coadapt_study.recording.atomic import append_line, atomic_write_bytes, atomic_write_text
from coadapt_study.recording.recorder import csv_line, steps_parquet_bytes
from coadapt_study.recording.records import (
    RUN_CURVE_COLUMNS,
    RUN_CURVE_FILE,
    RUN_MODEL_FILE,
    RUN_SUMMARY_FILE,
    RUN_TRACE_FILE,
    Phase,
)
from coadapt_study.recording.run_folders import curve_row, prepare_run_folder


@dataclass(frozen=True, slots=True)
class RunSummary:
    """What ``summary.json`` holds (keys = RUN_SUMMARY_KEYS)."""

    kind: str
    task: int
    seed: int
    episodes: int
    episodes_to_first_success: int | None
    episodes_to_sustained_success: int | None
    sustain_tests: int
    prior_episodes: int
    total_episodes_to_first_success: int | None
    total_episodes_to_sustained_success: int | None
    final_test_mae_n: float
    final_test_mae_ratio: float
    final_success: bool
    stiffness_z_final: float
    f_ai_final_n: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def run_autonomous(
    trainer: EpisodeTrainer,
    episodes: int,
    out: Path,
    *,
    kind: str = "baseline",
    prior_episodes: int = 0,
    test_every: int | None = None,
    on_episode: Callable[[int, dict[str, Any]], None] | None = None,
) -> RunSummary:
    """Train ``trainer`` for ``episodes`` episodes with no human, testing on the protocol's schedule
    (:func:`~coadapt_study.ppo.evaluation.is_test_episode`) or every ``test_every`` episodes.

    Writes the run folder ``out`` as it goes (see the module docstring) and returns the summary.
    """
    if trainer.human is not None:
        raise ValueError("an autonomous run has no human attached")
    prepare_run_folder(out)
    cfg = trainer.protocol.learning.evaluation
    curve = out / RUN_CURVE_FILE
    header = csv_line(RUN_CURVE_COLUMNS)
    tests: list[tuple[int, bool]] = []
    last_test: TestResult | None = None
    for ep in range(1, episodes + 1):
        result = trainer.train_episode()
        due = ep % test_every == 0 if test_every else is_test_episode(ep, cfg)
        test = trainer.test() if due or ep == episodes else None
        if test is not None:
            last_test = test
            tests.append((ep, test.success))
        row = curve_row(ep, result.summary, test)
        append_line(curve, csv_line([row[c] for c in RUN_CURVE_COLUMNS]), header=header)
        if on_episode is not None:
            on_episode(ep, row)
    assert last_test is not None
    trainer.save(out / RUN_MODEL_FILE)
    records = last_test.trace.step_records(kind, 1, trainer.task, Phase.TEST, episodes)
    atomic_write_bytes(out / RUN_TRACE_FILE, steps_parquet_bytes(records))
    first = episodes_to_first_success(tests)
    sustained = episodes_to_sustained_success(tests, cfg.sustain_tests)
    summary = RunSummary(
        kind=kind,
        task=trainer.task,
        seed=trainer.seed,
        episodes=episodes,
        episodes_to_first_success=first,
        episodes_to_sustained_success=sustained,
        sustain_tests=cfg.sustain_tests,
        prior_episodes=prior_episodes,
        total_episodes_to_first_success=None if first is None else prior_episodes + first,
        total_episodes_to_sustained_success=None if sustained is None else prior_episodes + sustained,
        final_test_mae_n=last_test.mae_n,
        final_test_mae_ratio=last_test.ratio,
        final_success=last_test.success,
        stiffness_z_final=last_test.summary.stiffness_z_mean,
        f_ai_final_n=last_test.summary.f_ai_mean_n,
    )
    atomic_write_text(out / RUN_SUMMARY_FILE, json.dumps(summary.as_dict(), indent=2) + "\n")
    return summary


def run_baseline(
    protocol: Protocol,
    task: int,
    episodes: int,
    seed: int,
    out: Path,
    on_episode: Callable[[int, dict[str, Any]], None] | None = None,
    tensorboard: Path | None = None,
) -> RunSummary:
    """The PPO-only baseline of ``task`` for ``episodes`` episodes with ``seed``, written to ``out``;
    PPO's statistics also to ``tensorboard/T{task}-s{seed}/`` when given (:mod:`.tensorboard`)."""
    log = None if tensorboard is None else training_logger(tensorboard, f"T{task}-s{seed}")
    trainer = EpisodeTrainer(protocol, task, seed, log=log)
    return run_autonomous(trainer, episodes, out, kind="baseline", on_episode=on_episode)
