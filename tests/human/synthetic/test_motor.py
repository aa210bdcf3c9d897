"""Motor: the slew limit, the drift that outlives an episode, the noise, the clipping; the reaction delay."""

from __future__ import annotations

import numpy as np
import pytest

from coadapt_study.human.synthetic import SyntheticParticipant
from coadapt_study.human.synthetic.motor import Motor
from tests.human.synthetic.conftest import TICK_S, with_section


def _quiet(params):
    return with_section(params, "motor", noise_sd_n=0.0, drift_sd_n=0.0)


def test_the_intention_moves_at_most_the_slew_limit_per_tick_then_holds(attentive):
    params = _quiet(attentive)
    motor = Motor(params.motor, TICK_S, 100.0, np.random.default_rng(0))
    slew = params.motor.slew_limit_n_per_s * TICK_S  # 5 N per tick
    forces = [motor.press(22.0) for _ in range(7)]
    assert forces == pytest.approx([slew, 2 * slew, 3 * slew, 4 * slew, 22.0, 22.0, 22.0])
    assert motor.press(20.0) == 20.0  # a change within one tick's slew is made at once


def test_forces_stay_within_zero_and_full_scale_whatever_the_noise(attentive):
    params = with_section(attentive, "motor", noise_sd_n=40.0)
    motor = Motor(params.motor, TICK_S, 100.0, np.random.default_rng(1))
    forces = [motor.press(t) for t in [0.0] * 50 + [100.0] * 80]
    assert min(forces) == 0.0 and max(forces) == 100.0


def test_the_drift_carries_over_a_release_and_the_stick_starts_from_rest(attentive):
    params = with_section(attentive, "motor", noise_sd_n=0.0)
    motor = Motor(params.motor, TICK_S, 100.0, np.random.default_rng(2))
    for _ in range(30):
        motor.press(40.0)
    drift = motor.drift_n
    motor.release()
    assert motor.u == 0.0 and motor.drift_n == drift


def test_the_drift_keeps_its_stationary_sd(attentive):
    params = with_section(attentive, "motor", noise_sd_n=0.0, drift_sd_n=2.0, drift_tau_s=0.2)
    motor = Motor(params.motor, TICK_S, 1000.0, np.random.default_rng(3))
    drifts = []
    for _ in range(40_000):
        motor.press(500.0)
        drifts.append(motor.drift_n)
    assert np.std(drifts) == pytest.approx(2.0, rel=0.1)


def test_the_same_stream_gives_the_same_forces(attentive):
    a, b = (Motor(attentive.motor, TICK_S, 100.0, np.random.default_rng(4)) for _ in range(2))
    assert [a.press(30.0) for _ in range(50)] == [b.press(30.0) for _ in range(50)]


@pytest.mark.parametrize("seed", range(5))
def test_each_participant_reacts_within_its_personas_delay_range(attentive, seed):
    p = SyntheticParticipant(attentive, TICK_S, seed=seed)
    d = attentive.reaction_delay_s
    assert d.low_s <= p.reaction_delay_s <= d.high_s
    assert p.delay_ticks == round(p.reaction_delay_s / TICK_S)
