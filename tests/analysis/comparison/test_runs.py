"""Reading the arm runs: censoring at the cap, and one-line errors for bad tables."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest

from coadapt_study.analysis.comparison.runs import arm_runs, cap_of, grid_keys, paired
from coadapt_study.errors import AnalysisError


def test_failures_are_censored_at_the_cap_and_successes_are_events(frame_of):
    runs = arm_runs(
        frame_of({"ppo_only": [3, None, 12], "coadaptive": [None, 2, None]}),
        {("ppo_only", 1): 40, ("coadaptive", 1): 20},
    )
    ref, arm = runs[("ppo_only", 1)], runs[("coadaptive", 1)]
    assert ref.durations.tolist() == [3.0, 40.0, 12.0] and ref.events.tolist() == [True, False, True]
    assert arm.durations.tolist() == [20.0, 2.0, 20.0] and arm.successes == 1 and arm.n == 3
    assert list(runs) == [("ppo_only", 1), ("coadaptive", 1)]


def test_a_run_that_stopped_before_its_cap_is_censored_where_it_stopped(frame_of):
    frame = frame_of({"ppo_only": [None, None, 5]})
    frame["episodes_run"] = [17, 90, 5]  # stopped at 17; ran past the cap of 60: censored at the cap
    r = arm_runs(frame, 60)[("ppo_only", 1)]
    assert r.durations.tolist() == [17.0, 60.0, 5.0]


def test_scores_count_failures_at_the_cap_and_truncation_stops_every_run_there(frame_of):
    r = arm_runs(frame_of({"a": [3, None, 50]}), 60)[("a", 1)]
    assert r.at_cap(60).tolist() == [3.0, 60.0, 50.0]
    assert r.at_cap(40).tolist() == [3.0, 40.0, 40.0]
    durations, events = r.truncated(40)
    assert durations.tolist() == [3.0, 40.0, 40.0] and events.tolist() == [True, False, False]


def test_a_csv_round_trip_with_empty_episodes_reads_the_same(frame_of):
    frame = frame_of({"ppo_only": [3, None], "coadaptive": [None, 7]})
    text = io.StringIO()
    frame.to_csv(text, index=False)
    again = pd.read_csv(io.StringIO(text.getvalue()))
    a, b = arm_runs(frame, 30), arm_runs(again, 30)
    for key in a:
        assert np.array_equal(a[key].durations, b[key].durations) and np.array_equal(
            a[key].events, b[key].events
        )
        assert a[key].units.tolist() == b[key].units.tolist()


def test_units_are_paired_by_their_id_whatever_the_row_order(frame_of):
    frame = frame_of({"a": [1, 2, 3], "b": [4, 5]})
    frame = frame.iloc[::-1].reset_index(drop=True)
    runs = arm_runs(frame, 10)
    ia, ib = paired(runs[("a", 1)], runs[("b", 1)])
    assert runs[("a", 1)].units[ia].tolist() == runs[("b", 1)].units[ib].tolist() == ["U01", "U02"]


def test_grid_keys_are_the_columns_beyond_the_comparison_columns(frame_of):
    frame = frame_of({"a": [1]}).assign(cell=0, **{"regime.human_share": 0.5})
    assert grid_keys(frame) == ["cell", "regime.human_share"]


U01 = "runs.csv: arm 'a', task 1, unit 'U01': "
U02 = "runs.csv: arm 'a', task 1, unit 'U02': "
FIRST = "episodes_to_first_success"
WHOLE = FIRST + " must be a whole number ≥ 1 or empty"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda f: f.drop(columns="unit"), "runs.csv: missing column 'unit'"),
        (lambda f: f.assign(unit="U01"), "runs.csv: arm 'a', task 1: unit 'U01' appears more than once"),
        (lambda f: f.assign(episodes_to_first_success=[3, 99]), U02 + FIRST + " 99 is after the cap 60"),
        (lambda f: f.assign(episodes_to_first_success=[3, 0]), U02 + WHOLE + " (got 0)"),
        (lambda f: f.assign(episodes_to_first_success=[3.5, 4]), U01 + WHOLE + " (got 3.5)"),
        (lambda f: f.assign(episodes_to_first_success=["x", 4]), U01 + WHOLE + " (got 'x')"),
        (lambda f: f.assign(success=[False, True]), U01 + "success False contradicts " + FIRST + " 3"),
        (lambda f: f.assign(success=["maybe", True]), U01 + "success must be true or false (got 'maybe')"),
        (lambda f: f.assign(task=["one", 1]), "runs.csv: row 1: task must be a whole number (got 'one')"),
        (lambda f: f.assign(episodes_to_sustained_success=[2, 4]),
         U01 + "episodes_to_sustained_success 2 needs " + FIRST + " at or before it (got 3)"),
        (lambda f: f.assign(episodes_to_first_success=[None, 4], success=[False, True],
                            episodes_to_sustained_success=[5, None]),
         U01 + "episodes_to_sustained_success 5 needs " + FIRST + " at or before it (got empty)"),
        (lambda f: f.rename(columns={FIRST: "episodes_to_success"}),
         "runs.csv: has 'episodes_to_success', a name retired for the two endpoints"),
    ],
)  # fmt: skip
def test_bad_tables_get_one_line_errors_naming_the_file_and_row(frame_of, edit, message):
    frame = edit(frame_of({"a": [3, 4]}))
    with pytest.raises(AnalysisError) as info:
        arm_runs(frame, 60, source="runs.csv")
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_missing_or_invalid_cap_is_named():
    with pytest.raises(
        AnalysisError, match=r"no episode cap for arm 'dapg' in task 2 \(caps given for: a/task 1\)"
    ):
        cap_of({("a", 1): 10}, "dapg", 2)
    with pytest.raises(AnalysisError, match="must be ≥ 1"):
        cap_of(0, "a", 1)
    assert cap_of(np.int64(7), "a", 1) == 7


def test_each_endpoint_is_read_from_its_own_column_and_censored_where_not_reached(frame_of):
    frame = frame_of({"a": [3, 4, None]}, sustained={"a": [3, 9, None]}).assign(episodes_run=[3, 12, 20])
    first = arm_runs(frame, 20)[("a", 1)]
    sustained = arm_runs(frame, 20, endpoint="episodes_to_sustained_success")[("a", 1)]
    assert (first.endpoint, sustained.endpoint) == (
        "episodes_to_first_success",
        "episodes_to_sustained_success",
    )
    assert list(first.durations) == [3, 4, 20] and list(first.events) == [True, True, False]
    assert list(sustained.durations) == [3, 9, 20] and list(sustained.events) == [True, True, False]
    # a run stopped at its cap after a first success but before a sustained one is censored at the cap
    capped = frame.assign(episodes_to_sustained_success=pd.array([3, None, None], dtype="Int64"))
    again = arm_runs(capped, 20, endpoint="episodes_to_sustained_success")[("a", 1)]
    assert list(again.durations) == [3, 12, 20] and list(again.events) == [True, False, False]
    with pytest.raises(AnalysisError, match="unknown endpoint 'episodes_to_success'; valid: "):
        arm_runs(frame, 20, endpoint="episodes_to_success")
