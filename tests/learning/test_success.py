"""The success test and the two endpoints: one definition each, in learning/success.py."""

from __future__ import annotations

import math

import pytest

from coadapt_study.errors import AnalysisError
from coadapt_study.learning.success import (
    RETIRED_NAME,
    check_not_retired,
    episodes_to_first_success,
    episodes_to_sustained_success,
    is_successful_test,
)

PASS_THEN_FAIL = [(1, False), (2, True), (3, False), (4, True), (5, True), (6, True), (7, False)]


def test_the_success_test_is_the_mae_ratio_within_the_threshold_of_an_undiverged_episode():
    assert is_successful_test(0.12, 0.12) and is_successful_test(0.05, 0.12)
    assert not is_successful_test(0.1201, 0.12)
    assert not is_successful_test(0.05, 0.12, diverged=True)
    assert not is_successful_test(math.nan, 0.12)


def test_no_pass_reaches_neither_endpoint():
    tests = [(1, False), (2, False), (5, False)]
    assert episodes_to_first_success(tests) is None
    assert episodes_to_sustained_success(tests, 0) is None
    assert episodes_to_sustained_success(tests, 2) is None
    assert episodes_to_first_success([]) is None and episodes_to_sustained_success([], 2) is None


def test_the_first_success_is_the_first_passing_test_even_if_a_failure_follows():
    assert episodes_to_first_success(PASS_THEN_FAIL) == 2
    assert episodes_to_first_success([(10, True), (20, False)]) == 10


def test_the_sustained_success_is_the_first_test_of_a_run_of_k_plus_1_passes():
    assert episodes_to_sustained_success(PASS_THEN_FAIL, 1) == 4  # the lone pass at 2 is undone at 3
    assert episodes_to_sustained_success(PASS_THEN_FAIL, 2) == 4  # 4, 5, 6 pass; the fail at 7 is later
    assert episodes_to_sustained_success(PASS_THEN_FAIL, 3) is None  # no run of four passes
    # episodes are the tests' own: a sparser schedule later in the run is read as it is
    assert episodes_to_sustained_success([(99, False), (100, True), (105, True), (110, True)], 2) == 100


def test_k_zero_is_the_first_success():
    for tests in (PASS_THEN_FAIL, [(1, False)], [(3, True)], []):
        assert episodes_to_sustained_success(tests, 0) == episodes_to_first_success(tests)


def test_a_run_that_reaches_its_cap_inside_a_run_of_passes_has_not_reached_the_sustained_endpoint():
    capped = [(1, False), (2, False), (3, True), (4, True)]  # cap 4: two passes of the three needed
    assert episodes_to_first_success(capped) == 3
    assert episodes_to_sustained_success(capped, 2) is None
    assert episodes_to_sustained_success([*capped, (5, True)], 2) == 3


@pytest.mark.parametrize("tests", [PASS_THEN_FAIL, [(1, True)] * 1, [(e, e % 3 != 0) for e in range(1, 30)]])
@pytest.mark.parametrize("k", [0, 1, 2, 5])
def test_the_sustained_success_is_never_before_the_first(tests, k):
    first, sustained = episodes_to_first_success(tests), episodes_to_sustained_success(tests, k)
    assert sustained is None or (first is not None and sustained >= first)


def test_a_negative_k_is_refused():
    with pytest.raises(ValueError, match="sustain_tests must be >= 0, got -1"):
        episodes_to_sustained_success([(1, True)], -1)


def test_a_record_with_the_retired_name_is_refused_in_one_line_naming_where():
    check_not_retired(["episodes_to_first_success"], "x.csv", AnalysisError)
    with pytest.raises(AnalysisError) as err:
        check_not_retired(["arm", RETIRED_NAME], "old/comparison.csv", AnalysisError)
    text = str(err.value)
    assert "\n" not in text and text.startswith("old/comparison.csv: has 'episodes_to_success'")
    assert "episodes_to_first_success" in text and "episodes_to_sustained_success" in text
