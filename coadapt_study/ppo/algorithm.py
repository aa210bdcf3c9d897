"""Co-adaptive PPO: stable-baselines3's PPO whose rollout and update are owned here, for SB3 2.9.2 only.

The method (paper, section II.C). The robot executes the superposition ``a~ = a + h`` of the action
``a ~ pi_old(.|s)`` the policy sampled and the human's press ``h``, which was fixed one tick earlier
(the unit delay of :mod:`coadapt_study.learning.human_seam`). On a *human-moved* tick (a press was
added and it changed the action), :class:`CoAdaptivePPO` stores the executed ``a~`` in the rollout buffer
instead of ``a``, so GAE and the clipped ratio are those of the action that produced the reward. The
value ``V(s)`` does not depend on the action. Ticks without a human store what stock PPO stores.

The importance weight (:attr:`LearningRule.importance`, the protocol's
``learning.coadaptive.importance``) is the log-probability stored with ``a~``:

- ``behaviour``: ``log pi_old(a|s)``, the density of the draw that produced ``a~``. Given ``h``, the
  behaviour distribution of ``a~`` is ``pi_old(. - h|s)``, whose density at ``a~`` is ``pi_old(a|s)``, so the
  ratio ``pi_theta(a~|s) / pi_old(a|s)`` is the importance ratio of that behaviour. At the first minibatch
  it is ``pi_old(a~|s) / pi_old(a|s)``, not 1: PPO's clip then lets the mean travel towards an
  intervention with a positive advantage until the ratio reaches ``1 + clip_range``, and gives an
  intervention with a negative advantage whose ratio starts below ``1 - clip_range`` no push at all.
  Where the executed action was clipped to the action bounds (the AI's press plus the human's above the
  press range), the stored action is the clipped ``a~`` and the weight is still ``pi_old(a|s)``, the
  density of the unclipped draw (equivalently, of the shifted behaviour at the unclipped ``a + h``), not
  the probability mass of the clipped region.
- ``recomputed``: ``log pi_old(a~|s)``, evaluated at the executed action, so every ratio starts at 1
  (kept as the ``coadaptive_recomputed`` ablation).

Demonstration terms (:attr:`LearningRule.demonstrations`), both on the *demonstrations*: the
observations and executed actions of every human-moved tick so far, kept across updates:

- ``dapg``: DAPG's augmented gradient (Rajeswaran et al., 2018, eq. 6; the authors' mjrl ``dapg.py``):
  the demonstrations join the policy-gradient batch with advantage ``lambda0 * lambda1**k`` (k: updates
  so far) in units of the normalised advantage, so the loss of each minibatch of ``n`` policy samples gets
  ``-w * sum_chunk log pi(a~|s) / n``, the demonstrations being split over the epoch's minibatches in the
  ratio of their count to the rollout's (mjrl: ``sum_all / N``). The term is part of the loss, so SB3's
  gradient-norm clipping acts on the whole gradient.
- ``bc``: supervised regression of the policy mean on the executed actions (HG-DAgger, Kelly et al.,
  2019): ``mean_chunk |mu(s) - a~|^2``, with :attr:`LearningRule.policy_gradient` False during the human
  phase (PPO's value loss still fits the critic on the rollout, so PPO afterwards starts from it).

Why owned. The substitution (which action, which log-probability), the demonstration terms inside the
loss, and the short rollout of a terminated (diverged) episode all sit inside SB3's ``collect_rollouts``
and ``PPO.train``. This module holds the one copy of both (and of ``DummyVecEnv.step_wait``, without its
deep copies), run with less Python per tick: the policy's MLPs as ops on their tensors
(:class:`.policy.MlpHeads`), the log-probabilities of a rollout computed once at its end, the buffer's
arrays written in place, the update's minibatches indexed from tensors made once. With no human and no
demonstration term it is stock PPO bit for bit (``tests/ppo/test_algorithm.py``, against SB3's ``PPO``
on the same seed). It is the only module that touches SB3's private attributes (``_last_obs``,
``_last_episode_starts``, ``_update_info_buffer``, ``_update_learning_rate``,
``_current_progress_remaining``, ``_n_updates``, ``_excluded_save_params``, the buffer's ``pos``,
``full``, ``generator_ready``, ``buffer_size`` and the vec env's ``_save_obs``), and it refuses to run on
another SB3 than :data:`TESTED_SB3_VERSION` or on a configuration it does not implement
(:func:`check_supported`), with a one-line :class:`~coadapt_study.errors.LearningError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import stable_baselines3
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from coadapt_study.errors import LearningError
from coadapt_study.ppo.demonstrations import Demonstrations
from coadapt_study.ppo.diagnostics import UpdateDiagnostics, diagnose, snapshot
from coadapt_study.ppo.policy import LOG_SQRT_2PI, MlpHeads, gaussian_log_density, unsupported_policy

#: The stable-baselines3 release whose ``collect_rollouts`` and ``PPO.train`` this module copies.
TESTED_SB3_VERSION = "2.9.2"

Importance = Literal["behaviour", "recomputed"]
DemoTerm = Literal["none", "dapg", "bc"]

_ENTROPY_CONST = 0.5 + 0.5 * math.log(2 * math.pi)  # the constant of Normal.entropy (as it adds it)
#: The arrays ``RolloutBuffer.get`` flattens, in its order.
_FLATTENED = ("observations", "actions", "values", "log_probs", "advantages", "returns")
#: The per-step arrays of SB3's RolloutBuffer (first axis: the step).
_BUFFER_ARRAYS = ("observations", "actions", "rewards", "returns", "episode_starts", "values", "log_probs",
                  "advantages")  # fmt: skip


def require_tested_sb3(version: str | None = None) -> None:
    """Refuse an SB3 other than :data:`TESTED_SB3_VERSION` (this module copies its internals)."""
    found = stable_baselines3.__version__ if version is None else version
    if found != TESTED_SB3_VERSION:
        raise LearningError(
            f"stable-baselines3 {found} is installed, but coadapt-study's PPO copies the internals of "
            f"{TESTED_SB3_VERSION} only: pip install stable-baselines3=={TESTED_SB3_VERSION}"
        )


@dataclass(frozen=True, slots=True)
class LearningRule:
    """What PPO learns from where a human pushed (module docstring).

    Attributes:
        store_executed: store the executed (superposed) action on human-moved ticks (the paper's method);
            False: the sampled one (the human is part of the environment only).
        importance: the log-probability stored with an executed action: ``behaviour`` or ``recomputed``.
        demonstrations: ``none``, ``dapg`` (DAPG's decaying likelihood term) or ``bc`` (mean regression).
        policy_gradient: PPO's clipped surrogate is in the loss (False: the ``bc`` human phase).
        dapg_lambda0, dapg_lambda1: DAPG's weight ``lambda0 * lambda1**k`` (normalised-advantage units).
    """

    store_executed: bool = True
    importance: Importance = "behaviour"
    demonstrations: DemoTerm = "none"
    policy_gradient: bool = True
    dapg_lambda0: float = 0.01
    dapg_lambda1: float = 0.95


@dataclass(slots=True)
class HumanTicks:
    """The human-moved ticks of the last rollout (env 0): a mask per step and each step's executed action."""

    mask: list[bool] = field(default_factory=list)
    executed: list[np.ndarray] = field(default_factory=list)

    @property
    def count(self) -> int:
        """How many ticks a human moved."""
        return int(sum(self.mask))


def check_supported(model: PPO, env: VecEnv | None = None) -> None:
    """Refuse what this module's rollout and update do not implement, in one line naming it.

    Implemented: one environment on the CPU, SB3's ``RolloutBuffer``, a 1-D float32 ``Box`` observation,
    SB3's Gaussian MLP actor-critic of ``Linear``/``Tanh`` layers (:func:`.policy.unsupported_policy`), no
    state-dependent exploration, no value clipping, no KL target.
    """
    problems = []
    if env is not None and env.num_envs != 1:
        problems.append(f"{env.num_envs} environments (one is implemented)")
    if model.device.type != "cpu":
        problems.append(f"device {model.device}")
    if type(model.rollout_buffer) is not RolloutBuffer:
        problems.append(f"rollout buffer {type(model.rollout_buffer).__name__}")
    if model.use_sde:
        problems.append("state-dependent exploration")
    if model.clip_range_vf is not None:
        problems.append("value clipping")
    if model.target_kl is not None:
        problems.append("a KL target")
    problems += unsupported_policy(model.policy)
    if problems:
        raise LearningError(f"coadapt-study's PPO does not implement: {'; '.join(problems)}")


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


class CoAdaptivePPO(PPO):
    """PPO with the co-adaptive substitution and demonstration terms (module docstring)."""

    def __init__(self, *args: Any, rule: LearningRule | None = None, **kwargs: Any) -> None:
        require_tested_sb3()
        #: What is learned from human-moved ticks (set by the trainer from the protocol; not saved).
        self.rule = rule or LearningRule()
        #: Called with the update's progress (0..1) after every minibatch step (the display), or None.
        self.update_progress: Callable[[float], None] | None = None
        #: Record :class:`.diagnostics.UpdateDiagnostics` of every update into :attr:`update_log`.
        self.record_diagnostics = False
        self.update_log: list[UpdateDiagnostics] = []
        #: Every human-moved tick so far (the demonstration terms' data).
        self.demonstrations = Demonstrations()
        #: The last rollout's human-moved ticks.
        self.last_rollout = HumanTicks()
        super().__init__(*args, **kwargs)

    def _excluded_save_params(self) -> list[str]:
        """SB3's save hook: the rule, hooks, logs and demonstrations are the run's, never in a model zip
        (so a saved model is plain SB3 PPO and loads with ``PPO.load``)."""
        live = [
            "rule",
            "update_progress",
            "record_diagnostics",
            "update_log",
            "demonstrations",
            "last_rollout",
        ]
        return [*super()._excluded_save_params(), *live]

    @property
    def replaced_last_rollout(self) -> int:
        """Ticks of the last rollout whose stored action is the executed one (0 unless stored)."""
        return self.last_rollout.count if self.rule.store_executed else 0

    # -- the rollout ----------------------------------------------------------------------------------
    def collect_rollouts(
        self, env: VecEnv, callback: BaseCallback, rollout_buffer: RolloutBuffer, n_rollout_steps: int
    ) -> bool:
        """One rollout of ``n_rollout_steps`` steps, as SB3's ``collect_rollouts``, with the co-adaptive
        substitution; a terminated episode ends it early and the short rollout is trained on.

        Returns True when the rollout was completed (returns and advantages computed, the callback's
        ``on_rollout_end`` called), False when a callback's ``on_step`` stopped it (SB3's rule). The
        callbacks get SB3's names for what they read (``infos``, ``actions`` (the raw sample),
        ``clipped_actions``, ``rewards``, ``dones``, ``new_obs``, ``values``, ``n_steps`` ...);
        ``log_probs`` is None on a step that does not end the episode.
        """
        check_supported(self, env)
        policy = self.policy
        policy.set_training_mode(False)
        buf = rollout_buffer
        buf.buffer_size = n_rollout_steps  # a short (terminated) rollout shrank it last time
        buf.reset()
        callback.on_rollout_start()
        low, high = self.action_space.low, self.action_space.high
        dim = int(self.action_space.shape[0])
        heads = MlpHeads(policy)
        run, actor, critic = heads.run, heads.actor, heads.critic
        with th.no_grad():
            std = th.ones((1, dim), dtype=policy.log_std.dtype) * policy.log_std.exp()
        means: list[th.Tensor] = []
        samples: list[th.Tensor] = []  # per stored step: the action its log-probability is taken at
        human = HumanTicks()
        self.last_rollout = human
        store_executed = self.rule.store_executed
        recompute = store_executed and self.rule.importance == "recomputed"
        new_obs = dones = None
        n_steps = 0
        while n_steps < n_rollout_steps:
            with th.no_grad():
                obs_tensor = th.from_numpy(self._last_obs)  # SB3: as_tensor (a copy of the same values)
                values = run(critic, obs_tensor)
                mean = run(actor, obs_tensor)
                eps = th.empty(mean.shape, dtype=mean.dtype).normal_()  # Normal.rsample's one draw
                sample = mean + eps * std
            actions = sample.numpy()
            if not np.isfinite(actions).all():
                raise ValueError(
                    f"the policy sampled a non-finite action {actions!r}: its parameters diverged"
                )
            clipped_actions = np.clip(actions, low, high)
            new_obs, rewards, dones, infos = env.step(clipped_actions)
            self.num_timesteps += 1
            log_probs = None
            if dones[0]:  # the step that ends the episode: its log-probability now, as SB3 has it
                with th.no_grad():
                    log_probs = gaussian_log_density(sample, mean, std).sum(dim=1)
            callback.update_locals(
                {"self": self, "env": env, "callback": callback, "rollout_buffer": rollout_buffer,
                 "obs_tensor": obs_tensor, "actions": actions, "values": values, "log_probs": log_probs,
                 "clipped_actions": clipped_actions, "new_obs": new_obs, "rewards": rewards, "dones": dones,
                 "infos": infos, "n_steps": n_steps, "n_rollout_steps": n_rollout_steps}
            )  # fmt: skip
            if not callback.on_step():
                self._fill_log_probs(buf, means, samples, std)
                return False
            self._update_info_buffer(infos, dones)
            n_steps += 1
            info = infos[0]
            stored, density_at = actions, sample
            executed = info.get("action_exec")
            moved = (
                executed is not None
                and float(info.get("f_human_n", 0.0)) != 0.0
                and not np.array_equal(executed, clipped_actions[0])
            )
            human.mask.append(moved)
            human.executed.append(clipped_actions[0] if executed is None else np.asarray(executed))
            if moved and store_executed:
                stored = np.asarray(executed, dtype=np.float32)[None]
                if recompute:
                    density_at = th.from_numpy(stored.copy())
            if dones[0] and info.get("terminal_observation") is not None and info.get("TimeLimit.truncated"):
                terminal_obs = policy.obs_to_tensor(info["terminal_observation"])[0]
                with th.no_grad():
                    terminal_value = policy.predict_values(terminal_obs)[0]  # type: ignore[arg-type]
                rewards[0] += self.gamma * terminal_value
            pos = buf.pos
            buf.observations[pos] = self._last_obs
            buf.actions[pos] = stored
            buf.rewards[pos] = rewards
            buf.episode_starts[pos] = self._last_episode_starts
            buf.values[pos] = values.numpy().reshape(-1)
            buf.pos = pos + 1
            if buf.pos == buf.buffer_size:
                buf.full = True
            means.append(mean)
            samples.append(density_at)
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones  # type: ignore[assignment]
            if dones[0] and n_steps < n_rollout_steps:  # one rollout is one episode: a terminated one ends it
                _shrink(buf, n_steps)
                break

        self._fill_log_probs(buf, means, samples, std)
        if self.rule.demonstrations != "none":
            self.demonstrations.add(
                buf.observations[:n_steps, 0], np.stack(human.executed), np.array(human.mask)
            )
        with th.no_grad():
            values = policy.predict_values(obs_as_tensor(new_obs, self.device))  # type: ignore[arg-type]
        buf.compute_returns_and_advantage(last_values=values, dones=dones)  # type: ignore[arg-type]
        callback.update_locals(
            {"self": self, "env": env, "callback": callback, "rollout_buffer": rollout_buffer,
             "values": values, "dones": dones, "new_obs": new_obs, "n_steps": n_steps}
        )  # fmt: skip
        callback.on_rollout_end()
        return True

    @staticmethod
    def _fill_log_probs(
        buf: RolloutBuffer, means: list[th.Tensor], at: list[th.Tensor], std: th.Tensor
    ) -> None:
        """The stored steps' log-probabilities, computed once from the per-step means (element-wise float32
        operations and a short row sum do not depend on the number of rows: equal to a per-step call)."""
        if means:
            with th.no_grad():
                lp = gaussian_log_density(th.cat(at), th.cat(means), std).sum(dim=1)
            buf.log_probs[: len(means), 0] = lp.numpy()

    # -- the update ---------------------------------------------------------------------------------
    def train(self) -> None:
        """PPO's update (SB3's ``PPO.train``) with the rule's demonstration term; diagnostics if recorded."""
        check_supported(self)
        before = snapshot(self) if self.record_diagnostics else None
        self._update()
        if self.record_diagnostics:
            clip_range = float(self.clip_range(self._current_progress_remaining))  # type: ignore[operator]
            self.update_log.append(diagnose(self, before, len(self.update_log) + 1, clip_range))

    def _update(self) -> None:
        """SB3's ``PPO.train``: the same tensor operations in the same order on the same values (so with no
        demonstration term the parameters, optimiser state and random streams after the update are SB3's),
        with the buffer's arrays made tensors once, the policy's evaluation written out as its ops, the
        approximate KL only in the logged last epoch, and Adam's multi-tensor step (the same element-wise
        arithmetic)."""
        policy: ActorCriticPolicy = self.policy  # type: ignore[assignment]
        for group in policy.optimizer.param_groups:  # set every update: loading restores the saved groups
            if "foreach" in group:
                group["foreach"] = True
        policy.set_training_mode(True)
        self._update_learning_rate(policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        buf = self.rollout_buffer
        n = buf.buffer_size * buf.n_envs
        batch_size = self.batch_size
        starts = list(range(0, n, batch_size))
        total = self.n_epochs * len(starts)
        heads = MlpHeads(policy)
        run, actor, critic = MlpHeads.run, heads.actor, heads.critic
        params = list(policy.parameters())
        rule = self.rule
        demo_weight = 0.0
        if rule.demonstrations == "dapg":
            demo_weight = rule.dapg_lambda0 * rule.dapg_lambda1**self.demonstrations.updates
        demos = self.demonstrations if rule.demonstrations != "none" and len(self.demonstrations) else None
        data = None
        entropy_losses: list[float] = []
        pg_losses: list[float] = []
        value_losses: list[float] = []
        clip_fractions: list[float] = []
        approx_kl_divs: list[np.ndarray] = []
        loss = None
        done = 0
        for epoch in range(self.n_epochs):
            indices = np.random.permutation(n)  # RolloutBuffer.get's draw, at the start of every epoch
            if data is None:
                data = _buffer_tensors(buf)
            all_obs, all_actions, _, all_old_log_prob, all_advantages, all_returns = data
            chunks = None if demos is None else demos.chunks(len(starts), (self.seed or 0, self._n_updates))
            last_epoch = epoch == self.n_epochs - 1
            if last_epoch:
                approx_kl_divs = []
            for b, start in enumerate(starts):
                idx = th.from_numpy(indices[start : start + batch_size])
                obs, actions = all_obs.index_select(0, idx), all_actions.index_select(0, idx)
                old_log_prob = all_old_log_prob.index_select(0, idx)
                advantages, returns = all_advantages.index_select(0, idx), all_returns.index_select(0, idx)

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
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                ratio = th.exp(log_prob - old_log_prob)
                policy_loss_1 = advantages * ratio
                policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()
                if not rule.policy_gradient:
                    policy_loss = th.zeros_like(policy_loss)
                if chunks is not None and len(chunks[b][0]):
                    policy_loss = policy_loss + self._demo_term(chunks[b], len(idx), demo_weight, run, actor)
                pg_losses.append(policy_loss.item())
                clip_fractions.append(th.mean((th.abs(ratio - 1) > clip_range).float()).item())
                value_loss = th.nn.functional.mse_loss(returns, values)
                value_losses.append(value_loss.item())
                entropy_loss = -th.mean(entropy)
                entropy_losses.append(entropy_loss.item())
                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                if last_epoch:  # only the last epoch's approximate KL divergences are logged
                    with th.no_grad():
                        log_ratio = log_prob - old_log_prob
                        approx_kl_divs.append(th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy())

                policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(params, self.max_grad_norm)
                policy.optimizer.step()
                done += 1
                if self.update_progress is not None:
                    self.update_progress(min(done / total, 1.0))
            self._n_updates += 1
        if rule.demonstrations != "none":
            self.demonstrations.updates += 1

        explained_var = explained_variance(buf.values.flatten(), buf.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/clip_fraction", np.mean(clip_fractions))
        if loss is None:
            raise LearningError("PPO's update made no minibatch step: the rollout buffer is empty")
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/std", th.exp(policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)

    def _demo_term(
        self, chunk: tuple[th.Tensor, th.Tensor], n: int, weight: float, run: Callable, actor: list
    ) -> th.Tensor:
        """The demonstration term of one minibatch of ``n`` policy samples (module docstring)."""
        obs, executed = chunk
        mean = run(actor, obs)
        if self.rule.demonstrations == "bc":
            return ((mean - executed) ** 2).sum(dim=1).mean()
        std = th.ones_like(mean) * self.policy.log_std.exp()
        return -weight * gaussian_log_density(executed, mean, std).sum(dim=1).sum() / n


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


def _shrink(buffer: RolloutBuffer, n_steps: int) -> None:
    """Keep the first ``n_steps`` steps of ``buffer`` and mark it full, so GAE and the update use exactly
    the collected episode (the next rollout restores the size before ``reset``)."""
    for name in _BUFFER_ARRAYS:
        setattr(buffer, name, getattr(buffer, name)[:n_steps])
    buffer.buffer_size = n_steps
    buffer.pos = n_steps
    buffer.full = True
