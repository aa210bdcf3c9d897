"""What the importance rules did, per arm: the summary of ``arm_diagnostics.csv`` in ``comparison.md``."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from coadapt_study.analysis.comparison.report import comparison_markdown
from coadapt_study.analysis.comparison.rule_diagnostics import (
    ARM_DIAGNOSTICS_FILE,
    RULE_SUMMARY_FILE,
    SUMMARY_COLUMNS,
    read_rule_diagnostics,
    rule_markdown,
    rule_summary,
    summarise_rule_diagnostics,
)
from coadapt_study.analysis.results_tables import ship_results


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


def test_a_shipped_comparison_or_sweep_keeps_the_summary_not_the_per_update_table(tmp_path):
    compare, sweep = tmp_path / "cmp", tmp_path / "sw"
    compare.mkdir()
    _updates("coadaptive", [300, 100, 0], [0.5, 0.7, 0.1]).to_csv(compare / ARM_DIAGNOSTICS_FILE, index=False)
    pd.DataFrame({"arm": ["ppo_only"], "task": [1]}).to_csv(compare / "comparison.csv", index=False)
    for cell, q50 in (("a=1", [0.2, 0.4]), ("a=2", [0.8, 0.9])):
        (sweep / "cells" / cell).mkdir(parents=True)
        _updates("coadaptive", [5, 5], q50).to_csv(sweep / "cells" / cell / ARM_DIAGNOSTICS_FILE, index=False)
    pd.DataFrame({"cell": ["a=1"], "arm": ["ppo_only"]}).to_csv(sweep / "sweep.csv", index=False)

    assert summarise_rule_diagnostics(tmp_path / "none") is None
    swept = summarise_rule_diagnostics(sweep)
    assert list(swept.columns[:3]) == ["cell", "task", "arm"]
    assert list(swept["cell"]) == ["a=1", "a=2"]
    assert list(swept["r0_q50"]) == [pytest.approx(0.3), pytest.approx(0.85)]  # each cell's own median

    written = ship_results(compare, tmp_path / "shipped", command="coadapt compare ...", rule="behaviour",
                           endpoint="episodes_to_sustained_success")  # fmt: skip
    names = [p.name for p in written]
    assert RULE_SUMMARY_FILE in names and ARM_DIAGNOSTICS_FILE not in names
    shipped = pd.read_csv(tmp_path / "shipped" / RULE_SUMMARY_FILE)
    assert list(shipped["updates"]) == [2] and list(shipped["r0_q50"]) == [0.6]
    assert RULE_SUMMARY_FILE in (tmp_path / "shipped" / "README.md").read_text()


def test_a_sweeps_cells_are_summarised_in_the_grids_order_not_by_folder_name(tmp_path):
    for cell, q50 in (("x=9", [0.2]), ("x=10", [0.8]), ("y=1", [0.5])):
        (tmp_path / "cells" / cell).mkdir(parents=True)
        _updates("coadaptive", [5], q50).to_csv(tmp_path / "cells" / cell / ARM_DIAGNOSTICS_FILE, index=False)
    pd.DataFrame({"cell": ["x=9", "x=9", "x=10"], "arm": ["ppo_only", "coadaptive", "ppo_only"]}).to_csv(
        tmp_path / "sweep.csv", index=False
    )
    swept = summarise_rule_diagnostics(tmp_path)
    assert list(swept["cell"]) == ["x=9", "x=10", "y=1"]  # the table's order, then unlisted cells by name
    assert list(swept["r0_q50"]) == [0.2, 0.8, 0.5]
