"""Eq. 13 (vibrotactile intensity) and eq. 14 (dominance), as properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from pydantic import ValidationError

from coadapt_study.errors import CoadaptError
from coadapt_study.human.feedback import (
    FeedbackInputError,
    RunningDominance,
    dominance_score,
    vibrotactile_intensity,
    vibrotactile_intensity_array,
)
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.testing.protocols import changed

# |e| <= 60 N: the intensity is still ~1e-6 there, far above float resolution, so a 0.01 N step in |e|
# changes it by many ulps. Beyond ~450 N it underflows to exactly 0 (monotone, but not strictly).
STRICT_RANGE_N = 60.0
STRICT_STEP_N = 0.01
errors = st.floats(-1e6, 1e6, allow_nan=False)
forces = st.floats(-500.0, 500.0, allow_nan=False)


@given(errors)
def test_intensity_is_symmetric_about_zero(e: float) -> None:
    assert vibrotactile_intensity(e) == vibrotactile_intensity(-e)


def test_intensity_is_exactly_one_at_zero_error() -> None:
    assert vibrotactile_intensity(0.0) == 1.0
    assert vibrotactile_intensity(-0.0) == 1.0


def test_intensity_matches_eq13_with_paper_values() -> None:
    e = 12.0
    expected = (0.75 * math.exp(-0.5) + 1.0 * math.exp(-2.0)) / 1.75
    assert vibrotactile_intensity(e) == pytest.approx(expected, rel=1e-15)


@given(st.floats(0.0, STRICT_RANGE_N), st.floats(0.0, STRICT_RANGE_N), st.booleans(), st.booleans())
def test_intensity_strictly_decreases_in_abs_error(e1: float, e2: float, neg1: bool, neg2: bool) -> None:
    lo, hi = sorted((e1, e2))
    assume(hi - lo >= STRICT_STEP_N)
    assert vibrotactile_intensity(-lo if neg1 else lo) > vibrotactile_intensity(-hi if neg2 else hi)


@given(errors, errors)
def test_intensity_never_increases_with_abs_error(e1: float, e2: float) -> None:
    lo, hi = sorted((abs(e1), abs(e2)))
    assert vibrotactile_intensity(lo) >= vibrotactile_intensity(hi)


@given(errors)
def test_intensity_is_in_unit_interval(e: float) -> None:
    assert 0.0 <= vibrotactile_intensity(e) <= 1.0


@given(st.lists(errors, min_size=1, max_size=20))
def test_array_variant_equals_scalar(values: list[float]) -> None:
    out = vibrotactile_intensity_array(values)
    assert out.shape == (len(values),)
    np.testing.assert_allclose(out, [vibrotactile_intensity(v) for v in values], rtol=1e-12, atol=0)


def test_intensity_peaks_at_configured_mu() -> None:
    cfg = changed(shipped_protocol().human.feedback, mu=5.0)
    assert vibrotactile_intensity(5.0, cfg) == 1.0
    assert vibrotactile_intensity(0.0, cfg) < 1.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_intensity_rejects_non_finite_error(bad: float) -> None:
    with pytest.raises(FeedbackInputError, match="force_error_n must be finite"):
        vibrotactile_intensity(bad)
    with pytest.raises(FeedbackInputError, match="force_error_n must be finite"):
        vibrotactile_intensity_array([0.0, bad])


def test_feedback_input_error_is_a_coadapt_and_value_error() -> None:
    assert issubclass(FeedbackInputError, CoadaptError)
    assert issubclass(FeedbackInputError, ValueError)


@pytest.mark.parametrize(
    "kwargs",
    [{"sigma_w": 0.0}, {"sigma_n": -1.0}, {"a": -0.1}, {"a": 0.0, "b": 0.0}, {"dominance_window_s": 0}],
)
def test_feedback_config_rejects_invalid_parameters(kwargs: dict) -> None:
    with pytest.raises(ValidationError):
        changed(shipped_protocol().human.feedback, **kwargs)


signals = st.lists(st.tuples(forces, forces), min_size=1, max_size=60)


@given(signals)
def test_dominance_is_in_unit_interval(pairs: list[tuple[float, float]]) -> None:
    ai, hu = zip(*pairs, strict=True)
    assert 0.0 <= dominance_score(ai, hu) <= 1.0


@given(st.lists(forces, min_size=1, max_size=60))
def test_dominance_is_one_when_human_applies_nothing(ai: list[float]) -> None:
    assert dominance_score(ai, [0.0] * len(ai)) == 1.0


def test_dominance_is_one_when_neither_applies_force() -> None:
    assert dominance_score([0.0, 0.0], [0.0, 0.0]) == 1.0


def test_dominance_is_zero_when_robot_applies_nothing() -> None:
    assert dominance_score([0.0, 0.0], [3.0, -1.0]) == 0.0


@given(st.lists(st.floats(0.5, 500.0), min_size=1, max_size=60), st.randoms())
def test_dominance_is_half_at_equal_rms(ai: list[float], rnd) -> None:
    hu = [-v for v in ai]
    rnd.shuffle(hu)  # same RMS, different signal
    assert dominance_score(ai, hu) == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize(
    ("ai", "hu", "message"),
    [
        ([1.0, math.nan], [1.0, 2.0], "f_ai must be finite"),
        ([1.0, 2.0], [math.inf, 2.0], "f_human must be finite"),
        ([1.0, 2.0], [1.0], "same length"),
        ([], [], "empty"),
        ([[1.0]], [[1.0]], "1-D"),
    ],
)
def test_dominance_rejects_bad_signals(ai, hu, message: str) -> None:
    with pytest.raises(FeedbackInputError, match=message):
        dominance_score(ai, hu)


@given(st.integers(1, 12), st.lists(st.tuples(forces, forces), min_size=1, max_size=80))
def test_running_dominance_equals_score_over_last_window(
    window: int, pairs: list[tuple[float, float]]
) -> None:
    running = RunningDominance(window)
    for k, (ai, hu) in enumerate(pairs):
        value = running.update(ai, hu)
        last = pairs[max(0, k + 1 - window) : k + 1]
        expected = dominance_score([p[0] for p in last], [p[1] for p in last])
        assert value == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert running.count == min(window, len(pairs))


@given(st.integers(1, 12), st.lists(st.tuples(forces, forces), min_size=1, max_size=80))
def test_running_dominance_series_is_the_tick_by_tick_value_from_an_empty_window(
    window: int, pairs: list[tuple[float, float]]
) -> None:
    running = RunningDominance(window)
    running.update(40.0, 3.0)  # a window left over from before: series starts afresh
    series = running.series([p[0] for p in pairs], [p[1] for p in pairs])
    fresh = RunningDominance(window)
    assert series.tolist() == [fresh.update(ai, hu) for ai, hu in pairs]


def test_running_dominance_series_refuses_signals_of_two_lengths() -> None:
    with pytest.raises(FeedbackInputError, match="one length"):
        RunningDominance(3).series([1.0, 2.0], [1.0])


def test_running_dominance_reset_and_empty_value() -> None:
    running = RunningDominance(3)
    assert running.value == 1.0
    running.update(0.0, 10.0)
    assert running.value == 0.0
    running.reset()
    assert running.count == 0 and running.value == 1.0


def test_running_dominance_rejects_nan_and_bad_window() -> None:
    with pytest.raises(FeedbackInputError, match="f_human must be finite"):
        RunningDominance(2).update(1.0, math.nan)
    with pytest.raises(FeedbackInputError, match="window_steps"):
        RunningDominance(0)


def test_running_dominance_window_from_config() -> None:
    assert RunningDominance.from_config(shipped_protocol().human.feedback, tick_s=0.02).window_steps == 50
    assert (
        RunningDominance.from_config(
            changed(shipped_protocol().human.feedback, dominance_window_s=0.001), tick_s=0.02
        ).window_steps
        == 1
    )
