"""The rollout policy's lean forward pass is SB3's, bit for bit, random stream included."""

from __future__ import annotations

import pytest
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.ppo.policy import RolloutPolicy
from coadapt_study.ppo.training import make_model


@pytest.mark.parametrize("task", [1, 3])
@pytest.mark.parametrize("batch", [1, 7])
@pytest.mark.parametrize("deterministic", [False, True])
def test_forward_equals_sb3s_forward_and_draws_the_same_random_numbers(protocol, task, batch, deterministic):
    env = CoAdaptEnv(task, protocol)
    policy = make_model(DummyVecEnv([lambda: env]), protocol, env.episode_steps, seed=1).policy
    assert isinstance(policy, RolloutPolicy)
    with th.no_grad():  # off the initial weights (log_std included), as after some updates
        for p in policy.parameters():
            p.add_(0.2 * th.randn_like(p))
    obs = th.randn(batch, *policy.observation_space.shape) * 3.0
    th.manual_seed(11)
    with th.no_grad():
        want = ActorCriticPolicy.forward(policy, obs, deterministic)
    state_after_sb3 = th.get_rng_state()
    th.manual_seed(11)

    def refuse(*args, **kwargs):  # the lean path must not fall back on SB3's forward
        raise AssertionError("RolloutPolicy.forward fell back on ActorCriticPolicy.forward")

    with pytest.MonkeyPatch.context() as mp, th.no_grad():
        mp.setattr(ActorCriticPolicy, "forward", refuse)
        got = policy(obs, deterministic)
    assert th.equal(th.get_rng_state(), state_after_sb3)
    for g, w, name in zip(got, want, ("actions", "values", "log_prob"), strict=True):
        assert g.shape == w.shape and g.dtype == w.dtype, name
        assert th.equal(g, w), name
    if not deterministic:  # the draw happened (the comparison is not between two means)
        assert not th.equal(got[0], policy.action_net(policy.mlp_extractor.forward_actor(obs)))


def test_a_zip_saved_with_sb3s_own_policy_loads_with_the_lean_forward(protocol, tmp_path):
    from stable_baselines3 import PPO

    from coadapt_study.ppo.coppo import CoAdaptivePPO

    env = CoAdaptEnv(1, protocol)
    stock = PPO("MlpPolicy", DummyVecEnv([lambda: env]), n_steps=env.episode_steps, batch_size=50, seed=2)
    assert type(stock.policy) is ActorCriticPolicy
    stock.save(tmp_path / "old.zip")
    loaded = CoAdaptivePPO.load(tmp_path / "old.zip", device="cpu")
    assert type(loaded.policy) is RolloutPolicy and loaded.policy_class is RolloutPolicy
    want_state, got_state = stock.policy.state_dict(), loaded.policy.state_dict()
    assert want_state.keys() == got_state.keys()
    assert all(th.equal(want_state[k], got_state[k]) for k in want_state)
    obs = th.randn(3, *loaded.observation_space.shape)
    th.manual_seed(0)
    with th.no_grad():
        want = ActorCriticPolicy.forward(stock.policy, obs)
    th.manual_seed(0)
    with th.no_grad():
        got = loaded.policy(obs)
    assert all(th.equal(g, w) for g, w in zip(got, want, strict=True))
    loaded.save(tmp_path / "again.zip")
    assert type(CoAdaptivePPO.load(tmp_path / "again.zip", device="cpu").policy) is RolloutPolicy
