"""Force error e = f_ref - f_meas (N) over time in the autonomous test episodes.

Three sources per task: each participant's test episode after the human phase
(``steps/task{T}_test_ep{NNN}.parquet``, the last test episode of the block), each PPO-only baseline
run's ``test_trace.parquet`` (labelled with the arm a baseline is,
:data:`~coadapt_study.arms.BASELINE_ARM`) and each retrain run's ``test_trace.parquet``. Only the needed
columns are read from the parquet files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from coadapt_study.analysis.files import DataIssue, load_trace
from coadapt_study.analysis.stats import band, quantile_band
from coadapt_study.analysis.study_data import TEST_PHASE, StudyData
from coadapt_study.arms import BASELINE_ARM

TRACE_COLUMNS = ("t_s", "force_error_n", "f_ref_n", "stiffness_z", "f_ai_n")

HUMAN = "human_guided"
BASELINE = BASELINE_ARM
RETRAIN = "retrained"


@dataclass(frozen=True, slots=True)
class TestTrace:
    """One test episode's force error over time and its summary numbers."""

    source: str  # HUMAN, BASELINE or RETRAIN
    who: str  # participant id or run name
    task: int
    condition: str | None
    success: bool | None  # the participant's test outcome (human traces); None for runs
    t_s: np.ndarray
    error_n: np.ndarray
    mae_n: float
    mae_ratio: float
    stiffness_z_mean: float
    f_ai_mean_n: float
    ref_mean_n: float = float("nan")  # mean |f_ref| over the episode, N (the success threshold's scale)


def collect_test_traces(study: StudyData, outcomes: pd.DataFrame, issues: list[DataIssue]) -> list[TestTrace]:
    """Every readable test trace of the study (problems are appended to ``issues``)."""
    traces: list[TestTrace] = []
    success = {(r.participant, r.task): r.success for r in outcomes.itertuples(index=False)}
    for p in study.participants:
        tests = p.episodes.loc[p.episodes["phase"] == TEST_PHASE]
        for task, block in tests.groupby("task"):
            episode = int(block["episode"].max())
            frame = load_trace(
                p.step_path(int(task), TEST_PHASE, episode), TRACE_COLUMNS, issues, p.id, int(task)
            )
            if frame is not None:
                traces.append(
                    _trace(HUMAN, p.id, int(task), p.condition, success.get((p.id, int(task))), frame)
                )
    for source, runs in ((BASELINE, study.baseline), (RETRAIN, study.retrain_runs)):
        for run in runs:
            if run.task is None:
                continue
            who = run.participant or f"baseline:{run.name}"
            frame = load_trace(run.trace_path, TRACE_COLUMNS, issues, who, run.task)
            if frame is not None:
                traces.append(_trace(source, run.name, run.task, None, None, frame))
    return traces


def _trace(
    source: str, who: str, task: int, condition: str | None, success, frame: pd.DataFrame
) -> TestTrace:
    error = frame["force_error_n"].to_numpy(dtype=float)
    ref = frame["f_ref_n"].to_numpy(dtype=float)
    mae = float(np.nanmean(np.abs(error))) if error.size else float("nan")
    mean_ref = float(np.nanmean(np.abs(ref))) if ref.size else float("nan")
    return TestTrace(
        source=source,
        who=who,
        task=task,
        condition=condition,
        success=None if success is None or pd.isna(success) else bool(success),
        t_s=frame["t_s"].to_numpy(dtype=float),
        error_n=error,
        mae_n=mae,
        mae_ratio=mae / mean_ref if mean_ref and np.isfinite(mean_ref) else float("nan"),
        stiffness_z_mean=float(np.nanmean(frame["stiffness_z"])) if len(frame) else float("nan"),
        f_ai_mean_n=float(np.nanmean(frame["f_ai_n"])) if len(frame) else float("nan"),
        ref_mean_n=mean_ref,
    )


@dataclass(frozen=True, slots=True)
class ErrorBand:
    """Mean, sd, median and IQR of the error across traces per agent tick; ``t_s`` is the median time of
    that tick."""

    t_s: np.ndarray
    mean: np.ndarray
    sd: np.ndarray
    n: np.ndarray
    traces: int
    median: np.ndarray
    q25: np.ndarray
    q75: np.ndarray


def error_band(traces: list[TestTrace]) -> ErrorBand | None:
    """Aligns traces by tick index (traces of different length leave NaN gaps)."""
    if not traces:
        return None
    length = max(t.error_n.size for t in traces)
    err = np.full((len(traces), length), np.nan)
    times = np.full((len(traces), length), np.nan)
    for i, t in enumerate(traces):
        err[i, : t.error_n.size] = t.error_n
        times[i, : t.t_s.size] = t.t_s
    mean, sd, n = band(err)
    median, q25, q75, _ = quantile_band(err)
    with np.errstate(all="ignore"):
        t_s = np.nanmedian(times, axis=0)
    return ErrorBand(t_s, mean, sd, n, len(traces), median, q25, q75)
