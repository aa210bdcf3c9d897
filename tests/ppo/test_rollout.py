"""The lean rollout loop stores exactly what SB3's loop stores, and the trainer really takes it."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.ppo import rollout
from coadapt_study.ppo.training import EpisodeTrainer, make_model

_BUFFER = ("observations", "actions", "rewards", "episode_starts", "values", "log_probs", "returns",
           "advantages")  # fmt: skip


def _train(protocol, task: int, lean: bool, monkeypatch, episodes: int = 2, human: bool = True) -> dict:
    """Train ``episodes`` episodes with the lean loop (or SB3's); buffers, traces, parameters, RNG."""
    th.manual_seed(0)
    press = ScriptedForce(lambda t: 40.0 if t > 0.5 else 0.0) if human else None
    trainer = EpisodeTrainer(protocol, task, seed=7, human=press)
    used = {"lean": 0}
    original = rollout.collect_rollout

    def counted(*args, **kwargs):
        used["lean"] += 1
        return original(*args, **kwargs)

    buffers, traces = [], []
    with monkeypatch.context() as m:
        m.setattr(rollout, "collect_rollout", counted)
        if not lean:
            m.setattr(rollout, "applies", lambda model, env: False)
        for _ in range(episodes):
            ep = trainer.train_episode()
            buf = trainer.model.rollout_buffer
            buffers.append({k: getattr(buf, k).copy() for k in _BUFFER})
            traces.append(ep.trace)
    assert used["lean"] == (episodes if lean else 0)
    params = {k: v.clone() for k, v in trainer.model.policy.state_dict().items()}
    model = trainer.model
    return {"buffers": buffers, "traces": traces, "params": params, "torch_rng": th.get_rng_state(),
            "human_rows": list(model._human_rows), "replaced": model.replaced_last_rollout}  # fmt: skip


def _assert_equal(a: dict, b: dict) -> None:
    for x, y in zip(a["buffers"], b["buffers"], strict=True):
        for k in _BUFFER:
            assert x[k].shape == y[k].shape and np.array_equal(x[k], y[k]), k
    for ta, tb in zip(a["traces"], b["traces"], strict=True):  # what the callbacks saw, tick by tick
        assert ta.rows.keys() == tb.rows.keys() and len(ta) == len(tb) > 0
        for name in ta.rows:
            assert np.array_equal(ta.array(name), tb.array(name), equal_nan=True), name
    for k in a["params"]:
        assert th.equal(a["params"][k], b["params"][k]), k
    assert th.equal(a["torch_rng"], b["torch_rng"])
    assert a["human_rows"] == b["human_rows"] and a["replaced"] == b["replaced"]


@pytest.mark.parametrize("task", [1, 3])
def test_the_lean_loop_fills_the_same_buffers_and_callbacks_as_sb3s_loop(protocol, monkeypatch, task):
    lean = _train(protocol, task, True, monkeypatch)
    sb3 = _train(protocol, task, False, monkeypatch)
    assert sum(lean["human_rows"]) > 50  # the human moved the action: the co-adaptive path is exercised
    _assert_equal(lean, sb3)


def test_a_terminated_episode_is_stored_the_same_by_both_loops(protocol, monkeypatch, diverging_at):
    """The simulation diverges at agent tick 20: the callback stores that step with the log-probability
    the lean loop computes on the spot; the others get theirs at the rollout's end."""

    def run(lean: bool) -> dict:
        with diverging_at(20):
            return _train(protocol, 1, lean, monkeypatch)

    lean, sb3 = run(True), run(False)
    assert lean["buffers"][0]["log_probs"].shape == (20, 1)
    assert np.all(lean["buffers"][0]["log_probs"] != 0.0)  # every step has its log-probability
    _assert_equal(lean, sb3)


def test_the_trainer_never_falls_back_on_sb3s_loop(protocol, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the trainer fell back on SB3's collect_rollouts")

    monkeypatch.setattr(OnPolicyAlgorithm, "collect_rollouts", refuse)
    for task in (1, 2, 3):
        trainer = EpisodeTrainer(protocol, task, seed=0)
        assert trainer.train_episode().summary is not None
        assert rollout.applies(trainer.model, trainer.vec_env)  # (it needs the last observation: after learn)


def test_two_envs_take_sb3s_loop(protocol):
    envs = DummyVecEnv([lambda: CoAdaptEnv(1, protocol), lambda: CoAdaptEnv(1, protocol)])
    model = make_model(envs, protocol, 25, seed=0)  # 2 x 25 steps: one minibatch of 50
    assert not rollout.applies(model, envs)
    model.learn(total_timesteps=50)  # SB3's loop, through CoAdaptivePPO.collect_rollouts
    assert model.rollout_buffer.full and np.all(model.rollout_buffer.log_probs != 0.0)
