"""The owned rollout: SB3 2.9.2's ``PPO.collect_rollouts`` (and ``DummyVecEnv.step_wait``) with the
co-adaptive substitution, for one environment.

On a human-moved tick (a press was added and it changed the executed action) the stored action is the
superposition before clipping, the raw sample plus the human's shift (``info["action_shift"]``,
:mod:`coadapt_study.learning.actions`), and the point its log-probability is taken at follows the
rule's importance (:mod:`.rules`). A terminated episode ends the rollout, whose buffer is cut to the
collected steps and trained on. The log-probabilities of the whole rollout are computed once at its
end from the per-step means (element-wise float32 operations and a short row sum do not depend on the
number of rows: equal to a per-step call).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from coadapt_study.errors import LearningError
from coadapt_study.ppo.algorithm.rules import HumanTicks, check_supported
from coadapt_study.ppo.policy import MlpHeads, gaussian_log_density

#: The per-step arrays of SB3's RolloutBuffer (first axis: the step).
_BUFFER_ARRAYS = (
    "observations",
    "actions",
    "rewards",
    "returns",
    "episode_starts",
    "values",
    "log_probs",
    "advantages",
)


class EpisodeVecEnv(DummyVecEnv):
    """SB3's ``DummyVecEnv`` for one env that builds a new ``info`` of new objects every step
    (:class:`coadapt_study.learning.env.CoAdaptEnv`): ``step_wait`` copies each info dict instead of deep
    copying the list, and the observation without its one-key dict (results identical)."""

    def __init__(self, env_fns: list[Callable[[], Any]]) -> None:
        super().__init__(env_fns)
        if not isinstance(self.observation_space, spaces.Box):
            raise LearningError(f"EpisodeVecEnv needs a Box observation space, got {self.observation_space}")

    def step_wait(self) -> VecEnvStepReturn:
        """One step of every env, as ``DummyVecEnv.step_wait`` with a shallow copy of the infos."""
        for i, env in enumerate(self.envs):
            obs, self.buf_rews[i], terminated, truncated, info = env.step(self.actions[i])
            self.buf_dones[i] = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if self.buf_dones[i]:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            self.buf_infos[i] = info
            self._save_obs(i, obs)
        infos = [dict(info) for info in self.buf_infos]
        return self.buf_obs[None].copy(), np.copy(self.buf_rews), np.copy(self.buf_dones), infos


def human_moved(info: dict[str, Any], clipped_action: np.ndarray) -> bool:
    """A human press was added and it changed the executed action (against the env's clipped sample)."""
    executed = info.get("action_exec")
    return (
        executed is not None
        and float(info.get("f_human_n", 0.0)) != 0.0
        and not np.array_equal(executed, clipped_action)
    )


def collect_rollout(
    model: Any, env: VecEnv, callback: BaseCallback, buf: RolloutBuffer, n_rollout_steps: int
) -> bool:
    """``CoAdaptivePPO.collect_rollouts``: one rollout of ``model`` (module docstring, SB3's contract)."""
    check_supported(model, env)
    policy = model.policy
    policy.set_training_mode(False)
    buf.buffer_size = n_rollout_steps  # a short (terminated) rollout shrank it last time
    buf.reset()
    callback.on_rollout_start()
    low, high = model.action_space.low, model.action_space.high
    dim = int(model.action_space.shape[0])
    heads = MlpHeads(policy)
    run, actor, critic = heads.run, heads.actor, heads.critic
    with th.no_grad():
        std = th.ones((1, dim), dtype=policy.log_std.dtype) * policy.log_std.exp()
    means: list[th.Tensor] = []
    samples: list[th.Tensor] = []  # per stored step: the raw sample a
    superposed: list[th.Tensor] = []  # per stored step: a + h before clipping (a where no human moved it)
    density_at: list[th.Tensor] = []  # per stored step: the action its log-probability is taken at
    labels: list[np.ndarray] = []  # per step: the demonstration's action (used on human-moved ticks)
    human = HumanTicks()
    model.last_rollout = human
    rule = model.rule
    store_executed = rule.store_executed
    at_stored = store_executed and rule.importance in ("recomputed", "decoupled")
    new_obs = dones = None
    n_steps = 0
    while n_steps < n_rollout_steps:
        with th.no_grad():
            obs_tensor = th.from_numpy(model._last_obs)  # SB3: as_tensor (a copy of the same values)
            values = run(critic, obs_tensor)
            mean = run(actor, obs_tensor)
            eps = th.empty(mean.shape, dtype=mean.dtype).normal_()  # Normal.rsample's one draw
            sample = mean + eps * std
        actions = sample.numpy()
        if not np.isfinite(actions).all():
            raise ValueError(f"the policy sampled a non-finite action {actions!r}: its parameters diverged")
        clipped_actions = np.clip(actions, low, high)
        new_obs, rewards, dones, infos = env.step(clipped_actions)
        model.num_timesteps += 1
        log_probs = None
        if dones[0]:  # the step that ends the episode: its log-probability now, as SB3 has it
            with th.no_grad():
                log_probs = gaussian_log_density(sample, mean, std).sum(dim=1)
        callback.update_locals(
            {
                "self": model,
                "env": env,
                "callback": callback,
                "rollout_buffer": buf,
                "obs_tensor": obs_tensor,
                "actions": actions,
                "values": values,
                "log_probs": log_probs,
                "clipped_actions": clipped_actions,
                "new_obs": new_obs,
                "rewards": rewards,
                "dones": dones,
                "infos": infos,
                "n_steps": n_steps,
                "n_rollout_steps": n_rollout_steps,
            }
        )
        if not callback.on_step():
            _fill_log_probs(model, buf, means, (samples, superposed, density_at), std)
            return False
        model._update_info_buffer(infos, dones)
        n_steps += 1
        info = infos[0]
        stored, at = actions, sample
        moved = human_moved(info, clipped_actions[0])
        executed = clipped_actions[0] if info.get("action_exec") is None else np.asarray(info["action_exec"])
        human.mask.append(moved)
        human.executed.append(executed)
        if rule.demonstrations == "bc":  # the policy mean plus the human's shift of the executed action
            labels.append(mean[0].numpy() + (executed - clipped_actions[0]))
        else:
            labels.append(executed)
        over = sample
        if moved:  # the superposition before clipping (module docstring)
            over = th.from_numpy((actions[0] + np.asarray(info["action_shift"])).astype(np.float32)[None])
            if store_executed:
                stored = over.numpy()
                if at_stored:
                    at = over
        if dones[0] and info.get("terminal_observation") is not None and info.get("TimeLimit.truncated"):
            terminal_obs = policy.obs_to_tensor(info["terminal_observation"])[0]
            with th.no_grad():
                terminal_value = policy.predict_values(terminal_obs)[0]  # type: ignore[arg-type]
            rewards[0] += model.gamma * terminal_value
        pos = buf.pos
        buf.observations[pos] = model._last_obs
        buf.actions[pos] = stored
        buf.rewards[pos] = rewards
        buf.episode_starts[pos] = model._last_episode_starts
        buf.values[pos] = values.numpy().reshape(-1)
        buf.pos = pos + 1
        if buf.pos == buf.buffer_size:
            buf.full = True
        means.append(mean)
        samples.append(sample)
        superposed.append(over)
        density_at.append(at)
        model._last_obs = new_obs
        model._last_episode_starts = dones
        if dones[0] and n_steps < n_rollout_steps:  # one rollout is one episode: a terminated one ends it
            _shrink(buf, n_steps)
            break

    _fill_log_probs(model, buf, means, (samples, superposed, density_at), std)
    if rule.demonstrations != "none":
        model.demonstrations.add(buf.observations[:n_steps, 0], np.stack(labels), np.array(human.mask))
    with th.no_grad():
        values = policy.predict_values(obs_as_tensor(new_obs, model.device))  # type: ignore[arg-type]
    buf.compute_returns_and_advantage(last_values=values, dones=dones)  # type: ignore[arg-type]
    callback.update_locals(
        {
            "self": model,
            "env": env,
            "callback": callback,
            "rollout_buffer": buf,
            "values": values,
            "dones": dones,
            "new_obs": new_obs,
            "n_steps": n_steps,
        }
    )
    callback.on_rollout_end()
    return True


def _fill_log_probs(
    model: Any,
    buf: RolloutBuffer,
    means: list[th.Tensor],
    at: tuple[list[th.Tensor], list[th.Tensor], list[th.Tensor]],
    std: th.Tensor,
) -> None:
    """The stored steps' log-probabilities (at each step's ``density_at``) into the buffer, and
    ``log r0 = log pi_old(a + h) - log pi_old(a)`` per step into ``model.last_rollout`` (0 where no human
    moved the action; whatever the arm stores)."""
    samples, superposed, density_at = at
    n = len(means)
    model.last_rollout.log_r0 = np.zeros(n, dtype=np.float32)
    if not means:
        return
    with th.no_grad():
        mean = th.cat(means)
        lp = gaussian_log_density(th.cat(density_at), mean, std).sum(dim=1)
        buf.log_probs[:n, 0] = lp.numpy()
        if any(model.last_rollout.mask[:n]):
            log_r0 = gaussian_log_density(th.cat(superposed), mean, std).sum(dim=1) - gaussian_log_density(
                th.cat(samples), mean, std
            ).sum(dim=1)
            model.last_rollout.log_r0 = log_r0.numpy()


def _shrink(buffer: RolloutBuffer, n_steps: int) -> None:
    """Keep the first ``n_steps`` steps of ``buffer`` and mark it full, so GAE and the update use exactly
    the collected episode (the next rollout restores the size before ``reset``)."""
    for name in _BUFFER_ARRAYS:
        setattr(buffer, name, getattr(buffer, name)[:n_steps])
    buffer.buffer_size = n_steps
    buffer.pos = n_steps
    buffer.full = True
