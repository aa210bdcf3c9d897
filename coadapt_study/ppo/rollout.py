"""One PPO rollout, collected as SB3's ``collect_rollouts`` collects it, with less Python per agent tick.

SB3's loop (``OnPolicyAlgorithm.collect_rollouts``, SB3 2.9) does, per agent tick: the policy's forward
pass (actions, values, log-probabilities), ``np.clip`` of the sample, ``env.step``, the callbacks with
``locals()``, the time-limit bootstrap and ``RolloutBuffer.add`` (copies of every array, ``clone()`` of
the tensors). :func:`collect_rollout` runs the same steps on the same values, with these changes, which
leave every stored number bit-identical (``tests/ppo/test_rollout.py``, against SB3's loop;
``tests/ppo/test_coppo.py``, against stock PPO; ``tests/ppo/fingerprint_training.py``):

- **The log-probabilities of the sampled actions are computed once, for the whole rollout, at its end**
  (before the callbacks' ``on_rollout_end``), from the stored means and samples. They are the same
  element-wise operations as :meth:`.policy.RolloutPolicy.forward`'s, and element-wise float32
  operations and a two- to six-term sum per row do not depend on how many rows a tensor has, so the
  results are equal to the last bit. (The network's matrix products *do* depend on the batch size,
  by a few ulps, so the means and values are still computed one tick at a time, as in the rollout.)
  A step that ends the episode early (a terminated episode, where :class:`.coppo.CoAdaptiveRollout`
  stores the step itself) gets its log-probability at that step.
- **The exploration sd** ``ones_like(mean) * exp(log_std)`` is computed once per rollout: the
  parameters do not change before the update.
- **The mean and value heads run as ops on their parameter tensors** (:class:`.policy.MlpHeads`: the same
  ``linear`` and ``tanh`` calls, the layers looked up once per rollout), on the observation array
  viewed as a tensor (``from_numpy``; SB3 copies it with ``as_tensor``: the same values), without the
  policy's feature extractor (SB3's ``FlattenExtractor`` and float conversion leave a 1-D float32
  observation as it is).
- **The buffer's arrays are written in place**, without ``RolloutBuffer.add``'s copies, and the sample
  is clipped by ``np.clip``'s ufunc itself (:data:`np_clip`).

The callbacks are called at the same points with SB3's names for what they read (``self``, ``env``,
``callback``, ``rollout_buffer``, ``infos``, ``actions``, ``clipped_actions``, ``rewards``, ``dones``,
``new_obs``, ``values``, ``n_steps``, ``n_rollout_steps``, ``obs_tensor``); ``log_probs`` is None on
a step that does not end the episode (it does not exist yet); SB3's other local variables are not
passed. It applies to what every run here uses (:func:`applies`): one environment on the CPU, a 1-D
float32 ``Box`` observation with SB3's ``FlattenExtractor``, SB3's ``MlpExtractor`` of ``Linear`` and
``Tanh`` layers, a ``Box`` action space, SB3's diagonal Gaussian without state-dependent exploration,
:class:`.policy.RolloutPolicy` with its own ``forward`` and SB3's ``predict_values``; anything else
takes SB3's own loop.
"""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor, MlpExtractor
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from coadapt_study.ppo.policy import MlpHeads, RolloutPolicy, gaussian_log_density, plain_mlp

#: ``np.clip``'s ufunc, without ``np.clip``'s two Python layers (same function, same results).
np_clip = np.clip if not hasattr(np, "_core") else np._core.umath.clip


def applies(model: OnPolicyAlgorithm, env: VecEnv) -> bool:
    """Whether :func:`collect_rollout` reproduces SB3's loop for ``model`` on ``env`` (module docstring)."""
    policy = model.policy
    last_obs = model._last_obs
    return (
        env.num_envs == 1
        and model.device.type == "cpu"
        and type(model.rollout_buffer) is RolloutBuffer
        and isinstance(policy, RolloutPolicy)
        and type(policy).forward is RolloutPolicy.forward
        and type(policy).predict_values is ActorCriticPolicy.predict_values
        and not model.use_sde
        and isinstance(last_obs, np.ndarray)
        and last_obs.dtype == np.float32
        and applies_to_policy(policy)
    )


def applies_to_policy(policy: object) -> bool:
    """Whether ``policy`` is SB3's Gaussian MLP actor-critic that :class:`.policy.MlpHeads` runs as ops: a 1-D
    float32 ``Box`` observation through one shared ``FlattenExtractor``, ``Linear``/``Tanh`` layers, a
    diagonal Gaussian on a 1-D ``Box`` action space, no squashing."""
    if not isinstance(policy, ActorCriticPolicy):
        return False
    obs_space, action_space = policy.observation_space, policy.action_space
    return (
        policy.share_features_extractor
        and type(policy.features_extractor) is FlattenExtractor
        and type(policy.mlp_extractor) is MlpExtractor
        and isinstance(policy.action_dist, DiagGaussianDistribution)
        and not policy.squash_output
        and isinstance(obs_space, spaces.Box)
        and len(obs_space.shape) == 1
        and obs_space.dtype == np.float32
        and isinstance(action_space, spaces.Box)
        and len(action_space.shape) == 1
        and plain_mlp(policy.mlp_extractor.policy_net)
        and plain_mlp(policy.mlp_extractor.value_net)
        and type(policy.action_net) is th.nn.Linear
        and type(policy.value_net) is th.nn.Linear
    )


