"""Every problem in the recorded data becomes a DataIssue; nothing is dropped silently or raised."""

from __future__ import annotations

import pandas as pd
import pytest

from coadapt_study.analysis.api import analyze
from coadapt_study.analysis.loading import load_study
from coadapt_study.errors import AnalysisError
from coadapt_study.recording.records import EPISODES_FILE, QUESTIONNAIRES_FILE, STEPS_DIR, steps_filename


def _reasons(study, pid):
    return [(i.task, i.reason) for i in study.issues if i.participant == pid]


def test_clean_cohort_has_no_issues(fresh_cohort):
    study = load_study(fresh_cohort.data, fresh_cohort.baseline)
    assert study.issues == []
    assert [p.id for p in study.participants] == ["P01", "P02"]
    assert {r.task for r in study.baseline} == {1, 2}


def test_missing_step_file_is_an_issue_and_the_episode_is_kept(fresh_cohort):
    (fresh_cohort.data / "P01" / STEPS_DIR / steps_filename(2, "human", 2)).unlink()
    study = load_study(fresh_cohort.data)
    assert (2, "steps/task2_human_ep002.parquet missing (human episode 2 has a row)") in _reasons(
        study, "P01"
    )
    assert len(study.participant("P01").episodes.query("task == 2 and phase == 'human'")) == 3


def test_missing_episodes_file_keeps_the_participant(fresh_cohort):
    (fresh_cohort.data / "P02" / EPISODES_FILE).unlink()
    study = load_study(fresh_cohort.data)
    assert any("episodes.csv missing" in r for _, r in _reasons(study, "P02"))
    assert study.participant("P02") is not None
    # its step files are now unreferenced: each is listed, not ignored
    assert any("has no row in episodes.csv" in r for _, r in _reasons(study, "P02"))


def test_missing_questionnaires_is_an_issue(fresh_cohort):
    (fresh_cohort.data / "P01" / QUESTIONNAIRES_FILE).unlink()
    study = load_study(fresh_cohort.data)
    assert any("questionnaires.csv missing" in r for _, r in _reasons(study, "P01"))


def test_task_without_test_episode_is_partial(fresh_cohort):
    path = fresh_cohort.data / "P01" / EPISODES_FILE
    frame = pd.read_csv(path)
    frame = frame.loc[~((frame["task"] == 2) & (frame["phase"] == "test"))]
    frame.to_csv(path, index=False)
    (fresh_cohort.data / "P01" / STEPS_DIR / steps_filename(2, "test", 1)).unlink()
    study = load_study(fresh_cohort.data)
    assert (2, "3 human episode(s), no test episode") in _reasons(study, "P01")


def test_stopping_short_without_early_end_is_partial(fresh_cohort):
    path = fresh_cohort.data / "P01" / EPISODES_FILE
    frame = pd.read_csv(path)
    frame = frame.loc[~((frame["task"] == 1) & (frame["phase"] == "human") & (frame["episode"] == 3))]
    frame.to_csv(path, index=False)
    (fresh_cohort.data / "P01" / STEPS_DIR / steps_filename(1, "human", 3)).unlink()
    study = load_study(fresh_cohort.data)
    assert any(
        t == 1 and r.startswith("partial task: 2 of 3 human episodes") for t, r in _reasons(study, "P01")
    )


def test_partial_last_line_is_reported_and_earlier_rows_kept(fresh_cohort):
    path = fresh_cohort.data / "P01" / EPISODES_FILE
    with path.open("a", encoding="utf-8") as fh:
        fh.write("P01,1,vibrotactile_visual,2,hu")
    study = load_study(fresh_cohort.data)
    assert any("partial last line" in r for _, r in _reasons(study, "P01"))
    assert len(study.participant("P01").episodes) == 8  # 2 tasks x (3 human + 1 test)


def test_missing_columns_are_named(fresh_cohort):
    path = fresh_cohort.data / "P02" / EPISODES_FILE
    pd.read_csv(path).drop(columns=["dominance"]).to_csv(path, index=False)
    study = load_study(fresh_cohort.data)
    assert any("lacks columns dominance" in r for _, r in _reasons(study, "P02"))


def test_orphan_and_set_aside_files_are_listed(fresh_cohort):
    steps = fresh_cohort.data / "P02" / STEPS_DIR
    (steps / steps_filename(1, "human", 9)).write_bytes(b"not parquet")
    (steps / (steps_filename(1, "human", 8) + ".orphan-20250301T100000Z")).write_bytes(b"x")
    study = load_study(fresh_cohort.data)
    reasons = [r for _, r in _reasons(study, "P02")]
    assert any("task1_human_ep009.parquet has no row" in r for r in reasons)
    assert any("task1_human_ep009.parquet unreadable" in r for r in reasons)
    assert any("set aside on resume" in r for r in reasons)


def test_registry_and_folders_are_cross_checked(fresh_cohort):
    registry = fresh_cohort.data / "participants.csv"
    frame = pd.read_csv(registry)
    extra = frame.iloc[[0]].assign(participant="P09", status="withdrawn")
    pd.concat([frame, extra]).to_csv(registry, index=False)
    study = load_study(fresh_cohort.data)
    assert any(
        i.participant == "P09" and "no data folder" in i.reason and "withdrawn" in i.reason
        for i in study.issues
    )


def test_baseline_run_without_trace_is_an_issue(fresh_cohort):
    (fresh_cohort.baseline / "T1-s0" / "test_trace.parquet").unlink()
    study = load_study(fresh_cohort.data, fresh_cohort.baseline)
    assert any(
        i.participant == "baseline:T1-s0" and "test_trace.parquet missing" in i.reason for i in study.issues
    )


def test_missing_roots_raise_analysis_error(tmp_path, fresh_cohort):
    with pytest.raises(AnalysisError, match="data folder not found"):
        load_study(tmp_path / "nowhere")
    with pytest.raises(AnalysisError, match="baseline folder not found"):
        load_study(fresh_cohort.data, tmp_path / "no-runs")
    with pytest.raises(AnalysisError, match="must not be inside the data folder"):
        analyze(fresh_cohort.data, None, fresh_cohort.data / "analysis")
