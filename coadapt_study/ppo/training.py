"""Train PPO one episode at a time: the driver behind the baseline, the study sessions and retraining.

Each call of :meth:`EpisodeTrainer.train_episode` collects exactly one episode (``n_steps`` equals the
episode length) and runs one PPO update on it, so a caller can show prompts, record, checkpoint or
stop between episodes. The same PPO hyper-parameters (``protocol.learning.ppo``) serve every run.
"""

from __future__ import annotations

import copy
import os
import random
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from coadapt_study.errors import RecordingError
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import HumanForceSource
from coadapt_study.learning.trace import EpisodeSummary, EpisodeTrace
from coadapt_study.loop import ControlLoop
from coadapt_study.ppo.algorithm import CoAdaptivePPO, EpisodeVecEnv, LearningRule
from coadapt_study.ppo.checkpoint_load import load_checkpoint
from coadapt_study.ppo.evaluation import TestResult, run_test_episode
from coadapt_study.protocol.schema import Protocol


def single_thread() -> None:
    """One torch thread for this process, as every simulation job runs (``simulate.jobs``).

    The policy is a 64x64 MLP on one observation per tick and minibatches of 50: a second intra-op
    thread mostly waits for work, and on a loaded 2-core machine it competes with the physics
    (``coadapt bench train`` uses one thread, to time what the jobs do). The thread count changes the
    floating-point results (same seed, 1 vs 2 threads: different actions from the first episode on;
    ``tests/ppo/fingerprint_training.py``), so it is part of a run's configuration: the simulation
    jobs use 1; ``coadapt baseline``/``retrain`` keep torch's default (the machine's core count).
    ``OMP_NUM_THREADS`` (unless set) is 1 too, for the OpenMP libraries a job loads after this call.
    """
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    th.set_num_threads(1)


class _TraceCallback(BaseCallback):
    """Collects the infos of the rollout (one episode) into a trace; optional per-step hook."""

    def __init__(self, trace: EpisodeTrace, on_step: Callable[[dict], None] | None) -> None:
        super().__init__()
        self.trace = trace
        self.hook = on_step

    def _on_step(self) -> bool:
        info = self.locals["infos"][0]
        sampled = self.locals.get("actions")  # SB3's raw policy sample (before clipping)
        self.trace.add(info, sampled_action=None if sampled is None else sampled[0])
        if self.hook is not None:
            self.hook(info)
        return True


@dataclass(frozen=True, slots=True)
class TrainedEpisode:
    """One training episode: its trace and summary."""

    index: int  # 1-based count of episodes trained by this trainer's model
    summary: EpisodeSummary
    trace: EpisodeTrace


def protocol_rule(protocol: Protocol) -> LearningRule:
    """The paper's method as the protocol sets it: executed actions stored with its importance rule."""
    c = protocol.learning
    a = c.ablations
    return LearningRule(
        store_executed=True,
        importance=c.coadaptive.importance,
        rho_bar=c.coadaptive.rho_bar,
        dapg_lambda0=a.dapg_lambda0,
        dapg_lambda1=a.dapg_lambda1,
        bc_epochs=a.dapg_bc_epochs,
        bc_batch_size=a.dapg_bc_batch_size,
        bc_learning_rate=a.dapg_bc_learning_rate,
    )


def make_model(env: VecEnv, protocol: Protocol, n_steps: int, seed: int) -> CoAdaptivePPO:
    """A fresh co-adaptive PPO with the protocol's hyper-parameters and rule, one update per episode."""
    p = protocol.learning.ppo
    return CoAdaptivePPO(
        "MlpPolicy",
        env,
        rule=protocol_rule(protocol),
        learning_rate=p.learning_rate,
        n_steps=n_steps,
        batch_size=p.batch_size,
        n_epochs=p.n_epochs,
        gamma=p.gamma,
        gae_lambda=p.gae_lambda,
        clip_range=p.clip_range,
        ent_coef=p.ent_coef,
        vf_coef=p.vf_coef,
        max_grad_norm=p.max_grad_norm,
        policy_kwargs={"net_arch": list(p.net_arch), "log_std_init": p.log_std_init},
        seed=seed,
        device="cpu",
        verbose=0,
    )


