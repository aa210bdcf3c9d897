"""The ratio of KM medians to the reference with a paired bootstrap CI, per sweep cell."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from coadapt_study.analysis.comparison.ratio import RATIO_COLUMNS, ratio_to_reference
from coadapt_study.errors import AnalysisError

REF = [4, 6, 8, 10, 12, 14, 16, 18, 20, 22]


def _one(table: pd.DataFrame, **where) -> pd.Series:
    rows = table
    for k, v in where.items():
        rows = rows[rows[k] == v]
    assert len(rows) == 1, where
    return rows.iloc[0]


def test_the_ratio_is_the_quotient_of_the_hand_medians(frame_of):
    frame = frame_of({"ppo_only": REF, "coadaptive": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]})
    row = _one(ratio_to_reference(frame, 40, n_boot=300), arm="coadaptive")
    # medians: 5 (S(5) = 1/2 exactly) over 12 (S(12) = 1/2 exactly)
    assert (row["median"], row["reference_median"]) == (5.0, 12.0)
    assert row["ratio"] == pytest.approx(5 / 12) and row["relation"] == "=" and row["pairs"] == 10
    assert list(ratio_to_reference(frame, 40, n_boot=10).columns) == list(RATIO_COLUMNS)


def test_the_bootstrap_is_paired_the_same_units_resampled_in_both_arms(frame_of):
    # every unit needs exactly half the reference's episodes: any paired resample gives 0.5; an
    # unpaired one would not
    frame = frame_of({"ppo_only": REF, "coadaptive": [v // 2 for v in REF]})
    row = _one(ratio_to_reference(frame, 40, n_boot=2000), arm="coadaptive")
    assert row["ratio"] == 0.5 and (row["ci_low"], row["ci_high"]) == (0.5, 0.5)
    assert row["verdict"] == "faster" and not row["crosses_one"]


def test_an_arm_like_the_reference_cannot_be_told_apart(frame_of):
    frame = frame_of({"ppo_only": REF, "disturbance": REF})
    row = _one(ratio_to_reference(frame, 40, n_boot=500), arm="disturbance")
    assert row["ratio"] == 1.0 and row["crosses_one"] and row["verdict"] == "cannot tell"


def test_open_ended_ratios_are_bounds_and_neither_reached_is_undefined(frame_of):
    never = [None] * 10
    frame = frame_of({"ppo_only": REF, "dapg": never})
    row = _one(ratio_to_reference(frame, 40, n_boot=300), arm="dapg")
    assert row["relation"] == ">" and row["ratio"] == pytest.approx(40 / 12)
    assert (
        math.isinf(row["ci_high"])
        and row["reported"].startswith(">3.33 [")
        and row["reported"].endswith("∞]")
    )
    assert row["verdict"] == "slower" and math.isnan(row["median"])
    frame = frame_of({"ppo_only": never, "coadaptive": REF})
    row = _one(ratio_to_reference(frame, 40, n_boot=300), arm="coadaptive")
    assert row["relation"] == "<" and row["ratio"] == pytest.approx(12 / 40) and row["ci_low"] == 0.0
    frame = frame_of({"ppo_only": never, "dapg": never})
    row = _one(ratio_to_reference(frame, 40, n_boot=300), arm="dapg")
    assert row["relation"] == "undefined" and math.isnan(row["ratio"]) and row["crosses_one"]
    assert row["undefined_share"] == 1.0 and row["reported"] == "undefined [–, –]"


def test_resamples_reaching_neither_median_are_left_out_and_counted(frame_of):
    frame = frame_of({"ppo_only": [3, None, None, None], "coadaptive": [None, 2, 2, None]})
    row = _one(ratio_to_reference(frame, 40, n_boot=2000), arm="coadaptive")
    assert 0.0 < row["undefined_share"] < 1.0 and "reached neither median" in row["note"]


def test_sweep_cells_are_grouped_by_their_key_columns_and_seeded_independently(frame_of):
    def cell(i: int, share: float, arm: list) -> pd.DataFrame:
        return frame_of({"ppo_only": REF, "coadaptive": arm}).assign(cell=i, **{"regime.human_share": share})

    fast, slow = [v // 2 for v in REF], [v + 10 for v in REF]
    sweep = pd.concat([cell(0, 0.2, fast), cell(1, 0.5, slow), cell(2, 0.8, REF)], ignore_index=True)
    table = ratio_to_reference(sweep, 40, n_boot=400, seed=3)
    assert list(table.columns[:2]) == ["cell", "regime.human_share"]
    assert table["regime.human_share"].tolist() == [0.2, 0.5, 0.8]
    assert table["verdict"].tolist() == ["faster", "slower", "cannot tell"]
    alone = ratio_to_reference(sweep[sweep["cell"] == 1], 40, n_boot=400, seed=3)
    assert (alone["ci_low"].item(), alone["ci_high"].item()) == (table["ci_low"][1], table["ci_high"][1])
    explicit = ratio_to_reference(sweep, 40, n_boot=50, keys=["regime.human_share"])
    assert list(explicit.columns[:1]) == ["regime.human_share"]


def test_missing_reference_units_or_keys_are_rows_or_errors(frame_of):
    table = ratio_to_reference(frame_of({"coadaptive": REF}), 40, n_boot=10)
    assert "the reference arm 'ppo_only' has no runs" in table["note"].item()
    table = ratio_to_reference(frame_of({"ppo_only": REF[:1], "coadaptive": REF[:1]}), 40, n_boot=10)
    assert "1 unit(s) in common" in table["note"].item()
    with pytest.raises(AnalysisError, match=r"sweep\.csv: no column 'cell' to group the cells by"):
        ratio_to_reference(frame_of({"ppo_only": REF}), 40, keys=["cell"])
    with pytest.raises(AnalysisError, match="unit 'U01' appears more than once"):
        doubled = pd.concat([frame_of({"ppo_only": REF})] * 2)
        ratio_to_reference(doubled, 40, keys=[])
    with pytest.raises(AnalysisError, match="resamples must be ≥ 1"):
        ratio_to_reference(frame_of({"ppo_only": REF}), 40, n_boot=0)


def test_the_same_seed_gives_the_same_table(frame_of):
    rng = np.random.default_rng(0)
    frame = frame_of({"ppo_only": list(rng.integers(1, 40, 10)), "coadaptive": list(rng.integers(1, 40, 10))})
    a = ratio_to_reference(frame, 40, n_boot=500, seed=1)
    b = ratio_to_reference(frame, 40, n_boot=500, seed=1)
    pd.testing.assert_frame_equal(a, b)
