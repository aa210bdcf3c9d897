"""The owned update: SB3 2.9.2's ``PPO.train`` with the rule's surrogate and demonstration terms.

The same tensor operations in the same order on the same values as SB3's ``PPO.train`` (so with no human
and no demonstration term the parameters, optimiser state and random streams after the update are
SB3's), with the buffer's arrays made tensors once and each epoch's rows gathered once, the logged
scalars converted once per update, the gradients cleared directly, the policy's evaluation written out
as its ops, the approximate KL only in the logged last epoch, and Adam's multi-tensor step (the same
element-wise arithmetic). The clipped surrogate is :func:`.rules.clipped_surrogate`, with the decoupled
rule's weights where it applies. With diagnostics recorded, :class:`UpdateProbe` reads what the rule did from
the loss's own tensors without changing them.

Demonstration terms (:attr:`.rules.LearningRule.demonstrations`), on the demonstrations (every
human-moved tick so far, :mod:`coadapt_study.ppo.demonstrations`):

- ``dapg``: DAPG's augmented gradient (Rajeswaran et al., 2018, eq. 6; the authors' mjrl ``dapg.py``):
  the demonstrations join the policy-gradient batch with advantage ``lambda0 * lambda1**k`` (k: updates
  so far) in units of the normalised advantage, so each minibatch's loss of ``n`` policy samples gets
  ``-w * sum_chunk log pi(a~|s) / n`` over its share of the demonstrations (mjrl: ``sum_all / N``). The
  term is part of the loss, so SB3's gradient-norm clipping acts on the whole gradient. The authors'
  ``hand_dapg`` job script clones the demonstrations (mjrl ``BC``, ``loss_type='MSE'``) before DAPG, so
  every rollout DAPG learns from is sampled by the cloned policy. Here the demonstrations arrive during
  the human phase, one rollout at a time: after the policy-gradient epochs of every update whose rollout
  added demonstrations, :func:`behaviour_cloning` clones all the demonstrations so far, so the next
  rollout is sampled by the cloned policy and its PPO ratios start at 1 (cloning before the update
  instead would move the policy away from the ``pi_old`` its rollout was sampled from, and PPO's clip
  would then stop most of that update). The first update that sees a demonstration uses it in DAPG's
  term before it is cloned.
- ``bc``: supervised regression of the policy mean on the demonstrations' labels (HG-DAgger, Kelly et
  al., 2019): ``mean_chunk |mu(s) - label|^2``, the label being the policy mean plus the human's shift
  of the executed action (:mod:`.rollout`), with :attr:`.rules.LearningRule.policy_gradient` False during
  the human phase (PPO's value loss still fits the critic on the rollout).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import explained_variance

from coadapt_study.errors import LearningError
from coadapt_study.ppo.algorithm.rules import behaviour_weights, clipped_surrogate
from coadapt_study.ppo.policy import LOG_SQRT_2PI, MlpHeads, gaussian_log_density

_ENTROPY_CONST = 0.5 + 0.5 * math.log(2 * math.pi)  # the constant of Normal.entropy (as it adds it)
#: The arrays ``RolloutBuffer.get`` flattens, in its order.
_FLATTENED = ("observations", "actions", "values", "log_probs", "advantages", "returns")


@dataclass(slots=True)
class UpdateProbe:
    """What the clipped surrogate did in one update, read from the loss's tensors.

    Attributes:
        clip_fraction_first_step: fraction of the first minibatch's ticks whose ratio is outside
            ``1 +/- clip_range`` at the first step (before any parameter moved).
        approx_kl_first_step: SB3's approximate KL ``mean((r - 1) - log r)`` of that minibatch.
        zero_gradient_human: human-moved ticks whose surrogate term had no gradient in the first epoch (the
            min picked the clipped term: positive advantage and ratio above ``1 + eps``, or negative and
            below ``1 - eps``), and human_ticks: the human-moved ticks the first epoch visited.
    """

    clip_fraction_first_step: float = math.nan
    approx_kl_first_step: float = math.nan
    zero_gradient_human: int = 0
    human_ticks: int = 0


def run_update(model: Any, probe: UpdateProbe | None = None) -> None:
    """``CoAdaptivePPO.train``'s update of ``model`` (module docstring); fills ``probe`` if given."""
    policy: ActorCriticPolicy = model.policy
    for group in policy.optimizer.param_groups:  # set every update: loading restores the saved groups
        if "foreach" in group:
            group["foreach"] = True
    policy.set_training_mode(True)
    model._update_learning_rate(policy.optimizer)
    clip_range = model.clip_range(model._current_progress_remaining)
    buf = model.rollout_buffer
    n = buf.buffer_size * buf.n_envs
    batch_size = model.batch_size
    starts = list(range(0, n, batch_size))
    total = model.n_epochs * len(starts)
    heads = MlpHeads(policy)
    run, actor, critic = MlpHeads.run, heads.actor, heads.critic
    params = list(policy.parameters())
    rule = model.rule
    human = model.last_rollout
    moved = np.asarray(human.mask[:n], dtype=bool)
    weights = behaviour_weights(rule, th.from_numpy(human.log_r0[:n]), moved) if len(moved) == n else None
    demo_weight = 0.0
    if rule.demonstrations == "dapg":
        demo_weight = rule.dapg_lambda0 * rule.dapg_lambda1**model.demonstrations.updates
    demos = model.demonstrations if rule.demonstrations != "none" and len(model.demonstrations) else None
    human_tensor = th.from_numpy(moved) if probe is not None and len(moved) == n else None
    data = None
    # the logged scalars stay 0-d tensors until the update ends, then become the same Python floats that
    # SB3's per-minibatch ``.item()`` gives (one conversion per update instead of four per minibatch)
    entropy_losses: list[th.Tensor] = []
    pg_losses: list[th.Tensor] = []
    value_losses: list[th.Tensor] = []
    clip_fractions: list[th.Tensor] = []
    approx_kl_divs: list[th.Tensor] = []
    optimised = [p for group in policy.optimizer.param_groups for p in group["params"]]
    loss = None
    done = 0
    for epoch in range(model.n_epochs):
        indices = np.random.permutation(n)  # RolloutBuffer.get's draw, at the start of every epoch
        if data is None:
            data = _buffer_tensors(buf)
        # the epoch's rows in the drawn order, gathered once: each minibatch is a view of its slice, the
        # rows RolloutBuffer.get's per-minibatch indexing gives
        order = th.from_numpy(indices)
        all_obs, all_actions, _, all_old_log_prob, all_advantages, all_returns = (
            x.index_select(0, order) for x in data
        )
        epoch_weights = None if weights is None else weights.index_select(0, order)
        chunks = None if demos is None else demos.chunks(len(starts), (model.seed or 0, model._n_updates))
        last_epoch = epoch == model.n_epochs - 1
        if last_epoch:
            approx_kl_divs = []
        for b, start in enumerate(starts):
            rows = slice(start, start + batch_size)
            idx = order[rows]
            obs, actions = all_obs[rows], all_actions[rows]
            old_log_prob = all_old_log_prob[rows]
            advantages, returns = all_advantages[rows], all_returns[rows]

            # ActorCriticPolicy.evaluate_actions written out; Normal.log_prob with its var and log-scale
            # made first, in its order (the graph's node order sets how gradients add up)
            mean_actions = run(actor, obs)
            action_std = th.ones_like(mean_actions) * policy.log_std.exp()
            loc, scale = th.broadcast_tensors(mean_actions, action_std)
            var = scale**2
            log_scale = scale.log()
            log_prob = (-((actions - loc) ** 2) / (2 * var) - log_scale - LOG_SQRT_2PI).sum(dim=1)
            values = run(critic, obs)
            entropy = (_ENTROPY_CONST + th.log(scale)).sum(dim=1)

            # PPO.train's loss, as SB3 writes it
            values = values.flatten()
            if model.normalize_advantage and len(advantages) > 1:
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
            weight = None if epoch_weights is None else epoch_weights[rows]
            policy_loss, ratio = clipped_surrogate(log_prob, old_log_prob, advantages, clip_range, weight)
            if not rule.policy_gradient:
                policy_loss = th.zeros_like(policy_loss)
            if chunks is not None and len(chunks[b][0]):
                policy_loss = policy_loss + _demo_term(model, chunks[b], len(idx), demo_weight, run, actor)
            pg_losses.append(policy_loss.detach())
            clip_fractions.append(th.mean((th.abs(ratio - 1) > clip_range).float()))
            value_loss = th.nn.functional.mse_loss(returns, values)
            value_losses.append(value_loss.detach())
            entropy_loss = -th.mean(entropy)
            entropy_losses.append(entropy_loss.detach())
            loss = policy_loss + model.ent_coef * entropy_loss + model.vf_coef * value_loss
            if last_epoch:  # only the last epoch's approximate KL divergences are logged
                with th.no_grad():
                    log_ratio = log_prob - old_log_prob
                    approx_kl_divs.append(th.mean((th.exp(log_ratio) - 1) - log_ratio))
            if probe is not None and epoch == 0:
                _probe(probe, b, ratio, log_prob, old_log_prob, advantages, clip_range, human_tensor, idx)

            for p in optimised:  # optimizer.zero_grad() (set_to_none), without its wrappers
                p.grad = None
            loss.backward()
            th.nn.utils.clip_grad_norm_(params, model.max_grad_norm)
            policy.optimizer.step()
            done += 1
            if model.update_progress is not None:
                model.update_progress(min(done / total, 1.0))
        model._n_updates += 1
    if rule.demonstrations == "dapg" and rule.bc_epochs > 0 and moved.any():
        behaviour_cloning(model, run, actor)
    if rule.demonstrations != "none":
        model.demonstrations.updates += 1

    explained_var = explained_variance(buf.values.flatten(), buf.returns.flatten())
    if loss is None:
        raise LearningError("PPO's update made no minibatch step: the rollout buffer is empty")
    model.logger.record("train/entropy_loss", np.mean(_floats(entropy_losses)))
    model.logger.record("train/policy_gradient_loss", np.mean(_floats(pg_losses)))
    model.logger.record("train/value_loss", np.mean(_floats(value_losses)))
    model.logger.record("train/approx_kl", np.mean(th.stack(approx_kl_divs).numpy()))  # float32, as SB3's
    model.logger.record("train/clip_fraction", np.mean(_floats(clip_fractions)))
    model.logger.record("train/loss", loss.item())
    model.logger.record("train/explained_variance", explained_var)
    model.logger.record("train/std", th.exp(policy.log_std).mean().item())
    model.logger.record("train/n_updates", model._n_updates, exclude="tensorboard")
    model.logger.record("train/clip_range", clip_range)


