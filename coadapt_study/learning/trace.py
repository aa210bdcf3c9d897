"""Collect an episode's step infos into arrays, summarise them, and turn them into recorded rows."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from coadapt_study.human.feedback import dominance_score
from coadapt_study.recording.records import REWARD_TERMS, VECTOR_FIELDS, StepRecord

#: Per-tick arrays an :class:`EpisodeTrace` keeps (names of the recorded StepRecord columns).
_FIELDS = (
    "t_s", "f_ai_n", "f_human_n", "f_press_n", "f_cmd_z_n", "f_meas_n", "f_ref_n", "force_error_n",
    "stiffness_x", "stiffness_y", "stiffness_z", "f_ai_x_n", "f_ai_y_n", "rumble", "dominance_running",
    "reward", *REWARD_TERMS, "tool_x_m", "tool_y_m", "tool_z_m", "contact", "saturated_ticks",
    *VECTOR_FIELDS,
)  # fmt: skip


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
        the recorded ``action_ai`` is the action the env received (``info["ai_action"]``, clipped).
        """
        r = self.rows
        k = info["stiffness"]
        pos = info["tool_pos"]
        r["t_s"].append(float(info["t_s"]))
        r["f_ai_n"].append(float(info["f_ai_n"]))
        r["f_human_n"].append(float(info["human_force"]))
        r["f_press_n"].append(float(info["f_press_n"]))
        r["f_cmd_z_n"].append(float(info["f_cmd_z_n"]))
        r["f_meas_n"].append(float(info["f_meas_n"]))
        r["f_ref_n"].append(float(info["f_ref_n"]))
        r["force_error_n"].append(float(info["force_error_n"]))
        r["stiffness_x"].append(float(k[0]))
        r["stiffness_y"].append(float(k[1]))
        r["stiffness_z"].append(float(k[2]))
        r["f_ai_x_n"].append(float(info["f_ai_x_n"]))
        r["f_ai_y_n"].append(float(info["f_ai_y_n"]))
        r["rumble"].append(float(info.get("rumble", 0.0)))
        r["dominance_running"].append(float(info.get("dominance_running", 1.0)))
        r["reward"].append(float(info["reward"]))
        for term in REWARD_TERMS:
            r[term].append(float(info[term]))
        r["tool_x_m"].append(float(pos[0]))
        r["tool_y_m"].append(float(pos[1]))
        r["tool_z_m"].append(float(pos[2]))
        r["contact"].append(bool(info["contact"]))
        r["saturated_ticks"].append(int(info["saturated_ticks"]))
        r["obs"].append(info["obs"])
        r["action_ai"].append(np.array(info["ai_action"] if sampled_action is None else sampled_action))
        r["action_exec"].append(np.array(info["executed_action"]))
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
                    t_s=r["t_s"][i],
                    f_ai_n=r["f_ai_n"][i],
                    f_human_n=r["f_human_n"][i],
                    f_press_n=r["f_press_n"][i],
                    f_cmd_z_n=r["f_cmd_z_n"][i],
                    f_meas_n=r["f_meas_n"][i],
                    f_ref_n=r["f_ref_n"][i],
                    force_error_n=r["force_error_n"][i],
                    stiffness_z=r["stiffness_z"][i],
                    stiffness_x=r["stiffness_x"][i],
                    stiffness_y=r["stiffness_y"][i],
                    f_ai_x_n=r["f_ai_x_n"][i],
                    f_ai_y_n=r["f_ai_y_n"][i],
                    rumble=r["rumble"][i],
                    dominance_running=r["dominance_running"][i],
                    reward=r["reward"][i],
                    r_force=r["r_force"][i],
                    r_position=r["r_position"][i],
                    r_force_rate=r["r_force_rate"][i],
                    r_velocity=r["r_velocity"][i],
                    r_band=r["r_band"][i],
                    tool_x_m=r["tool_x_m"][i],
                    tool_y_m=r["tool_y_m"][i],
                    tool_z_m=r["tool_z_m"][i],
                    contact=r["contact"][i],
                    obs=r["obs"][i],
                    action_ai=r["action_ai"][i],
                    action_exec=r["action_exec"][i],
                    q=r["q"][i],
                    qd=r["qd"][i],
                )
            )
        return out
