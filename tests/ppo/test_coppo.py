"""Co-adaptive PPO: stock PPO without a human; the executed (superposed) action with one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.ppo import training
from coadapt_study.ppo.coppo import CoAdaptivePPO, _shrink
from coadapt_study.ppo.training import EpisodeTrainer, make_model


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


# -- the callback against the pre-refactor implementation ---------------------------------------------------


class _PreRefactorCoAdaptivePPO(CoAdaptivePPO):
    """PRE-REFACTOR REFERENCE, tests only: ``CoAdaptivePPO.collect_rollouts`` as it was before the
    co-adaptive substitution moved into :class:`coadapt_study.ppo.coppo.CoAdaptiveRollout` (SB3
    2.9's method copied, the substitution done per step). Frozen: do not edit, it is the reference the
    callback must reproduce."""

    def _init_callback(self, callback, progress_bar: bool = False) -> BaseCallback:
        return PPO._init_callback(self, callback, progress_bar)  # no CoAdaptiveRollout around it

    def _executed(self, infos: list[dict], clipped: np.ndarray) -> np.ndarray | None:
        """Rows where the executed action differs from the clipped sampled one, else None."""
        rows = None
        for i, info in enumerate(infos):
            ex = info.get("action_exec")
            if ex is None or float(info.get("f_human_n", 0.0)) == 0.0:
                continue
            if not np.array_equal(ex, clipped[i]):
                if rows is None:
                    rows = np.full(len(infos), False)
                rows[i] = True
        return rows

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """SB3's rollout collection with the executed-action substitution (marked below)."""
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.buffer_size = n_rollout_steps  # a short (terminated) rollout shrank it last time
        rollout_buffer.reset()
        if self.use_sde:
            self.policy.reset_noise(env.num_envs)
        callback.on_rollout_start()
        self.replaced_last_rollout = 0
        self._human_rows: list[bool] = []  # per rollout step: a human force was added
        self._executed_actions: list[np.ndarray] = []  # per rollout step: the executed action

        while n_steps < n_rollout_steps:
            if self.use_sde and self.sde_sample_freq > 0 and n_steps % self.sde_sample_freq == 0:
                self.policy.reset_noise(env.num_envs)

            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                actions, values, log_probs = self.policy(obs_tensor)
            actions = actions.cpu().numpy()
            sampled_actions = actions  # the raw policy sample, kept for the recorder (callback locals)
            clipped_actions = actions
            if isinstance(self.action_space, spaces.Box):
                if self.policy.squash_output:
                    clipped_actions = self.policy.unscale_action(clipped_actions)
                else:
                    clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)

            new_obs, rewards, dones, infos = env.step(clipped_actions)
            self.num_timesteps += env.num_envs

            # --- co-adaptation: store the executed action and its log-probability -------------------
            rows = self._executed(infos, np.asarray(clipped_actions))
            self._human_rows.append(rows is not None and bool(rows[0]))
            self._executed_actions.append(
                np.asarray(infos[0].get("action_exec", clipped_actions[0]), dtype=np.float32)
            )
            if rows is not None and self.store_executed:
                actions = np.array(actions, copy=True)
                for i in np.flatnonzero(rows):
                    actions[i] = np.asarray(infos[i]["action_exec"], dtype=actions.dtype)
                with th.no_grad():
                    _, exec_log_probs, _ = self.policy.evaluate_actions(
                        obs_tensor, th.as_tensor(actions, device=self.device)
                    )
                mask = th.as_tensor(rows, device=self.device)
                log_probs = th.where(mask, exec_log_probs, log_probs)
                self.replaced_last_rollout += int(rows.sum())
            # ----------------------------------------------------------------------------------------

            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            n_steps += 1

            for idx, done in enumerate(dones):
                if (
                    done
                    and infos[idx].get("terminal_observation") is not None
                    and infos[idx].get("TimeLimit.truncated", False)
                ):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with th.no_grad():
                        terminal_value = self.policy.predict_values(terminal_obs)[0]  # type: ignore[arg-type]
                    rewards[idx] += self.gamma * terminal_value

            rollout_buffer.add(
                self._last_obs,  # type: ignore[arg-type]
                actions,
                rewards,
                self._last_episode_starts,  # type: ignore[arg-type]
                values,
                log_probs,
            )
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones
            if dones.any() and n_steps < n_rollout_steps:
                # one rollout is one episode: a terminated episode (the simulation diverged) ends it early
                _shrink(rollout_buffer, n_steps)
                break

        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))  # type: ignore[arg-type]
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True  # fmt: skip


_BUFFER = (
    "observations",
    "actions",
    "rewards",
    "episode_starts",
    "values",
    "log_probs",
    "returns",
    "advantages",
)


class _BufferAtRolloutEnd(BaseCallback):
    """Copies of the rollout buffer's arrays when the rollout ends (before the update reads it)."""

    def __init__(self, out: list[dict[str, np.ndarray]]) -> None:
        super().__init__()
        self.out = out

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buf = self.model.rollout_buffer
        self.out.append({k: getattr(buf, k).copy() for k in _BUFFER} | {"size": buf.buffer_size})


def _run(protocol, monkeypatch, cls, seed, human, episodes, configure=None):
    """Train ``episodes`` episodes with ``cls`` as the model class; buffers at each rollout end, state."""
    with monkeypatch.context() as m:
        m.setattr(training, "CoAdaptivePPO", cls)
        trainer = EpisodeTrainer(protocol, 1, seed=seed, human=human)
    assert type(trainer.model) is cls
    if configure is not None:
        configure(trainer.model)
    buffers: list[dict[str, np.ndarray]] = []
    rows, replaced = [], []
    for _ in range(episodes):
        trainer.model.learn(1, callback=_BufferAtRolloutEnd(buffers), reset_num_timesteps=False)
        rows.append(list(trainer.model._human_rows))
        replaced.append(trainer.model.replaced_last_rollout)
    params = {k: v.clone() for k, v in trainer.model.policy.state_dict().items()}
    diags = list(trainer.model.update_log)
    return buffers, params, rows, replaced, diags


