"""The per-episode forces of a comparison's or a sweep's arm runs, and the ratchet test on each run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from coadapt_study.analysis.force_trajectory import (
    AI_RISE_N,
    FORCES_FILE,
    RATCHET_FILE,
    arm_runs,
    episode_forces,
    ratchet_summary,
    ratchets,
    write_force_tables,
)
from coadapt_study.analysis.results_tables import result_folder, ship_results
from coadapt_study.cli.app import app
from coadapt_study.errors import AnalysisError
from coadapt_study.recording.records import ARM_CURVE_COLUMNS

#: Per run: the AI's press, the human's press and the test after each episode (NaN: no test).
RATCHETING = ([150.0, 200.0, 260.0], [60.0, 30.0, 10.0], [0.9, 1.1, 1.4])
KEY = "tasks.task1.z_offset_m"  # a grid key is a dotted protocol path
STEADY = ([150.0, 160.0, 158.0, 157.0], [60.0, 62.0, 61.0, 0.0], [1.0, 1.0, 0.5, 0.3])


def _curve(ai: list[float], human: list[float], test: list[float]) -> pd.DataFrame:
    frame = pd.DataFrame(0.0, index=range(len(ai)), columns=ARM_CURVE_COLUMNS)
    frame["episode"] = range(1, len(ai) + 1)
    frame["f_ai_mean_n"], frame["f_human_mean_n"], frame["test_mae_ratio"] = ai, human, test
    frame["stiffness_z_mean"] = 100.0
    frame["success"] = [t <= 0.12 for t in test]
    return frame


def _comparison(folder: Path, runs: dict[tuple[str, str], tuple]) -> Path:
    """A ``coadapt compare`` output: ``comparison.csv`` and one arm run folder per (arm, unit)."""
    folder.mkdir(parents=True)
    rows = []
    for (arm, unit), series in runs.items():
        run = folder / "arms" / f"T1-{arm}-{unit}"
        run.mkdir(parents=True)
        _curve(*series).to_csv(run / "learning_curve.csv", index=False)
        rows.append({"arm": arm, "task": 1, "unit": unit, "seed": 0, "episodes_run": len(series[0])})
    pd.DataFrame(rows).to_csv(folder / "comparison.csv", index=False)
    return folder


@pytest.fixture
def compare_out(tmp_path: Path) -> Path:
    slow = ([150.0, 190.0, 250.0, 280.0], [60.0, 40.0, 20.0, 5.0], [1.0, 1.2, 1.3, 1.5])
    return _comparison(tmp_path / "compare", {
        ("coadaptive", "P01"): RATCHETING, ("coadaptive", "P02"): slow, ("coadaptive", "P03"): STEADY,
        ("coadaptive_recomputed", "P01"): STEADY,
    })  # fmt: skip


def test_forces_are_the_median_over_the_units_that_ran_each_episode(compare_out):
    forces = episode_forces(arm_runs(compare_out))
    coadaptive = forces[forces["arm"] == "coadaptive"].set_index("episode")
    assert list(coadaptive["units"]) == [3, 3, 3, 2]  # P01 stopped after 3 episodes
    assert coadaptive.loc[2, "f_ai_mean_n"] == 190.0  # median of 200, 190, 160
    assert coadaptive.loc[4, "f_ai_mean_n"] == pytest.approx((280.0 + 157.0) / 2)
    assert coadaptive.loc[3, "test_mae_ratio"] == 1.3 and coadaptive.loc[1, "f_human_mean_n"] == 60.0
    assert list(forces["arm"]) == ["coadaptive"] * 4 + ["coadaptive_recomputed"] * 4
    assert list(forces.columns[:3]) == ["task", "arm", "episode"]


def test_a_run_ratchets_only_when_the_ai_rises_the_human_backs_off_and_the_test_worsens():
    assert ratchets(_curve(*RATCHETING))["ratchet"]
    ai, human, test = RATCHETING
    assert not ratchets(_curve(ai, human, [0.9, 0.3, 0.1]))["ratchet"]  # the AI learnt the press it lacked
    assert ratchets(_curve(ai, human, [0.5, 0.1, 0.23]))["ratchet"]  # passed, then pressed past the band
    assert not ratchets(_curve(ai, human, [0.5, 0.1, 0.2]))["ratchet"]  # worse, but within a band's width
    small = [150.0, 170.0, 150.0 + AI_RISE_N]
    assert not ratchets(_curve(small, human, test))["ratchet"]  # the AI rose by exactly the threshold
    assert not ratchets(_curve(ai, [10.0, 30.0, 60.0], test))["ratchet"]  # the human pressed harder


def test_a_runs_human_phase_ends_at_its_last_press_and_an_error_a_band_past_the_reference_overshoots():
    ai, human, test = RATCHETING
    assert ratchets(_curve(*RATCHETING))["overshoot"]
    assert not ratchets(_curve(ai, human, [1.0, 0.8, 1.0]))["overshoot"]  # 1.0: no contact, not too hard
    assert not ratchets(_curve(ai, human, [1.0, 1.1, 1.0]))["overshoot"]  # within a band of losing contact
    steady = ratchets(_curve(*STEADY))
    assert steady["human_episodes"] == 3 and steady["f_ai_last_n"] == 158.0  # the last pressed episode
    assert steady["test_best"] == 0.5 and steady["test_last"] == 0.5 and steady["test_final"] == 0.3
    alone = ratchets(_curve(ai, [0.0, 0.0, 0.0], test))
    assert not alone["ratchet"] and alone["human_episodes"] == 0 and np.isnan(alone["f_ai_first_n"])


def test_the_ratchet_summary_counts_the_units_that_ratcheted(compare_out):
    summary = ratchet_summary(arm_runs(compare_out)).set_index("arm")
    assert summary.loc["coadaptive", "units"] == 3 and summary.loc["coadaptive", "ratchet_units"] == 2
    assert summary.loc["coadaptive", "f_ai_first_n"] == 150.0
    assert summary.loc["coadaptive", "f_ai_last_n"] == 260.0  # median of 260, 280 and 158
    assert summary.loc["coadaptive", "overshoot_units"] == 2 and summary.loc["coadaptive", "test_best"] == 0.9
    assert summary.loc["coadaptive_recomputed", "ratchet_units"] == 0


def test_a_sweep_keeps_its_cell_columns_and_finds_its_runs_under_cells(tmp_path):
    out = tmp_path / "sweep"
    rows = []
    for cell, value, series in (("z=0.25", 0.25, RATCHETING), ("z=0.4", 0.4, STEADY)):
        comparison = _comparison(out / "cells" / cell, {("coadaptive", "P01"): series})
        rows.append(pd.read_csv(comparison / "comparison.csv").assign(cell=cell, **{KEY: value}))
    table = pd.concat(rows)
    table[["cell", KEY, "arm", "task", "unit", "seed", "episodes_run"]].to_csv(out / "sweep.csv", index=False)
    files = write_force_tables(out, tmp_path)
    assert [f.name for f in files] == [FORCES_FILE, RATCHET_FILE]
    summary = pd.read_csv(tmp_path / RATCHET_FILE)
    assert list(summary.columns[:4]) == ["cell", KEY, "task", "arm"]
    assert list(summary["ratchet_units"]) == [1, 0] and list(summary[KEY]) == [0.25, 0.4]
    forces = pd.read_csv(tmp_path / FORCES_FILE)
    assert list(forces.groupby("cell", sort=False).size()) == [3, 4]
    assert list(forces.columns[:5]) == ["cell", KEY, "task", "arm", "episode"]


def test_a_missing_curve_is_an_error_naming_it_and_tables_without_runs_give_no_forces(compare_out, tmp_path):
    (compare_out / "arms" / "T1-coadaptive-P02" / "learning_curve.csv").unlink()
    with pytest.raises(AnalysisError, match=r"T1-coadaptive-P02/learning_curve\.csv: the arm run's"):
        write_force_tables(compare_out, tmp_path)
    copied = tmp_path / "copied"
    copied.mkdir()
    (copied / "comparison.csv").write_bytes((compare_out / "comparison.csv").read_bytes())
    assert arm_runs(copied) is None and write_force_tables(copied, tmp_path) == []


def test_coadapt_results_ship_writes_the_force_tables_of_the_arm_runs(compare_out, tmp_path):
    root = tmp_path / "repo"
    shipped = CliRunner().invoke(app, [
        "results", "ship", str(compare_out), "--name", "ratchet", "--command", "coadapt compare ...",
        "--rule", "behaviour", "--endpoint", "episodes_to_sustained_success", "--root", str(root),
    ])  # fmt: skip
    assert shipped.exit_code == 0, shipped.output
    folder = result_folder(root, "ratchet")
    assert (folder / FORCES_FILE).is_file() and (folder / RATCHET_FILE).is_file()
    assert "`forces.csv`, `ratchet.csv`" in (folder / "README.md").read_text(encoding="utf-8")
    again = ship_results(compare_out, folder, command="c", rule="r", endpoint="e", replace=True)
    assert pd.read_csv(folder / RATCHET_FILE).equals(
        ratchet_summary(arm_runs(compare_out)).reset_index(drop=True)
    )
    assert folder / FORCES_FILE in again
