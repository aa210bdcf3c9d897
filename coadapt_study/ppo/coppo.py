"""Co-adaptive PPO: PPO that learns from the *superposed* action that actually moved the robot.

In stock PPO the rollout buffer stores the action ``a_t`` the policy sampled, with its log-probability
``log pi_old(a_t|s_t)`` and the value ``V(s_t)``. Here the environment reports in ``info`` the
``action_exec`` ``a~_t = a_t^AI + a_t^human`` (normalised, clipped to the action bounds like the
applied force). :class:`CoAdaptivePPO` stores ``a~_t`` instead, with ``log pi_old(a~_t|s_t)``
recomputed under the current (rollout) policy, so GAE and the clipped ratio
``pi_new(a~_t|s_t) / pi_old(a~_t|s_t)`` are those of the action that produced the reward. The value
``V(s_t)`` does not depend on the action and is unchanged.

How. SB3's rollout loop runs (or :func:`.rollout.collect_rollout`, the same loop with less Python per
tick and bit-identical buffers); the substitution is an SB3 callback,
:class:`CoAdaptiveRollout`, that :class:`CoAdaptivePPO` wraps around the caller's callback. It records
the human-moved ticks while the rollout runs and overwrites their actions and log-probabilities when
it ends (GAE uses only rewards, values and episode starts, so the order does not matter). Only a
terminated episode's short rollout is finished by :meth:`CoAdaptivePPO.collect_rollouts` (around
SB3's, see there). Tested against SB3 2.9, which pyproject pins (``>=2.9,<2.10``).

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
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.type_aliases import MaybeCallback
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from coadapt_study.ppo import rollout, update
from coadapt_study.ppo.policy import RolloutPolicy


@contextmanager
def distribution_checks_off() -> Iterator[None]:
    """Skip torch.distributions' argument and sample checks for the block (restored afterwards).

    The checks only raise on an invalid argument (a non-positive sd, a NaN mean); they consume no
    random numbers and change no value, and SB3's Gaussian policy builds a distribution per agent tick
    and per minibatch, where they cost about a fifth of the policy's forward pass. What they caught (a
    policy whose parameters became NaN) still stops training with a ValueError: see
    :meth:`CoAdaptiveRollout._on_step`. Test episodes keep the checks.
    """
    previous = th.distributions.Distribution._validate_args
    th.distributions.Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        th.distributions.Distribution.set_default_validate_args(previous)


def multi_tensor_optimiser(optimizer: th.optim.Optimizer) -> None:
    """Let the optimiser update all parameter tensors per operation (``foreach``) instead of one by one.

    SB3's Adam (``foreach=None``) takes torch's per-tensor loop on the CPU: about 10 dispatches for
    each of the policy's 13 tensors per minibatch step. The multi-tensor path runs the same
    element-wise operations in the same order (on the CPU, torch's ``_foreach_*`` kernels loop over the
    tensors with the ordinary kernels), so the parameters are bit-identical
    (``tests/ppo/fingerprint_training.py``, ``tests/ppo/test_coppo.py``); it is set on every
    update because loading a model restores the saved parameter groups.
    """
    for group in optimizer.param_groups:
        if "foreach" in group:
            group["foreach"] = True


class CoAdaptivePPO(PPO):
    """PPO whose rollouts store the executed (human + AI) action; see the module docstring."""

    #: ``"MlpPolicy"`` is SB3's Gaussian MLP with the lean rollout forward pass (ppo/policy.py).
    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {**PPO.policy_aliases, "MlpPolicy": RolloutPolicy}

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

    @classmethod
    def load(cls, *args: Any, **kwargs: Any) -> CoAdaptivePPO:
        """SB3's ``load``; a zip saved with SB3's own ``ActorCriticPolicy`` (before :mod:`.policy` existed)
        gets the lean rollout forward pass too (:class:`RolloutPolicy` only replaces ``forward``, with the
        same results), and keeps it when saved again."""
        model = super().load(*args, **kwargs)
        if type(model.policy) is ActorCriticPolicy:
            model.policy.__class__ = RolloutPolicy
            model.policy_class = RolloutPolicy
        return model

    def _excluded_save_params(self) -> list[str]:
        """SB3's save hook: the progress hook is a live callback (it may hold a window), never saved."""
        live = ["update_progress", "_update_log", "_human_rows", "_executed_actions"]
        return [*super()._excluded_save_params(), *live]

    def train(self) -> None:
        """PPO's update, then DAPG's term (if :attr:`demo_weight`) and the diagnostics (if recorded)."""
        multi_tensor_optimiser(self.policy.optimizer)
        with distribution_checks_off():
            self._train()

    def _train(self) -> None:
        before = self._policy_snapshot() if self.record_diagnostics else None
        if self.demo_weight is None:
            self._ppo_update()
        else:
            self._with_demo_term(self._ppo_update)
        if before is not None:
            self.update_log.append(self._diagnose(before))

    def _ppo_update(self) -> None:
        """PPO's update; reports progress through :attr:`update_progress` when it is set.

        The update is :func:`.update.ppo_update` (SB3's ``PPO.train`` with less overhead, bit-identical)
        where it :func:`~.update.applies`, which reports progress after every minibatch step; otherwise
        SB3's own, with progress counted by wrapping the rollout buffer's minibatch generator for this
        call only.
        """
        hook = self.update_progress
        if update.applies(self):
            update.ppo_update(self, hook)
            return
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

    def _init_callback(self, callback: MaybeCallback, progress_bar: bool = False) -> BaseCallback:
        """SB3's callback set-up, wrapped in :class:`CoAdaptiveRollout` (the executed-action substitution)."""
        inner = super()._init_callback(callback, progress_bar)
        rollout = CoAdaptiveRollout(inner)
        rollout.init_callback(self)
        return rollout

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """SB3's rollout collection (its loop, or the same loop with less Python per tick,
        :func:`.rollout.collect_rollout`, bit-identical); an episode that terminates early is finished here.

        One rollout is one episode. When the simulation diverges (``terminated``) before the rollout's
        last step, :class:`CoAdaptiveRollout` stores that step and returns False from ``on_step``, which
        makes SB3 stop collecting and return False, and SB3's ``learn`` would then skip the update. This
        method instead finishes the shortened rollout as SB3 finishes a full one (the last value, GAE,
        ``on_rollout_end``) and returns True, so the terminated episode is trained on.
        """
        rollout_buffer.buffer_size = n_rollout_steps  # a short (terminated) rollout shrank it last time
        with distribution_checks_off():
            if rollout.applies(self, env):  # the same loop with less Python per tick (ppo/rollout.py)
                complete = rollout.collect_rollout(self, env, callback, rollout_buffer, n_rollout_steps)
            else:
                complete = super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        steps = callback.ended_at if isinstance(callback, CoAdaptiveRollout) else None
        if complete or steps is None:
            return complete
        _shrink(rollout_buffer, steps)
        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(self._last_obs, self.device))  # type: ignore[arg-type]
        dones = self._last_episode_starts
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)  # type: ignore[arg-type]
        callback.update_locals({"values": values, "dones": dones, "n_steps": steps})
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


