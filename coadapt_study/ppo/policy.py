"""The PPO policy: SB3's Gaussian MLP actor-critic, with a rollout forward pass that skips its objects.

:class:`RolloutPolicy` is ``MlpPolicy`` (SB3's :class:`~stable_baselines3.common.policies.ActorCriticPolicy`)
with one method replaced: :meth:`RolloutPolicy.forward`, which SB3's ``collect_rollouts`` calls once
per agent tick. SB3's version builds a ``DiagGaussianDistribution`` and a ``torch.distributions.Normal``
per tick and calls through them; here the same tensor operations are written out, in the same order,
on the same tensors: the mean ``action_net(latent_pi)``, the sd ``ones_like(mean) * exp(log_std)``, the
sample ``mean + eps * sd`` with ``eps = empty(shape).normal_()`` (the one draw of torch's random stream
that ``Normal.rsample`` makes), and the log-density of ``Normal.log_prob`` summed over the action
dimensions. The MLP's ``Linear`` and ``Tanh`` layers run as the ops their ``forward`` calls
(``torch.nn.functional.linear``, ``torch.tanh``), without ``Module.__call__`` (so module hooks are not
called in the rollout). The actions, values and log-probabilities are bit-identical and the random
stream is the same (``tests/learning/test_policy.py``, ``tests/learning/test_coppo.py`` against stock
PPO, ``tests/learning/fingerprint_training.py``); one call takes 65 us here against SB3's 138 us.
Every other method (``evaluate_actions`` in the update, ``predict``, saving, loading) is SB3's.
"""

from __future__ import annotations

import math

import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy

LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # the constant of Normal.log_prob


def gaussian_log_density(actions: th.Tensor, mean: th.Tensor, std: th.Tensor) -> th.Tensor:
    """``Normal(mean, std).log_prob(actions)`` per action dimension, as its operations compute it."""
    return -((actions - mean) ** 2) / (2 * std**2) - std.log() - LOG_SQRT_2PI


def _linear(layer: th.nn.Module, x: th.Tensor) -> th.Tensor:
    """``layer(x)`` for an ``nn.Linear`` as the op its ``forward`` calls, without ``Module.__call__``."""
    return th.nn.functional.linear(x, layer.weight, layer.bias) if type(layer) is th.nn.Linear else layer(x)


def _run(net: th.nn.Module, x: th.Tensor) -> th.Tensor:
    """``net(x)`` for SB3's ``Sequential`` of ``Linear`` and ``Tanh`` layers, layer by layer as above."""
    if type(net) is not th.nn.Sequential:
        return net(x)
    for layer in net:
        x = th.tanh(x) if type(layer) is th.nn.Tanh else _linear(layer, x)
    return x


def actor_mean(policy: ActorCriticPolicy, features: th.Tensor) -> th.Tensor:
    """The Gaussian's mean ``action_net(mlp_extractor.forward_actor(features))``, layer by layer as above."""
    return _linear(policy.action_net, _run(policy.mlp_extractor.policy_net, features))


def critic_value(policy: ActorCriticPolicy, features: th.Tensor) -> th.Tensor:
    """The value ``value_net(mlp_extractor.forward_critic(features))``, layer by layer as above."""
    return _linear(policy.value_net, _run(policy.mlp_extractor.value_net, features))


def plain_mlp(net: th.nn.Module) -> bool:
    """A ``Sequential`` of ``Linear`` and ``Tanh`` layers only (SB3's ``MlpExtractor`` with its default
    activation), which :class:`MlpHeads` runs as ops."""
    return type(net) is th.nn.Sequential and all(type(m) in (th.nn.Linear, th.nn.Tanh) for m in net)


class MlpHeads:
    """The policy's mean and value heads as a list of ops on its parameter tensors (for networks where
    :func:`plain_mlp` holds), built once per rollout or update.

    The same ``torch.nn.functional.linear`` and ``torch.tanh`` calls as :func:`actor_mean` and
    :func:`critic_value` (hence as SB3's modules), on the same tensors, without looking the layers and
    their parameters up through ``Module.__getattr__`` at every call (about a fifth of the rollout's
    forward pass). The parameters are the optimiser's tensors, updated in place (autograd sees the same
    leaves as through the modules); the lists stay valid while the policy's layers are not replaced."""

    def __init__(self, policy: ActorCriticPolicy) -> None:
        ext = policy.mlp_extractor
        self.actor = self._ops(ext.policy_net, policy.action_net)
        self.critic = self._ops(ext.value_net, policy.value_net)

    @staticmethod
    def _ops(net: th.nn.Module, head: th.nn.Linear) -> list[tuple[th.Tensor, th.Tensor] | None]:
        ops: list[tuple[th.Tensor, th.Tensor] | None] = [
            None if type(m) is th.nn.Tanh else (m.weight, m.bias) for m in net
        ]
        ops.append((head.weight, head.bias))
        return ops

    @staticmethod
    def run(ops: list[tuple[th.Tensor, th.Tensor] | None], x: th.Tensor) -> th.Tensor:
        """The ops in order: ``linear`` for a weight and bias, ``tanh`` for None."""
        linear, tanh = th.nn.functional.linear, th.tanh
        for op in ops:
            x = tanh(x) if op is None else linear(x, op[0], op[1])
        return x


class RolloutPolicy(ActorCriticPolicy):
    """SB3's ``MlpPolicy`` with a lean, bit-identical :meth:`forward` (module docstring)."""

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Actions, values and log-probabilities for a batch of observations, as SB3's ``forward``."""
        if not (self.share_features_extractor and isinstance(self.action_dist, DiagGaussianDistribution)):
            return super().forward(obs, deterministic)
        features = BasePolicy.extract_features(self, obs, self.features_extractor)
        values = critic_value(self, features)
        mean = actor_mean(self, features)
        std = th.ones_like(mean) * self.log_std.exp()
        if deterministic:
            actions = mean
        else:
            eps = th.empty(mean.shape, dtype=mean.dtype, device=mean.device).normal_()
            actions = mean + eps * std
        log_density = gaussian_log_density(actions, mean, std)
        log_prob = log_density.sum(dim=1) if log_density.dim() > 1 else log_density.sum()
        return actions.reshape((-1, *self.action_space.shape)), values, log_prob
