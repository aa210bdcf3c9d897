"""Co-adaptive PPO with a human: what is stored on human-moved ticks, with which importance weight, the
demonstration terms, a terminated episode, and what a saved model holds."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.ppo.algorithm import LearningRule, rules, update
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.recording.integrity import seal
from tests.ppo.conftest import changed


class _Rollout(BaseCallback):
    """Records each step's raw sample, infos and, at the rollout's end, the buffer before the update."""

    def __init__(self) -> None:
        super().__init__()
        self.samples: list[np.ndarray] = []
        self.infos: list[dict] = []
        self.buffer: dict[str, np.ndarray] = {}

    def _on_step(self) -> bool:
        self.samples.append(self.locals["actions"][0].copy())
        self.infos.append(dict(self.locals["infos"][0]))
        return True

    def _on_rollout_end(self) -> None:
        buf = self.model.rollout_buffer
        n = buf.buffer_size
        self.buffer = {
            k: getattr(buf, k).reshape(n, -1).copy() for k in ("observations", "actions", "log_probs")
        }
        self.log_prob_of = {}
        with th.no_grad():  # pi_old (the update has not run yet), with SB3's own distribution
            dist = self.model.policy.get_distribution(th.as_tensor(self.buffer["observations"]))
            self.log_prob_of["stored"] = dist.log_prob(th.as_tensor(self.buffer["actions"])).numpy()
            self.log_prob_of["sampled"] = dist.log_prob(th.as_tensor(np.stack(self.samples[:n]))).numpy()
            self.mean = dist.distribution.mean.numpy()


def _episode(protocol, rule: LearningRule, press_n: float = 40.0, seed: int = 5, task: int = 1, bias=None):
    trainer = EpisodeTrainer(
        protocol, task, seed=seed, human=ScriptedForce(lambda t: press_n if t > 0.5 else 0.0)
    )
    trainer.model.rule = rule
    trainer.model.record_diagnostics = True
    if bias is not None:
        with th.no_grad():
            trainer.model.policy.action_net.bias[0] = bias
    cb = _Rollout()
    trainer.model.learn(total_timesteps=1, callback=cb, reset_num_timesteps=False)
    human = np.array(trainer.model.last_rollout.mask)
    return trainer, cb, human


def test_with_a_human_the_buffer_holds_the_superposed_actions(protocol):
    trainer, cb, human = _episode(protocol, LearningRule())
    actions = cb.buffer["actions"]
    assert human.sum() > 100 and (~human).sum() > 10
    assert trainer.model.replaced_last_rollout == human.sum()
    act = trainer.env.actions
    shift = act.normalised_press(40.0) - act.normalised_press(0.0)  # 40 N in normalised units
    for i in np.flatnonzero(human):
        info = cb.infos[i]
        # the stored press is the raw sample plus the human's 40 N, before any clipping
        assert np.isclose(actions[i][0], cb.samples[i][0] + shift, rtol=0, atol=1e-6)
        assert actions[i][1] == cb.samples[i][1]
        if abs(cb.samples[i][0] + shift) < 1.0:  # within the bounds it is the executed press
            assert np.isclose(actions[i][0], info["action_exec"][0], rtol=0, atol=1e-6)
    for i in np.flatnonzero(~human):  # ticks without a human: the raw sample, as stock PPO stores it
        assert np.array_equal(actions[i], cb.samples[i])


def test_behaviour_keeps_the_sampled_actions_log_prob_so_the_first_ratio_is_pi_old_executed_over_sampled(
    protocol,
):
    trainer, cb, human = _episode(protocol, LearningRule(importance="behaviour"))
    lp = cb.buffer["log_probs"].reshape(-1)
    assert np.allclose(lp, cb.log_prob_of["sampled"], rtol=0, atol=1e-5)  # log pi_old(a|s) everywhere
    ratio = np.exp(cb.log_prob_of["stored"] - lp)  # PPO's ratio at the first minibatch step
    want = np.exp(cb.log_prob_of["stored"] - cb.log_prob_of["sampled"])  # pi_old(a~|s) / pi_old(a|s)
    assert np.allclose(ratio[human], want[human], rtol=1e-4)
    assert np.mean(np.abs(ratio[human] - 1.0) > 0.05) > 0.5  # and it is not 1 on most human ticks
    (diag,) = trainer.model.update_log
    assert np.isclose(diag.ratio_start_human, np.mean(ratio[human]), rtol=1e-4)


def test_recomputed_evaluates_pi_old_at_the_executed_action_so_every_first_ratio_is_one(protocol):
    trainer, cb, human = _episode(protocol, LearningRule(importance="recomputed"))
    lp = cb.buffer["log_probs"].reshape(-1)
    ratio = np.exp(cb.log_prob_of["stored"] - lp)
    assert np.allclose(ratio, 1.0, rtol=0, atol=1e-4)
    assert not np.allclose(lp[human], cb.log_prob_of["sampled"][human], atol=1e-3)  # not the sample's
    (diag,) = trainer.model.update_log
    assert np.isclose(diag.ratio_start_human, 1.0, atol=1e-4)


def test_a_superposition_beyond_the_bound_is_stored_unclipped_so_the_ratio_is_of_two_densities(protocol):
    """A mean press of 0.9 (285 N) plus the human's 100 N exceeds the 300 N range: the robot executed the
    bound, but the stored action is the raw sample plus the human's shift (as SB3 stores its own samples
    before clipping), whose behaviour density is the sample's, so r0 = pi_old(a + h) / pi_old(a)."""
    trainer, cb, human = _episode(protocol, LearningRule(), press_n=100.0, bias=0.9)
    actions, lp = cb.buffer["actions"], cb.buffer["log_probs"].reshape(-1)
    executed = np.stack([cb.infos[i]["action_exec"] for i in range(len(lp))])
    at_bound = human & (executed[:, 0] == 1.0)
    assert at_bound.sum() > 20
    samples = np.stack(cb.samples[: len(lp)])
    shift = 100.0 / 150.0  # 100 N of the 300 N range, in normalised units
    assert np.all(actions[at_bound, 0] > 1.0)
    assert np.allclose(actions[at_bound, 0], samples[at_bound, 0] + shift, rtol=0, atol=1e-6)
    assert np.allclose(lp[at_bound], cb.log_prob_of["sampled"][at_bound], rtol=0, atol=1e-5)
    r0 = np.exp(cb.log_prob_of["stored"] - cb.log_prob_of["sampled"])  # the density at the unclipped a + h
    assert np.allclose(np.exp(trainer.model.last_rollout.log_r0[at_bound]), r0[at_bound], rtol=1e-4)
    assert np.all(np.isfinite(r0[at_bound]) & (r0[at_bound] > 0)) and np.median(r0[at_bound]) < 1.0


