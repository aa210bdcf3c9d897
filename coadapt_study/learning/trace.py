"""Collect an episode's step infos into arrays, summarise them, and turn them into recorded rows.

The env's ``info`` carries every tick field under its record name (records.TICK_FIELDS), so a trace
copies the fields as they are: nothing here renames a quantity.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from coadapt_study.human.feedback import dominance_score
from coadapt_study.recording.records import (
    CHANNEL_DEFAULTS,
    REWARD_TERMS,
    TICK_FIELDS,
    VECTOR_FIELDS,
    StepRecord,
)

#: Scalar tick fields a trace keeps, with the type each is recorded as (``step`` is the row index).
_SCALARS: dict[str, type] = {
    f.name: bool if f.name == "contact" else float
    for f in fields(StepRecord)
    if f.name in TICK_FIELDS and f.name not in VECTOR_FIELDS and f.name != "step"
}
#: Tick fields copied into each StepRecord.
_RECORDED = (*_SCALARS, *VECTOR_FIELDS)
#: Per-tick arrays an :class:`EpisodeTrace` keeps (the recorded StepRecord fields, plus diagnostics).
_FIELDS = (*_SCALARS, "saturated_ticks", *VECTOR_FIELDS)


@dataclass(frozen=True, slots=True)
class EpisodeSummary:
    """Totals and means of one episode (forces in N, stiffness in 1/s^2)."""

    steps: int
    episode_return: float
    term_sums: dict[str, float]
    term_means: dict[str, float]
    dominance: float  # eq. 14 over the episode (1.0 without a human)
    force_mae_n: float
    force_mae_ratio: float  # MAE / mean reference force
    stiffness_z_mean: float
    f_ai_mean_n: float
    f_human_mean_n: float
    saturated_ticks: int
    diverged: bool


class EpisodeTrace:
    """Appends one row per agent tick from the env's ``info``."""

    def __init__(self) -> None:
        self.rows: dict[str, list[float]] = {k: [] for k in _FIELDS}
        self.diverged = False

    def __len__(self) -> int:
        return len(self.rows["t_s"])

    def add(self, info: Mapping[str, Any], sampled_action: np.ndarray | None = None) -> None:
        """Add one step's info (as returned by :meth:`CoAdaptEnv.step`).

        ``sampled_action``: the policy's raw (unclipped) sample of this tick, when training; without it
        the recorded ``action_ai`` is the action the env received (``info["action_ai"]``, clipped).
        """
        r = self.rows
        for name, kind in _SCALARS.items():
            r[name].append(kind(info[name] if name in info else CHANNEL_DEFAULTS[name]))
        r["saturated_ticks"].append(int(info["saturated_ticks"]))
        r["obs"].append(info["obs"])
        r["action_ai"].append(np.array(info["action_ai"] if sampled_action is None else sampled_action))
        r["action_exec"].append(np.array(info["action_exec"]))
        r["q"].append(info["q"])
        r["qd"].append(info["qd"])
        self.diverged = self.diverged or bool(info["diverged"])

    def array(self, name: str) -> np.ndarray:
        """One column as a numpy array."""
        return np.asarray(self.rows[name])

    def summary(self) -> EpisodeSummary:
        """Totals and means; the force MAE compares measured and reference contact force."""
        n = len(self)
        if n == 0:
            raise ValueError("an empty episode has no summary")
        f_ref, f_meas = self.array("f_ref_n"), self.array("f_meas_n")
        mae = float(np.mean(np.abs(f_ref - f_meas)))
        ref_mean = float(np.mean(f_ref))
        return EpisodeSummary(
            steps=n,
            episode_return=float(np.sum(self.array("reward"))),
            term_sums={t: float(np.sum(self.array(t))) for t in REWARD_TERMS},
            term_means={t: float(np.mean(self.array(t))) for t in REWARD_TERMS},
            dominance=dominance_score(self.array("f_ai_n"), self.array("f_human_n")),
            force_mae_n=mae,
            force_mae_ratio=mae / ref_mean if ref_mean > 0 else float("inf"),
            stiffness_z_mean=float(np.mean(self.array("stiffness_z"))),
            f_ai_mean_n=float(np.mean(self.array("f_ai_n"))),
            f_human_mean_n=float(np.mean(self.array("f_human_n"))),
            saturated_ticks=int(np.sum(self.array("saturated_ticks"))),
            diverged=self.diverged,
        )

    def step_records(
        self, participant: str, session: int, task: int, phase: str, episode: int
    ) -> list[StepRecord]:
        """The episode as recorded rows (the column contract of :mod:`coadapt_study.recording.records`)."""
        r = self.rows
        out = []
        for i in range(len(self)):
            out.append(
                StepRecord(
                    participant=participant,
                    session=session,
                    task=task,
                    phase=phase,
                    episode=episode,
                    step=i,
                    **{name: r[name][i] for name in _RECORDED},
                )
            )
        return out
