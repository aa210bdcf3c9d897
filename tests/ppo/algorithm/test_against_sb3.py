"""The owned PPO (ppo/algorithm/) against the original: SB3's ``PPO`` on the same env and seed.

With no human and no demonstration term, :class:`CoAdaptivePPO` must be stock PPO bit for bit: the
buffers, what the callbacks see, the parameters, the optimiser's state, both random streams and every
logged value (no tolerance). Checked on gymnasium's Pendulum (time limits, a callback that stops the
rollout, no advantage normalisation, separate actor and critic sizes) and on the study's env.
"""

from __future__ import annotations

import copy
import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

from coadapt_study.errors import LearningError
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.ppo.algorithm import (
    TESTED_SB3_VERSION,
    CoAdaptivePPO,
    EpisodeVecEnv,
    LearningRule,
    require_tested_sb3,
)
from coadapt_study.ppo.training import make_model

_BUFFER = ("observations", "actions", "rewards", "episode_starts", "values", "log_probs", "returns",
           "advantages")  # fmt: skip


class _Seen(BaseCallback):
    """Records what it saw at every step; returns False from its ``stop``-th ``on_step``."""

    def __init__(self, stop: int | None = None) -> None:
        super().__init__()
        self.stop = stop
        self.seen: list[tuple] = []

    def _on_step(self) -> bool:
        loc = self.locals
        self.seen.append((loc["actions"].copy(), loc["clipped_actions"].copy(), loc["rewards"].copy(),
                          loc["dones"].copy(), loc["n_steps"]))  # fmt: skip
        assert loc["rollout_buffer"] is self.model.rollout_buffer and loc["self"] is self.model
        return self.stop is None or self.n_calls < self.stop


def _state(model, cb: _Seen) -> dict:
    buf = model.rollout_buffer
    return {
        "buffer": {k: getattr(buf, k).copy() for k in _BUFFER},
        "state": (buf.pos, buf.full, buf.generator_ready, model.num_timesteps, model._n_updates),
        "params": {k: v.clone() for k, v in model.policy.state_dict().items()},
        "optimizer": copy.deepcopy(model.policy.optimizer.state_dict()["state"]),
        "rng": (th.get_rng_state(), np.random.get_state()[1].copy()),
        "seen": cb.seen,
        "logged": dict(model.logger.name_to_value),
    }


def _learn(cls, make_env, steps: int, stop: int | None = None, **kwargs) -> dict:
    th.manual_seed(0)
    model = cls("MlpPolicy", DummyVecEnv([make_env]), seed=3, device="cpu", verbose=0, **kwargs)
    cb = _Seen(stop)
    model.learn(total_timesteps=steps, callback=cb)
    return _state(model, cb)


def _assert_equal(a: dict, b: dict) -> None:
    for k in _BUFFER:
        assert np.array_equal(a["buffer"][k], b["buffer"][k]), k
    assert a["state"] == b["state"]
    for k in a["params"]:
        assert th.equal(a["params"][k], b["params"][k]), k
    for key, sa in a["optimizer"].items():
        for name, value in sa.items():
            assert th.equal(value, b["optimizer"][key][name]), (key, name)
    assert th.equal(a["rng"][0], b["rng"][0]) and np.array_equal(a["rng"][1], b["rng"][1])
    assert len(a["seen"]) == len(b["seen"])
    for x, y in zip(a["seen"], b["seen"], strict=True):
        assert all(np.array_equal(p, q) for p, q in zip(x[:4], y[:4], strict=True)) and x[4] == y[4]
    own = {k: v for k, v in a["logged"].items() if not k.startswith("coadaptive/")}  # diagnostics only
    assert own == b["logged"]


def _pendulum():
    return gym.make("Pendulum-v1")


@pytest.mark.parametrize("importance", ["behaviour", "recomputed", "decoupled"])
def test_pendulum_rollouts_ending_in_their_time_limit_are_stock_ppo_whatever_the_rule(importance):
    """Pendulum truncates at 200 steps, each rollout's last (the time-limit bootstrap, as in the study)."""
    kw = dict(n_steps=200, batch_size=50, n_epochs=2, policy_kwargs={"net_arch": [16, 8]})
    rule = LearningRule(importance=importance)
    ours = _learn(lambda *a, **k: CoAdaptivePPO(*a, rule=rule, **k), _pendulum, 800, **kw)
    stock = _learn(PPO, _pendulum, 800, **kw)
    assert ours["state"][4] == 4 * 2 and np.all(ours["buffer"]["log_probs"] != 0.0)
    _assert_equal(ours, stock)


