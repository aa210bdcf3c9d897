"""Episodes to success of a participant: probe tests (in silico) and the block's test, one rule."""

from __future__ import annotations

import math

import pandas as pd

from coadapt_study.analysis.outcomes import episodes_to_success, participant_episodes_to_success


def _probes(*pairs: tuple[int, bool]) -> pd.DataFrame:
    return pd.DataFrame({"episode": [e for e, _ in pairs], "success": [ok for _, ok in pairs]})


def test_without_probes_a_successful_participant_needed_the_episodes_used():
    assert participant_episodes_to_success(_probes(), 7, True) == 7
    assert math.isnan(participant_episodes_to_success(_probes(), 7, False))
    assert math.isnan(participant_episodes_to_success(_probes(), 7, None))  # never tested


def test_probes_credit_the_episode_after_which_every_later_test_succeeded():
    # robot alone succeeded after episode 3, failed after 4, then held from episode 5 to the end (test, 8)
    probes = _probes((1, False), (2, False), (3, True), (4, False), (5, True), (6, True), (7, True))
    assert participant_episodes_to_success(probes, 8, True) == 5
    # the final test failing cancels every earlier probe success
    assert math.isnan(participant_episodes_to_success(probes, 8, False))
    # a probe row at or after the last human episode is not a probe of this block (defensive)
    assert participant_episodes_to_success(_probes((1, True), (2, False)), 2, True) == 1


def test_the_table_gives_median_and_quartiles_of_those_that_reached_success():
    outcomes = pd.DataFrame(
        {
            "task": [1] * 5,
            "tested": [True] * 5,
            "success": [True, True, True, True, False],
            "episodes_to_success": [2.0, 4.0, 6.0, 10.0, float("nan")],
        }
    )
    row = episodes_to_success(outcomes, pd.DataFrame({"task": [], "total_episodes_to_success": []}), [], [1])
    row = row.iloc[0]
    assert (row["method"], row["n"], row["not_reached"]) == ("human-guided", 4, 1)
    assert (row["median"], row["q1"], row["q3"]) == (5.0, 3.5, 7.0)
    assert row["mean"] == 5.5