def _floats(scalars: list[th.Tensor]) -> list[float]:
    """The 0-d tensors ``scalars`` as the Python floats ``.item()`` gives, one conversion for all."""
    return th.stack(scalars).tolist()


def _probe(
    probe: UpdateProbe,
    b: int,
    ratio: th.Tensor,
    log_prob: th.Tensor,
    old_log_prob: th.Tensor,
    advantages: th.Tensor,
    clip_range: float,
    human: th.Tensor | None,
    idx: th.Tensor,
) -> None:
    """Read one first-epoch minibatch step into ``probe`` (no tensor of the loss is changed)."""
    with th.no_grad():
        if b == 0:
            probe.clip_fraction_first_step = th.mean((th.abs(ratio - 1) > clip_range).float()).item()
            log_ratio = log_prob - old_log_prob
            probe.approx_kl_first_step = th.mean((th.exp(log_ratio) - 1) - log_ratio).item()
        if human is not None:
            h = human.index_select(0, idx)
            up = (advantages > 0) & (ratio > 1 + clip_range)
            flat = up | ((advantages < 0) & (ratio < 1 - clip_range))
            probe.zero_gradient_human += int((flat & h).sum())
            probe.human_ticks += int(h.sum())


def _demo_term(
    model: Any, chunk: tuple[th.Tensor, th.Tensor], n: int, weight: float, run: Callable, actor: list
) -> th.Tensor:
    """The demonstration term of one minibatch of ``n`` policy samples (module docstring)."""
    obs, labels = chunk
    mean = run(actor, obs)
    if model.rule.demonstrations == "bc":
        return ((mean - labels) ** 2).sum(dim=1).mean()
    std = th.ones_like(mean) * model.policy.log_std.exp()
    return -weight * gaussian_log_density(labels, mean, std).sum(dim=1).sum() / n