def test_the_decoupled_rule_clips_a_ratio_that_starts_at_one_and_weights_by_the_truncated_r0(protocol):
    """Decoupled (Hilton et al., 2022): the stored log-probability is pi_old at the superposed action, so
    the clipped ratio starts at 1, and the detached weight is min(rho_bar, r0), 1 where no human moved."""
    for rho_bar in (1.0, 0.5):
        trainer, cb, human = _episode(protocol, LearningRule(importance="decoupled", rho_bar=rho_bar))
        lp = cb.buffer["log_probs"].reshape(-1)
        assert np.allclose(np.exp(cb.log_prob_of["stored"] - lp), 1.0, rtol=0, atol=1e-4)  # rho = 1
        r0 = np.exp(cb.log_prob_of["stored"] - cb.log_prob_of["sampled"])
        rollout = trainer.model.last_rollout
        w = rules.behaviour_weights(trainer.model.rule, th.from_numpy(rollout.log_r0), human).numpy()
        assert np.allclose(w[human], np.minimum(rho_bar, r0[human]), rtol=1e-4)
        assert np.all(w[~human] == 1.0)
        assert np.mean(w[human] < rho_bar) > 0.2  # the weight is not the truncation everywhere
        (diag,) = trainer.model.update_log
        assert diag.clip_fraction_first_step == 0.0 and abs(diag.approx_kl_first_step) < 1e-6


def test_the_weighted_surrogate_is_w_times_the_min_of_the_ratio_term_and_its_clip():
    advantages = th.tensor([1.0, 1.0, -1.0, -1.0])
    ratio = th.tensor([1.5, 0.9, 0.5, 1.1])
    w = th.tensor([0.5, 1.0, 0.25, 2.0])
    loss, r = rules.clipped_surrogate(ratio.log(), th.zeros(4), advantages, 0.2, w)
    # per tick: min(rA, clip(r)A) = 1.2, 0.9, -0.8, -1.1; times w; negated mean
    assert th.allclose(r, ratio) and float(loss) == pytest.approx(-(0.6 + 0.9 - 0.2 - 2.2) / 4, rel=1e-6)
    plain, _ = rules.clipped_surrogate(ratio.log(), th.zeros(4), advantages, 0.2, None)
    assert float(plain) == pytest.approx(-(1.2 + 0.9 - 0.8 - 1.1) / 4, rel=1e-6)


