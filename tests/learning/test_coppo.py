"""Co-adaptive PPO: stock PPO without a human; the executed (superposed) action with one."""

from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.learning.training import EpisodeTrainer, make_model


def _ppo_kwargs(model) -> dict:
    return dict(
        learning_rate=model.learning_rate, n_steps=model.n_steps, batch_size=model.batch_size,
        n_epochs=model.n_epochs, gamma=model.gamma, gae_lambda=model.gae_lambda,
        clip_range=model.clip_range(1.0), ent_coef=model.ent_coef, vf_coef=model.vf_coef,
        max_grad_norm=model.max_grad_norm, policy_kwargs=model.policy_kwargs, device="cpu", verbose=0,
    )  # fmt: skip


def test_without_a_human_it_is_exactly_stock_ppo(protocol):
    env_a = CoAdaptEnv(1, protocol)
    co = make_model(DummyVecEnv([lambda: env_a]), protocol, env_a.episode_steps, seed=3)
    kwargs = _ppo_kwargs(co)
    co.learn(total_timesteps=env_a.episode_steps)
    env_b = CoAdaptEnv(1, protocol)
    stock = PPO("MlpPolicy", DummyVecEnv([lambda: env_b]), seed=3, **kwargs)
    stock.learn(total_timesteps=env_b.episode_steps)
    pa, pb = co.policy.state_dict(), stock.policy.state_dict()
    assert pa.keys() == pb.keys()
    for k in pa:
        assert th.equal(pa[k], pb[k]), k
    assert np.array_equal(co.rollout_buffer.actions, stock.rollout_buffer.actions)
    assert np.array_equal(co.rollout_buffer.log_probs, stock.rollout_buffer.log_probs)
    assert co.replaced_last_rollout == 0
    # and the update really changed the policy (the comparison is not between two untouched nets)
    fresh = make_model(DummyVecEnv([lambda: CoAdaptEnv(1, protocol)]), protocol, env_a.episode_steps, seed=3)
    assert any(not th.equal(pa[k], fresh.policy.state_dict()[k]) for k in pa)


def test_with_a_scripted_human_the_buffer_holds_the_superposed_actions(protocol):
    human = ScriptedForce(lambda t: 40.0 if t > 0.5 else 0.0)
    trainer = EpisodeTrainer(protocol, 1, seed=5, human=human)
    infos: list[dict] = []
    trainer.train_episode(on_step=lambda info: infos.append(dict(info)))
    buf = trainer.model.rollout_buffer
    actions = buf.actions.reshape(len(infos), -1)
    obs = buf.observations.reshape(len(infos), -1)
    with_human = [i for i, info in enumerate(infos) if info["f_human_n"] > 0]
    without = [i for i, info in enumerate(infos) if info["f_human_n"] == 0]
    assert len(with_human) > 100 and len(without) > 10
    assert trainer.model.replaced_last_rollout == len(with_human)
    act = trainer.env.actions
    for i in with_human:
        ex = infos[i]["action_exec"]
        assert np.allclose(actions[i], ex)
        # the stored press is the AI's press plus the human's 40 N (within the action bounds)
        expected = act.normalised_press(infos[i]["f_ai_n"] + infos[i]["f_human_n"])
        assert np.isclose(actions[i][0], np.clip(expected, -1, 1))
    for i in without:
        assert np.allclose(np.clip(actions[i], -1, 1), infos[i]["action_ai"])
    # stored log-probabilities are those of the executed actions under the rollout policy... which the
    # update has since changed; recompute them with a copy of the pre-update policy instead:
    # the buffer's log_prob for a human tick must differ from that of the AI's own sample
    lp = buf.log_probs.reshape(-1)
    policy = trainer.model.policy
    with th.no_grad():
        _, lp_ai, _ = policy.evaluate_actions(
            th.as_tensor(obs[with_human]), th.as_tensor(np.stack([infos[i]["action_ai"] for i in with_human]))
        )
    assert not np.allclose(lp[with_human], lp_ai.numpy())


