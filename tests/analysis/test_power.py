"""Resampling power of the planned tests, against values computed by hand."""

from __future__ import annotations

import matplotlib.figure
import numpy as np
import pandas as pd
import pytest

from coadapt_study.analysis.figures import power_figure
from coadapt_study.analysis.inference import MEASURE_COLUMNS, SUCCESS, VIBROTACTILE, VISUAL_ONLY
from coadapt_study.analysis.power import (
    POWER_COLUMNS,
    Pool,
    draw_notes,
    pool_power,
    simulate_power,
    split_pools,
)
from coadapt_study.errors import AnalysisError


def _separated(per_arm: int = 10) -> pd.DataFrame:
    """Every vibrotactile participant succeeds in task 1, no visual-only one does; Likert all 3."""
    rows = []
    for arm, ok in ((VIBROTACTILE, 1.0), (VISUAL_ONLY, 0.0)):
        for i in range(per_arm):
            pid = f"{arm[:3]}{i}"
            rows.append((pid, arm, 1, SUCCESS, ok))
            rows.append((pid, arm, 0, "likert:calm", 3.0))
    return pd.DataFrame(rows, columns=MEASURE_COLUMNS)


def test_draws_without_replacement_while_the_arm_is_large_enough():
    pool = Pool(_separated(4))
    cohort = pool.draw(3, np.random.default_rng(0))
    per_arm = cohort.loc[cohort["outcome"] == SUCCESS].groupby("arm")["participant"].nunique()
    assert per_arm.to_dict() == {VIBROTACTILE: 3, VISUAL_ONLY: 3}
    originals = cohort["participant"].str.split("#").str[0]
    assert originals.nunique() == 6  # no participant twice
    big = pool.draw(6, np.random.default_rng(0))  # more than the 4 per arm: with replacement
    assert big.loc[big["outcome"] == SUCCESS, "participant"].nunique() == 12


def test_separated_success_has_power_one_at_five_and_zero_at_two_per_arm():
    # Fisher 5/5 vs 0/5: p = 2 / C(10,5) = 0.0079 < 0.05 in every draw; 2/2 vs 0/2: p = 2 / C(4,2) = 1/3.
    # 50 per arm: at least 10 x 5, so the cohorts are resampled
    table, draws = simulate_power(_separated(50), [2, 5], 20, [1], [("calm", "I was calm.")], seed=1)
    assert set(table["draw"]) == {"resampled"} and set(table["cohorts"]) == {20}
    assert list(table.columns) == POWER_COLUMNS
    success = table.loc[table["outcome"] == "task 1: test success"].set_index("n")
    assert success.loc[5, "power"] == 1.0 and success.loc[2, "power"] == 0.0
    # Clopper-Pearson for 20/20: lower bound 0.025 ** (1/20)
    assert success.loc[5, "ci_low"] == pytest.approx(0.025 ** (1 / 20))
    assert success.loc[2, "ci_high"] == pytest.approx(1 - 0.025 ** (1 / 20))
    assert success.loc[5, "reported"] == f"1.00 [{0.025 ** (1 / 20):.2f}, 1.00]"
    assert success.loc[2, "reported"] == f"0.00 [0.00, {1 - 0.025 ** (1 / 20):.2f}]"
    assert success.loc[5, "pool_spread"] == "1.00–1.00"  # one pool
    calm = table.loc[table["outcome"].str.startswith("calm")]
    assert (calm["power"] == 0.0).all()  # identical answers in both arms never differ
    # two sizes x 20 draws x five planned tests (success, first and sustained success, calm, dominance;
    # the two endpoints and dominance have no data and cannot run)
    assert len(draws) == 2 * 20 * 5


def test_power_is_reproducible_for_a_seed():
    a, _ = simulate_power(_separated(), [3], 10, [1], [], seed=4)
    b, _ = simulate_power(_separated(), [3], 10, [1], [], seed=4)
    pd.testing.assert_frame_equal(a, b)


