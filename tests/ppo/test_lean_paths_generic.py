"""The lean rollout and update against SB3's on a gymnasium env, in configurations the study does not use
(episodes that end in a time limit, inside a rollout or at its end; a callback that stops the rollout;
two envs; separate actor and critic sizes; no advantage normalisation): exactly equal, or not taken."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

from coadapt_study.ppo import rollout, update
from coadapt_study.ppo.coppo import CoAdaptivePPO

_BUFFER = ("observations", "actions", "rewards", "episode_starts", "values", "log_probs", "returns",
           "advantages")  # fmt: skip


class _StopAt(BaseCallback):
    """Returns False from its ``stop``-th ``on_step``; records what it saw at every step."""

    def __init__(self, stop: int | None) -> None:
        super().__init__()
        self.stop = stop
        self.seen: list[tuple] = []

    def _on_step(self) -> bool:
        loc = self.locals
        self.seen.append((loc["actions"].copy(), loc["rewards"].copy(), loc["dones"].copy(), loc["n_steps"]))
        assert loc["rollout_buffer"] is self.model.rollout_buffer and loc["self"] is self.model
        return self.stop is None or self.n_calls < self.stop


def _model(n_envs: int, **kwargs) -> CoAdaptivePPO:
    env = DummyVecEnv([lambda: gym.make("Pendulum-v1") for _ in range(n_envs)])
    return CoAdaptivePPO("MlpPolicy", env, seed=3, device="cpu", verbose=0, **kwargs)


def _run(lean_rollout: bool, lean_update: bool, n_envs: int, stop: int | None, steps: int, **kwargs) -> dict:
    th.manual_seed(0)
    model = _model(n_envs, **kwargs)
    calls = {"rollout": 0, "update": 0}
    with pytest.MonkeyPatch.context() as mp:
        for mod, name in (
            (rollout, "collect_rollout"),
            (update, "ppo_update"),
        ):
            original = getattr(mod, name)

            def counted(*a, _original=original, _key=name, **k):
                calls["rollout" if _key == "collect_rollout" else "update"] += 1
                return _original(*a, **k)

            mp.setattr(mod, name, counted)
        if not lean_rollout:
            mp.setattr(rollout, "applies", lambda m, e: False)
        if not lean_update:
            mp.setattr(update, "applies", lambda m: False)
        cb = _StopAt(stop)
        model.learn(total_timesteps=steps, callback=cb)
    buf = model.rollout_buffer
    return {
        "buffer": {k: getattr(buf, k).copy() for k in _BUFFER},
        "state": (buf.pos, buf.full, buf.generator_ready, model.num_timesteps, model._n_updates),
        "params": {k: v.clone() for k, v in model.policy.state_dict().items()},
        "rng": (th.get_rng_state(), np.random.get_state()[1].copy()),
        "seen": cb.seen,
        "calls": calls,
        "logged": dict(model.logger.name_to_value),
    }


def _assert_equal(a: dict, b: dict) -> None:
    for k in _BUFFER:
        assert np.array_equal(a["buffer"][k], b["buffer"][k]), k
    assert a["state"] == b["state"]
    for k in a["params"]:
        assert th.equal(a["params"][k], b["params"][k]), k
    assert th.equal(a["rng"][0], b["rng"][0]) and np.array_equal(a["rng"][1], b["rng"][1])
    assert len(a["seen"]) == len(b["seen"])
    for x, y in zip(a["seen"], b["seen"], strict=True):
        assert all(np.array_equal(p, q) for p, q in zip(x[:3], y[:3], strict=True)) and x[3] == y[3]
    assert a["logged"] == b["logged"]


@pytest.mark.parametrize("n_steps", [200, 450])
def test_rollouts_ending_in_a_time_limit_equal_sb3s(n_steps):
    """Pendulum truncates at 200 steps. ``n_steps`` 200: the truncation is each rollout's last step (the
    lean loop's time-limit bootstrap, as in the study); 450: CoAdaptiveRollout ends the rollout at the
    episode's end (one rollout is one episode) and stores that step itself."""
    kw = dict(n_steps=n_steps, batch_size=50, n_epochs=2, policy_kwargs={"net_arch": [16, 8]})
    lean = _run(True, True, 1, None, 900, **kw)
    sb3 = _run(False, False, 1, None, 900, **kw)
    assert lean["calls"] == {"rollout": 5, "update": 5} and sb3["calls"] == {"rollout": 0, "update": 0}
    assert lean["state"][0] == 200 and lean["buffer"]["log_probs"].shape == (200, 1)
    assert np.all(lean["buffer"]["log_probs"] != 0.0)
    _assert_equal(lean, sb3)


def test_a_callback_that_stops_the_rollout_stops_both_loops_at_the_same_step():
    kw = dict(n_steps=300, batch_size=100, n_epochs=1)
    lean = _run(True, True, 1, 100, 300, **kw)
    sb3 = _run(False, False, 1, 100, 300, **kw)
    assert lean["state"][0] == 99 and lean["state"][4] == 0  # 99 steps stored, no update
    assert np.all(lean["buffer"]["log_probs"][:99] != 0.0)
    _assert_equal(lean, sb3)


def test_the_update_without_advantage_normalisation_and_with_separate_nets_on_two_envs_equals_sb3s():
    kw = dict(n_steps=64, batch_size=48, n_epochs=3, normalize_advantage=False, ent_coef=0.01,
              policy_kwargs={"net_arch": {"pi": [16], "vf": [8, 8]}})  # fmt: skip
    lean = _run(True, True, 2, None, 256, **kw)  # two envs: SB3's rollout loop, the lean update
    sb3 = _run(False, False, 2, None, 256, **kw)
    assert lean["calls"] == {"rollout": 0, "update": 2}
    _assert_equal(lean, sb3)
