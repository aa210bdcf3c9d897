"""The shipped protocol is in the paper's regime (docs/regime.md): the untrained robot cannot make contact
alone, the paper's converged Task-1 actions succeed, and the human's full press makes the first contact."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.learning.trace import EpisodeTrace
from coadapt_study.ppo.training import EpisodeTrainer

#: The paper's converged Task-1 actions (section III, Fig. 5): (k_z, press N). Both succeeded.
PAPER_TASK1 = {"ppo_only": (62.04, 182.98), "human_guided": (103.10, 262.67)}
UNTRAINED = (100.0, 150.0)  # the policy's initial mean: the middle of both action ranges
HUMAN_MAX_N = 100.0


def _held(protocol, task: int, k_z: float, press_n: float, human_n: float = 0.0):
    """One episode with the action held constant; the trace and the peak |tau| / limit of each tick."""
    env = CoAdaptEnv(task, protocol, ScriptedForce(lambda t: human_n) if human_n else None)
    a = np.zeros(env.actions.dim)
    a[0] = env.actions.normalised_press(press_n)
    rng = protocol.learning.actions.stiffness_z
    a[1] = 2.0 * (k_z - rng.low) / (rng.high - rng.low) - 1.0
    limits = np.array(protocol.robot.torque_limits_nm)
    env.reset(seed=0)
    trace, torque_use, done = EpisodeTrace(), [], False
    while not done:
        *_, term, trunc, info = env.step(a)
        trace.add(info)
        torque_use.append(float(np.max(np.abs(env.loop.controller.tau) / limits)))
        done = term or trunc
    return trace, np.array(torque_use), env.episode_steps


def _last_second(trace: EpisodeTrace, name: str, steps: int, rate_hz: float) -> np.ndarray:
    return trace.array(name)[steps - int(rate_hz) :]


@pytest.mark.parametrize("task", [1, 2, 3])
def test_the_untrained_mean_action_makes_no_contact(protocol, task):
    trace, _, steps = _held(protocol, task, *UNTRAINED)
    rate = protocol.learning.agent_rate_hz
    # the tip starts touching; the z spring lifts it off within the first second and it never comes back
    assert not np.any(trace.array("contact")[int(rate) :]), task
    assert np.all(_last_second(trace, "f_meas_n", steps, rate) < 0.5)


def test_the_untrained_policy_itself_makes_no_contact_in_its_test_episode(protocol):
    result = EpisodeTrainer(protocol, 1, seed=0).test()
    rate = protocol.learning.agent_rate_hz
    assert not np.any(result.trace.array("contact")[int(rate) :])
    assert result.ratio > 0.9


@pytest.mark.parametrize("name", sorted(PAPER_TASK1))
def test_each_of_the_papers_task1_actions_held_constant_succeeds(protocol, name):
    trace, torque_use, steps = _held(protocol, 1, *PAPER_TASK1[name])
    thr = protocol.learning.evaluation.success_threshold
    assert trace.summary().force_mae_ratio <= thr, (name, trace.summary().force_mae_ratio)
    # the Panda's torque limits hold at the reference: no tick saturates, some margin left
    assert trace.summary().saturated_ticks == 0
    assert np.max(torque_use[steps // 2 :]) < 1.0


def test_the_papers_two_task1_actions_give_the_same_contact_force(protocol):
    rate = protocol.learning.agent_rate_hz
    f = {}
    for name, pair in PAPER_TASK1.items():
        trace, _, steps = _held(protocol, 1, *pair)
        f[name] = float(np.mean(_last_second(trace, "f_meas_n", steps, rate)))
    ref = protocol.tasks.get(1).reference_force_n
    assert abs(f["ppo_only"] - f["human_guided"]) < 0.03 * ref, f
    assert all(abs(v - ref) < 0.03 * ref for v in f.values()), f


def test_the_untrained_mean_plus_the_full_human_press_reaches_toward_the_band(protocol):
    trace, torque_use, steps = _held(protocol, 1, *UNTRAINED, human_n=HUMAN_MAX_N)
    assert np.max(torque_use) < 1.0
    rate = protocol.learning.agent_rate_hz
    ref = protocol.tasks.get(1).reference_force_n
    assert np.all(_last_second(trace, "contact", steps, rate))
    f_last = float(np.mean(_last_second(trace, "f_meas_n", steps, rate)))
    assert 0.8 * ref <= f_last <= ref, f_last
    assert trace.summary().saturated_ticks == 0


def test_the_human_alone_makes_no_contact(protocol):
    trace, _, steps = _held(protocol, 1, UNTRAINED[0], 0.0, human_n=HUMAN_MAX_N)
    rate = protocol.learning.agent_rate_hz
    assert not np.any(_last_second(trace, "contact", steps, rate))
