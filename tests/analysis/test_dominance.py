"""Dominance table and trend from a hand-built episodes.csv."""

from __future__ import annotations

import pytest

from coadapt_study.analysis.dominance import dominance_matrix, dominance_table, dominance_trend
from coadapt_study.analysis.loading import load_study

from .conftest import episode_row


@pytest.fixture
def study(make_root):
    def rows(pid, cond, values):
        out = [episode_row(pid, cond, 1, "human", i + 1, dominance=v) for i, v in enumerate(values)]
        return [*out, episode_row(pid, cond, 1, "test", 1, dominance=1.0)]

    root = make_root(
        {
            "P01": {
                "condition": "vibrotactile_visual",
                "episodes": rows("P01", "vibrotactile_visual", [0.2, 0.5, 0.9]),
            },
            "P02": {"condition": "visual", "episodes": rows("P02", "visual", [0.4, 0.7])},
        }
    )
    return load_study(root, check_step_schemas=False)


def test_table_holds_human_episodes_only(study):
    table = dominance_table(study.episodes)
    assert list(table.columns) == ["participant", "condition", "task", "episode", "dominance"]
    assert table[["participant", "episode", "dominance"]].values.tolist() == [
        ["P01", 1, 0.2],
        ["P01", 2, 0.5],
        ["P01", 3, 0.9],
        ["P02", 1, 0.4],
        ["P02", 2, 0.7],
    ]
    assert set(table["condition"]) == {"vibrotactile_visual", "visual"}


def test_trend_compares_episode_one_with_each_last_episode(study):
    trend = dominance_trend(dominance_matrix(dominance_table(study.episodes), 1))
    assert trend.first.mean == pytest.approx(0.3) and trend.first.n == 2
    assert trend.last.mean == pytest.approx(0.8)
    assert trend.first.sd == pytest.approx(0.1414, abs=1e-4)
    sentence = trend.sentence()
    assert sentence.startswith("Dominance rose from 0.30 ± 0.14 in episode 1 to 0.80 ± 0.14")
    assert "n = 2 participants" in sentence


def test_matrix_leaves_gaps_for_shorter_participants(study):
    matrix = dominance_matrix(dominance_table(study.episodes), 1)
    mean, sd, n = matrix.band
    assert n.tolist() == [2, 2, 1]
    assert mean[2] == pytest.approx(0.9) and sd[2] == 0.0


def test_task_without_rows_gives_an_empty_trend(study):
    trend = dominance_trend(dominance_matrix(dominance_table(study.episodes), 2))
    assert trend.first.n == 0
    assert "No human-phase dominance" in trend.sentence()