def _log_prob(actions: th.Tensor, mean: th.Tensor, std: th.Tensor) -> th.Tensor:
    """``Normal(mean, std).log_prob(actions).sum(dim=1)``, as :meth:`.policy.RolloutPolicy.forward` has it."""
    return gaussian_log_density(actions, mean, std).sum(dim=1)


def collect_rollout(
    model: OnPolicyAlgorithm,
    env: VecEnv,
    callback: BaseCallback,
    rollout_buffer: RolloutBuffer,
    n_rollout_steps: int,
) -> bool:
    """SB3's ``collect_rollouts`` for a model and env where :func:`applies` (module docstring).

    Returns True when ``n_rollout_steps`` steps were collected (the returns and advantages computed,
    ``on_rollout_end`` called), False when a callback's ``on_step`` stopped the rollout (the steps
    stored so far have their log-probabilities)."""
    assert model._last_obs is not None, "No previous observation was provided"
    policy: RolloutPolicy = model.policy  # type: ignore[assignment]
    policy.set_training_mode(False)
    rollout_buffer.reset()
    callback.on_rollout_start()
    low, high = model.action_space.low, model.action_space.high
    dim = int(model.action_space.shape[0])
    buf = rollout_buffer
    heads = MlpHeads(policy)
    run, actor, critic = heads.run, heads.actor, heads.critic
    clip = np_clip
    with th.no_grad():
        std = th.ones((1, dim), dtype=policy.log_std.dtype) * policy.log_std.exp()
    means: list[th.Tensor] = []
    samples: list[th.Tensor] = []
    stored = 0  # steps written here (a step that ends the episode early is stored by the callback)

    def fill_log_probs() -> None:
        if stored:
            with th.no_grad():
                lp = _log_prob(th.cat(samples[:stored]), th.cat(means[:stored]), std)
            buf.log_probs[:stored, 0] = lp.numpy()

    n_steps = 0
    new_obs = dones = None
    while n_steps < n_rollout_steps:
        with th.no_grad():
            obs_tensor = th.from_numpy(model._last_obs)  # SB3: as_tensor (a copy of the same values)
            values = run(critic, obs_tensor)
            mean = run(actor, obs_tensor)
            eps = th.empty(mean.shape, dtype=mean.dtype).normal_()
            sample = mean + eps * std
        actions = sample.numpy()
        clipped_actions = clip(actions, low, high)
        new_obs, rewards, dones, infos = env.step(clipped_actions)
        model.num_timesteps += 1
        log_probs = None
        if dones.any():  # the step that ends the episode: its log-probability now (a callback may store it)
            with th.no_grad():
                log_probs = _log_prob(sample, mean, std)
        callback.update_locals(
            {
                "self": model, "env": env, "callback": callback, "rollout_buffer": rollout_buffer,
                "obs_tensor": obs_tensor, "actions": actions, "values": values, "log_probs": log_probs,
                "clipped_actions": clipped_actions, "new_obs": new_obs, "rewards": rewards,
                "dones": dones, "infos": infos, "n_steps": n_steps, "n_rollout_steps": n_rollout_steps,
            }
        )  # fmt: skip
        if not callback.on_step():
            fill_log_probs()
            return False
        model._update_info_buffer(infos, dones)
        n_steps += 1
        info = infos[0]
        truncated = info.get("TimeLimit.truncated", False)
        if dones[0] and info.get("terminal_observation") is not None and truncated:
            terminal_obs = policy.obs_to_tensor(info["terminal_observation"])[0]
            with th.no_grad():
                terminal_value = policy.predict_values(terminal_obs)[0]  # type: ignore[arg-type]
            rewards[0] += model.gamma * terminal_value
        pos = buf.pos
        buf.observations[pos] = model._last_obs
        buf.actions[pos] = actions
        buf.rewards[pos] = rewards
        buf.episode_starts[pos] = model._last_episode_starts
        buf.values[pos] = values.numpy().reshape(-1)
        buf.pos = pos + 1
        if buf.pos == buf.buffer_size:
            buf.full = True
        means.append(mean)
        samples.append(sample)
        stored += 1
        model._last_obs = new_obs  # type: ignore[assignment]
        model._last_episode_starts = dones  # type: ignore[assignment]

    fill_log_probs()
    with th.no_grad():
        values = policy.predict_values(obs_as_tensor(new_obs, model.device))  # type: ignore[arg-type]
    rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)  # type: ignore[arg-type]
    callback.update_locals(
        {"self": model, "env": env, "callback": callback, "rollout_buffer": rollout_buffer,
         "values": values, "dones": dones, "new_obs": new_obs, "n_steps": n_steps}
    )  # fmt: skip
    callback.on_rollout_end()
    return True
