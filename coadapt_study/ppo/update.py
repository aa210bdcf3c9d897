"""PPO's update (SB3's ``PPO.train``), run as SB3 runs it with less Python and dispatch per minibatch.

SB3's update (``PPO.train``, SB3 2.9) does, per minibatch step (40 to 60 per episode here): the
minibatch's six ``th.tensor`` copies of the buffer's fancy-indexed arrays (``RolloutBuffer._get_samples``),
``ActorCriticPolicy.evaluate_actions`` (``Module.__call__`` around every layer, a
``DiagGaussianDistribution`` and a ``torch.distributions.Normal`` built and called through), the clipped
surrogate, value and entropy losses, four ``.item()`` and one ``.cpu().numpy()`` for the logged means,
``zero_grad``, ``backward``, ``clip_grad_norm_`` and the optimiser's step. :func:`ppo_update` runs the
same tensor operations, in the same order, on the same values, so the graph autograd records and
walks is the same (the gradients, the parameters and the optimiser's state after the update are
bit-identical), with these changes (``tests/ppo/test_update.py``, against ``PPO.train`` on the
same model and buffer; ``tests/ppo/test_coppo.py``, against stock PPO;
``tests/ppo/fingerprint_training.py``):

- **The buffer's arrays become tensors once per update** (``th.as_tensor`` of the flattened arrays,
  as ``RolloutBuffer.get`` flattens them) and each minibatch indexes them with the same indices
  (``index_select``: new contiguous tensors holding the values ``th.tensor(array[indices])`` copies,
  freshly allocated as those copies are, so even an alignment-dependent kernel sees the same input).
  The permutation is still ``np.random.permutation(buffer_size * n_envs)``, drawn at the start of
  every epoch as ``RolloutBuffer.get`` draws it, so numpy's random stream moves as in SB3 (torch's
  is not touched, as in SB3); the buffer's arrays are flattened and ``generator_ready`` set as
  ``get`` leaves them.
- **The policy's evaluation is written out**: the MLPs as ``torch.nn.functional.linear`` and
  ``torch.tanh`` on the parameter tensors (the ops ``Linear.forward`` and ``Tanh.forward`` call,
  without ``Module.__call__``: :class:`.policy.MlpHeads`, as for the rollout; module hooks are not
  called; each parameter is used once, so the order the actor's and critic's ops are made in does not
  change how gradients add up),
  then the operations
  ``DiagGaussianDistribution.proba_distribution`` (``ones_like(mean) * exp(log_std)``),
  ``Normal.__init__`` (``broadcast_tensors``), ``Normal.log_prob`` (``scale ** 2``, ``scale.log()``,
  then the density), ``value_net`` and ``Normal.entropy`` perform, in ``evaluate_actions``' order, each
  summed over the action dimensions as ``sum_independent_dims`` sums them. The observation needs no
  operation (``preprocess_obs`` of a float32 ``Box`` and ``FlattenExtractor`` of a (batch, dim) tensor
  return it).
- **The approximate KL divergence is computed in the last epoch only**: only the last epoch's values
  are logged and, with ``target_kl`` None, they stop nothing; its operations run under ``no_grad``
  and record nothing for autograd (3 % of the update). The logged losses and clip fractions are SB3's
  ``.item()`` per minibatch: keeping detached tensors and converting them at the end measured no
  faster on the CPU (0.25 us per ``.item()``).
- ``optimizer.zero_grad()``, ``loss.backward()``, ``th.nn.utils.clip_grad_norm_`` (on the list of the
  policy's parameters, which SB3's generator yields) and ``policy.optimizer.step()`` are SB3's; the
  step is looked up on the optimiser at every minibatch (DAPG's term wraps it on the instance,
  :meth:`.coppo.CoAdaptivePPO._with_demo_term`).

Progress is reported through ``progress`` after every minibatch step, as
:meth:`.coppo.CoAdaptivePPO._ppo_update` counts SB3's minibatches. It applies to what every run here
uses (:func:`applies`): SB3's ``RolloutBuffer`` on the CPU, a 1-D float32 ``Box`` observation with
``FlattenExtractor`` shared by actor and critic, SB3's ``MlpExtractor`` and ``evaluate_actions`` (as
:class:`.policy.RolloutPolicy` keeps them), the diagonal Gaussian without state-dependent exploration
on a 1-D ``Box`` action, no value clipping (``clip_range_vf`` None) and no early stop (``target_kl``
None); anything else takes SB3's ``PPO.train``.

What it saves: 11 to 14 % of an update (one torch thread, CPU time, medians of alternating blocks on
the shared machine: Task 2 112 ms against SB3's 126 ms, Task 1 77 against 87). The rest is the floor
of the same operations: ``backward``, the optimiser's step and ``clip_grad_norm_`` are about two
thirds of a minibatch step, and the network's ``addmm`` and ``tanh`` kernels most of the forward pass.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import explained_variance

from coadapt_study.ppo.policy import LOG_SQRT_2PI, MlpHeads
from coadapt_study.ppo.rollout import applies_to_policy

_ENTROPY_CONST = 0.5 + 0.5 * math.log(2 * math.pi)  # the constant of Normal.entropy (as it adds it)

#: The arrays ``RolloutBuffer.get`` flattens, in its order.
_FLATTENED = ("observations", "actions", "values", "log_probs", "advantages", "returns")


def applies(model: PPO) -> bool:
    """Whether :func:`ppo_update` reproduces SB3's ``PPO.train`` for ``model`` (module docstring): the
    policy the lean rollout runs (:func:`.rollout.applies_to_policy`: SB3's ``MlpExtractor`` of
    ``Linear``/``Tanh`` layers ...) with SB3's own evaluation, SB3's CPU rollout buffer, no SDE, no value
    clipping, no KL target."""
    policy = model.policy
    return (
        type(model.rollout_buffer) is RolloutBuffer
        and model.device.type == "cpu"
        and applies_to_policy(policy)
        and type(policy).evaluate_actions is ActorCriticPolicy.evaluate_actions
        and type(policy)._get_action_dist_from_latent is ActorCriticPolicy._get_action_dist_from_latent
        and not model.use_sde
        and model.clip_range_vf is None
        and model.target_kl is None
    )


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


def ppo_update(model: PPO, progress: Callable[[float], None] | None = None) -> None:
    """SB3's ``PPO.train`` for a model where :func:`applies` (module docstring); ``progress`` is called
    with the fraction of minibatch steps done (0..1) after each step."""
    policy: ActorCriticPolicy = model.policy  # type: ignore[assignment]
    policy.set_training_mode(True)
    model._update_learning_rate(policy.optimizer)
    clip_range = model.clip_range(model._current_progress_remaining)  # type: ignore[operator]
    buf = model.rollout_buffer
    assert buf.full, ""
    n = buf.buffer_size * buf.n_envs
    batch_size = model.batch_size
    total = model.n_epochs * math.ceil(n / batch_size)
    heads = MlpHeads(policy)  # the MLPs as ops on their tensors, looked up once per update
    run, actor, critic = MlpHeads.run, heads.actor, heads.critic
    params = list(policy.parameters())
    normalize = model.normalize_advantage
    ent_coef, vf_coef, max_grad_norm = model.ent_coef, model.vf_coef, model.max_grad_norm
    data: tuple[th.Tensor, ...] | None = None
    entropy_losses: list[float] = []
    pg_losses: list[float] = []
    value_losses: list[float] = []
    clip_fractions: list[float] = []
    approx_kl_divs: list[np.ndarray] = []
    loss = None
    done = 0
    for epoch in range(model.n_epochs):
        indices = np.random.permutation(n)  # RolloutBuffer.get's draw, at the start of every epoch
        if data is None:
            data = _buffer_tensors(buf)
        all_obs, all_actions, _, all_old_log_prob, all_advantages, all_returns = data  # old values: unused
        last_epoch = epoch == model.n_epochs - 1
        if last_epoch:
            approx_kl_divs = []
        for start in range(0, n, batch_size):
            idx = th.from_numpy(indices[start : start + batch_size])
            obs, actions = all_obs.index_select(0, idx), all_actions.index_select(0, idx)
            old_log_prob = all_old_log_prob.index_select(0, idx)
            advantages, returns = all_advantages.index_select(0, idx), all_returns.index_select(0, idx)

            # ActorCriticPolicy.evaluate_actions, written out (module docstring)
            mean_actions = run(actor, obs)
            action_std = th.ones_like(mean_actions) * policy.log_std.exp()
            loc, scale = th.broadcast_tensors(mean_actions, action_std)
            var = scale**2
            log_scale = scale.log()
            # Normal.log_prob with its var and log-scale made first, in its order (the order the graph's
            # nodes are made in sets the order their gradients add up; policy.gaussian_log_density makes
            # them in another, which is fine without autograd only)
            log_prob = (-((actions - loc) ** 2) / (2 * var) - log_scale - LOG_SQRT_2PI).sum(dim=1)
            values = run(critic, obs)
            entropy = (_ENTROPY_CONST + th.log(scale)).sum(dim=1)

            # PPO.train's loss, as SB3 writes it
            values = values.flatten()
            if normalize and len(advantages) > 1:
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
            ratio = th.exp(log_prob - old_log_prob)
            policy_loss_1 = advantages * ratio
            policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
            policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()
            pg_losses.append(policy_loss.item())
            clip_fractions.append(th.mean((th.abs(ratio - 1) > clip_range).float()).item())
            value_loss = th.nn.functional.mse_loss(returns, values)
            value_losses.append(value_loss.item())
            entropy_loss = -th.mean(entropy)
            entropy_losses.append(entropy_loss.item())
            loss = policy_loss + ent_coef * entropy_loss + vf_coef * value_loss
            if last_epoch:  # only the last epoch's approximate KL divergences are logged
                with th.no_grad():
                    log_ratio = log_prob - old_log_prob
                    approx_kl_divs.append(th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy())

            policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(params, max_grad_norm)
            policy.optimizer.step()
            done += 1
            if progress is not None:
                progress(min(done / total, 1.0))
        model._n_updates += 1

    explained_var = explained_variance(buf.values.flatten(), buf.returns.flatten())

    # PPO.train's logs, in its order
    model.logger.record("train/entropy_loss", np.mean(entropy_losses))
    model.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
    model.logger.record("train/value_loss", np.mean(value_losses))
    model.logger.record("train/approx_kl", np.mean(approx_kl_divs))
    model.logger.record("train/clip_fraction", np.mean(clip_fractions))
    assert loss is not None, "PPO's update made no minibatch step"
    model.logger.record("train/loss", loss.item())
    model.logger.record("train/explained_variance", explained_var)
    model.logger.record("train/std", th.exp(policy.log_std).mean().item())
    model.logger.record("train/n_updates", model._n_updates, exclude="tensorboard")
    model.logger.record("train/clip_range", clip_range)
