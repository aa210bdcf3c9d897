"""``CoAdaptivePPO``: stable-baselines3's ``PPO`` whose rollout (:mod:`.rollout`) and update
(:mod:`.update`) are the owned copies, with the learning rule of :mod:`.rules` and per-update
diagnostics (:mod:`coadapt_study.ppo.diagnostics`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from coadapt_study.ppo.algorithm.rollout import collect_rollout
from coadapt_study.ppo.algorithm.rules import HumanTicks, LearningRule, check_supported, require_tested_sb3
from coadapt_study.ppo.algorithm.update import UpdateProbe, run_update
from coadapt_study.ppo.demonstrations import Demonstrations
from coadapt_study.ppo.diagnostics import UpdateDiagnostics, diagnose, log_diagnostics, snapshot


class CoAdaptivePPO(PPO):
    """PPO with the co-adaptive substitution and demonstration terms (:mod:`coadapt_study.ppo.algorithm`)."""

    def __init__(self, *args: Any, rule: LearningRule | None = None, **kwargs: Any) -> None:
        require_tested_sb3()
        #: What is learned from human-moved ticks (set by the trainer from the protocol; not saved).
        self.rule = rule or LearningRule()
        #: Called with the update's progress (0..1) after every minibatch step (the display), or None.
        self.update_progress: Callable[[float], None] | None = None
        #: Record :class:`.diagnostics.UpdateDiagnostics` of every update into :attr:`update_log` (and the
        #: logger's ``coadaptive/*`` keys).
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
        """Ticks of the last rollout whose stored action is the superposed one (0 unless stored)."""
        return self.last_rollout.count if self.rule.store_executed else 0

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
        return collect_rollout(self, env, callback, rollout_buffer, n_rollout_steps)

    def train(self) -> None:
        """PPO's update (SB3's ``PPO.train``) with the rule's surrogate and demonstration terms;
        diagnostics if recorded (read beside the update, which they do not change)."""
        check_supported(self)
        before = snapshot(self) if self.record_diagnostics else None
        probe = UpdateProbe() if self.record_diagnostics else None
        run_update(self, probe)
        if probe is not None:
            clip_range = float(self.clip_range(self._current_progress_remaining))  # type: ignore[operator]
            diagnostics = diagnose(self, before, len(self.update_log) + 1, clip_range, probe)
            self.update_log.append(diagnostics)
            log_diagnostics(self.logger, diagnostics)