def test_executed_action_log_prob_is_recomputed_under_the_rollout_policy(protocol):
    """Freeze the policy (no update: lr 0) so the rollout policy is the one we evaluate with."""
    frozen = protocol.model_copy(
        update={"learning": protocol.learning.model_copy(
            update={"ppo": protocol.learning.ppo.model_copy(update={"learning_rate": 0.0, "n_epochs": 1})}
        )}
    )  # fmt: skip
    trainer = EpisodeTrainer(frozen, 1, seed=2, human=ScriptedForce(lambda t: 30.0))
    trainer.train_episode()
    buf = trainer.model.rollout_buffer
    obs = th.as_tensor(buf.observations.reshape(buf.buffer_size, -1))
    acts = th.as_tensor(buf.actions.reshape(buf.buffer_size, -1))
    with th.no_grad():
        _, lp, _ = trainer.model.policy.evaluate_actions(obs, acts)
    assert np.allclose(buf.log_probs.reshape(-1)[1:], lp.numpy()[1:], atol=1e-5)


def test_a_model_with_a_display_progress_hook_saves_and_loads(protocol, tmp_path):
    """The display's hook holds unpicklable objects (a pygame Surface, ctypes); it must not be saved."""
    import ctypes

    class Unpicklable:
        buf = ctypes.pointer(ctypes.c_int(1))

    seen: list[float] = []
    holder = Unpicklable()
    trainer = EpisodeTrainer(protocol, 1, seed=1)
    trainer.update_progress = lambda p: seen.append(p) or holder
    trainer.train_episode()
    assert seen and seen[-1] == 1.0
    trainer.save(tmp_path / "m.zip")
    loaded = type(trainer.model).load(tmp_path / "m.zip", device="cpu")
    assert loaded.update_progress is None
    assert trainer.model.update_progress is not None


def test_storing_the_sampled_action_leaves_the_human_in_the_environment_only(protocol):
    """The ``disturbance`` arm: the same human, but the buffer keeps PPO's own samples."""
    human = ScriptedForce(lambda t: 40.0 if t > 0.5 else 0.0)
    trainer = EpisodeTrainer(protocol, 1, seed=5, human=human)
    trainer.model.store_executed = False
    infos: list[dict] = []
    trainer.train_episode(on_step=lambda info: infos.append(dict(info)))
    actions = trainer.model.rollout_buffer.actions.reshape(len(infos), -1)
    with_human = [i for i, info in enumerate(infos) if info["f_human_n"] > 0]
    assert len(with_human) > 100 and trainer.model.replaced_last_rollout == 0
    for i in range(len(infos)):
        assert np.allclose(np.clip(actions[i], -1, 1), infos[i]["action_ai"])
    assert any(not np.allclose(infos[i]["action_exec"], infos[i]["action_ai"]) for i in with_human)


def _shift_toward_executed(protocol, demo_weight):
    human = ScriptedForce(lambda t: 100.0)
    trainer = EpisodeTrainer(protocol, 1, seed=3, human=human)
    model = trainer.model
    model.store_executed = False
    model.demo_weight = demo_weight
    model.record_diagnostics = True
    trainer.train_episode()
    (diag,) = model.update_log
    return diag


def test_the_dapg_term_pulls_the_policy_mean_toward_the_executed_actions(protocol):
    plain = _shift_toward_executed(protocol, None)
    dapg = _shift_toward_executed(protocol, (0.1, 0.95))
    assert plain.human_ticks == dapg.human_ticks > 150
    assert dapg.mean_shift_toward_executed > plain.mean_shift_toward_executed + 0.05, (plain, dapg)
    # same rollout (same seed, the term acts only in the update): same advantages, same exploration sd
    assert dapg.advantage_human_mean == plain.advantage_human_mean
    assert dapg.sigma_mean == plain.sigma_mean


def test_update_diagnostics_describe_the_human_ticks(protocol):
    human = ScriptedForce(lambda t: 60.0 if t > 1.0 else 0.0)
    trainer = EpisodeTrainer(protocol, 1, seed=1, human=human)
    trainer.model.record_diagnostics = True
    infos: list[dict] = []
    trainer.train_episode(on_step=lambda info: infos.append(dict(info)))
    trainer.train_episode()
    log = trainer.model.update_log
    assert [d.update for d in log] == [1, 2]
    d = log[0]
    assert d.human_ticks == sum(1 for i in infos if i["f_human_n"] > 0)
    assert 0.0 <= d.clip_fraction_human <= 1.0 and 0.0 <= d.clip_fraction_other <= 1.0
    assert np.isclose(d.sigma_mean, np.exp(protocol.learning.ppo.log_std_init), rtol=1e-3)
    assert d.executed_tail_sigmas > 0.5  # the executed press lies in the tail of pi_old
    assert np.isfinite(d.advantage_human_mean) and d.advantage_sd > 0
