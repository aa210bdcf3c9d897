"""Dominance score C (eq. 14) per co-adaptive training episode: 0 = full human control, 1 = full robot.

The per-episode value is the recorder's ``dominance`` column of ``episodes.csv`` (RMS of F_AI and
F_human over the whole episode), for the ``human`` phase rows only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from coadapt_study.analysis.stats import Summary, band, summarize
from coadapt_study.analysis.study_data import HUMAN_PHASE

DOMINANCE_COLUMNS = ["participant", "condition", "task", "episode", "dominance"]


def dominance_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """participant, condition, task, episode, dominance for every human-phase episode, sorted."""
    human = episodes.loc[episodes["phase"] == HUMAN_PHASE, DOMINANCE_COLUMNS].copy()
    human["dominance"] = human["dominance"].astype(float)
    return human.sort_values(["task", "participant", "episode"], kind="stable").reset_index(drop=True)


@dataclass(frozen=True, slots=True)
class DominanceMatrix:
    """C of one task as participants x episodes (NaN where a participant had no such episode)."""

    task: int
    participants: list[str]
    conditions: list[str | None]
    episodes: np.ndarray  # 1-based episode numbers, shape (E,)
    values: np.ndarray  # shape (P, E)

    @property
    def band(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mean, sd and n across participants per episode."""
        return band(self.values)


def dominance_matrix(table: pd.DataFrame, task: int) -> DominanceMatrix:
    sub = table.loc[table["task"] == task]
    if sub.empty:
        return DominanceMatrix(task, [], [], np.array([], dtype=int), np.empty((0, 0)))
    wide = sub.pivot_table(index="participant", columns="episode", values="dominance", aggfunc="last")
    conditions = sub.groupby("participant")["condition"].first()
    return DominanceMatrix(
        task=task,
        participants=[str(p) for p in wide.index],
        conditions=[conditions.get(p) for p in wide.index],
        episodes=wide.columns.to_numpy(dtype=int),
        values=wide.to_numpy(dtype=float),
    )


@dataclass(frozen=True, slots=True)
class DominanceTrend:
    """C in the first episode and in each participant's last episode, plus the group minimum."""

    task: int
    first: Summary
    last: Summary
    last_episode: Summary  # which episode was each participant's last
    dip_episode: int | None  # episode of the lowest mean C, if it lies after the first episode

    def sentence(self) -> str:
        if self.first.n == 0:
            return f"No human-phase dominance values were recorded for task {self.task}."
        change = self.last.mean - self.first.mean
        verb = "rose" if change > 0.02 else "fell" if change < -0.02 else "stayed about level"
        n = f"n = {self.last.n} participant{'s' if self.last.n != 1 else ''}"
        last_where = (
            f"in episode {int(self.last_episode.mean)} ({n})"
            if self.last_episode.n <= 1 or self.last_episode.sd == 0
            else f"in each participant's last episode (episode {self.last_episode.mean:.1f} on average; {n})"
        )
        text = f"Dominance {verb} from {_plain(self.first)} in episode 1 to {_plain(self.last)} {last_where}."
        if self.dip_episode is not None:
            text += (
                f" The mean first decreased, reaching its lowest value in episode {self.dip_episode},"
                " before rising."
            )
        return text


def _plain(s: Summary) -> str:
    """mean ± sd, or the single value (the n is stated once per sentence)."""
    return f"{s.mean:.2f}" if s.n == 1 else s.text()


def dominance_trend(matrix: DominanceMatrix) -> DominanceTrend:
    if matrix.values.size == 0:
        empty = summarize([])
        return DominanceTrend(matrix.task, empty, empty, empty, None)
    first_col = matrix.values[:, 0] if matrix.episodes[0] == 1 else np.full(len(matrix.participants), np.nan)
    last_vals, last_eps = [], []
    for row in matrix.values:
        idx = np.flatnonzero(np.isfinite(row))
        if idx.size:
            last_vals.append(row[idx[-1]])
            last_eps.append(matrix.episodes[idx[-1]])
    mean, _, counts = matrix.band
    dip = None
    valid = np.flatnonzero(counts > 0)
    if valid.size > 2:
        lowest = valid[np.nanargmin(mean[valid])]
        if 0 < lowest < valid[-1] and mean[lowest] < mean[valid[0]] - 0.02:
            dip = int(matrix.episodes[lowest])
    return DominanceTrend(matrix.task, summarize(first_col), summarize(last_vals), summarize(last_eps), dip)
