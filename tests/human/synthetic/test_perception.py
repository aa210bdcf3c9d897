"""Perception: the reaction delay, the integration window, the absolute and Weber thresholds, the gauge."""

from __future__ import annotations

import math

import pytest

from coadapt_study.human.synthetic.perception import MAX_JUDGED_DOMINANCE, EpisodePercepts, Perception
from tests.human.synthetic.conftest import TICK_S


def _perception(params, delay_ticks=3) -> Perception:
    return Perception(params.perception, params.learning, delay_ticks, TICK_S)


def test_the_window_and_the_gauge_settle_time_are_whole_ticks_of_the_stated_seconds(attentive):
    p = _perception(attentive)
    assert p.integ_ticks == round(attentive.perception.integration_s / TICK_S) == 25
    assert p.gauge_ticks == round(attentive.learning.gauge_settle_s / TICK_S)


def test_nothing_is_felt_until_the_first_intensity_has_come_through_the_reaction_delay(attentive):
    p = _perception(attentive, delay_ticks=3)
    assert p.sense([0.9, 0.9, 0.9]) == (0.0, 0.0)  # the newest is 0 ticks old, the oldest 2
    value, flicker = p.sense([0.9, 0.9, 0.9, 0.9])  # the first is now 3 ticks old
    assert value == 0.9 and flicker == 0.0


def test_the_felt_rumble_is_the_mean_and_its_flicker_the_sd_of_the_window_a_delay_ago(attentive):
    p = _perception(attentive, delay_ticks=2)
    rumble = [float(i % 2) for i in range(40)] + [0.5, 0.5]  # the last two are not felt yet
    value, flicker = p.sense(rumble)
    window = rumble[40 - p.integ_ticks : 40]
    mean = sum(window) / len(window)
    assert value == pytest.approx(mean)
    assert flicker == pytest.approx(math.sqrt(sum((x - mean) ** 2 for x in window) / len(window)))
    assert flicker > 0.4  # an on-off rumble flickers


def test_a_rumble_is_felt_from_the_absolute_threshold_on(attentive):
    p = _perception(attentive)
    threshold = attentive.perception.rumble_threshold
    assert p.feels(threshold) and not p.feels(math.nextafter(threshold, 0.0))


def test_a_noticeable_change_is_a_weber_fraction_of_the_reference_plus_a_share_of_the_flicker(attentive):
    p = _perception(attentive)
    c = attentive.perception
    assert p.jnd(0.5, 0.0) == pytest.approx(c.weber_fraction * 0.5)
    assert p.jnd(0.5, 0.2) == pytest.approx(c.weber_fraction * 0.5 + c.flicker_fraction * 0.2)
    # below the absolute threshold the threshold is the reference (a change from nothing)
    assert p.jnd(0.0, 0.0) == pytest.approx(c.weber_fraction * c.rumble_threshold)


def test_the_contact_marker_is_seen_a_reaction_delay_late_and_touching_at_the_start(attentive):
    ep = EpisodePercepts(_perception(attentive, delay_ticks=2))
    seen = []
    for contact in (False, False, True, False, True):
        ep.see(contact, 0.0, 0.0)
        seen.append(ep.contact_now())
    assert seen == [True, True, False, False, True]


def test_the_robot_press_is_read_off_the_gauge_only_once_its_own_input_was_steady(attentive):
    p = _perception(attentive)
    ep = EpisodePercepts(p)
    for _ in range(p.gauge_ticks - 1):
        ep.see(True, 30.0, 0.4)
    assert ep.robot_press() is None  # not steady long enough yet
    ep.see(True, 30.0, 0.4)
    assert ep.robot_press() == pytest.approx(30.0 * 0.4 / 0.6)  # C = A/(A+H)  =>  A = H C/(1-C)


@pytest.mark.parametrize(("own_n", "dominance"), [(0.0, 0.5), (30.0, MAX_JUDGED_DOMINANCE)])
def test_no_robot_press_is_read_without_own_input_or_at_a_saturated_gauge(attentive, own_n, dominance):
    p = _perception(attentive)
    ep = EpisodePercepts(p)
    for _ in range(2 * p.gauge_ticks):
        ep.see(True, own_n, dominance)
    assert ep.robot_press() is None


def test_a_moving_input_gives_no_gauge_reading(attentive):
    p = _perception(attentive)
    ep = EpisodePercepts(p)
    swing = attentive.learning.steady_range_n + 1.0
    for i in range(3 * p.gauge_ticks):
        ep.see(True, 30.0 + swing * (i % 2), 0.5)
    assert ep.robot_press() is None


def test_the_means_over_the_end_of_an_episode_default_to_nothing_felt_and_a_full_gauge(attentive):
    ep = EpisodePercepts(_perception(attentive))
    assert ep.last_means(10) == (0.0, 0.0, 1.0)
    ep.see(True, 10.0, 0.2)
    ep.see(True, 20.0, 0.4)
    assert ep.last_means(1) == (0.0, 20.0, 0.4)
    assert ep.late_display(2) == pytest.approx((0.3, 15.0))
