"""A participant's two endpoints: probe tests (in silico) and the block's test, the rules of a run."""

from __future__ import annotations

import math

import pandas as pd

from coadapt_study.analysis.outcomes import participant_endpoints, success_episodes


def _probes(*pairs: tuple[int, bool]) -> pd.DataFrame:
    return pd.DataFrame({"episode": [e for e, _ in pairs], "success": [ok for _, ok in pairs]})


def test_without_probes_a_successful_participant_first_succeeded_at_the_episodes_used():
    assert participant_endpoints(_probes(), 7, True, 0) == (7, 7)
    first, sustained = participant_endpoints(_probes(), 7, True, 2)
    assert first == 7 and math.isnan(sustained)  # one test cannot show three consecutive passes
    assert all(math.isnan(v) for v in participant_endpoints(_probes(), 7, False, 2))
    assert all(math.isnan(v) for v in participant_endpoints(_probes(), 7, None, 0))  # never tested


def test_probes_give_the_first_pass_and_the_first_run_of_k_plus_1_passes():
    # robot alone succeeded after episode 3, failed after 4, then held from episode 5 to the end (test, 8)
    probes = _probes((1, False), (2, False), (3, True), (4, False), (5, True), (6, True), (7, True))
    assert participant_endpoints(probes, 8, True, 2) == (3, 5)
    assert participant_endpoints(probes, 8, True, 0) == (3, 3)
    # the final test failing does not undo a run of passes that was already complete
    assert participant_endpoints(probes, 8, False, 2) == (3, 5)
    first, sustained = participant_endpoints(probes, 8, False, 3)  # 5, 6, 7 pass, the test (8) fails
    assert first == 3 and math.isnan(sustained)
    # a probe row at or after the last human episode is not a probe of this block (defensive)
    assert participant_endpoints(_probes((1, True), (2, False)), 2, True, 1) == (1, 1)
    first, sustained = participant_endpoints(_probes((1, True), (2, True)), 2, False, 1)
    assert first == 1 and math.isnan(sustained)


def test_the_table_gives_median_and_quartiles_of_those_that_reached_success():
    outcomes = pd.DataFrame(
        {
            "task": [1] * 5,
            "tested": [True] * 5,
            "success": [True, True, True, True, False],
            "probes": [9] * 5,
            "episodes_to_first_success": [2.0, 4.0, 6.0, 10.0, float("nan")],
            "episodes_to_sustained_success": [4.0, 4.0, float("nan"), 12.0, float("nan")],
        }
    )
    retrain = pd.DataFrame(
        {"task": [], "total_episodes_to_first_success": [], "total_episodes_to_sustained_success": []}
    )
    table = success_episodes(outcomes, retrain, [], [1])
    assert list(table["endpoint"]) == ["episodes_to_first_success", "episodes_to_sustained_success"]
    sustained = table.iloc[1]
    assert (sustained["n"], sustained["not_reached"], sustained["median"]) == (3, 2, 4.0)
    row = table.iloc[0]
    assert (row["method"], row["n"], row["not_reached"]) == ("human-guided", 4, 1)
    assert (row["median"], row["q1"], row["q3"]) == (5.0, 3.5, 7.0)
    assert row["mean"] == 5.5
