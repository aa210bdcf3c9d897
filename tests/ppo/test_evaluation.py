"""The success criterion and the "neither alone" design of the defaults."""

from __future__ import annotations

import numpy as np

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.learning.trace import EpisodeTrace
from coadapt_study.ppo.training import EpisodeTrainer


def _episode_ratio(env: CoAdaptEnv, action: np.ndarray) -> float:
    env.reset(seed=0)
    trace = EpisodeTrace()
    done = False
    while not done:
        *_, term, trunc, info = env.step(action)
        trace.add(info)
        done = term or trunc
    return trace.summary().force_mae_ratio


def test_test_episode_is_deterministic_and_scored(protocol):
    trainer = EpisodeTrainer(protocol, 1, seed=0)
    a, b = trainer.test(), trainer.test()
    assert a.mae_n == b.mae_n and a.ratio == b.ratio
    assert a.success == (a.ratio <= protocol.learning.evaluation.success_threshold)
    f_ref, f_meas = a.trace.array("f_ref_n"), a.trace.array("f_meas_n")
    assert a.mae_n == np.mean(np.abs(f_ref - f_meas))
    assert len(a.trace) == trainer.test_env.episode_steps


def test_in_the_easy_regime_neither_alone_succeeds_but_the_untrained_policy_plus_a_small_press_can(
    easy_protocol,
):
    """The earlier regime (coadaptation-easy.yaml); the paper's regime is tests/learning/test_regime.py."""
    protocol = easy_protocol
    thr = protocol.learning.evaluation.success_threshold
    act = CoAdaptEnv(1, protocol).actions
    zero_ai = act.normalised_press(0.0)
    # the human's full 100 N with the AI's force at zero (stiffness at its default mid value)
    human_full = _episode_ratio(
        CoAdaptEnv(1, protocol, ScriptedForce(lambda t: 100.0)), np.array([zero_ai, 0.0])
    )
    assert human_full > thr, human_full
    # the untrained policy
    untrained = EpisodeTrainer(protocol, 1, seed=0).test()
    assert not untrained.success, untrained.ratio
    # a combination: the same untrained policy plus a human adding a steady press
    together = min(_policy_with_human_ratio(protocol, h) for h in (30.0, 35.0, 40.0))
    assert together <= thr, together


def _policy_with_human_ratio(protocol, human_n: float) -> float:
    trainer = EpisodeTrainer(protocol, 1, seed=0)
    env = CoAdaptEnv(1, protocol, ScriptedForce(lambda t: human_n))
    obs, _ = env.reset(seed=0)
    trace = EpisodeTrace()
    done = False
    while not done:
        action, _ = trainer.model.predict(obs, deterministic=True)
        obs, _, term, trunc, info = env.step(action)
        trace.add(info)
        done = term or trunc
    return trace.summary().force_mae_ratio


def test_the_test_episodes_actor_is_predict_bit_for_bit(protocol):
    """deterministic_actor (the test episodes' fast path) == model.predict(deterministic=True)."""
    import torch as th

    from coadapt_study.ppo.evaluation import deterministic_actor

    for task in (1, 3):
        trainer = EpisodeTrainer(protocol, task, seed=4)
        model = trainer.model
        with th.no_grad():  # move the weights off their initial values, as training does
            for p in model.policy.parameters():
                p.add_(0.3 * th.randn_like(p))
        act = deterministic_actor(model)
        rng = np.random.default_rng(task)
        space = model.observation_space
        real_predict = model.predict
        for _ in range(200):
            obs = rng.normal(0.0, 3.0, size=space.shape).astype(np.float32)
            expected, _ = real_predict(obs, deterministic=True)
            model.predict = _refuse  # the fast path must not fall back on predict
            try:
                got = act(obs)
            finally:
                del model.predict
            assert got.dtype == expected.dtype and got.shape == expected.shape
            assert np.array_equal(got, expected), (got, expected)


def _refuse(*args, **kwargs):
    raise AssertionError("deterministic_actor fell back on model.predict")


def test_the_test_episodes_actor_refuses_a_non_finite_policy(protocol):
    import pytest
    import torch as th

    from coadapt_study.ppo.evaluation import deterministic_actor

    model = EpisodeTrainer(protocol, 1, seed=0).model
    with th.no_grad():
        next(model.policy.action_net.parameters()).fill_(float("nan"))
    zero = np.zeros(model.observation_space.shape, dtype=np.float32)
    with pytest.raises(ValueError, match="NaN"):
        deterministic_actor(model)(zero)
    with pytest.raises(ValueError):  # what predict did: the distribution's check
        model.predict(zero, deterministic=True)
    # an infinite mean is clipped to the bounds by both; an sd that is not positive is refused by both
    model = EpisodeTrainer(protocol, 1, seed=0).model
    with th.no_grad():
        model.policy.action_net.bias.fill_(float("inf"))
    assert np.array_equal(deterministic_actor(model)(zero), model.predict(zero, deterministic=True)[0])
    for bad in (float("nan"), float("-inf")):  # sd = exp(log_std): NaN, 0
        model = EpisodeTrainer(protocol, 1, seed=0).model
        with th.no_grad():
            model.policy.log_std.fill_(bad)
        with pytest.raises(ValueError):
            model.predict(zero, deterministic=True)
        with pytest.raises(ValueError, match="sd is not positive"):
            deterministic_actor(model)


def test_the_test_episodes_actor_runs_the_heads_as_ops_and_accepts_other_dtypes(protocol, monkeypatch):
    """A float32 observation takes the ops of ppo/rollout.py (no SB3 feature extraction); a
    float64 one the general path; both equal predict."""
    from stable_baselines3.common.policies import BasePolicy

    from coadapt_study.ppo.evaluation import deterministic_actor

    model = EpisodeTrainer(protocol, 3, seed=1).model
    obs32 = np.random.default_rng(0).normal(0.0, 2.0, size=model.observation_space.shape).astype(np.float32)
    want = model.predict(obs32, deterministic=True)[0]
    act = deterministic_actor(model)
    with monkeypatch.context() as m:
        m.setattr(BasePolicy, "extract_features", _refuse)
        assert np.array_equal(act(obs32), want)
    obs64 = obs32.astype(np.float64)
    assert np.array_equal(act(obs64), model.predict(obs64, deterministic=True)[0])