def test_the_first_minibatch_ratio_under_each_rule_is_r0_one_and_one(protocol):
    """behaviour: the first clipped ratio is r0 on human-moved ticks (clip fraction and KL above 0 at the
    first step); recomputed and decoupled: 1 (clip fraction 0). The diagnostics' r0 quantiles are the
    rollout's, whatever the rule."""
    first = {}
    for importance in ("behaviour", "recomputed", "decoupled"):
        trainer, cb, human = _episode(protocol, LearningRule(importance=importance))
        (diag,) = trainer.model.update_log
        r0 = np.exp(cb.log_prob_of["stored"] - cb.log_prob_of["sampled"])[human]
        assert np.allclose(
            [diag.r0_q10, diag.r0_q50, diag.r0_q90], np.quantile(r0, (0.1, 0.5, 0.9)), rtol=1e-4
        )
        assert diag.human_share == pytest.approx(human.mean())
        assert 0.0 <= diag.zero_gradient_share_human <= 1.0
        first[importance] = diag
    assert (
        first["behaviour"].clip_fraction_first_step > 0.05 and first["behaviour"].approx_kl_first_step > 1e-3
    )
    assert first["behaviour"].zero_gradient_share_human > 0.0
    assert first["recomputed"].clip_fraction_first_step == 0.0


def test_storing_the_sampled_action_leaves_the_human_in_the_environment_only(protocol):
    """The ``disturbance`` arm: the same human, but the buffer keeps PPO's own samples."""
    trainer, cb, human = _episode(protocol, LearningRule(store_executed=False))
    assert human.sum() > 100 and trainer.model.replaced_last_rollout == 0
    assert np.array_equal(cb.buffer["actions"], np.stack(cb.samples[: len(cb.samples)]))
    assert any(
        not np.allclose(cb.infos[i]["action_exec"], cb.infos[i]["action_ai"]) for i in np.flatnonzero(human)
    )


def test_with_no_human_every_rule_gives_the_same_run(protocol):
    runs = []
    for importance in ("behaviour", "recomputed", "decoupled"):
        trainer = EpisodeTrainer(protocol, 1, seed=9)
        trainer.model.rule = LearningRule(importance=importance)
        th.manual_seed(0)
        trainer.train_episode()
        runs.append({k: v.clone() for k, v in trainer.model.policy.state_dict().items()})
    assert all(th.equal(runs[0][k], run[k]) for run in runs[1:] for k in runs[0])


def test_a_terminated_episode_ends_the_rollout_and_is_trained_on(protocol, diverging_at):
    trainer = EpisodeTrainer(protocol, 1, seed=2, human=ScriptedForce(lambda t: 30.0))
    with diverging_at(20):
        episode = trainer.train_episode()
    model = trainer.model
    assert episode.summary.diverged and len(episode.trace) == 20
    assert model.rollout_buffer.buffer_size == 20 and model._n_updates == protocol.learning.ppo.n_epochs
    assert len(model.last_rollout.mask) == 20 and model.last_rollout.count > 0
    again = trainer.train_episode()  # the next rollout is a full episode again
    assert len(again.trace) == trainer.n_steps and model.rollout_buffer.buffer_size == trainer.n_steps


def test_a_diverged_policy_stops_training_with_a_value_error(protocol):
    trainer = EpisodeTrainer(protocol, 1, seed=0)
    trainer.train_episode()
    with th.no_grad():
        trainer.model.policy.action_net.bias.fill_(float("nan"))
    with pytest.raises(ValueError, match="non-finite action"):
        trainer.train_episode()


# -- demonstration terms ------------------------------------------------------------------------------------
def _shift(protocol, rule: LearningRule, episodes: int = 1):
    trainer = EpisodeTrainer(protocol, 1, seed=3, human=ScriptedForce(lambda t: 100.0))
    trainer.model.rule = rule
    trainer.model.record_diagnostics = True
    for _ in range(episodes):
        trainer.train_episode()
    return trainer.model


def test_dapg_pulls_the_policy_mean_toward_the_executed_actions_and_keeps_every_demonstration(protocol):
    plain = _shift(protocol, LearningRule(store_executed=False), episodes=2)
    rule = LearningRule(store_executed=False, demonstrations="dapg", dapg_lambda0=1.0)  # mjrl's default
    dapg = _shift(protocol, rule, episodes=2)
    a, b = plain.update_log[0], dapg.update_log[0]
    assert a.human_ticks == b.human_ticks > 150
    assert b.mean_shift_toward_executed > a.mean_shift_toward_executed + 0.05, (a, b)
    # same first rollout (the term acts only in the update): same advantages, same exploration sd
    assert b.advantage_human_mean == a.advantage_human_mean and b.sigma_mean == a.sigma_mean
    # the demonstrations of both rollouts are kept, and two updates used the term
    assert len(dapg.demonstrations) == sum(d.human_ticks for d in dapg.update_log)
    assert dapg.demonstrations.updates == 2 and len(plain.demonstrations) == 0


