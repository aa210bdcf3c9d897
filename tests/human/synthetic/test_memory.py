"""Memory across episodes: the prior guess, the start input, learning from an episode, the beliefs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coadapt_study.human.synthetic.episode import EpisodeOutcome
from coadapt_study.human.synthetic.memory import Beliefs, TaskMemories, TaskMemory, clip, learn, start_input

OUTCOME = EpisodeOutcome(
    ticks=200, felt_ticks=150, start_n=30.0, best_n=40.0, let_go=False, holding_feel=0.6, regained_n=None,
    lost_contact=False, robot_n=None, late_rumble=0.5, dominance=0.4, own_input_n=38.0, end_rumble=0.55,
    end_input_n=39.0, end_dominance=0.45, end_contact=(True,) * 40,
)  # fmt: skip
NOTHING_FELT = dataclasses.replace(OUTCOME, felt_ticks=0, best_n=None)


def test_a_tasks_memory_is_made_once_with_a_prior_guess_from_the_strategy_stream(attentive):
    lc = attentive.learning
    memories = TaskMemories(lc, 100.0, np.random.default_rng(7))
    assert memories.get(1) is None
    mem = memories.recall(1)
    assert memories.recall(1) is mem and memories.get(1) is mem
    assert mem.guess_n == clip(
        float(np.random.default_rng(7).normal(lc.prior_guess_mean_n, lc.prior_guess_sd_n)), 100.0
    )
    assert memories.recall(2) is not mem  # per task


def test_it_starts_from_its_remembered_input_else_its_guess(attentive):
    h = attentive.handover
    assert start_input(TaskMemory(guess_n=25.0), h) == 25.0
    assert start_input(TaskMemory(guess_n=25.0, remembered_n=35.0), h) == 35.0


def test_it_hands_over_only_from_the_handover_episode_after_an_episode_it_saw_succeed(attentive):
    h = attentive.handover
    late = TaskMemory(guess_n=25.0, remembered_n=40.0, episodes=h.from_episode - 1, perceived_success=True)
    assert start_input(late, h) == pytest.approx(40.0 * (1.0 - h.fade_fraction))
    assert start_input(dataclasses.replace(late, perceived_success=False), h) == 40.0
    assert start_input(dataclasses.replace(late, episodes=h.from_episode - 2), h) == 40.0


def test_it_never_starts_below_the_press_that_brought_a_lost_contact_back(attentive):
    mem = TaskMemory(guess_n=10.0, contact_n=42.0)
    assert start_input(mem, attentive.handover) == 42.0


def test_a_felt_rumble_is_remembered_exponentially(attentive):
    lc = attentive.learning
    mem, beliefs = TaskMemory(guess_n=25.0), Beliefs(expectation=0.2)
    learn(mem, beliefs, OUTCOME, lc, np.random.default_rng(0), 100.0)
    assert (mem.remembered_n, mem.target_feel, mem.felt, mem.peak_input_n) == (40.0, 0.6, True, 40.0)
    assert beliefs.expectation == 1.0
    learn(
        mem,
        beliefs,
        dataclasses.replace(OUTCOME, best_n=30.0, holding_feel=0.8),
        lc,
        np.random.default_rng(0),
        100.0,
    )
    w = lc.memory_weight
    assert mem.remembered_n == pytest.approx((1 - w) * 40.0 + w * 30.0)
    assert mem.target_feel == pytest.approx((1 - w) * 0.6 + w * 0.8)
    assert mem.peak_input_n == 40.0  # the largest best input of the task
    assert (mem.episodes, mem.episode_ticks, mem.dominance) == (2, 200, 0.4)


def test_after_a_successful_let_go_the_input_that_works_is_none(attentive):
    mem = TaskMemory(guess_n=25.0)
    learn(
        mem,
        Beliefs(1.0),
        dataclasses.replace(OUTCOME, let_go=True),
        attentive.learning,
        np.random.default_rng(0),
        100.0,
    )
    assert mem.remembered_n == 0.0 and mem.peak_input_n == 40.0


def test_without_a_rumble_the_guess_wanders_and_a_belief_never_confirmed_fades(attentive):
    lc = attentive.learning
    mem, beliefs = TaskMemory(guess_n=25.0), Beliefs(expectation=1.0)
    learn(mem, beliefs, NOTHING_FELT, lc, np.random.default_rng(3), 100.0)
    assert mem.guess_n == pytest.approx(25.0 + float(np.random.default_rng(3).normal(0.0, lc.explore_sd_n)))
    assert beliefs.expectation == pytest.approx(lc.expectation_decay)
    assert mem.remembered_n is None and not mem.felt
    knows = Beliefs(expectation=1.0, felt_ever=True)
    learn(TaskMemory(guess_n=25.0), knows, NOTHING_FELT, lc, np.random.default_rng(3), 100.0)
    assert knows.expectation == 1.0  # it knows the rumble exists


def test_it_eases_off_by_the_robots_noticeable_gain_read_off_the_gauge(attentive):
    lc = attentive.learning
    mem = TaskMemory(guess_n=30.0, remembered_n=40.0, robot_estimate_n=20.0)
    gain = 20.0 * (1.0 + 2 * lc.robot_gain_jnd)
    outcome = dataclasses.replace(NOTHING_FELT, robot_n=gain)
    rng = np.random.default_rng(5)
    walk = float(np.random.default_rng(5).normal(0.0, lc.explore_sd_n))
    learn(mem, Beliefs(1.0, felt_ever=True), outcome, lc, rng, 100.0)
    eased = lc.easing_gain * (gain - 20.0)
    assert mem.remembered_n == pytest.approx(40.0 - eased)
    assert mem.guess_n == pytest.approx(30.0 + walk - eased)
    assert (mem.robot_estimate_n, mem.robot_trend_n) == (gain, pytest.approx(gain - 20.0))


def test_an_unnoticeable_robot_gain_changes_nothing_it_does(attentive):
    lc = attentive.learning
    mem = TaskMemory(guess_n=30.0, remembered_n=40.0, robot_estimate_n=20.0)
    outcome = dataclasses.replace(OUTCOME, robot_n=20.0 * (1.0 + 0.5 * lc.robot_gain_jnd), best_n=40.0)
    learn(mem, Beliefs(1.0), outcome, lc, np.random.default_rng(0), 100.0)
    assert mem.remembered_n == pytest.approx(40.0)


def test_the_contact_floor_is_the_press_that_brought_the_contact_back_and_a_let_go_clears_it(attentive):
    lc = attentive.learning
    mem = TaskMemory(guess_n=30.0)
    learn(
        mem,
        Beliefs(1.0),
        dataclasses.replace(OUTCOME, regained_n=44.0, lost_contact=True),
        lc,
        np.random.default_rng(0),
        100.0,
    )
    assert mem.contact_n == 44.0
    learn(mem, Beliefs(1.0), dataclasses.replace(OUTCOME, let_go=True), lc, np.random.default_rng(0), 100.0)
    assert mem.contact_n is None


def test_the_training_demonstration_makes_it_know_the_rumble():
    beliefs = Beliefs(expectation=0.1)
    beliefs.felt_outside()
    assert beliefs == Beliefs(expectation=1.0, felt_ever=True)
