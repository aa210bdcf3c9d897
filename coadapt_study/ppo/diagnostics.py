"""Per-update diagnostics: how one PPO update moved the policy on the human-moved ticks of its rollout.

Read from the rollout buffer and the policy's distribution before and after the update (SB3's public
``get_distribution``); actions are normalised to [-1, 1].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.utils import explained_variance


@dataclass(frozen=True, slots=True)
class UpdateDiagnostics:
    """One PPO update seen from the human-moved ticks of its rollout.

    Attributes:
        update: 1-based update count.
        human_ticks: ticks of the rollout where a human force moved the action.
        mean_shift_toward_executed: how far the policy mean moved toward the executed action, as a
            fraction of the distance from pi_old's mean (0: not at all, 1: all the way), mean over ticks.
        executed_tail_sigmas: distance of the executed action from pi_old's mean in exploration sds.
        ratio_start_human: mean over human-moved ticks of the ratio pi_old(stored action) / exp(stored
            log-probability), i.e. PPO's ratio at the update's first minibatch step (1 when the
            log-probability was recomputed at the stored action).
        clip_fraction_human: fraction of human-moved ticks whose ratio pi_new / exp(stored log-probability)
            left 1 +/- clip_range after the update; clip_fraction_other: the same, other ticks.
        sigma_mean: exploration sd of pi_old (mean over action dimensions).
        advantage_human_mean / advantage_other_mean: mean GAE advantage (before normalisation) of the
            human-moved and the other ticks; advantage_sd: its sd over the rollout.
        explained_variance: of the returns by pi_old's value estimates (SB3's ``train/explained_variance``).
    """

    update: int
    human_ticks: int
    mean_shift_toward_executed: float
    executed_tail_sigmas: float
    ratio_start_human: float
    clip_fraction_human: float
    clip_fraction_other: float
    sigma_mean: float
    advantage_human_mean: float
    advantage_other_mean: float
    advantage_sd: float
    explained_variance: float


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
    }


def diagnose(
    model: Any, before: dict[str, np.ndarray] | None, index: int, clip_range: float
) -> UpdateDiagnostics:
    """The diagnostics of update ``index`` from :func:`snapshot` (taken before it) and the policy now;
    ``clip_range``: PPO's clip range in that update."""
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
    )
