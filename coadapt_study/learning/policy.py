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

_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # the constant of Normal.log_prob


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
        log_density = -((actions - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI
        log_prob = log_density.sum(dim=1) if log_density.dim() > 1 else log_density.sum()
        return actions.reshape((-1, *self.action_space.shape)), values, log_prob
