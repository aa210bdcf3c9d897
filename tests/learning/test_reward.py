"""Eqs. 8-12 as named terms."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from coadapt_study.learning.reward import RewardFunction, huber
from coadapt_study.protocol.loader import shipped_protocol


@given(st.floats(-1e4, 1e4), st.floats(0.01, 100))
def test_huber_is_quadratic_inside_and_linear_outside(x, d):
    h = huber(x, d)
    if abs(x) <= d:
        assert h == pytest.approx(0.5 * x * x)
    else:
        assert h == pytest.approx(d * (abs(x) - d / 2))
    assert huber(-x, d) == h and h >= 0


def test_each_term_uses_its_own_weight_delta_and_quantity():
    cfg = shipped_protocol().learning.reward
    terms = RewardFunction(cfg).terms(
        f_ref_n=80, f_meas_n=60, z_ref_m=0.41, z_m=0.31, force_rate_n_s=500.0, z_dot_m_s=0.02
    )
    assert terms.r_force == pytest.approx(-cfg.w_force * huber(20, cfg.delta_force_n))
    assert terms.r_position == pytest.approx(-cfg.w_position * huber(0.1, cfg.delta_position_m))
    assert terms.r_force_rate == pytest.approx(-cfg.w_force_rate * huber(500.0, cfg.delta_force_rate_n_s))
    assert terms.r_velocity == pytest.approx(-cfg.w_velocity * huber(0.02, cfg.delta_velocity_m_s))
    assert terms.r_band == pytest.approx(cfg.w_band * math.exp(-(400.0) / (2 * cfg.band_sigma_n**2)))
    assert terms.total == pytest.approx(sum(terms))


def test_band_term_peaks_at_the_reference():
    f = RewardFunction(shipped_protocol().learning.reward)
    at = f.terms(80, 80, 0, 0, 0, 0)
    assert at.r_band == pytest.approx(shipped_protocol().learning.reward.w_band)
    assert f.terms(80, 70, 0, 0, 0, 0).r_band < at.r_band
    assert at.r_force == 0.0 and at.total == pytest.approx(at.r_band)
