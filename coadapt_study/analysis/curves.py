"""Learning curves: episode return of the human-guided phase, the PPO-only baseline and retraining runs.

Human-phase returns come from ``episodes.csv`` (sum of tick rewards); baseline and retrain returns from
each run's ``learning_curve.csv``. A retrain curve is placed after its participant's human phase: its
episode ``k`` is drawn at ``prior_episodes + k``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from coadapt_study.analysis.runs import RunData
from coadapt_study.analysis.stats import band, quantile_band
from coadapt_study.analysis.study_data import HUMAN_PHASE

CURVE_COLUMNS = ["participant", "condition", "task", "episode", "return"]


@dataclass(frozen=True, slots=True)
class CurveBand:
    """Mean and sd, median and interquartile range across curves per episode; ``n`` curves contribute at
    each episode."""

    episode: np.ndarray
    mean: np.ndarray
    sd: np.ndarray
    n: np.ndarray
    curves: int  # how many curves (participants or seeds)
    median: np.ndarray = field(default_factory=lambda: np.array([]))
    q25: np.ndarray = field(default_factory=lambda: np.array([]))
    q75: np.ndarray = field(default_factory=lambda: np.array([]))

    @property
    def empty(self) -> bool:
        return self.episode.size == 0


EMPTY_BAND = CurveBand(np.array([]), np.array([]), np.array([]), np.array([]), 0)


@dataclass(frozen=True, slots=True)
class RetrainCurve:
    participant: str | None
    name: str
    episode: np.ndarray  # on the participant's axis: prior_episodes + autonomous episode
    value: np.ndarray
    prior_episodes: int


def human_curves(episodes: pd.DataFrame) -> pd.DataFrame:
    """participant, condition, task, episode, return of every human-phase episode."""
    sub = episodes.loc[episodes["phase"] == HUMAN_PHASE, CURVE_COLUMNS].copy()
    return sub.sort_values(["task", "participant", "episode"], kind="stable").reset_index(drop=True)


def _curve_band(wide: pd.DataFrame) -> CurveBand:
    values = wide.to_numpy(dtype=float)
    mean, sd, n = band(values)
    median, q25, q75, _ = quantile_band(values)
    return CurveBand(wide.columns.to_numpy(dtype=float), mean, sd, n, len(wide), median, q25, q75)


def human_band(curves: pd.DataFrame, task: int, condition: str | None = None) -> CurveBand:
    """Across participants of ``task`` (of one ``condition`` if given)."""
    sub = curves.loc[curves["task"] == task]
    if condition is not None:
        sub = sub.loc[sub["condition"] == condition]
    if sub.empty:
        return EMPTY_BAND
    wide = sub.pivot_table(index="participant", columns="episode", values="return", aggfunc="last")
    return _curve_band(wide)


def runs_band(runs: list[RunData], task: int, column: str = "return") -> CurveBand:
    """Mean +- sd and median / IQR over the runs (seeds) of one task, aligned on the episode number."""
    frames = [
        r.curve[["episode", column]].assign(run=r.name) for r in runs if r.task == task and len(r.curve)
    ]
    if not frames:
        return EMPTY_BAND
    long = pd.concat(frames, ignore_index=True)
    wide = long.pivot_table(index="run", columns="episode", values=column, aggfunc="last")
    return _curve_band(wide)


def retrain_curves(runs: list[RunData], task: int, human_episodes: dict[str, int]) -> list[RetrainCurve]:
    """Retrain curves of one task, shifted by their prior (human-phase) episodes."""
    out = []
    for run in runs:
        if run.task != task or run.curve.empty:
            continue
        prior = run.summary_number("prior_episodes")
        if not np.isfinite(prior):
            prior = human_episodes.get(run.participant or "", 0)
        out.append(
            RetrainCurve(
                participant=run.participant,
                name=run.name,
                episode=run.curve["episode"].to_numpy(dtype=float) + prior,
                value=run.curve["return"].to_numpy(dtype=float),
                prior_episodes=int(prior),
            )
        )
    return out


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Centred running mean that ignores NaN (for long, noisy baseline curves)."""
    if window <= 1 or values.size < window:
        return values
    ok = np.isfinite(values)
    kernel = np.ones(window)
    num = np.convolve(np.where(ok, values, 0.0), kernel, mode="same")
    den = np.convolve(ok.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)