def test_a_callback_that_stops_the_rollout_stops_it_at_the_same_step_as_sb3():
    kw = dict(n_steps=300, batch_size=100, n_epochs=1)
    ours = _learn(CoAdaptivePPO, _pendulum, 300, stop=100, **kw)
    stock = _learn(PPO, _pendulum, 300, stop=100, **kw)
    assert ours["state"][0] == 99 and ours["state"][4] == 0  # 99 steps stored, no update
    assert np.all(ours["buffer"]["log_probs"][:99] != 0.0)
    _assert_equal(ours, stock)


def test_no_advantage_normalisation_entropy_and_separate_nets_are_stock_ppo():
    kw = dict(n_steps=200, batch_size=48, n_epochs=3, normalize_advantage=False, ent_coef=0.01,
              policy_kwargs={"net_arch": {"pi": [16], "vf": [8, 8]}})  # fmt: skip
    _assert_equal(_learn(CoAdaptivePPO, _pendulum, 400, **kw), _learn(PPO, _pendulum, 400, **kw))


def test_an_episode_that_ends_inside_a_rollout_ends_the_rollout_and_is_trained_on():
    """One rollout is one episode: Pendulum's time limit at 200 of a 450-step rollout ends it (with the
    time-limit bootstrap, as SB3 bootstraps a truncation), and PPO updates on the 200 steps."""
    th.manual_seed(0)
    model = CoAdaptivePPO("MlpPolicy", DummyVecEnv([_pendulum]), n_steps=450, batch_size=50, n_epochs=1,
                          seed=3, device="cpu")  # fmt: skip
    model.learn(total_timesteps=1)
    buf = model.rollout_buffer
    assert buf.buffer_size == 200 and model._n_updates == 1 and model.num_timesteps == 200


@pytest.mark.parametrize(
    ("task", "importance", "diagnostics"),
    [(1, "behaviour", False), (3, "behaviour", False), (1, "decoupled", True)],
)
def test_the_study_env_through_the_trainers_vec_env_is_stock_ppo_on_dummyvecenv(
    protocol, task, importance, diagnostics
):
    """Two episodes of the study's env: EpisodeVecEnv (no deep copies) and the owned loop and update
    against stock PPO on SB3's DummyVecEnv; with the decoupled rule, also while the per-update
    diagnostics are recorded (they read the update, never change it)."""
    p = protocol.learning.ppo

    def ours():
        env = CoAdaptEnv(task, protocol)
        model = make_model(EpisodeVecEnv([lambda: env]), protocol, env.episode_steps, seed=4)
        model.rule = dataclasses.replace(model.rule, importance=importance)
        model.record_diagnostics = diagnostics
        return model

    def stock():
        env = CoAdaptEnv(task, protocol)
        return PPO(
            "MlpPolicy", DummyVecEnv([lambda: env]), seed=4, n_steps=env.episode_steps,
            learning_rate=p.learning_rate, batch_size=p.batch_size, n_epochs=p.n_epochs, gamma=p.gamma,
            gae_lambda=p.gae_lambda, clip_range=p.clip_range, ent_coef=p.ent_coef, vf_coef=p.vf_coef,
            max_grad_norm=p.max_grad_norm, device="cpu", verbose=0,
            policy_kwargs={"net_arch": list(p.net_arch), "log_std_init": p.log_std_init},
        )  # fmt: skip

    states, models = [], []
    for make in (ours, stock):  # one at a time: made (seeded) and trained before the other
        model = make()
        cb = _Seen()
        for _ in range(2):
            model.learn(total_timesteps=1, callback=cb, reset_num_timesteps=False)
        states.append(_state(model, cb))
        models.append(model)
    _assert_equal(*states)
    assert len(models[0].update_log) == (2 if diagnostics else 0)
    assert ("coadaptive/approx_kl_first_step" in states[0]["logged"]) == diagnostics
    assert all(g["foreach"] for g in models[0].policy.optimizer.param_groups)
    assert not any(g["foreach"] for g in models[1].policy.optimizer.param_groups)


def test_another_sb3_version_is_refused_in_one_line_naming_it():
    require_tested_sb3(TESTED_SB3_VERSION)
    with pytest.raises(LearningError, match=r"stable-baselines3 2\.10\.0 is installed") as err:
        require_tested_sb3("2.10.0")
    assert "\n" not in str(err.value) and TESTED_SB3_VERSION in str(err.value)


def test_a_configuration_the_copy_does_not_implement_is_refused_in_one_line():
    model = CoAdaptivePPO("MlpPolicy", DummyVecEnv([_pendulum, _pendulum]), n_steps=64, batch_size=32,
                          seed=0, device="cpu", use_sde=True)  # fmt: skip
    with pytest.raises(LearningError, match=r"2 environments.*state-dependent exploration") as err:
        model.learn(total_timesteps=64)
    assert "\n" not in str(err.value)
