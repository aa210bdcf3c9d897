"""The test episode of section III: a deterministic, autonomous episode of the policy, scored by the
success test of :func:`coadapt_study.learning.success.is_successful_test` (the force MAE at most
``learning.evaluation.success_threshold`` of the mean reference force), and the test schedule.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from coadapt_study.errors import LearningError
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.success import is_successful_test
from coadapt_study.learning.trace import EpisodeSummary, EpisodeTrace
from coadapt_study.ppo.policy import MlpHeads, unsupported_policy
from coadapt_study.protocol.learning import EvaluationConfig


@dataclass(frozen=True, slots=True)
class TestResult:
    """The outcome of one test episode."""

    mae_n: float  # mean |F_ref - F_meas|, N
    ratio: float  # mae_n / mean F_ref
    success: bool
    threshold: float
    summary: EpisodeSummary
    trace: EpisodeTrace  # per-step trace


def run_test_episode(
    model: BaseAlgorithm, env: CoAdaptEnv, threshold: float, seed: int | None = 0
) -> TestResult:
    """Run one deterministic episode of ``model`` on ``env`` with no human attached and score it."""
    if env.human is not None:
        raise ValueError("the test episode is autonomous: the env must have no human attached")
    obs, _ = env.reset(seed=seed)
    trace = EpisodeTrace()
    done = False
    act = deterministic_actor(model)
    while not done:
        action = act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        trace.add(info)
        done = terminated or truncated
    s = trace.summary()
    ok = is_successful_test(s.force_mae_ratio, threshold, s.diverged)
    return TestResult(s.force_mae_n, s.force_mae_ratio, ok, threshold, s, trace)


def deterministic_actor(model: BaseAlgorithm) -> Callable[[np.ndarray], np.ndarray]:
    """``obs -> action`` equal to ``model.predict(obs, deterministic=True)[0]``, without its per-tick work.

    For SB3's Gaussian MLP policy the deterministic action is the mean, ``action_net`` of the actor's
    latent, clipped to the action space. ``predict`` also rebuilds the policy's training mode (a walk
    over every module) and a ``Normal`` distribution at every call, about half of a test tick; here the
    mode is set once and only the mean is computed, by the heads as ops (:class:`.policy.MlpHeads`: the
    same operations on the same tensors), so the actions are bit-identical
    (``tests/ppo/test_evaluation.py``). The observation is cast to float32 as SB3's preprocessing casts
    it. What ``predict`` refuses still raises ``ValueError``: an sd that is not positive (checked once: it
    is fixed during a test episode) and a NaN mean; an infinite mean is clipped, as ``predict`` clips it.

    Raises:
        LearningError: a policy the heads do not implement (:func:`.policy.unsupported_policy`).
    """
    policy = model.policy
    problems = unsupported_policy(policy)
    if problems:
        raise LearningError(f"the test actor does not implement: {'; '.join(problems)}")
    policy.set_training_mode(False)
    with th.no_grad():  # predict's Normal(mean, sd) refuses an sd that is not > 0 (NaN included)
        sd = policy.log_std.exp()
    if not bool((sd > 0).all()):
        raise ValueError(f"the policy's action sd is not positive: {sd.tolist()}")
    space = policy.action_space
    low, high, shape = space.low, space.high, space.shape
    obs_shape = policy.observation_space.shape
    ops, run = MlpHeads(policy).actor, MlpHeads.run

    def act(obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float32).reshape((-1, *obs_shape))
        with th.no_grad():
            mean = run(ops, th.from_numpy(x)).numpy().reshape((-1, *shape))
        if np.isnan(mean).any():  # predict's check (Real: NaN only; an infinite mean is clipped below)
            raise ValueError(f"the policy's mean action is NaN: {mean.ravel().tolist()}")
        return np.clip(mean, low, high)[0]

    return act


def is_test_episode(episode: int, cfg: EvaluationConfig) -> bool:
    """An autonomous run tests after this (1-based) episode: every episode up to
    ``cfg.test_every_episode_until``, then every ``cfg.test_every_episodes``-th."""
    return episode <= cfg.test_every_episode_until or episode % cfg.test_every_episodes == 0


def count_test_episodes(episodes: int, cfg: EvaluationConfig) -> int:
    """How many tests a run of ``episodes`` episodes has (the last episode is always tested)."""
    n = sum(1 for e in range(1, episodes + 1) if is_test_episode(e, cfg))
    return n + (0 if episodes < 1 or is_test_episode(episodes, cfg) else 1)