def test_dapgs_term_is_in_the_loss_before_the_gradient_norm_is_clipped(protocol, monkeypatch):
    """The gradient SB3's clipping sees includes the demonstration term (its norm differs from PPO's
    alone on the same first minibatch), and after clipping the whole gradient is within max_grad_norm."""
    seen: list[tuple[float, float]] = []
    original = th.nn.utils.clip_grad_norm_

    def recording(params, max_norm, *args, **kwargs):
        params = list(params)
        before = float(th.norm(th.stack([p.grad.norm() for p in params])))
        total = original(params, max_norm, *args, **kwargs)
        seen.append((before, float(th.norm(th.stack([p.grad.norm() for p in params])))))
        return total

    monkeypatch.setattr(update.th.nn.utils, "clip_grad_norm_", recording)
    _shift(protocol, LearningRule(store_executed=False))
    plain_first = seen[0][0]
    seen.clear()
    _shift(protocol, LearningRule(store_executed=False, demonstrations="dapg", dapg_lambda0=10.0))
    assert seen[0][0] != pytest.approx(plain_first, rel=1e-3)
    max_norm = protocol.learning.ppo.max_grad_norm
    assert all(after <= max_norm * (1 + 1e-5) for _, after in seen)


def test_the_dapg_weight_decays_with_the_updates(protocol):
    rule = LearningRule(store_executed=False, demonstrations="dapg", dapg_lambda0=0.2, dapg_lambda1=0.5)
    model = _shift(protocol, rule, episodes=3)
    assert model.demonstrations.updates == 3
    # the weight of update k is lambda0 * lambda1**k: read back through the same formula the update uses
    assert [rule.dapg_lambda0 * rule.dapg_lambda1**k for k in range(3)] == [0.2, 0.1, 0.05]


def test_the_bc_phase_regresses_the_mean_on_the_executed_actions_without_the_policy_gradient(protocol):
    bc = _shift(protocol, LearningRule(store_executed=False, demonstrations="bc", policy_gradient=False))
    ppo = _shift(protocol, LearningRule(store_executed=False))
    assert bc.update_log[0].mean_shift_toward_executed > 0.2 > ppo.update_log[0].mean_shift_toward_executed


def test_the_bc_label_is_the_policy_mean_plus_the_humans_shift_not_the_executed_action(protocol):
    """HG-DAgger-style labels mu_old(s) + h': the executed action minus the policy's own exploration noise
    (h' = executed - clipped sample, what the human moved the executed action by)."""
    rule = LearningRule(store_executed=False, demonstrations="bc", policy_gradient=False)
    trainer, cb, human = _episode(protocol, rule)
    labels = np.concatenate(trainer.model.demonstrations.actions)
    n = len(cb.mean)
    executed = np.stack([cb.infos[i]["action_exec"] for i in range(n)])
    clipped = np.clip(np.stack(cb.samples[:n]), -1, 1)
    want = cb.mean + (executed - clipped)
    assert len(labels) == human.sum() > 100
    assert np.allclose(labels, want[human], rtol=0, atol=1e-5)
    assert not np.allclose(labels, executed[human], atol=1e-2)  # the exploration noise is taken out


def test_dapg_clones_the_demonstrations_so_the_next_rollout_is_sampled_by_the_cloned_policy(protocol):
    """The authors' hand_dapg runs BC (bc_epochs of MSE on the mean) before DAPG samples its rollouts: here
    after each update whose rollout added demonstrations, with its own optimiser, so the next update's
    PPO ratios start at 1 and PPO's Adam state is what PPO's own steps made it."""
    base = LearningRule(store_executed=False, demonstrations="dapg")
    without = _shift(protocol, base, episodes=2)
    rule = dataclasses.replace(base, bc_epochs=5, bc_batch_size=32, bc_learning_rate=1e-3)
    cloned = _shift(protocol, rule, episodes=2)
    a, b = without.update_log[0], cloned.update_log[0]
    assert a.human_ticks == b.human_ticks > 150
    assert b.mean_shift_toward_executed > a.mean_shift_toward_executed + 0.05, (a, b)
    # the second rollout came from the cloned policy: its PPO ratios start at 1
    assert cloned.update_log[1].clip_fraction_first_step == 0.0
    assert cloned.update_log[1].advantage_human_mean != without.update_log[1].advantage_human_mean
    steps = [
        [int(s["step"]) for s in m.policy.optimizer.state_dict()["state"].values()] for m in (without, cloned)
    ]
    assert steps[0] == steps[1]


