"""The whole analysis over generated cohorts: every table and figure, the report, edge sizes."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
from matplotlib import image

from coadapt_study.analysis.api import analyze
from coadapt_study.recording.records import EPISODES_FILE, STEPS_DIR, steps_filename
from coadapt_study.testing.fake_cohort import generate_cohort

from .conftest import episode_row

FIGURES = [
    "likert",
    *(f"{kind}_task{t}" for t in (1, 2, 3) for kind in ("dominance", "curves", "force_error")),
]
TABLES = ["likert", "dominance", "outcomes", "success_rates", "actions", "success_episodes", "adaptation"]


def _non_blank(path) -> bool:
    pixels = image.imread(path)
    flat = pixels.reshape(-1, pixels.shape[-1])
    return float(pixels.var()) > 0 and len(np.unique(flat[::7], axis=0)) > 10


def test_every_figure_is_written_and_not_blank(small_result):
    assert set(FIGURES) <= set(small_result.figures)
    for name in FIGURES:
        path = small_result.out / f"{name}.png"
        assert path == small_result.figures[name] and path.is_file()
        assert _non_blank(path), name


def test_every_table_is_written_with_its_columns(small_result):
    for name in TABLES:
        assert (small_result.out / f"{name}.csv").is_file(), name
    dominance = pd.read_csv(small_result.out / "dominance.csv")
    assert list(dominance.columns) == ["participant", "condition", "task", "episode", "dominance"]
    outcomes = pd.read_csv(small_result.out / "outcomes.csv")
    assert {"condition", "episodes_used", "ended_early", "test_mae_n", "test_mae_ratio", "success"} <= set(
        outcomes
    )
    assert len(outcomes) == 4 * 3
    ets = pd.read_csv(small_result.out / "success_episodes.csv")
    assert {"human-guided", "PPO-only"} <= set(ets["method"])
    assert set(ets["endpoint"]) == {"episodes_to_first_success", "episodes_to_sustained_success"}
    assert {"episodes_to_first_success", "episodes_to_sustained_success"} <= set(outcomes)
    both = outcomes.dropna(subset=["episodes_to_first_success", "episodes_to_sustained_success"])
    assert (both["episodes_to_sustained_success"] >= both["episodes_to_first_success"]).all()


def test_success_follows_the_threshold(small_result):
    o = small_result.outcomes
    assert (o["success"] == (o["test_mae_ratio"] <= 0.12)).all()
    rates = small_result.success_rates.set_index(["task", "condition"])
    for task in (1, 2, 3):
        expected = 100 * (o.loc[o["task"] == task, "success"] == True).mean()  # noqa: E712
        assert rates.loc[(task, "all"), "success_rate_pct"] == expected


def test_report_links_figures_with_computed_sentences(small_result):
    text = small_result.report.read_text(encoding="utf-8")
    assert text.startswith("# ")
    for name in FIGURES:
        assert f"]({name}.png)" in text
    m = small_result.dominance
    first = m.loc[(m["task"] == 1) & (m["episode"] == 1), "dominance"]
    assert f"from {first.mean():.2f} ± {first.std():.2f} in episode 1" in text
    assert "## Missing or partial data" in text
    assert "| task | method |" in text  # tables rendered as markdown


def test_missing_files_are_listed_in_the_report_not_dropped(fresh_cohort, tmp_path):
    (fresh_cohort.data / "P01" / STEPS_DIR / steps_filename(1, "human", 2)).unlink()
    (fresh_cohort.data / "P02" / EPISODES_FILE).unlink()
    result = analyze(fresh_cohort.data, fresh_cohort.baseline, tmp_path / "out")
    text = result.report.read_text(encoding="utf-8")
    missing = text.split("## Missing or partial data", 1)[1]
    assert "| P01 | 1 | steps/task1_human_ep002.parquet missing" in missing
    assert "| P02 | – | episodes.csv missing" in missing
    assert "- 2 participants" in text
    assert set(result.outcomes["participant"]) == {"P01"}  # P02 has no episodes, but is counted and listed


def test_one_participant_without_baseline(tmp_path):
    cohort = generate_cohort(
        tmp_path / "c", participants=1, tasks=2, episodes=3, steps=40, seed=2, baseline_seeds=0, retrain=False
    )
    result = analyze(cohort.data, None, tmp_path / "out")
    text = result.report.read_text(encoding="utf-8")
    assert "- 1 participant:" in text
    assert "(n = 1)" in text
    assert not re.search(r"\bnan\b", text, re.IGNORECASE)
    assert "No PPO-only baseline was given" in text
    assert all(_non_blank(p) for p in result.figures.values())


def test_many_participants(tmp_path):
    cohort = generate_cohort(
        tmp_path / "c",
        participants=100,
        tasks=1,
        episodes=2,
        steps=20,
        seed=4,
        baseline_seeds=1,
        baseline_episodes=20,
    )
    result = analyze(cohort.data, cohort.baseline, tmp_path / "out")
    assert result.n_participants == 100
    assert result.likert.loc[result.likert["condition"] == "all", "n"].max() == 100


def test_empty_data_root_still_reports(tmp_path):
    (tmp_path / "participants").mkdir()
    result = analyze(tmp_path / "participants", None, tmp_path / "out")
    text = result.report.read_text(encoding="utf-8")
    assert "No participant data" in text and "participants.csv missing" in text


def test_analysis_never_imports_the_simulator():
    code = (
        "import sys\n"
        "import coadapt_study.analysis.api, coadapt_study.testing.fake_cohort\n"
        "import coadapt_study.cli.analyze, coadapt_study.bench.analyze\n"
        "heavy = ('mujoco', 'pinocchio', 'torch', 'stable_baselines3', 'pygame')\n"
        "print([m for m in heavy if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_task_without_any_data_is_stated(make_root, tmp_path):
    rows = [episode_row("P01", "visual", 1, "human", 1), episode_row("P01", "visual", 1, "test", 1)]
    root = make_root({"P01": {"condition": "visual", "episodes": rows, "answers": []}}, tasks=3, episodes=1)
    result = analyze(root, None, tmp_path / "out")
    text = result.report.read_text(encoding="utf-8")
    assert result.tasks == [1] and result.empty_tasks == [2, 3]
    assert "No participant or run has data for task 3." in text
    assert "| P01 | 2 | no episodes recorded for this task" in text


def test_analyze_writes_stats_csv_with_the_planned_tests(small_result):
    from coadapt_study.analysis.inference import STATS_COLUMNS

    frame = pd.read_csv(small_result.out / "stats.csv")
    assert list(frame.columns) == STATS_COLUMNS
    assert {"success_rate", "likert", "dominance"} <= set(frame["family"])
    ran = frame.loc[frame["p"].notna()]
    assert ((ran["p"] >= 0) & (ran["p"] <= 1) & (ran["p_adj"] >= ran["p"] - 1e-12)).all()
    assert "stats.csv" in small_result.report.read_text(encoding="utf-8")


def test_analysis_output_has_a_datapackage_that_frictionless_validates(small_result):
    import json

    import frictionless

    path = small_result.out / "datapackage.json"
    report = frictionless.validate(str(path))
    assert report.valid, report.flatten(["rowNumber", "fieldName", "type", "note"])
    package = json.loads(path.read_text(encoding="utf-8"))
    names = {r["path"] for r in package["resources"]}
    assert {"stats.csv", "outcomes.csv", "likert.csv"} <= names
    stats = next(r for r in package["resources"] if r["path"] == "stats.csv")
    assert [f["name"] for f in stats["schema"]["fields"]][:3] == ["family", "outcome", "test"]
    outcomes = next(r for r in package["resources"] if r["path"] == "outcomes.csv")
    units = {f["name"]: f.get("unit") for f in outcomes["schema"]["fields"]}
    assert units["test_mae_n"] == "N" and units["test_stiffness_z"] == "1/s^2"
    assert all(f["description"] for r in package["resources"] for f in r["schema"]["fields"])


def test_an_interrupted_run_is_named_under_data_issues_and_kept_out_of_the_tables(fresh_cohort, tmp_path):
    runs = sorted((fresh_cohort.data).glob("P*/retrain/task*/s*"))
    assert runs, "the generated cohort has a retrained model"
    run = runs[0]
    aside = run.with_name(f"{run.name}.incomplete-20250101T000000Z")
    shutil.copytree(run, aside)
    base_runs = sorted(p for p in fresh_cohort.baseline.iterdir() if p.is_dir())
    shutil.copytree(base_runs[0], base_runs[0].with_name(f"{base_runs[0].name}.incomplete-20250101T000000Z"))
    result = analyze(fresh_cohort.data, fresh_cohort.baseline, tmp_path / "out")
    assert len(result.retrain) and ".incomplete-" not in result.retrain.to_csv()
    text = result.report.read_text(encoding="utf-8")
    retrained = text.split("### Retrained models", 1)[1].split("\n## ", 1)[0]
    assert ".incomplete-" not in retrained
    issues = pd.read_csv(tmp_path / "out" / "issues.csv")
    reasons = " ".join(issues["reason"])
    assert f"{run.name}.incomplete-20250101T000000Z: an interrupted run set aside" in reasons
    assert f"{base_runs[0].name}.incomplete-20250101T000000Z: an interrupted run set aside" in reasons
    assert "an interrupted run set aside" in text.split("## Missing or partial data", 1)[1]


def test_issues_csv_writes_tasks_as_integers(fresh_cohort, tmp_path):
    (fresh_cohort.data / "P01" / STEPS_DIR / steps_filename(1, "human", 2)).unlink()
    (fresh_cohort.data / "P02" / EPISODES_FILE).unlink()
    analyze(fresh_cohort.data, fresh_cohort.baseline, tmp_path / "out")
    lines = (tmp_path / "out" / "issues.csv").read_text().splitlines()
    assert any(line.startswith("P01,1,steps/task1_human_ep002.parquet missing") for line in lines)
    assert any(line.startswith("P02,,") for line in lines)
    assert not any(",1.0," in line for line in lines)
