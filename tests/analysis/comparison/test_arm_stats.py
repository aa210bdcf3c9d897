"""``comparison_stats``: every test per arm and task, wrapped libraries checked directly, not-run rows."""

from __future__ import annotations

import io
import math

import numpy as np
import pandas as pd
import pytest
from lifelines.statistics import logrank_test
from pingouin import multicomp

from coadapt_study.analysis.comparison.arm_stats import (
    COMPARISON_STATS_COLUMNS,
    IQM,
    KM_MEDIAN,
    LOGRANK,
    PAIRED_POI,
    POI,
    SIGN_TEST,
    comparison_stats,
)

FAST = [2, 3, 3, 4, 5, 5, 6, 7, 8, 9]
SLOW = [10, 14, 20, 22, 25, 31, None, 38, None, None]
CAPS = {("ppo_only", 1): 40, ("coadaptive", 1): 40, ("disturbance", 1): 40}


def _row(table: pd.DataFrame, arm: str, test: str) -> pd.Series:
    rows = table[(table["arm"] == arm) & (table["test"] == test)]
    assert len(rows) == 1, (arm, test)
    return rows.iloc[0]


@pytest.fixture
def three_arms(frame_of) -> pd.DataFrame:
    return frame_of({"ppo_only": SLOW, "coadaptive": FAST, "disturbance": SLOW[::-1]})


def test_every_arm_gets_every_test_and_the_reference_only_its_own(three_arms):
    table = comparison_stats(three_arms, CAPS, n_boot=500)
    assert tuple(table.columns) == COMPARISON_STATS_COLUMNS
    assert table[table["arm"] == "ppo_only"]["test"].tolist() == [KM_MEDIAN, IQM]
    for arm in ("coadaptive", "disturbance"):
        assert table[table["arm"] == arm]["test"].tolist() == [
            KM_MEDIAN, IQM, LOGRANK, POI, SIGN_TEST, PAIRED_POI
        ]  # fmt: skip
    assert (table["reference"] == "ppo_only").all() and (table["task"] == 1).all()


def test_the_km_rows_are_the_hand_medians_and_a_median_not_reached_is_not_a_number(frame_of):
    frame = frame_of({"ppo_only": SLOW, "coadaptive": FAST, "dapg": [None] * 8 + [3, 5]})
    caps = {**CAPS, ("dapg", 1): 40}
    table = comparison_stats(frame, caps, n_boot=200)
    assert _row(table, "coadaptive", KM_MEDIAN)["estimate"] == 5.0  # 10 events: S(5) = 4/10 after 6 of them
    ref = _row(table, "ppo_only", KM_MEDIAN)
    # SLOW: 10, 14, 20, 22, 25 events: S(25) = 5/10 = 1/2 exactly -> the median is 25
    assert ref["estimate"] == 25.0 and ref["units"] == 10 and ref["successes"] == 7
    dapg = _row(table, "dapg", KM_MEDIAN)
    assert math.isnan(dapg["estimate"]) and dapg["reported"].startswith("not reached (> 40)")
    assert "8 of 10 units had not succeeded" in dapg["note"]


def test_the_logrank_row_is_lifelines_and_holm_is_pingouins_across_the_arms(three_arms):
    table = comparison_stats(three_arms, CAPS, n_boot=200)
    fast = np.array(FAST, float)
    slow = np.array([40.0 if v is None else v for v in SLOW])
    ref = logrank_test(fast, slow, event_observed_A=np.ones(10, bool),
                       event_observed_B=np.array([v is not None for v in SLOW]))  # fmt: skip
    row = _row(table, "coadaptive", LOGRANK)
    assert row["statistic"] == pytest.approx(ref.test_statistic) and row["p"] == pytest.approx(ref.p_value)
    ps = [_row(table, a, LOGRANK)["p"] for a in ("coadaptive", "disturbance")]
    _, adjusted = multicomp(np.array(ps), method="holm")
    assert [_row(table, a, LOGRANK)["p_holm"] for a in ("coadaptive", "disturbance")] == pytest.approx(
        adjusted
    )
    # the disturbance arm is the reference's units in reverse order: the same sample, no difference
    assert _row(table, "disturbance", LOGRANK)["statistic"] == pytest.approx(0.0, abs=1e-12)
    assert _row(table, "disturbance", POI)["estimate"] == pytest.approx(0.5)


def test_iqm_counts_failures_at_the_cap_and_poi_compares_at_the_common_cap(frame_of):
    frame = frame_of({"ppo_only": [None, None, None, None], "coadaptive": [50, 50, 50, 50]})
    table = comparison_stats(frame, {("ppo_only", 1): 40, ("coadaptive", 1): 60}, n_boot=200)
    assert _row(table, "ppo_only", IQM)["estimate"] == 40.0
    assert _row(table, "coadaptive", IQM)["estimate"] == 50.0
    # at the common cap 40 the coadaptive successes at 50 are failures too: a tie, not a loss
    assert _row(table, "coadaptive", POI)["estimate"] == 0.5
    assert "never succeeded and count as the cap 40" in _row(table, "ppo_only", IQM)["note"]


def test_the_sign_test_row_counts_from_the_arms_side(three_arms):
    row = _row(comparison_stats(three_arms, CAPS, n_boot=200), "coadaptive", SIGN_TEST)
    assert (row["wins"], row["losses"], row["ties"]) == (10, 0, 0)
    assert row["p"] == pytest.approx(2 / 1024) and "first in 10, later in 0, tied in 0" in row["reported"]


