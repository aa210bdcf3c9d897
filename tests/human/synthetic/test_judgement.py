"""The end-early judgement: the rumble rule, the gauge rule, the streak, ending on target."""

from __future__ import annotations

import dataclasses

import pytest

from coadapt_study.human.synthetic.judgement import (
    EndView,
    ended_on_target,
    judge_end,
    remember,
    strong_level,
)
from coadapt_study.human.synthetic.memory import TaskMemory

#: Late in a task: the rumble strong at the end while its own input is small (the robot does it).
ALONE = EndView(
    felt_now=True, end_rumble=0.7, end_input_n=2.0, end_dominance=0.98, holding_feel=0.7, best_n=None
)


def _felt_task(ee, **kw) -> TaskMemory:
    return TaskMemory(
        guess_n=30.0, felt=True, target_feel=0.8, peak_input_n=40.0, episodes=ee.min_episodes, **kw
    )


def test_strong_is_relative_to_how_it_felt_at_its_best_input_with_a_floor(attentive):
    ee = attentive.end_early
    assert strong_level(0.9, ee) == pytest.approx(ee.rumble_strong_fraction * 0.9)
    assert strong_level(0.0, ee) == ee.rumble_strong_min


def test_a_strong_rumble_at_a_small_input_counts_and_ends_after_the_streak(attentive):
    ee = attentive.end_early
    mem = _felt_task(ee)
    assert judge_end(mem, ALONE, ee) == (True, ee.rumble_episodes <= 1)
    mem.end_streak = ee.rumble_episodes - 1
    assert judge_end(mem, ALONE, ee) == (True, True)


def test_a_large_own_input_or_a_weak_rumble_does_not_count(attentive):
    ee = attentive.end_early
    mem = _felt_task(ee, end_streak=5)
    big = dataclasses.replace(ALONE, end_input_n=ee.small_input_fraction * 40.0 + 1.0)
    weak = dataclasses.replace(ALONE, end_rumble=0.5 * strong_level(0.8, ee))
    assert judge_end(mem, big, ee) == (False, False)
    assert judge_end(mem, weak, ee) == (False, False)


def test_it_never_ends_a_task_before_its_minimum_episodes(attentive):
    ee = attentive.end_early
    mem = _felt_task(ee, end_streak=5)
    mem.episodes = ee.min_episodes - 2
    assert judge_end(mem, ALONE, ee) == (True, False)


def test_without_a_rumble_it_judges_by_the_gauge_plateau(attentive):
    ee = attentive.end_early
    mem = TaskMemory(
        guess_n=30.0, episodes=ee.min_episodes, top_dominance=0.975, end_streak=ee.plateau_episodes - 1
    )
    plateau = EndView(False, 0.0, 5.0, 0.978, 0.0, None)
    assert judge_end(mem, plateau, ee) == (True, True)
    new_high = dataclasses.replace(plateau, end_dominance=0.975 + 2 * ee.plateau_rise)
    assert judge_end(mem, new_high, ee) == (False, False)  # still rising
    low = dataclasses.replace(plateau, end_dominance=ee.plateau_dominance - 0.1)
    assert judge_end(mem, low, ee)[0] is False


def test_which_rule_follows_from_what_it_felt_not_the_condition(attentive):
    ee = attentive.end_early
    mem = TaskMemory(guess_n=30.0, episodes=ee.min_episodes, top_dominance=0.97)
    # a high gauge, but it felt a rumble in this episode: the rumble rule applies (its input is large)
    view = EndView(True, 0.1, 30.0, 0.975, 0.5, 30.0)
    assert judge_end(mem, view, ee)[0] is False
    assert judge_end(mem, dataclasses.replace(view, felt_now=False), ee)[0] is True


def test_an_episode_ended_on_target_by_the_rumble_or_never_having_felt_one_by_the_contact(attentive):
    ee = attentive.end_early
    felt = _felt_task(ee)
    assert ended_on_target(felt, 0.7, 0.0, (False,), ee)
    assert not ended_on_target(felt, 0.1, 0.0, (True,), ee)
    never = TaskMemory(guess_n=30.0)
    assert ended_on_target(never, 0.0, 0.0, (True, True), ee)
    assert not ended_on_target(never, 0.0, 0.0, (True, False), ee)
    assert not ended_on_target(never, 0.0, 0.0, (), ee)


def test_the_streak_and_the_highest_dominance_are_remembered(attentive):
    mem = TaskMemory(guess_n=30.0)
    remember(mem, True, 0.8, True)
    remember(mem, True, 0.7, False)
    assert (mem.end_streak, mem.top_dominance, mem.perceived_success) == (2, 0.8, False)
    remember(mem, False, 0.9, True)
    assert (mem.end_streak, mem.top_dominance) == (0, 0.9)