def _assert_same_runs(a, b):
    """Exactly equal, no tolerance: the callback evaluates the human-moved ticks one at a time on
    (1, dim) tensors, as the reference did during the rollout (a batched ``evaluate_actions`` moved
    some log-probabilities by up to 8 float32 ulps; that is why the callback does not batch)."""
    buf_a, par_a, rows_a, rep_a, diag_a = a
    buf_b, par_b, rows_b, rep_b, diag_b = b
    assert len(buf_a) == len(buf_b)
    for x, y in zip(buf_a, buf_b, strict=True):
        assert x["size"] == y["size"]
        for k in _BUFFER:
            assert x[k].shape == y[k].shape, k
            assert np.array_equal(x[k], y[k]), k
    assert rows_a == rows_b and rep_a == rep_b
    assert par_a.keys() == par_b.keys()
    for k in par_a:
        assert th.equal(par_a[k], par_b[k]), k
    assert len(diag_a) == len(diag_b)
    for p, q in zip(diag_a, diag_b, strict=True):  # exactly equal (NaN where no tick of a kind)
        assert np.array_equal(
            np.array(dataclasses.astuple(p)), np.array(dataclasses.astuple(q)), equal_nan=True
        )


def _step_human():
    return ScriptedForce(lambda t: 40.0 if t > 0.5 else 0.0)


@pytest.mark.parametrize(
    "configure",
    [
        None,
        lambda m: setattr(m, "record_diagnostics", True),
        lambda m: (setattr(m, "store_executed", False), setattr(m, "record_diagnostics", True)),
        lambda m: (setattr(m, "demo_weight", (0.1, 0.95)), setattr(m, "record_diagnostics", True)),
    ],
    ids=["coadaptive", "diagnostics", "disturbance", "dapg"],
)
def test_the_callback_fills_the_same_buffers_as_the_pre_refactor_rollout(protocol, monkeypatch, configure):
    ref = _run(protocol, monkeypatch, _PreRefactorCoAdaptivePPO, 5, _step_human(), 2, configure)
    new = _run(protocol, monkeypatch, CoAdaptivePPO, 5, _step_human(), 2, configure)
    assert sum(ref[2][0]) > 100  # the human really moved the action on most ticks
    if configure is None:
        assert ref[3][0] == sum(ref[2][0]) > 100
    _assert_same_runs(new, ref)


def test_a_terminated_episode_ends_the_rollout_and_is_trained_on_as_before(
    protocol, monkeypatch, diverging_at
):
    """The simulation diverges at agent tick 20 of the first episode: the rollout ends there, the
    20-step rollout is updated on, and the next episode starts fresh (a full rollout)."""

    def run(cls):
        with diverging_at(20):
            return _run(protocol, monkeypatch, cls, 4, _step_human(), 2)

    ref, new = run(_PreRefactorCoAdaptivePPO), run(CoAdaptivePPO)
    assert [b["size"] for b in ref[0]] == [20, 200]
    assert ref[0][0]["episode_starts"][0, 0] == 1.0 and ref[0][1]["episode_starts"][0, 0] == 1.0
    _assert_same_runs(new, ref)


def test_a_diverged_policy_still_stops_training_with_the_distribution_checks_off(protocol):
    trainer = EpisodeTrainer(protocol, 1, seed=0)
    checks = th.distributions.Distribution._validate_args
    trainer.train_episode()
    assert th.distributions.Distribution._validate_args == checks  # restored after the rollout and update
    with th.no_grad():
        trainer.model.policy.action_net.bias.fill_(float("nan"))
    with pytest.raises(ValueError, match="non-finite action"):
        trainer.train_episode()
    assert th.distributions.Distribution._validate_args == checks


@pytest.mark.parametrize("task", [1, 3])
def test_the_trainers_vec_env_and_policy_train_exactly_as_stock_ppo_on_dummyvecenv(protocol, task):
    """EpisodeVecEnv (no deep copy of the infos) + RolloutPolicy (lean forward) + the multi-tensor
    optimiser step, over two episodes, against stock PPO on SB3's DummyVecEnv."""
    names = ("observations", "actions", "log_probs", "values", "rewards", "advantages")

    def train(model) -> list[dict]:  # one model at a time: both draw from torch's global random stream
        buffers = []
        for _ in range(2):
            model.learn(total_timesteps=1, reset_num_timesteps=False)
            buffers.append({n: getattr(model.rollout_buffer, n).copy() for n in names})
        return buffers

    env_a = CoAdaptEnv(task, protocol)
    co = make_model(training.EpisodeVecEnv([lambda: env_a]), protocol, env_a.episode_steps, seed=4)
    kwargs = _ppo_kwargs(co)
    got = train(co)
    env_b = CoAdaptEnv(task, protocol)
    stock = PPO("MlpPolicy", DummyVecEnv([lambda: env_b]), seed=4, **kwargs)
    assert type(stock.policy).forward is not type(co.policy).forward
    want = train(stock)
    for g, w in zip(got, want, strict=True):
        for n in names:
            assert np.array_equal(g[n], w[n]), n
    pa, pb = co.policy.state_dict(), stock.policy.state_dict()
    for k in pa:
        assert th.equal(pa[k], pb[k]), k
    assert all(g["foreach"] for g in co.policy.optimizer.param_groups)
    assert not any(g["foreach"] for g in stock.policy.optimizer.param_groups)
