"""What the importance rules did, per arm: the summary of ``arm_diagnostics.csv`` in ``comparison.md``."""

from __future__ import annotations

import math

import pandas as pd

from coadapt_study.analysis.comparison.report import comparison_markdown
from coadapt_study.analysis.comparison.rule_diagnostics import (
    ARM_DIAGNOSTICS_FILE,
    SUMMARY_COLUMNS,
    read_rule_diagnostics,
    rule_markdown,
    rule_summary,
)


def _updates(arm: str, human_ticks: list[int], r0_q50: list[float], task: int = 1) -> pd.DataFrame:
    n = len(human_ticks)
    frame = pd.DataFrame({"arm": arm, "task": task, "unit": "P01", "update": range(1, n + 1),
                          "human_ticks": human_ticks, "r0_q50": r0_q50})  # fmt: skip
    for column in SUMMARY_COLUMNS:
        if column not in frame:
            frame[column] = 0.25
    return frame


def test_the_summary_is_the_median_over_the_updates_with_a_human_moved_tick():
    frame = pd.concat([_updates("coadaptive", [300, 200, 100, 0], [0.5, 0.7, 0.9, math.nan]),
                       _updates("coadaptive_decoupled", [0, 0], [math.nan, math.nan])])  # fmt: skip
    summary = rule_summary(frame)
    assert list(summary["arm"]) == ["coadaptive", "coadaptive_decoupled"]
    coadaptive = summary.iloc[0]
    assert coadaptive["updates"] == 3 and coadaptive["r0_q50"] == 0.7  # the autonomous update is left out
    assert summary.iloc[1]["updates"] == 0 and math.isnan(summary.iloc[1]["r0_q50"])


def test_comparison_md_has_a_rule_table_per_task_when_the_diagnostics_are_given(frame_of):
    from coadapt_study.analysis.comparison.arm_stats import comparison_stats

    frame = frame_of({"ppo_only": [5, 6, 7], "coadaptive": [2, 3, 4]})
    stats = comparison_stats(frame, 40, n_boot=100)
    diagnostics = _updates("coadaptive", [300, 100], [0.5, 0.7])
    text = comparison_markdown(frame, stats, 40, diagnostics=diagnostics)
    row = next(line for line in text.splitlines() if line.startswith("| `coadaptive` | 2 |"))
    assert "| 0.6 |" in row  # the median of the two updates' r0 medians
    assert "r0 median" in text and "no gradient, epoch 1" in text
    assert "What the importance rule did" not in comparison_markdown(frame, stats, 40)
    assert rule_markdown(diagnostics, task=2) == []


def test_the_table_is_read_from_the_comparisons_csv_or_is_absent(tmp_path):
    assert read_rule_diagnostics(tmp_path) is None
    (tmp_path / ARM_DIAGNOSTICS_FILE).write_text("\n")  # what pandas writes for no rows
    assert read_rule_diagnostics(tmp_path) is None
    _updates("coadaptive", [10], [0.4]).to_csv(tmp_path / ARM_DIAGNOSTICS_FILE, index=False)
    read = read_rule_diagnostics(tmp_path)
    assert read is not None and list(read["r0_q50"]) == [0.4]


def test_a_table_written_before_a_column_existed_summarises_it_as_missing():
    frame = _updates("coadaptive", [10], [0.4]).drop(columns=["approx_kl_first_step"])
    assert math.isnan(rule_summary(frame).iloc[0]["approx_kl_first_step"])