def test_a_pool_under_ten_times_the_cohort_is_dealt_into_disjoint_fresh_cohorts():
    pool = Pool(_separated(10))
    cohorts = pool.fresh_cohorts(3, 100, np.random.default_rng(0))
    assert len(cohorts) == 3  # 10 per arm fill three cohorts of 3
    originals = [set(c["participant"].str.split("#").str[0]) for c in cohorts]
    assert all(len(o) == 6 for o in originals)
    assert all(not (a & b) for i, a in enumerate(originals) for b in originals[i + 1 :])  # disjoint
    assert len(pool.fresh_cohorts(3, 2, np.random.default_rng(0))) == 2  # at most `resamples` of them
    table, _ = simulate_power(_separated(10), [2, 3], 50, [1], [], seed=0)
    drawn = table[table["outcome"] == "task 1: test success"].set_index("n")
    assert drawn.loc[2, "draw"] == "fresh" and drawn.loc[2, "cohorts"] == 5  # 10 < 10 x 2
    assert drawn.loc[3, "cohorts"] == 3
    assert [note.split(":")[0] for note in draw_notes(table)] == ["n = 2", "n = 3"]
    resampled, _ = simulate_power(_separated(20), [2], 50, [1], [], seed=0)
    assert set(resampled["draw"]) == {"resampled"} and draw_notes(resampled) == []


def test_pools_are_disjoint_equal_and_reproducible():
    measures = _separated(9)
    parts = split_pools(measures, 2, seed=3)
    ids = [set(p["participant"]) for p in parts]
    assert not (ids[0] & ids[1]) and len(ids[0]) == len(ids[1]) == 8  # 4 per arm each; one per arm left out
    assert all(p.groupby("arm")["participant"].nunique().tolist() == [4, 4] for p in parts)
    again = split_pools(measures, 2, seed=3)
    assert [set(p["participant"]) for p in again] == ids
    with pytest.raises(AnalysisError, match="the 2 pool\\(s\\) hold 4 participants"):
        simulate_power(measures, [5], 10, [1], [], pools=2)


def _coin_flips(per_arm: int, p_vib: float, p_vis: float, seed: int) -> pd.DataFrame:
    """Task-1 success drawn per participant (a true difference in success rates); Likert all 3."""
    rng = np.random.default_rng(seed)
    rows = []
    for arm, p in ((VIBROTACTILE, p_vib), (VISUAL_ONLY, p_vis)):
        for i in range(per_arm):
            pid = f"{arm[:3]}{i}"
            rows.append((pid, arm, 1, SUCCESS, float(rng.random() < p)))
            rows.append((pid, arm, 0, "likert:calm", 3.0))
    return pd.DataFrame(rows, columns=MEASURE_COLUMNS)


def test_the_table_gives_the_spread_between_pools_and_where_each_effect_comes_from():
    measures = _coin_flips(400, 0.9, 0.3, seed=2)  # four pools of 100 per arm: 10 x 10
    table, draws = simulate_power(measures, [5, 10], 40, [1], [("calm", "I was calm.")], seed=0, pools=4)
    per_pool = pool_power(draws)
    success = table[table["outcome"] == "task 1: test success"].set_index("n")
    for n in (5, 10):
        powers = per_pool[(per_pool["n"] == n) & (per_pool["outcome"] == "task 1: test success")]["power"]
        assert len(powers) == 4 and success.loc[n, "pools"] == 4
        assert success.loc[n, "pool_power_min"] == powers.min()
        assert success.loc[n, "pool_power_max"] == powers.max()
        assert success.loc[n, "pool_power_sd"] == pytest.approx(powers.std(ddof=1))
        assert success.loc[n, "power"] == pytest.approx(powers.mean())  # equal cohorts in every pool
        assert success.loc[n, "cohorts"] == 4 * 40 and success.loc[n, "draw"] == "resampled"
    assert success.loc[10, "power"] > success.loc[5, "power"]
    sources = dict(zip(table["test"], table["source"], strict=False))
    assert sources["Fisher's exact test"] == "simulation"
    assert sources["Mann-Whitney U, Holm-adjusted across the Likert items"] == "persona_model"


def test_the_power_figure_names_the_importance_rule(tmp_path, monkeypatch):
    titles: list[str] = []
    real = matplotlib.figure.Figure.suptitle
    monkeypatch.setattr(
        matplotlib.figure.Figure, "suptitle", lambda self, t, **k: titles.append(t) or real(self, t, **k)
    )
    table, _ = simulate_power(_separated(50), [5], 5, [1], [("calm", "I was calm.")], seed=1)
    power_figure(table.assign(rule="decoupled"), tmp_path / "power.png")
    assert titles and "importance rule: decoupled" in titles[0]