class EpisodeTrainer:
    """A CoAdaptivePPO model, its training env (optionally with a human) and an autonomous test env."""

    def __init__(
        self,
        protocol: Protocol,
        task: int,
        seed: int,
        human: HumanForceSource | None = None,
        model_path: Path | None = None,
        loop: ControlLoop | None = None,
        log: Logger | None = None,
    ) -> None:
        """``loop`` is shared with the training env only (the test env always has its own plant);
        ``log``: SB3's logger for PPO's statistics (``--tensorboard``, :mod:`.tensorboard`)."""
        self.protocol = protocol
        self.task = task
        self.seed = seed
        self.env = CoAdaptEnv(task, protocol, human, loop=loop)
        ppo = protocol.learning.ppo
        self.vec_env: VecEnv = EpisodeVecEnv([lambda: self.env])
        #: The reward normaliser (``learning.ppo.normalize_reward``) between the env and PPO, or None.
        self.normalizer: VecNormalize | None = None
        if ppo.normalize_reward:
            self.normalizer = VecNormalize(self.vec_env, norm_obs=False, norm_reward=True, gamma=ppo.gamma)
            self.vec_env = self.normalizer
        self.n_steps = self.env.episode_steps
        if model_path is None:
            self.model = make_model(self.vec_env, protocol, self.n_steps, seed)
        else:
            self.model = load_checkpoint(model_path, self.vec_env, protocol)
            self.model.rule = protocol_rule(protocol)
            if self.model.n_steps != self.n_steps:
                raise ValueError(
                    f"{model_path}: model n_steps {self.model.n_steps} != episode length {self.n_steps}"
                )
        if log is not None:
            self.model.set_logger(log)
        self.test_env = CoAdaptEnv(task, protocol, None)
        self.episodes_trained = 0
        self.update_progress: Callable[[float], None] | None = None

    @property
    def human(self) -> HumanForceSource | None:
        """The human force source of the training env."""
        return self.env.human

    def set_human(self, human: HumanForceSource | None) -> None:
        """Attach or detach the human (takes effect at the next episode's reset)."""
        self.env.set_human(human)

    def train_episode(self, on_step: Callable[[dict], None] | None = None) -> TrainedEpisode:
        """Collect one episode with the current policy (plus the human, if any) and update PPO once."""
        trace = EpisodeTrace()
        self.model.update_progress = self.update_progress
        # total_timesteps=1 with reset_num_timesteps=False: exactly one rollout (of n_steps, or shorter when
        # the episode terminates) and one update, however long the rollout was
        self.model.learn(
            total_timesteps=1,
            callback=_TraceCallback(trace, on_step),
            reset_num_timesteps=False,
            progress_bar=False,
        )
        self.episodes_trained += 1
        return TrainedEpisode(self.episodes_trained, trace.summary(), trace)

    def test(self) -> TestResult:
        """The deterministic, autonomous test episode (success criterion)."""
        return run_test_episode(
            self.model, self.test_env, self.protocol.learning.evaluation.success_threshold
        )

    # -- persistence -------------------------------------------------------------------------------
    def save(self, path: Path) -> None:
        """Write the SB3 model zip (loadable with ``PPO.load`` / ``CoAdaptivePPO.load``).

        Raises:
            RecordingError: the zip could not be written (a full disk, a read-only folder), naming it.
        """
        try:
            self.model.save(path)
        except OSError as exc:  # SB3's zip writer names no file: say which one
            raise RecordingError(f"{path}: the model could not be written ({exc.strerror or exc})") from exc

    def rng_state(self) -> dict[str, Any]:
        """Every random state training depends on (torch, numpy global, random, env), for exact resume."""
        return {
            "torch": th.get_rng_state().numpy(),  # uint8: saved as an array, no pickle
            "numpy": np.random.get_state(),
            "random": random.getstate(),
            "env": self.env.np_random.bit_generator.state if self.env._np_random is not None else None,
            "episodes_trained": self.episodes_trained,
            "reward_normalizer": None if self.normalizer is None else self.normalizer_state(),
        }

    #: The classes :meth:`rng_state` holds besides plain values and arrays (for its state file).
    STATE_CLASSES: tuple[type, ...] = (RunningMeanStd,)

    def normalizer_state(self) -> dict[str, Any]:
        """The reward normaliser's running statistics (``VecNormalize.ret_rms``) and discounted returns."""
        assert self.normalizer is not None
        return {"ret_rms": copy.deepcopy(self.normalizer.ret_rms), "returns": self.normalizer.returns.copy()}

    def set_rng_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`rng_state`."""
        th.set_rng_state(th.as_tensor(state["torch"], dtype=th.uint8))
        np.random.set_state(state["numpy"])
        random.setstate(state["random"])
        if state.get("env") is not None:
            self.env.np_random.bit_generator.state = state["env"]
        self.episodes_trained = int(state["episodes_trained"])
        saved = state.get("reward_normalizer")
        if self.normalizer is not None and saved is not None:
            self.normalizer.ret_rms = copy.deepcopy(saved["ret_rms"])
            self.normalizer.returns = saved["returns"].copy()
