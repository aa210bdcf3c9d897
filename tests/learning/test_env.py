"""CoAdaptEnv: gymnasium/SB3 compliance, layout, reproducibility, the human seam."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import coadapt_study  # noqa: F401  (registers the envs)
from coadapt_study.learning.env import INFO_KEYS, CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.learning.reward import RewardTerms


@pytest.mark.parametrize("task", [1, 2, 3])
def test_registered_envs_pass_both_env_checkers(task):
    env = gym.make(f"coadapt/Task{task}-v0")
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    assert env.unwrapped.action_space.shape == ((6,) if task == 3 else (2,))
    assert env.unwrapped.observation_space.shape == ((37,) if task == 3 else (33,))
    env.close()


def test_rates_and_episode_length_come_from_the_protocol(protocol):
    env = CoAdaptEnv(1, protocol)
    assert env.substeps == round(1.0 / (protocol.learning.agent_rate_hz * protocol.scene.timestep_s)) == 20
    assert env.episode_steps == round(protocol.tasks.task1.duration_s * protocol.learning.agent_rate_hz)
    env.reset(seed=0)
    steps, truncated, terminated = 0, False, False
    while not truncated:
        _, _, terminated, truncated, info = env.step(np.zeros(2))
        steps += 1
        assert not terminated
    assert steps == env.episode_steps
    assert info["t_s"] == pytest.approx(protocol.tasks.task1.duration_s)


def test_seeded_resets_are_reproducible_bit_for_bit(protocol):
    noisy = protocol.model_copy(
        update={"learning": protocol.learning.model_copy(update={"reset_noise_m": 0.005})}
    )
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(60, 2))

    def rollout(seed):
        env = CoAdaptEnv(1, noisy)
        obs = [env.reset(seed=seed)[0]]
        for a in actions:
            obs.append(env.step(a)[0])
        return np.array(obs)

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)  # the seed matters (start jitter)


def test_info_carries_every_documented_key(protocol):
    env = CoAdaptEnv(2, protocol)
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.zeros(2))
    assert set(INFO_KEYS) <= set(info)
    terms = RewardTerms(*(info[k] for k in RewardTerms._fields))
    assert reward == pytest.approx(terms.total)


def _no_lag(protocol):
    return protocol.model_copy(
        update={"learning": protocol.learning.model_copy(update={"command_filter_s": 0.0})}
    )


def test_human_force_enters_z_only_with_a_unit_delay(protocol):
    human = ScriptedForce(lambda t: 20.0 if t >= 0.2 else 0.0)  # t = time the next tick starts
    env = CoAdaptEnv(1, _no_lag(protocol), human=human)
    env.reset(seed=0)
    forces = []
    for _ in range(20):
        *_, info = env.step(np.array([-0.5, 0.0]))
        forces.append(info["f_human_n"])
        assert info["f_press_n"] == pytest.approx(info["f_ai_n"] + info["f_human_n"])
        assert info["f_ai_x_n"] == 0.0 and info["f_ai_y_n"] == 0.0
    # ticks start at 0, 0.02, ...; the value read after the tick ending at t=0.2 is applied from tick 10 on
    assert forces[:10] == [0.0] * 10 and forces[10:] == [20.0] * 10


def test_superposed_press_is_clipped_and_stored_alike(protocol):
    env = CoAdaptEnv(1, _no_lag(protocol), human=ScriptedForce(lambda t: 100.0))
    env.reset(seed=0)
    env.step(np.array([0.9, 0.0]))  # the human's 100 N arrives from the next tick
    *_, info = env.step(np.array([0.9, 0.0]))  # AI 285 N + human 100 N > 300 N
    hi = protocol.learning.actions.press_force_n.high
    assert info["f_press_n"] == hi
    assert info["action_exec"][0] == 1.0
    assert info["f_human_n"] == pytest.approx(hi - info["f_ai_n"])
    assert info["f_cmd_z_n"] < 0  # pressing down (+z up)


def test_without_a_human_the_executed_action_is_the_clipped_ai_action(protocol):
    env = CoAdaptEnv(3, _no_lag(protocol))
    env.reset(seed=0)
    a = np.array([1.7, -0.3, 0.2, -2.0, 0.5, 0.0])
    *_, info = env.step(a)
    assert np.array_equal(info["action_exec"], np.clip(a, -1, 1))
    assert info["f_human_n"] == 0.0
    lat = protocol.learning.actions.lateral_force_n
    assert info["f_ai_x_n"] == lat.high and info["stiffness_x"] == protocol.learning.actions.stiffness_xy.low


def test_the_command_lag_is_first_order_with_the_protocol_time_constant(protocol):
    env = CoAdaptEnv(1, protocol)
    tau = protocol.learning.command_filter_s
    env.reset(seed=0)
    lo = env.actions.normalised_press(0.0)
    *_, first = env.step(np.array([lo, 0.0]))
    assert first["f_press_n"] == 0.0  # the first tick applies the command as it is
    presses = [env.step(np.array([1.0, 0.0]))[-1]["f_press_n"] for _ in range(10)]
    alpha = 1.0 - np.exp(-env.tick_s / tau)
    expected = [300.0 * (1.0 - (1.0 - alpha) ** (k + 1)) for k in range(10)]
    assert np.allclose(presses, expected)
