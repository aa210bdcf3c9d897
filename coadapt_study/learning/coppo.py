"""Co-adaptive PPO: PPO that learns from the *superposed* action that actually moved the robot.

In stock PPO the rollout buffer stores the action ``a_t`` the policy sampled, with its log-probability
``log pi_old(a_t|s_t)`` and the value ``V(s_t)``. Here the environment reports in ``info`` the
``executed_action`` ``a~_t = a_t^AI + a_t^human`` (normalised, clipped to the action bounds like the
applied force). :class:`CoAdaptivePPO` stores ``a~_t`` instead, with ``log pi_old(a~_t|s_t)``
recomputed under the current (rollout) policy, so GAE and the clipped ratio
``pi_new(a~_t|s_t) / pi_old(a~_t|s_t)`` are those of the action that produced the reward. The value
``V(s_t)`` does not depend on the action and is unchanged.

Off-policy caveat. The executed actions were not drawn from ``pi_old``: where the human pushed, ``a~_t``
can lie far in the tail of ``pi_old``, so the data is partly off-policy and the importance ratio is no
longer an unbiased on-policy correction. PPO's clipping keeps each update in a trust region around
``pi_old``: the objective stops rewarding a ratio beyond ``1 +/- clip_range``, so a human action with a
large positive advantage pulls the policy toward it by at most that much per update (and the
``log pi_old`` of a tail action is small, so its ratio saturates quickly). This is the "beneficial bias"
the paper describes: transitions shift toward high reward early, while the clip bounds how far a
single rollout of human-driven data can move the policy.

Ticks where no human force was added store exactly what stock PPO stores (the sampled action, before
clipping, and its original log-probability), so with no human attached this class *is* PPO (tested:
identical parameters after a rollout and an update with the same seed).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv


class CoAdaptivePPO(PPO):
    """PPO whose rollouts store the executed (human + AI) action; see the module docstring."""

    #: Ticks of the last rollout where a human contribution replaced the sampled action.
    replaced_last_rollout: int = 0
    #: Optional hook called with the update's progress (0..1) after every minibatch (for the display).
    update_progress: Callable[[float], None] | None = None

    def _excluded_save_params(self) -> list[str]:
        """SB3's save hook: the progress hook is a live callback (it may hold a window), never saved."""
        return [*super()._excluded_save_params(), "update_progress"]

    def train(self) -> None:
        """PPO's update; reports progress through :attr:`update_progress` when it is set.

        Progress is counted by wrapping the rollout buffer's minibatch generator for this call only;
        the update itself is SB3's, unchanged.
        """
        hook = self.update_progress
        if hook is None:
            super().train()
            return
        buf = self.rollout_buffer
        total = self.n_epochs * math.ceil(buf.buffer_size * buf.n_envs / self.batch_size)
        original = buf.get
        done = 0

        def counting_get(batch_size: int | None = None):
            nonlocal done
            for batch in original(batch_size):
                yield batch
                done += 1
                hook(min(done / total, 1.0))

        buf.get = counting_get  # type: ignore[method-assign]
        try:
            super().train()
        finally:
            del buf.get

    def _executed(self, infos: list[dict], clipped: np.ndarray) -> np.ndarray | None:
        """Rows where the executed action differs from the clipped sampled one, else None."""
        rows = None
        for i, info in enumerate(infos):
            ex = info.get("executed_action")
            if ex is None or float(info.get("human_force", 0.0)) == 0.0:
                continue
            if not np.array_equal(ex, clipped[i]):
                if rows is None:
                    rows = np.full(len(infos), False)
                rows[i] = True
        return rows

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """SB3's rollout collection with the executed-action substitution (marked below)."""
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.buffer_size = n_rollout_steps  # a short (terminated) rollout shrank it last time
        rollout_buffer.reset()
        if self.use_sde:
            self.policy.reset_noise(env.num_envs)
        callback.on_rollout_start()
        self.replaced_last_rollout = 0

        while n_steps < n_rollout_steps:
            if self.use_sde and self.sde_sample_freq > 0 and n_steps % self.sde_sample_freq == 0:
                self.policy.reset_noise(env.num_envs)

            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                actions, values, log_probs = self.policy(obs_tensor)
            actions = actions.cpu().numpy()
            sampled_actions = actions  # the raw policy sample, kept for the recorder (callback locals)
            clipped_actions = actions
            if isinstance(self.action_space, spaces.Box):
                if self.policy.squash_output:
                    clipped_actions = self.policy.unscale_action(clipped_actions)
                else:
                    clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)

            new_obs, rewards, dones, infos = env.step(clipped_actions)
            self.num_timesteps += env.num_envs

            # --- co-adaptation: store the executed action and its log-probability -------------------
            rows = self._executed(infos, np.asarray(clipped_actions))
            if rows is not None:
                actions = np.array(actions, copy=True)
                for i in np.flatnonzero(rows):
                    actions[i] = np.asarray(infos[i]["executed_action"], dtype=actions.dtype)
                with th.no_grad():
                    _, exec_log_probs, _ = self.policy.evaluate_actions(
                        obs_tensor, th.as_tensor(actions, device=self.device)
                    )
                mask = th.as_tensor(rows, device=self.device)
                log_probs = th.where(mask, exec_log_probs, log_probs)
                self.replaced_last_rollout += int(rows.sum())
            # ----------------------------------------------------------------------------------------

            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            n_steps += 1

            for idx, done in enumerate(dones):
                if (
                    done
                    and infos[idx].get("terminal_observation") is not None
                    and infos[idx].get("TimeLimit.truncated", False)
                ):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with th.no_grad():
                        terminal_value = self.policy.predict_values(terminal_obs)[0]  # type: ignore[arg-type]
                    rewards[idx] += self.gamma * terminal_value

            rollout_buffer.add(
                self._last_obs,  # type: ignore[arg-type]
                actions,
                rewards,
                self._last_episode_starts,  # type: ignore[arg-type]
                values,
                log_probs,
            )
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones
            if dones.any() and n_steps < n_rollout_steps:
                # one rollout is one episode: a terminated episode (the simulation diverged) ends it early
                _shrink(rollout_buffer, n_steps)
                break

        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))  # type: ignore[arg-type]
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True


#: The per-step arrays of SB3's RolloutBuffer (first axis: the step).
_BUFFER_ARRAYS = ("observations", "actions", "rewards", "returns", "episode_starts", "values", "log_probs",
                  "advantages")  # fmt: skip


def _shrink(buffer: RolloutBuffer, n_steps: int) -> None:
    """Keep the first ``n_steps`` steps of ``buffer`` and mark it full, so GAE and the update use exactly
    the collected episode (the next ``collect_rollouts`` restores the size before ``reset``)."""
    for name in _BUFFER_ARRAYS:
        setattr(buffer, name, getattr(buffer, name)[:n_steps])
    buffer.buffer_size = n_steps
    buffer.pos = n_steps
    buffer.full = True