def behaviour_cloning(model: Any, run: Callable, actor: list) -> None:
    """DAPG's behaviour cloning on the demonstrations so far: mjrl's ``BC.fit`` with ``loss_type='MSE'``,
    ``bc_epochs`` passes over them in shuffled minibatches of ``bc_batch_size``, Adam at
    ``bc_learning_rate`` on the actor's parameters (its own optimiser, as mjrl's ``BC`` has; PPO's Adam
    state is not touched). The order is drawn from a generator of its own (``.demonstrations``)."""
    rule, demos = model.rule, model.demonstrations
    policy = model.policy
    obs = th.from_numpy(np.concatenate(demos.observations))
    act = th.from_numpy(np.concatenate(demos.actions))
    actor_params = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]
    optimiser = th.optim.Adam(actor_params, lr=rule.bc_learning_rate)
    rng = np.random.default_rng([model.seed or 0, model._n_updates, 1])
    for _ in range(rule.bc_epochs):
        order = th.from_numpy(rng.permutation(len(obs)))
        for start in range(0, len(obs), rule.bc_batch_size):
            i = order[start : start + rule.bc_batch_size]
            loss = th.nn.functional.mse_loss(run(actor, obs.index_select(0, i)), act.index_select(0, i))
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    policy.optimizer.zero_grad()


def _buffer_tensors(buf: RolloutBuffer) -> tuple[th.Tensor, ...]:
    """The buffer's arrays flattened as ``RolloutBuffer.get`` flattens them, as tensors sharing their memory:
    observations (N, obs dim), actions (N, action dim) float32, old values, old log-probabilities,
    advantages and returns (N,)."""
    if not buf.generator_ready:
        for name in _FLATTENED:
            buf.__dict__[name] = buf.swap_and_flatten(buf.__dict__[name])
        buf.generator_ready = True
    obs = th.as_tensor(buf.observations, device=buf.device)
    actions = th.as_tensor(buf.actions.astype(np.float32, copy=False), device=buf.device)
    flat = [th.as_tensor(getattr(buf, name), device=buf.device).reshape(-1) for name in _FLATTENED[2:]]
    return obs, actions, *flat
