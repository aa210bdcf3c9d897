"""The rollout policy's lean forward pass is SB3's, bit for bit, random stream included."""

from __future__ import annotations

import pytest
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.policy import RolloutPolicy
from coadapt_study.learning.training import make_model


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
    with th.no_grad():
        got = policy(obs, deterministic)
    assert th.equal(th.get_rng_state(), state_after_sb3)
    for g, w, name in zip(got, want, ("actions", "values", "log_prob"), strict=True):
        assert g.shape == w.shape and g.dtype == w.dtype, name
        assert th.equal(g, w), name
    if not deterministic:  # the draw happened (the comparison is not between two means)
        assert not th.equal(got[0], policy.action_net(policy.mlp_extractor.forward_actor(obs)))
