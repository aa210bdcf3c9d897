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

Ablation switches (``coadapt simulate``'s arms, :mod:`coadapt_study.simulate.arms`):

- :attr:`CoAdaptivePPO.store_executed` False: the buffer keeps the *sampled* action even where the human
  pushed, so the human is just part of the environment (the ``disturbance`` arm).
- :attr:`CoAdaptivePPO.demo_weight` ``(lambda0, lambda1)``: DAPG's decaying behaviour-cloning term
  (Rajeswaran et al., 2018, eq. 6): in each PPO update the log-likelihood of the executed actions of the
  human-moved ticks is raised with weight ``lambda0 * lambda1**k`` (k = updates so far) in units of the
  normalised advantage, summed over those ticks and divided by the rollout's length, as in the authors'
  mjrl ``dapg.py`` (there the demonstrations join the policy-gradient batch; here the term is added to
  the gradient of every PPO minibatch step, see :meth:`CoAdaptivePPO._with_demo_term`).
- :attr:`CoAdaptivePPO.record_diagnostics`: per update, how the policy moved on the human-moved ticks
  (:meth:`CoAdaptivePPO.diagnostics`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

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
    #: Store the executed (superposed) action on human-moved ticks (the paper); False: the sampled one.
    store_executed: bool = True
    #: DAPG's (lambda0, lambda1): a decaying behaviour-cloning term on the human-moved ticks, or None.
    demo_weight: tuple[float, float] | None = None
    #: Record :class:`UpdateDiagnostics` for every update into :attr:`update_log`.
    record_diagnostics: bool = False

    def _excluded_save_params(self) -> list[str]:
        """SB3's save hook: the progress hook is a live callback (it may hold a window), never saved."""
        live = ["update_progress", "_update_log", "_human_rows", "_executed_actions"]
        return [*super()._excluded_save_params(), *live]

    def train(self) -> None:
        """PPO's update, then DAPG's term (if :attr:`demo_weight`) and the diagnostics (if recorded)."""
        before = self._policy_snapshot() if self.record_diagnostics else None
        if self.demo_weight is None:
            self._ppo_update()
        else:
            self._with_demo_term(self._ppo_update)
        if before is not None:
            self.update_log.append(self._diagnose(before))

    def _ppo_update(self) -> None:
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
            ex = info.get("action_exec")
            if ex is None or float(info.get("f_human_n", 0.0)) == 0.0:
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
        self._human_rows: list[bool] = []  # per rollout step: a human force was added
        self._executed_actions: list[np.ndarray] = []  # per rollout step: the executed action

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
            self._human_rows.append(rows is not None and bool(rows[0]))
            self._executed_actions.append(
                np.asarray(infos[0].get("action_exec", clipped_actions[0]), dtype=np.float32)
            )
            if rows is not None and self.store_executed:
                actions = np.array(actions, copy=True)
                for i in np.flatnonzero(rows):
                    actions[i] = np.asarray(infos[i]["action_exec"], dtype=actions.dtype)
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

    # -- DAPG and diagnostics ----------------------------------------------------------------------------
    def _human_batch(self) -> tuple[th.Tensor, th.Tensor, np.ndarray] | None:
        """Observations and executed actions of the last rollout's human-moved ticks, and their mask."""
        mask = np.asarray(getattr(self, "_human_rows", []), dtype=bool)
        if not mask.any():
            return None
        obs = self.rollout_buffer.observations.reshape(len(mask), -1)
        executed = np.stack(self._executed_actions)
        return (
            th.as_tensor(obs[mask], device=self.device),
            th.as_tensor(executed[mask], device=self.device),
            mask,
        )

    def _with_demo_term(self, update: Callable[[], None]) -> None:
        """Run ``update`` (PPO's) with DAPG's term added to every gradient step (module docstring).

        PPO's loss per minibatch step is ``-mean_batch(clipped ratio x normalised advantage)``; the
        demonstration term added to it is ``-w * sum_D log pi(a_executed|s) / N`` (D: the rollout's
        human-moved ticks, N: its length, w = lambda0 * lambda1**k), so that over an epoch the
        demonstrations weigh ``w`` per tick against the policy samples' normalised advantages, as in
        DAPG's augmented gradient. SB3's optimiser step is wrapped for this update only (its gradient
        clipping has already run: the demonstration gradient is added after it).
        """
        assert self.demo_weight is not None
        lam0, lam1 = self.demo_weight
        k = getattr(self, "_demo_updates", 0)
        self._demo_updates = k + 1
        batch = self._human_batch()
        if batch is None:
            update()
            return
        obs, executed, mask = batch
        weight = lam0 * lam1**k
        optimizer = self.policy.optimizer
        original = optimizer.step

        def step_with_demo(*args, **kwargs):
            _, log_prob, _ = self.policy.evaluate_actions(obs, executed)
            (-weight * log_prob.sum() / len(mask)).backward()
            return original(*args, **kwargs)

        optimizer.step = step_with_demo  # type: ignore[method-assign]
        try:
            update()
        finally:
            del optimizer.step

    def _policy_snapshot(self) -> dict[str, np.ndarray] | None:
        """pi_old on the rollout: means, sd, stored actions and their log-probabilities, advantages."""
        mask = np.asarray(getattr(self, "_human_rows", []), dtype=bool)
        if len(mask) == 0:
            return None
        buf = self.rollout_buffer
        obs = th.as_tensor(buf.observations.reshape(len(mask), -1), device=self.device)
        with th.no_grad():
            dist = self.policy.get_distribution(obs).distribution
        return {
            "obs": buf.observations.reshape(len(mask), -1).copy(),
            "stored": buf.actions.reshape(len(mask), -1).copy(),
            "log_prob_old": buf.log_probs.reshape(-1).copy(),
            "advantages": buf.advantages.reshape(-1).copy(),
            "mean_old": dist.mean.cpu().numpy(),
            "sigma": dist.stddev.cpu().numpy()[0],
            "executed": np.stack(self._executed_actions),
            "mask": mask,
        }

    def _diagnose(self, before: dict[str, np.ndarray] | None) -> UpdateDiagnostics:
        """How the update moved the policy on the human-moved ticks (see :class:`UpdateDiagnostics`)."""
        index = len(self.update_log) + 1
        if before is None:
            return UpdateDiagnostics(index, 0, *([float("nan")] * 8))
        mask = before["mask"]
        obs = th.as_tensor(before["obs"], device=self.device)
        with th.no_grad():
            dist = self.policy.get_distribution(obs)
            mean_new = dist.distribution.mean.cpu().numpy()
            log_prob_new = dist.log_prob(th.as_tensor(before["stored"], device=self.device)).cpu().numpy()
        ratio = np.exp(log_prob_new - before["log_prob_old"])
        clipped = np.abs(ratio - 1.0) > float(self.clip_range(self._current_progress_remaining))
        adv = before["advantages"]
        sigma = before["sigma"]
        nan = float("nan")
        if mask.any():
            d = before["executed"][mask] - before["mean_old"][mask]  # from pi_old's mean to the executed
            moved = mean_new[mask] - before["mean_old"][mask]
            norm2 = np.maximum(np.sum(d * d, axis=1), 1e-12)
            toward = float(np.mean(np.sum(moved * d, axis=1) / norm2))
            tail = float(np.mean(np.sqrt(np.sum((d / sigma) ** 2, axis=1))))
            clip_h, adv_h = float(np.mean(clipped[mask])), float(np.mean(adv[mask]))
        else:
            toward = tail = clip_h = adv_h = nan
        rest = ~mask
        return UpdateDiagnostics(
            update=index,
            human_ticks=int(mask.sum()),
            mean_shift_toward_executed=toward,
            executed_tail_sigmas=tail,
            clip_fraction_human=clip_h,
            clip_fraction_other=float(np.mean(clipped[rest])) if rest.any() else nan,
            sigma_mean=float(np.mean(sigma)),
            advantage_human_mean=adv_h,
            advantage_other_mean=float(np.mean(adv[rest])) if rest.any() else nan,
            advantage_sd=float(np.std(adv)),
        )

    @property
    def update_log(self) -> list[UpdateDiagnostics]:
        """The diagnostics of every update since the model was made (with :attr:`record_diagnostics`)."""
        log = self.__dict__.get("_update_log")
        if log is None:
            log = self.__dict__["_update_log"] = []
        return log


@dataclass(frozen=True, slots=True)
class UpdateDiagnostics:
    """One PPO update seen from the human-moved ticks of its rollout (actions normalised to [-1, 1]).

    Attributes:
        update: 1-based update count.
        human_ticks: ticks of the rollout where a human force was added.
        mean_shift_toward_executed: how far the policy mean moved toward the executed action, as a
            fraction of the distance from pi_old's mean (0: not at all, 1: all the way), mean over ticks.
        executed_tail_sigmas: distance of the executed action from pi_old's mean in exploration sds.
        clip_fraction_human: fraction of human-moved ticks whose ratio pi_new/pi_old of the *stored*
            action left 1 +/- clip_range after the update; clip_fraction_other: the same, other ticks.
        sigma_mean: exploration sd of pi_old (mean over action dimensions).
        advantage_human_mean / advantage_other_mean: mean GAE advantage (before normalisation) of the
            human-moved and the other ticks; advantage_sd: its sd over the rollout.
    """

    update: int
    human_ticks: int
    mean_shift_toward_executed: float
    executed_tail_sigmas: float
    clip_fraction_human: float
    clip_fraction_other: float
    sigma_mean: float
    advantage_human_mean: float
    advantage_other_mean: float
    advantage_sd: float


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