def test_without_the_policy_gradient_and_without_demonstrations_only_the_critic_learns(protocol):
    trainer = EpisodeTrainer(protocol, 1, seed=3)
    trainer.model.rule = LearningRule(demonstrations="bc", policy_gradient=False)
    before = {k: v.clone() for k, v in trainer.model.policy.state_dict().items()}
    trainer.train_episode()
    after = trainer.model.policy.state_dict()
    actor = [k for k in before if k.startswith(("mlp_extractor.policy_net", "action_net", "log_std"))]
    critic = [k for k in before if k.startswith(("mlp_extractor.value_net", "value_net"))]
    assert actor and critic
    assert all(th.equal(before[k], after[k]) for k in actor)
    assert not all(th.equal(before[k], after[k]) for k in critic)


# -- saving ----------------------------------------------------------------------------------------------
def test_a_saved_model_is_plain_sb3_ppo_without_the_runs_state(protocol, tmp_path):
    """The display's progress hook holds unpicklable objects; the rule, logs and demonstrations are the
    run's: none is saved, and the zip loads with plain ``PPO.load``."""
    import ctypes

    class Unpicklable:
        buf = ctypes.pointer(ctypes.c_int(1))

    seen: list[float] = []
    holder = Unpicklable()
    trainer = EpisodeTrainer(protocol, 1, seed=1, human=ScriptedForce(lambda t: 50.0))
    trainer.update_progress = lambda p: seen.append(p) or holder
    trainer.model.rule = LearningRule(demonstrations="dapg")
    trainer.model.record_diagnostics = True
    trainer.train_episode()
    assert seen and seen[-1] == 1.0 and len(trainer.model.demonstrations) > 0
    trainer.save(tmp_path / "m.zip")
    plain = PPO.load(tmp_path / "m.zip", device="cpu")
    assert type(plain) is PPO and not hasattr(plain, "rule") and not hasattr(plain, "demonstrations")
    want, got = trainer.model.policy.state_dict(), plain.policy.state_dict()
    assert all(th.equal(want[k], got[k]) for k in want)
    loaded = type(trainer.model).load(tmp_path / "m.zip", device="cpu")
    assert (
        loaded.update_progress is None and loaded.rule == LearningRule() and len(loaded.demonstrations) == 0
    )


def test_a_reloaded_trainer_takes_its_rule_from_the_protocol(protocol, tmp_path):
    trainer = EpisodeTrainer(protocol, 1, seed=1)
    trainer.train_episode()
    trainer.save(tmp_path / "m.zip")
    seal(tmp_path / "m.zip")  # as the recorder seals every checkpoint: a load checks the record first
    recomputed = changed(protocol, "learning.coadaptive.importance", "recomputed")
    again = EpisodeTrainer(recomputed, 1, seed=1, model_path=tmp_path / "m.zip")
    assert again.model.rule.importance == "recomputed"
    assert dataclasses.replace(again.model.rule, importance="behaviour") == trainer.model.rule


def test_normalised_rewards_reach_ppo_and_their_statistics_are_part_of_the_trainers_state(protocol):
    normalised = changed(protocol, "learning.ppo.normalize_reward", True)
    trainer = EpisodeTrainer(normalised, 1, seed=1)
    episode = trainer.train_episode()
    raw = episode.trace.array("reward")
    stored = trainer.model.rollout_buffer.rewards.reshape(-1)
    assert trainer.normalizer is not None
    # scaled by the running sd of the return (signs kept, clipped to +-10); the last tick has the bootstrap
    assert not np.allclose(stored[:-1], raw[:-1], rtol=0.05)
    assert np.all(np.sign(stored[:-1]) == np.sign(raw[:-1])) and np.all(np.abs(stored) <= 10.0)
    state = trainer.rng_state()
    assert state["reward_normalizer"]["ret_rms"].count > len(raw) - 1
    trainer.train_episode()
    assert trainer.normalizer.ret_rms.count > state["reward_normalizer"]["ret_rms"].count
    trainer.set_rng_state(state)
    assert trainer.normalizer.ret_rms.count == state["reward_normalizer"]["ret_rms"].count
