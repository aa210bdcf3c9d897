"""Per-update diagnostics: how one PPO update moved the policy on the human-moved ticks of its rollout.

Read from the rollout buffer and the policy's distribution before and after the update (SB3's public
``get_distribution``) and from the update's own loss tensors (:class:`.algorithm.update.UpdateProbe`);
actions are normalised to [-1, 1]. None of it changes the update's numbers. The row, its columns and
what each one means are the recording format's (:mod:`coadapt_study.recording.update_records`); this
module computes them. What the importance rule does (:mod:`.algorithm.rules`) is in the fields
``human_share``, ``r0_q10``/``r0_q50``/``r0_q90``, ``zero_gradient_share_human``,
``clip_fraction_first_step``, ``approx_kl_first_step`` and ``mean_shift_toward_executed``; every field
goes to SB3's logger as ``coadaptive/<field>`` (:func:`log_diagnostics`, TensorBoard with
``--tensorboard``) and, in an arm run, one row per update to the run folder's ``update_diagnostics.csv``
as it is produced (:func:`append_diagnostics_row`).
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.utils import explained_variance

from coadapt_study.recording.atomic import append_line
from coadapt_study.recording.recorder import csv_line
from coadapt_study.recording.update_records import (
    UPDATE_DIAGNOSTICS_COLUMNS,
    UPDATE_DIAGNOSTICS_FILE,
    UpdateDiagnostics,
)


def snapshot(model: Any) -> dict[str, np.ndarray] | None:
    """pi_old on the last rollout: means, sd, stored actions and their log-probabilities, advantages."""
    mask = np.asarray(model.last_rollout.mask, dtype=bool)
    if len(mask) == 0:
        return None
    buf = model.rollout_buffer
    obs = buf.observations.reshape(len(mask), -1).copy()
    stored = buf.actions.reshape(len(mask), -1).copy()
    with th.no_grad():
        dist = model.policy.get_distribution(th.as_tensor(obs, device=model.device))
        log_prob_stored = dist.log_prob(th.as_tensor(stored, device=model.device)).cpu().numpy()
    return {
        "obs": obs,
        "stored": stored,
        "log_prob_old": buf.log_probs.reshape(-1).copy(),
        "log_prob_stored": log_prob_stored,
        "advantages": buf.advantages.reshape(-1).copy(),
        "values": buf.values.reshape(-1).copy(),
        "returns": buf.returns.reshape(-1).copy(),
        "mean_old": dist.distribution.mean.cpu().numpy(),
        "sigma": dist.distribution.stddev.cpu().numpy()[0],
        "executed": np.stack(model.last_rollout.executed).astype(np.float32),
        "mask": mask,
        "r0": np.exp(np.asarray(model.last_rollout.log_r0, dtype=np.float64)),
    }


def diagnose(
    model: Any, before: dict[str, np.ndarray] | None, index: int, clip_range: float, probe: Any = None
) -> UpdateDiagnostics:
    """The diagnostics of update ``index`` from :func:`snapshot` (taken before it), the policy now and the
    update's ``probe`` (:class:`.algorithm.update.UpdateProbe`, or None); ``clip_range``: PPO's clip
    range in that update."""
    nan = float("nan")
    if before is None:
        return UpdateDiagnostics(index, 0, *([nan] * 10))
    mask = before["mask"]
    with th.no_grad():
        dist = model.policy.get_distribution(th.as_tensor(before["obs"], device=model.device))
        mean_new = dist.distribution.mean.cpu().numpy()
        log_prob_new = dist.log_prob(th.as_tensor(before["stored"], device=model.device)).cpu().numpy()
    ratio = np.exp(log_prob_new - before["log_prob_old"])
    ratio_start = np.exp(before["log_prob_stored"] - before["log_prob_old"])
    clipped = np.abs(ratio - 1.0) > clip_range
    adv, sigma = before["advantages"], before["sigma"]
    if mask.any():
        d = before["executed"][mask] - before["mean_old"][mask]  # from pi_old's mean to the executed
        moved = mean_new[mask] - before["mean_old"][mask]
        norm2 = np.maximum(np.sum(d * d, axis=1), 1e-12)
        toward = float(np.mean(np.sum(moved * d, axis=1) / norm2))
        tail = float(np.mean(np.sqrt(np.sum((d / sigma) ** 2, axis=1))))
        start = float(np.mean(ratio_start[mask]))
        clip_h, adv_h = float(np.mean(clipped[mask])), float(np.mean(adv[mask]))
    else:
        toward = tail = start = clip_h = adv_h = nan
    rest = ~mask
    r0 = before["r0"][: len(mask)][mask] if mask.any() and len(before["r0"]) >= len(mask) else np.zeros(0)
    q10, q50, q90 = np.quantile(r0, (0.1, 0.5, 0.9)) if len(r0) else (nan, nan, nan)
    visited = 0 if probe is None else probe.human_ticks
    return UpdateDiagnostics(
        update=index,
        human_ticks=int(mask.sum()),
        mean_shift_toward_executed=toward,
        executed_tail_sigmas=tail,
        ratio_start_human=start,
        clip_fraction_human=clip_h,
        clip_fraction_other=float(np.mean(clipped[rest])) if rest.any() else nan,
        sigma_mean=float(np.mean(sigma)),
        advantage_human_mean=adv_h,
        advantage_other_mean=float(np.mean(adv[rest])) if rest.any() else nan,
        advantage_sd=float(np.std(adv)),
        explained_variance=float(explained_variance(before["values"], before["returns"])),
        human_share=float(np.mean(mask)),
        r0_q10=float(q10),
        r0_q50=float(q50),
        r0_q90=float(q90),
        zero_gradient_share_human=probe.zero_gradient_human / visited if visited else nan,
        clip_fraction_first_step=nan if probe is None else probe.clip_fraction_first_step,
        approx_kl_first_step=nan if probe is None else probe.approx_kl_first_step,
    )


def log_diagnostics(logger: Logger, diagnostics: UpdateDiagnostics) -> None:
    """Every field of ``diagnostics`` into SB3's logger as ``coadaptive/<field>`` (the update count is
    excluded from TensorBoard, as SB3 excludes its ``train/n_updates``)."""
    for name, value in asdict(diagnostics).items():
        exclude = "tensorboard" if name == "update" else None
        logger.record(f"coadaptive/{name}", value, exclude=exclude)


def append_diagnostics_row(folder: Path, diagnostics: UpdateDiagnostics) -> None:
    """Append one update's row to ``folder``'s :data:`UPDATE_DIAGNOSTICS_FILE` (header first), fsynced."""
    row = asdict(diagnostics)
    append_line(
        Path(folder) / UPDATE_DIAGNOSTICS_FILE,
        csv_line([row[c] for c in UPDATE_DIAGNOSTICS_COLUMNS]),
        header=csv_line(UPDATE_DIAGNOSTICS_COLUMNS),
    )
