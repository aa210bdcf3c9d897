"""The arm that is PPO alone (``from_baseline`` in :mod:`coadapt_study.arms`) read from a finished PPO-only
baseline run instead of trained again.

The arm run of seed ``s`` on task ``t`` (:func:`coadapt_study.simulate.comparison.run.run_arm`) is the first
part of the baseline run of the same seed and task (:func:`coadapt_study.ppo.baseline.run_baseline`):
the same ``EpisodeTrainer(protocol, task, seed)``, no human attached (so ``CoAdaptivePPO`` stores the
sampled actions whatever its ablation switches say), the same test schedule
(:func:`~coadapt_study.ppo.evaluation.is_test_episode`), and tests on the trainer's own test
environment that consume no training randomness. The arm stops at its sustained success (the first test
of ``sustain_tests + 1`` consecutive passes); the baseline goes on to its cap. So the arm's tests are
the baseline's scheduled tests up to and including the last test of that run of passes, bit for bit
(tested: ``tests/simulate/comparison/test_from_baseline.py``). Two differences are handled here:

- the baseline also tests after its last episode when that one is off the schedule; the arm does not,
  so such a test is ignored;
- the baseline's endpoints are read off all of its tests, the arm's off the tests up to its cap, so both
  are recomputed from the curve (by the same functions, :mod:`coadapt_study.learning.success`).

The baseline's ``learning_curve.csv`` holds each test's MAE ratio as Python's shortest round-trip
decimal (the csv module's ``str(float)``), read back here with ``float()``: the same double.
"""

from __future__ import annotations

import csv
from pathlib import Path

from coadapt_study.errors import RecordingError
from coadapt_study.learning.success import episodes_to_first_success, episodes_to_sustained_success
from coadapt_study.ppo.evaluation import is_test_episode
from coadapt_study.protocol.learning import EvaluationConfig
from coadapt_study.recording.readers import read_json_object
from coadapt_study.recording.records import RUN_CURVE_FILE, RUN_SUMMARY_FILE
from coadapt_study.simulate.comparison.run import ArmOutcome

#: :attr:`ArmOutcome.source` of an outcome read from a baseline run.
FROM_BASELINE = "baseline"


def arm_from_baseline(
    arm: str, folder: Path, task: int, seed: int, episodes: int, evaluation: EvaluationConfig, unit: str
) -> ArmOutcome | None:
    """Unit ``unit``'s run of ``arm`` (an arm with ``from_baseline``) on ``task`` and ``seed`` with a cap
    of ``episodes``, from the baseline run folder ``folder``; None when that run cannot stand in for it
    (then the arm is trained).

    It can when its ``summary.json`` exists (the run finished: it is written last) and names a baseline
    of this task and seed of at least ``episodes`` episodes, and its ``learning_curve.csv`` has every
    episode up to the cap and a test on every scheduled episode up to the arm's sustained success (or
    the cap). The outcome's ``seconds`` is 0 (nothing was run).
    """
    summary_path, curve_path = folder / RUN_SUMMARY_FILE, folder / RUN_CURVE_FILE
    if not summary_path.is_file() or not curve_path.is_file():
        return None
    try:
        summary = read_json_object(summary_path, "run summary")
        with curve_path.open(newline="", encoding="utf-8") as fh:
            rows = {int(r["episode"]): r for r in csv.DictReader(fh)}
    except (OSError, ValueError, KeyError, TypeError, RecordingError):
        return None
    if not isinstance(summary, dict) or (summary.get("kind"), summary.get("task"), summary.get("seed")) != (
        "baseline",
        task,
        seed,
    ):
        return None
    if not isinstance(summary.get("episodes"), int) or summary["episodes"] < episodes:
        return None
    tests: list[tuple[int, float]] = []
    passes: list[tuple[int, bool]] = []
    k = evaluation.sustain_tests
    for episode in range(1, episodes + 1):
        row = rows.get(episode)
        if row is None:
            return None
        if not is_test_episode(episode, evaluation):
            continue
        ratio, success = row.get("test_mae_ratio", ""), row.get("success", "")
        if ratio in ("", None) or success not in ("True", "False"):
            return None
        tests.append((episode, float(ratio)))
        passes.append((episode, success == "True"))
        if success == "True" and episodes_to_sustained_success(passes, k) is not None:
            break
    sustained = episodes_to_sustained_success(passes, k)
    return ArmOutcome(
        arm=arm,
        task=task,
        unit=unit,
        seed=seed,
        condition="none",
        episodes_to_first_success=episodes_to_first_success(passes),
        episodes_to_sustained_success=sustained,
        sustain_tests=k,
        episodes_run=episodes if sustained is None else passes[-1][0],
        human_episodes=0,
        success_in_human_phase=False,
        tests=tests,
        source=FROM_BASELINE,
    )
