"""Held-action episodes: the contact map of docs/regime.md, read through one function."""

from __future__ import annotations

import pytest

from coadapt_study.errors import ProtocolError
from coadapt_study.learning.held_action import PRESS_LIMIT_N, held_contact, probe_protocol, untrained_mean


def test_the_untrained_mean_is_the_middle_of_both_ranges(protocol):
    assert untrained_mean(protocol) == (150.0, 100.0)


def test_the_papers_ppo_only_pair_settles_where_docs_regime_says(protocol):
    probe = held_contact(protocol, 1, 182.98, 62.04)
    assert probe.contact_n == pytest.approx(68.5, abs=0.3) and probe.in_contact and not probe.diverged
    assert probe.saturated_ticks == 0


def test_a_human_press_through_the_seam_acts_like_the_same_press_held_by_the_ai(protocol):
    seam = held_contact(protocol, 1, 150.0, 100.0, human_n=100.0)
    held = held_contact(protocol, 1, 250.0, 100.0)
    assert seam.contact_n == pytest.approx(61.6, abs=0.3)  # docs/regime.md: untrained mean + 100 N
    assert seam.contact_n == pytest.approx(held.contact_n, abs=0.5)


def test_the_spring_balances_press_weight_and_contact(protocol):
    """In static contact the surface carries the press less the spring's pull (the controller compensates
    the tool's weight), and the spring is Lambda_zz k_z e_z with Lambda_zz about 4.2-4.4 kg in contact."""
    for press, k_z in ((256.0, 100.0), (182.98, 62.04), (300.0, 150.0)):
        probe = held_contact(protocol, 1, press, k_z)
        assert probe.contact_n == pytest.approx(press - probe.spring_n, abs=0.05), (press, k_z)
        assert 4.1 < probe.spring_gradient_n_per_m / k_z < 4.5
        # the error bound never cuts the spring in contact: |e| stays under max_position_error_m
        assert probe.error_z_m == pytest.approx(protocol.tasks.get(1).z_offset_m, abs=1e-3)
        assert probe.largest_error_m < probe.error_bound_m


def test_a_probe_beyond_the_action_range_widens_the_range_only(protocol):
    assert probe_protocol(protocol, 250.0) is protocol
    wide = probe_protocol(protocol, 480.0)
    assert wide.learning.actions.press_force_n.high == 480.0
    assert wide.tasks == protocol.tasks and wide.controller == protocol.controller
    probe = held_contact(protocol, 1, 356.0, 100.0)  # 100 N more than the press that reaches 68 N
    assert probe.contact_n == pytest.approx(168.0, abs=2.0)
    with pytest.raises(ProtocolError, match="above the schema's 1000 N"):
        probe_protocol(protocol, PRESS_LIMIT_N + 1)