def test_tests_that_cannot_run_are_rows_that_say_why(frame_of):
    no_reference = comparison_stats(frame_of({"coadaptive": FAST, "dapg": SLOW}), 40, n_boot=100)
    row = _row(no_reference, "dapg", LOGRANK)
    assert "the reference arm 'ppo_only' has no runs in task 1" in row["note"] and math.isnan(row["p"])
    one_unit = comparison_stats(frame_of({"ppo_only": [3], "coadaptive": [2]}), 40, n_boot=100)
    for test in (LOGRANK, POI, SIGN_TEST, PAIRED_POI):
        row = _row(one_unit, "coadaptive", test)
        assert "fewer than 2 units" in row["note"] and math.isnan(row["p"]) and math.isnan(row["estimate"])
    assert "CI not computed" in _row(one_unit, "coadaptive", IQM)["note"]
    ties = comparison_stats(frame_of({"ppo_only": [None, None], "coadaptive": [None, None]}), 40, n_boot=100)
    assert "no unit succeeded in either arm" in _row(ties, "coadaptive", LOGRANK)["note"]
    assert "every paired unit is tied" in _row(ties, "coadaptive", SIGN_TEST)["note"]


def test_tasks_are_separate_and_a_ci_does_not_depend_on_the_other_arms(frame_of):
    frame = pd.concat([frame_of({"ppo_only": SLOW, "coadaptive": FAST}, task=t) for t in (1, 2)])
    table = comparison_stats(frame, 40, n_boot=300, seed=7)
    assert sorted(set(table["task"])) == [1, 2]
    alone = comparison_stats(frame_of({"ppo_only": SLOW, "coadaptive": FAST}), 40, n_boot=300, seed=7)
    with_other = comparison_stats(frame_of({"ppo_only": SLOW, "coadaptive": FAST, "dapg": SLOW}), 40,
                                  n_boot=300, seed=7)  # fmt: skip
    a, b = _row(alone, "coadaptive", IQM), _row(with_other, "coadaptive", IQM)
    assert (a["ci_low"], a["ci_high"]) == (b["ci_low"], b["ci_high"])


def test_the_table_survives_a_csv_round_trip(three_arms):
    table = comparison_stats(three_arms, CAPS, n_boot=200)
    text = io.StringIO()
    table.to_csv(text, index=False)
    again = pd.read_csv(io.StringIO(text.getvalue()))
    assert again.shape == table.shape
    assert again["p"].equals(table["p"].astype(float)) or np.allclose(
        again["p"].to_numpy(float), table["p"].to_numpy(float), equal_nan=True
    )


def test_both_endpoints_get_every_test_and_the_endpoint_column_names_them(frame_of):
    sustained = {
        "ppo_only": [None if v is None else v + 3 for v in SLOW],
        "coadaptive": [v + 1 for v in FAST],
    }
    frame = frame_of({"ppo_only": SLOW, "coadaptive": FAST}, sustained=sustained)
    table = comparison_stats(frame, 50, n_boot=200)
    assert list(table.columns) == list(COMPARISON_STATS_COLUMNS) and COMPARISON_STATS_COLUMNS[0] == "endpoint"
    first = table[table["endpoint"] == "episodes_to_first_success"]
    later = table[table["endpoint"] == "episodes_to_sustained_success"]
    assert len(first) == len(later) == 8 and list(table["endpoint"].iloc[:8]) == [first.iloc[0].endpoint] * 8
    # each endpoint's table is the one computed from that column alone
    alone = comparison_stats(
        frame.drop(columns="episodes_to_first_success").assign(success=None), 50, n_boot=200
    )
    assert set(alone["endpoint"]) == {"episodes_to_sustained_success"}
    pd.testing.assert_frame_equal(later.reset_index(drop=True), alone.reset_index(drop=True))
    assert _row(first, "coadaptive", KM_MEDIAN)["estimate"] == 5
    assert _row(later, "coadaptive", KM_MEDIAN)["estimate"] == 6


def test_the_paired_probability_of_improvement_compares_each_unit_with_itself(frame_of):
    # every unit one episode faster than its reference run: paired, the arm wins every unit (1.0, CI
    # [1, 1]); unpaired, any run against any, it is only 10 of 16 pairs (0.625)
    frame = frame_of({"ppo_only": [2, 4, 6, 8], "coadaptive": [1, 3, 5, 7]})
    table = comparison_stats(frame, 40, n_boot=500)
    paired_row, unpaired_row = _row(table, "coadaptive", PAIRED_POI), _row(table, "coadaptive", POI)
    assert (paired_row["estimate"], paired_row["ci_low"], paired_row["ci_high"]) == (1.0, 1.0, 1.0)
    assert unpaired_row["estimate"] == pytest.approx(10 / 16)
    assert (paired_row["wins"], paired_row["losses"], paired_row["ties"]) == (4, 0, 0)


def test_a_tie_counts_half_in_the_paired_probability_of_improvement(frame_of):
    # unit by unit: tie (2 v 2), win (3 v 4), loss (7 v 6), tie (neither succeeded): (0.5 + 1 + 0 + 0.5) / 4
    frame = frame_of({"ppo_only": [2, 4, 6, None], "coadaptive": [2, 3, 7, None]})
    row = _row(comparison_stats(frame, 40, n_boot=2000, seed=1), "coadaptive", PAIRED_POI)
    assert row["estimate"] == 0.5 and (row["wins"], row["losses"], row["ties"]) == (1, 1, 2)
    assert 0.0 <= row["ci_low"] < 0.5 < row["ci_high"] <= 1.0
    assert "a tie counts 1/2" in row["note"] and "ties count 1/2" in row["method"]
