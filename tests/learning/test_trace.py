"""Recorded step files can feed learning: a rollout buffer rebuilt from a recorded episode reproduces the
log-probabilities, observations and actions PPO collected."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import torch as th
from stable_baselines3.common.buffers import RolloutBuffer

from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.ppo.algorithm import CoAdaptivePPO
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.recording.recorder import steps_parquet_bytes
from coadapt_study.recording.records import STEP_COLUMNS, vector_columns


def _columns(frame: pd.DataFrame, name: str) -> list[str]:
    return [c for c in frame.columns if c.startswith(f"{name}_") and c[len(name) + 1 :].isdigit()]


def test_rollout_rebuilt_from_a_recorded_episode_has_the_saved_models_log_probabilities(tmp_path):
    # A human pressing during the middle of the episode, so some ticks store the executed action.
    human = ScriptedForce(lambda t: 15.0 if 1.0 <= t <= 2.5 else 0.0)
    trainer = EpisodeTrainer(shipped_protocol(), task=1, seed=3, human=human)
    trainer.train_episode()  # one update, so the policy is not the initial one
    trainer.save(tmp_path / "before.zip")  # the policy that collects the next episode
    episode = trainer.train_episode()
    buffer = trainer.model.rollout_buffer  # the rollout PPO trained on (kept after the update)

    rows = episode.trace.step_records("P01", 1, 1, "human", 2)
    frame = pd.read_parquet(io.BytesIO(steps_parquet_bytes(rows)))
    env = trainer.env
    n_obs, n_act = env.observation_space.shape[0], env.action_space.shape[0]
    assert _columns(frame, "obs") == vector_columns("obs", n_obs)
    assert _columns(frame, "action_ai") == vector_columns("action_ai", n_act)
    assert _columns(frame, "action_exec") == vector_columns("action_exec", n_act)
    assert _columns(frame, "q") == vector_columns("q", 7) and _columns(frame, "qd") == vector_columns("qd", 7)
    assert list(frame.columns[: len(STEP_COLUMNS)]) == STEP_COLUMNS

    obs = frame[_columns(frame, "obs")].to_numpy(dtype=np.float32)
    sampled = frame[_columns(frame, "action_ai")].to_numpy(dtype=np.float32)
    executed = frame[_columns(frame, "action_exec")].to_numpy(dtype=np.float32)
    # co-adaptive PPO's rule (ppo/algorithm/, the protocol's ``behaviour`` weight): where a human force
    # was added and changed the action, the rollout stores the executed action with the log-probability
    # of the (raw) sampled one
    assert shipped_protocol().learning.coadaptive.importance == "behaviour"
    changed = (frame["f_human_n"].to_numpy() != 0.0) & np.any(executed != np.clip(sampled, -1, 1), axis=1)
    assert 0 < changed.sum() < len(frame)
    actions = np.where(changed[:, None], executed, sampled)

    model = CoAdaptivePPO.load(tmp_path / "before.zip", device="cpu")
    rebuilt = RolloutBuffer(len(frame), env.observation_space, env.action_space, device="cpu")
    starts = (frame["step"].to_numpy() == 0).astype(np.float32)
    with th.no_grad():
        values, log_probs, _ = model.policy.evaluate_actions(
            th.as_tensor(obs.copy()), th.as_tensor(sampled.copy())
        )
    for i in range(len(frame)):
        rebuilt.add(obs[i : i + 1], actions[i : i + 1], frame["reward"].to_numpy()[i : i + 1],
                    starts[i : i + 1], values[i : i + 1], log_probs[i : i + 1])  # fmt: skip

    n = len(frame)

    def flat(a: np.ndarray) -> np.ndarray:  # (n, n_envs, ...) or, after the update, (n * n_envs, ...)
        return a.reshape(n, -1)

    np.testing.assert_array_equal(flat(rebuilt.observations), flat(buffer.observations))
    np.testing.assert_array_equal(flat(rebuilt.actions), flat(buffer.actions))
    np.testing.assert_allclose(flat(rebuilt.log_probs), flat(buffer.log_probs), rtol=0, atol=1e-5)
    np.testing.assert_allclose(flat(rebuilt.values), flat(buffer.values), rtol=0, atol=1e-5)
    # rewards match except the last tick, where PPO adds gamma * V(terminal) on truncation
    np.testing.assert_allclose(flat(rebuilt.rewards)[:-1], flat(buffer.rewards)[:-1], rtol=1e-6)


def test_joint_state_and_observation_are_recorded_per_tick():
    trainer = EpisodeTrainer(shipped_protocol(), task=1, seed=0)
    result = trainer.test()
    rows = result.trace.step_records("P01", 1, 1, "test", 1)
    frame = pd.read_parquet(io.BytesIO(steps_parquet_bytes(rows)))
    q = frame[vector_columns("q", 7)].to_numpy()
    assert np.isfinite(q).all() and np.ptp(q, axis=0).max() > 0  # the arm moves
    obs = frame[_columns(frame, "obs")].to_numpy()
    assert not np.array_equal(obs[0], obs[-1])
    assert np.all(np.abs(frame[_columns(frame, "action_exec")].to_numpy()) <= 1.0)
