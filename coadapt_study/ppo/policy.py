"""The policy as the owned PPO runs it: SB3's Gaussian MLP actor-critic, its heads as ops on their tensors.

The model's policy is SB3's own ``ActorCriticPolicy`` (``"MlpPolicy"``), so a saved model loads with
plain ``PPO.load``. The rollout, the update and the test actor do not call it per tick through
``Module.__call__`` and ``torch.distributions``: :class:`MlpHeads` runs the same ``linear`` and
``tanh`` ops on the same parameter tensors (bit-identical to the modules), and
:func:`gaussian_log_density` is ``Normal.log_prob``'s arithmetic. :func:`unsupported_policy` says what
of a policy they do not implement.
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor, MlpExtractor

LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # the constant of Normal.log_prob


def gaussian_log_density(actions: th.Tensor, mean: th.Tensor, std: th.Tensor) -> th.Tensor:
    """``Normal(mean, std).log_prob(actions)`` per action dimension, as its operations compute it."""
    return -((actions - mean) ** 2) / (2 * std**2) - std.log() - LOG_SQRT_2PI


def plain_mlp(net: th.nn.Module) -> bool:
    """A ``Sequential`` of ``Linear`` and ``Tanh`` layers only (SB3's ``MlpExtractor`` with its default
    activation), which :class:`MlpHeads` runs as ops."""
    return type(net) is th.nn.Sequential and all(type(m) in (th.nn.Linear, th.nn.Tanh) for m in net)


def unsupported_policy(policy: object) -> list[str]:
    """What of ``policy`` :class:`MlpHeads` and the owned PPO do not implement (empty: all supported).

    Supported: SB3's ``ActorCriticPolicy`` with one shared ``FlattenExtractor`` of a 1-D float32 ``Box``
    observation, an ``MlpExtractor`` of ``Linear``/``Tanh`` layers, ``Linear`` heads and a diagonal
    Gaussian (no squashing) on a 1-D ``Box`` action."""
    if not isinstance(policy, ActorCriticPolicy):
        return [f"policy {type(policy).__name__} (SB3's ActorCriticPolicy is implemented)"]
    obs, act = policy.observation_space, policy.action_space
    checks = {
        "a features extractor per head": policy.share_features_extractor,
        f"features extractor {type(policy.features_extractor).__name__}": type(policy.features_extractor)
        is FlattenExtractor,
        f"MLP extractor {type(policy.mlp_extractor).__name__}": type(policy.mlp_extractor) is MlpExtractor,
        "an action distribution other than the diagonal Gaussian": isinstance(
            policy.action_dist, DiagGaussianDistribution
        ),
        "squashed actions": not policy.squash_output,
        f"observation space {obs}": isinstance(obs, spaces.Box)
        and len(obs.shape) == 1
        and obs.dtype == np.float32,
        f"action space {act}": isinstance(act, spaces.Box) and len(act.shape) == 1,
        "layers other than Linear and Tanh": type(policy.mlp_extractor) is not MlpExtractor
        or (plain_mlp(policy.mlp_extractor.policy_net) and plain_mlp(policy.mlp_extractor.value_net)),
        "heads other than Linear": type(policy.action_net) is th.nn.Linear
        and type(policy.value_net) is th.nn.Linear,
    }
    return [what for what, ok in checks.items() if not ok]


class MlpHeads:
    """The policy's mean and value heads as a list of ops on its parameter tensors, built once per rollout
    or update (for a policy :func:`unsupported_policy` accepts).

    The same ``torch.nn.functional.linear`` and ``torch.tanh`` calls as SB3's modules, on the same
    tensors, without looking the layers and their parameters up through ``Module.__getattr__`` at every
    call. The parameters are the optimiser's tensors, updated in place (autograd sees the same leaves as
    through the modules); the lists stay valid while the policy's layers are not replaced."""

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