class CoAdaptiveRollout(BaseCallback):
    """The co-adaptive part of a rollout, as an SB3 callback around the caller's own callback.

    - ``on_step`` (after each ``env.step``, before SB3 stores the step): records whether a human force
      moved the action (``info["f_human_n"]`` non-zero and ``info["action_exec"]`` differs from the
      clipped sample) and the executed action; then runs the caller's callback. SB3's locals, read by
      the caller's callback, are untouched: ``actions`` is the raw policy sample.
    - ``on_rollout_end`` (after SB3's ``compute_returns_and_advantage``): with
      :attr:`CoAdaptivePPO.store_executed`, overwrites the buffer's actions and log-probabilities of the
      human-moved ticks with the executed actions and ``log pi_old(a~|s)``, recomputed by
      ``policy.evaluate_actions`` on those ticks' stored observations. GAE uses only rewards, values and
      episode starts, and the policy does not change before ``train()``, so this is exactly what storing
      them during the rollout gave; then runs the caller's ``on_rollout_end``. The ticks are evaluated
      one at a time, on (1, dim) tensors as during the rollout: a batched ``evaluate_actions`` rounds
      the network's matrix products differently and moves some log-probabilities by a few float32
      ulps (18 of 175 human-moved ticks, at most 8 ulps, 3.6e-7), which a long run would amplify;
      one at a time, the buffer is bit-identical to storing them during the rollout (tested against
      the pre-refactor implementation) at the same cost.
    - A terminated episode (the simulation diverged) before the rollout's last step ends the rollout:
      the step is stored here as SB3 would store it (no time-limit bootstrap: a truncation happens only
      at an episode's last step, which is the rollout's last), :attr:`ended_at` is set and ``on_step``
      returns False; :meth:`CoAdaptivePPO.collect_rollouts` finishes the short rollout.
    """

    def __init__(self, callback: BaseCallback) -> None:
        super().__init__()
        self.callback = callback
        #: Steps of the rollout when a terminated episode ended it early, else None.
        self.ended_at: int | None = None
        self._rows: list[np.ndarray] = []  # per step: (n_envs,) a human moved the action
        self._executed: list[np.ndarray] = []  # per step: (n_envs, action dim) executed actions

    def _init_callback(self) -> None:
        """Nothing: the caller's callback was initialised by SB3 before it was wrapped."""

    def _on_training_start(self) -> None:
        self.callback.on_training_start(self.locals, self.globals)

    def _on_training_end(self) -> None:
        self.callback.on_training_end()

    def update_child_locals(self, locals_: dict[str, Any]) -> None:
        """Pass SB3's locals on to the caller's callback."""
        self.callback.update_locals(locals_)

    def _on_rollout_start(self) -> None:
        model: CoAdaptivePPO = self.model  # type: ignore[assignment]
        model.replaced_last_rollout = 0
        model._human_rows = []  # per rollout step: a human force was added (env 0)
        model._executed_actions = []  # per rollout step: the executed action (env 0)
        self.ended_at = None
        self._rows, self._executed = [], []
        self.callback.on_rollout_start()

    def _on_step(self) -> bool:
        model: CoAdaptivePPO = self.model  # type: ignore[assignment]
        loc = self.locals
        infos: list[dict] = loc["infos"]
        clipped = loc["clipped_actions"]
        if not np.isfinite(clipped).all():  # torch's distribution checks are off (distribution_checks_off)
            raise ValueError(f"the policy sampled a non-finite action {clipped!r}: its parameters diverged")
        rows = np.zeros(len(infos), dtype=bool)
        executed = np.array(clipped, dtype=np.float32)  # where no human moved it: the clipped sample
        for i, info in enumerate(infos):
            ex = info.get("action_exec")
            if ex is None:
                continue
            executed[i] = ex
            if float(info.get("f_human_n", 0.0)) != 0.0 and not np.array_equal(ex, clipped[i]):
                rows[i] = True
        self._rows.append(rows)
        self._executed.append(executed)
        model._human_rows.append(bool(rows[0]))
        model._executed_actions.append(executed[0])
        if model.store_executed:
            model.replaced_last_rollout += int(rows.sum())
        if not self.callback.on_step():
            return False
        dones = loc["dones"]
        steps = loc["n_steps"] + 1
        if dones.any() and steps < loc["n_rollout_steps"]:
            # one rollout is one episode: a terminated episode ends it; store this step as SB3 would
            model._update_info_buffer(infos, dones)
            model.rollout_buffer.add(
                model._last_obs,  # type: ignore[arg-type]
                loc["actions"],
                loc["rewards"],
                model._last_episode_starts,  # type: ignore[arg-type]
                loc["values"],
                loc["log_probs"],
            )
            model._last_obs = loc["new_obs"]
            model._last_episode_starts = dones
            self.ended_at = steps
            return False
        return True

    def _on_rollout_end(self) -> None:
        model: CoAdaptivePPO = self.model  # type: ignore[assignment]
        if model.store_executed and self._rows:
            buf = model.rollout_buffer
            n = buf.buffer_size
            mask = np.stack(self._rows[:n])  # (steps, n_envs)
            executed = np.stack(self._executed[:n])
            for t, e in zip(*np.nonzero(mask), strict=True):
                buf.actions[t, e] = executed[t, e]
                with th.no_grad():  # one tick at a time, as SB3 evaluates the rollout (see the docstring)
                    _, log_prob, _ = model.policy.evaluate_actions(
                        obs_as_tensor(buf.observations[t, e][None], model.device),  # type: ignore[arg-type]
                        th.as_tensor(executed[t, e][None], device=model.device),
                    )
                buf.log_probs[t, e] = log_prob.cpu().numpy()[0]
        self.callback.on_rollout_end()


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
