"""The success criterion (section III): a deterministic, autonomous test episode.

Success when the mean absolute error between measured and reference contact force over the episode
is at most ``success_threshold`` (12 %) of the mean reference force.
"""

from __future__ import annotations

from dataclasses import dataclass

from stable_baselines3.common.base_class import BaseAlgorithm

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.trace import EpisodeSummary, EpisodeTrace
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
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        trace.add(info)
        done = terminated or truncated
    s = trace.summary()
    ok = (not s.diverged) and s.force_mae_ratio <= threshold
    return TestResult(s.force_mae_n, s.force_mae_ratio, ok, threshold, s, trace)


def is_test_episode(episode: int, cfg: EvaluationConfig) -> bool:
    """An autonomous run tests after this (1-based) episode: every episode up to
    ``cfg.test_every_episode_until``, then every ``cfg.test_every_episodes``-th."""
    return episode <= cfg.test_every_episode_until or episode % cfg.test_every_episodes == 0


def count_test_episodes(episodes: int, cfg: EvaluationConfig) -> int:
    """How many tests a run of ``episodes`` episodes has (the last episode is always tested)."""
    n = sum(1 for e in range(1, episodes + 1) if is_test_episode(e, cfg))
    return n + (0 if episodes < 1 or is_test_episode(episodes, cfg) else 1)
