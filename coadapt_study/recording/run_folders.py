"""Writing a run folder (the ``RUN_*`` and ``ARM_*`` files of :mod:`.records`): created once, never
overwritten, and its ``learning_curve.csv`` row built from one episode.

The PPO-only baseline, ``coadapt retrain`` and every arm run write run folders; they all start one with
:func:`prepare_run_folder` and write a curve row with :func:`curve_row`. The row is built from what an
episode's summary and its test give (:class:`EpisodeMeans`, :class:`TestScore`: the fields this module
reads, so that the recording format needs neither the env nor PPO).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

from coadapt_study.errors import RecordingError
from coadapt_study.recording.folders import output_folder
from coadapt_study.recording.records import REWARD_TERMS


class EpisodeMeans(Protocol):
    """What a curve row reads of a training episode's summary (``learning.trace.EpisodeSummary``)."""

    episode_return: float
    term_means: dict[str, float]
    stiffness_z_mean: float  # 1/s^2
    f_ai_mean_n: float  # N


class TestScore(Protocol):
    """What a curve row reads of a test episode's result (``ppo.evaluation.TestResult``)."""

    mae_n: float  # N
    ratio: float  # mae_n / mean reference force
    success: bool


def prepare_run_folder(out: Path) -> None:
    """Create ``out``; refuse if it exists and is not empty (a run is never overwritten).

    Raises:
        RecordingError: ``out`` holds files; the message names it.
    """
    if out.is_dir() and any(out.iterdir()):
        raise RecordingError(f"{out}: run folder exists and is not empty; choose another --out")
    output_folder(out)


def curve_row(episode: int, s: EpisodeMeans, test: TestScore | None) -> dict[str, Any]:
    """One ``learning_curve.csv`` row (``RUN_CURVE_COLUMNS``) of training ``episode`` (summary ``s``) and
    the test run after it, if any (its columns are empty otherwise)."""
    return {
        "episode": episode,
        "return": s.episode_return,
        **{t: s.term_means[t] for t in REWARD_TERMS},
        "stiffness_z_mean": s.stiffness_z_mean,
        "f_ai_mean_n": s.f_ai_mean_n,
        "test_mae_n": "" if test is None else test.mae_n,
        "test_mae_ratio": "" if test is None else test.ratio,
        "success": "" if test is None else test.success,
    }
