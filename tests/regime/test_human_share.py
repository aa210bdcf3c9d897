"""``regime.human_share``: measured from held-action episodes, set through the z offset, within the
schema's reach. Tolerance: a produced protocol's measured share is within 0.01 of the target."""

from __future__ import annotations

import math

import pytest

from coadapt_study.errors import ProtocolError
from coadapt_study.learning.held_action import held_contact, untrained_mean
from coadapt_study.regime.human_share import (
    ERROR_MARGIN_M,
    apply_human_share,
    human_share,
    max_z_offset_m,
    measure_share,
    with_geometry,
)

SHARE_TOLERANCE = 0.01
#: One episode's last-second force scatters about the map: < 0.5 N in Task 1, up to ~3.5 N in Tasks 2-3
#: (a sliding tip chatters).
FORCE_TOLERANCE_N = {1: 0.5, 2: 4.0, 3: 4.0}
CASES = [(1, 0.3), (1, 0.5), (1, 0.8), (2, 0.5), (3, 0.8)]


@pytest.fixture(scope="module")
def produced(protocol):
    """Protocols made by apply_human_share, one per (task, share) of :data:`CASES`, made once."""
    cache: dict = {}

    def get(task: int, share: float):
        if (task, share) not in cache:
            cache[(task, share)] = apply_human_share(protocol, share, [task])
        return cache[(task, share)]

    return get


def test_the_shipped_share_is_the_full_press_over_what_the_untrained_mean_lacks(protocol):
    m = measure_share(protocol, 1)
    # docs/regime.md: untrained mean + the full 100 N settles at 61.6 N of 68 N, and a press enters the
    # contact force with slope 1, so the untrained mean lacks 100 + 68 - 61.6 = 106.4 N
    seam = held_contact(protocol, 1, 150.0, 100.0, human_n=100.0)
    by_seam = 100.0 / (100.0 + 68.0 - seam.contact_n)
    assert m.share == pytest.approx(by_seam, abs=0.005) and m.share == pytest.approx(0.94, abs=0.01)
    assert (m.untrained_press_n, m.untrained_stiffness_z, m.human_max_n) == (150.0, 100.0, 100.0)
    assert m.press_to_reference_n == pytest.approx(256.4, abs=0.5)
    for task in (2, 3):
        assert 0.9 < human_share(protocol, task) < 1.0, task


@pytest.mark.parametrize(("task", "share"), CASES)
def test_a_produced_protocol_measures_the_share_it_was_made_for(protocol, produced, task, share):
    q = produced(task, share)
    assert abs(human_share(q, task) - share) <= SHARE_TOLERANCE
    # what the share means, checked directly: at the untrained stiffness the untrained press plus H/share
    # settles on the reference force
    p_u, k_u = untrained_mean(q)
    direct = held_contact(q, task, p_u + q.human.device.force_max_n / share, k_u)
    f_ref = q.tasks.get(task).reference_force_n
    assert direct.contact_n == pytest.approx(f_ref, abs=FORCE_TOLERANCE_N[task])
    # the spring is never cut by the error bound, and the AI alone can still reach the reference
    assert direct.largest_error_m < direct.error_bound_m
    a = q.learning.actions
    strongest = held_contact(q, task, a.press_force_n.high, a.stiffness_z.low)
    assert strongest.in_contact and strongest.contact_n >= f_ref


@pytest.mark.parametrize(("task", "share"), CASES)
def test_only_the_geometry_changes(protocol, produced, task, share):
    q = produced(task, share)
    for other in {1, 2, 3} - {task}:
        assert q.tasks.get(other) == protocol.tasks.get(other)
    changed = q.tasks.get(task)
    assert changed.model_dump(exclude={"z_offset_m"}) == protocol.tasks.get(task).model_dump(
        exclude={"z_offset_m"}
    )
    assert q.controller.max_position_error_m == max(0.6, round(changed.z_offset_m + ERROR_MARGIN_M, 4))
    assert q.learning == protocol.learning and q.human == protocol.human and q.study == protocol.study
    # a smaller share needs a higher z reference (a stronger pull off the surface)
    assert (changed.z_offset_m > protocol.tasks.get(task).z_offset_m) == (share < 0.94)


def test_at_share_one_the_untrained_mean_plus_the_full_press_lands_on_the_reference(produced):
    q = produced(1, 1.0)
    p_u, k_u = untrained_mean(q)
    seam = held_contact(q, 1, p_u, k_u, human_n=q.human.device.force_max_n)
    assert seam.contact_n == pytest.approx(q.tasks.get(1).reference_force_n, abs=0.5)


def test_a_share_below_the_reachable_range_is_refused_with_what_it_would_need(protocol):
    with pytest.raises(ProtocolError) as info:
        apply_human_share(protocol, 0.2, [1])
    text = str(info.value)
    assert text.startswith("regime.human_share=0.2 is not reachable in task 1: it needs z_offset_m ≈ 1.")
    assert "above the 0.95 m the schema allows" in text and "the smallest reachable share is 0.29" in text
    assert "\n" not in text


@pytest.mark.parametrize("share", [10, 100, 1e308])
def test_a_share_above_what_the_offset_grid_can_set_is_refused_with_the_range(protocol, share):
    with pytest.raises(ProtocolError) as info:
        apply_human_share(protocol, share, [1])
    text = str(info.value)
    assert text.startswith(f"regime.human_share={share:g} is outside the range task 1 can be set to: 0.29")
    assert "to 3.4" in text and "\n" not in text


@pytest.mark.parametrize("share", [0, -0.5, math.nan, math.inf, "0.5", None])
def test_a_share_that_is_not_a_positive_number_is_refused(protocol, share):
    with pytest.raises(ProtocolError, match=r"regime\.human_share: must be a positive number"):
        apply_human_share(protocol, share, [1])


def test_with_geometry_validates_and_keeps_the_rest(protocol):
    assert with_geometry(protocol, {}) == protocol
    q = with_geometry(protocol, {2: 0.7})
    assert q.tasks.get(2).z_offset_m == 0.7 and q.controller.max_position_error_m == 0.75
    assert q.tasks.get(1) == protocol.tasks.get(1) and q.study == protocol.study
    with pytest.raises(ProtocolError, match=r"regime\.human_share: tasks\.task2\.z_offset_m"):
        with_geometry(protocol, {2: 1.2})


def test_the_highest_offset_leaves_the_error_margin_under_the_schemas_bounds():
    assert max_z_offset_m() == pytest.approx(1.0 - ERROR_MARGIN_M)
