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
    # every resample's ratio is at least 40 over its reference median: a verdict, and an upper CI end
    # that is a bound (above the 97.5 % point of those lower bounds), not ∞
    assert row["ci_high_relation"] == ">" and math.isfinite(row["ci_high"]) and row["ci_high"] > 1.0
    assert row["reported"].startswith(">3.33 [") and row["reported"].endswith(f"> {row['ci_high']:.2f}]")
    assert "∞" not in row["reported"] and row["above_one_share"] == 1.0
    assert row["verdict"] == "slower" and math.isnan(row["median"])
    frame = frame_of({"ppo_only": never, "coadaptive": REF})
    row = _one(ratio_to_reference(frame, 40, n_boot=300), arm="coadaptive")
    assert row["relation"] == "<" and row["ratio"] == pytest.approx(12 / 40)
    assert row["ci_low_relation"] == "<" and row["ci_low"] > 0.0 and "[< " in row["reported"]
    frame = frame_of({"ppo_only": never, "dapg": never})
    row = _one(ratio_to_reference(frame, 40, n_boot=300), arm="dapg")
    assert row["relation"] == "undefined" and math.isnan(row["ratio"]) and row["crosses_one"]
    assert row["undefined_share"] == 1.0 and row["reported"] == "undefined [–, –]"
    assert (row["ci_low_relation"], row["ci_high_relation"]) == ("?", "?")


def test_a_reference_median_missing_in_some_resamples_gives_a_bound_not_zero(frame_of):
    # the reference reaches its median (12) only just: 5 of 10 succeed; many resamples draw fewer
    # successes and do not reach it. The arm succeeds early in every unit, so each such resample's ratio
    # is below (its median) / 40 < 1: on one side of 1, and the lower CI end is a bound, never 0
    ref = [4, 6, 8, 10, 12, None, None, None, None, None]
    frame = frame_of({"ppo_only": ref, "coadaptive": [1, 1, 2, 2, 3, 3, 4, 4, 5, 5]})
    row = _one(ratio_to_reference(frame, 40, n_boot=2000), arm="coadaptive")
    assert row["relation"] == "=" and row["ratio"] == pytest.approx(3 / 12)
    assert row["ci_low_relation"] == "<" and 0.0 < row["ci_low"] < 1.0
    assert "0.00" not in row["reported"] and row["reported"].startswith("0.25 [< ")
    assert row["below_one_share"] == 1.0 and row["undefined_share"] == 0.0 and row["verdict"] == "faster"


def test_more_than_2_5_percent_undefined_resamples_leave_no_verdict(frame_of):
    # a sweep cell like docs/sweeps.md's Task 2 share 0.3: the reference succeeds in 2 of 10 units
    # (median not reached), the arm in 6 of 10 (median 185 at cap 200). Resamples that reach neither
    # median cannot be placed on a side of 1 and count as cannot tell
    ref = [50, 120, None, None, None, None, None, None, None, None]
    arm = [20, 60, 100, 150, 185, 190, None, None, None, None]
    row = _one(ratio_to_reference(frame_of({"ppo_only": ref, "coadaptive": arm}), 200), arm="coadaptive")
    assert row["relation"] == "<" and row["ratio"] == pytest.approx(185 / 200)
    assert row["undefined_share"] > 0.025 and row["verdict"] == "cannot tell" and row["crosses_one"]
    assert row["below_one_share"] < 0.975
    assert row["below_one_share"] + row["above_one_share"] + row["undefined_share"] == pytest.approx(1.0)
    assert row["ci_low"] != 0.0 and row["ci_high_relation"] in (">", "?") and "0.00" not in row["reported"]
    assert "count as cannot tell" in row["note"]


@pytest.mark.parametrize("seed", range(12))
def test_the_verdict_is_where_the_ci_excludes_one(frame_of, seed):
    rng = np.random.default_rng(seed)

    def arm(p_fail: float, scale: float) -> list:
        return [None if rng.random() < p_fail else int(rng.integers(1, scale)) for _ in range(10)]

    frame = frame_of({"ppo_only": arm(0.4, 40), "coadaptive": arm(0.2, 15)})
    row = _one(ratio_to_reference(frame, 40, n_boot=400, seed=seed), arm="coadaptive")
    upper_below = row["ci_high_relation"] == "=" and row["ci_high"] < 1.0
    lower_above = row["ci_low_relation"] == "=" and row["ci_low"] > 1.0
    if row["relation"] != "undefined":
        assert (row["verdict"] == "faster") == upper_below
        assert (row["verdict"] == "slower") == lower_above
    assert row["verdict"] == "cannot tell" or max(row["below_one_share"], row["above_one_share"]) >= 0.975
    assert row["ci_low"] != 0.0 and not math.isinf(row["ci_high"])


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
