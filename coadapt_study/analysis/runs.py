"""Autonomous training run folders: the PPO-only baseline root (``runs/T1-s0/``) and a participant's
retrain runs (``participants/P07/retrain/task2/``), each with ``summary.json``, ``learning_curve.csv``
and ``test_trace.parquet`` (RUN_* in :mod:`coadapt_study.recording.records`)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coadapt_study.analysis.files import DataIssue, as_bool, as_float, as_int, one_line
from coadapt_study.learning.success import RETIRED_NAME
from coadapt_study.recording.records import (
    RUN_CURVE_COLUMNS,
    RUN_CURVE_FILE,
    RUN_SUMMARY_FILE,
    RUN_SUMMARY_KEYS,
    RUN_TRACE_FILE,
    SET_ASIDE_MARKERS,
)

_TASK_DIR = re.compile(r"^task(\d+)$")
_RUN_TASK = re.compile(r"T(\d+)", re.IGNORECASE)


@dataclass(slots=True)
class RunData:
    """An autonomous training run folder (PPO-only baseline or a retrain of a participant's model)."""

    name: str  # "T1-s0" for a baseline, "P07/retrain/task2" for a retrain
    path: Path
    kind: str  # "baseline" | "retrain" (as recorded; "" if the summary is unreadable)
    task: int | None
    seed: int | None
    summary: dict[str, Any]
    curve: pd.DataFrame  # RUN_CURVE_COLUMNS (possibly empty)
    trace_path: Path | None  # test_trace.parquet, None when missing
    participant: str | None = None  # the participant a retrain continues

    def summary_number(self, key: str) -> float:
        """A numeric summary value, NaN when absent or null."""
        return as_float(self.summary.get(key))


def load_retrain(folder: Path, pid: str, issues: list[DataIssue]) -> list[RunData]:
    base = folder / "retrain"
    if not base.is_dir():
        return []
    runs = []
    for task_dir in sorted(base.iterdir()):
        match = _TASK_DIR.match(task_dir.name)
        if not task_dir.is_dir() or not match:
            continue
        task = int(match[1])
        # Either retrain/task2/ is the run folder itself or it holds run folders.
        candidates = (
            [task_dir]
            if (task_dir / RUN_SUMMARY_FILE).exists() or (task_dir / RUN_CURVE_FILE).exists()
            else [d for d in sorted(task_dir.iterdir()) if d.is_dir()]
        )
        aside = [d for d in candidates if _set_aside(d)]
        for d in aside:
            candidates.remove(d)
            reason = f"retrain/{task_dir.name}/{d.name}: an interrupted run set aside"
            issues.append(DataIssue(pid, task, reason))
        if not candidates and not aside:
            issues.append(DataIssue(pid, task, f"retrain/{task_dir.name}/ holds no run files"))
        for run_dir in candidates:
            name = f"{pid}/{run_dir.relative_to(folder).as_posix()}"
            run = _load_run(run_dir, name, "retrain", pid, issues, task_hint=task)
            run.participant = pid
            runs.append(run)
    return runs


def _set_aside(folder: Path) -> bool:
    """A run folder set aside by a resume (``T1-s0.incomplete-<stamp>``): named in the data issues, never
    analysed as a run."""
    return any(marker in folder.name for marker in SET_ASIDE_MARKERS)


def load_baseline(root: Path, issues: list[DataIssue]) -> list[RunData]:
    run_dirs = sorted(
        d
        for d in root.iterdir()
        if d.is_dir()
        and not d.name.startswith(".")
        and any((d / f).exists() for f in (RUN_SUMMARY_FILE, RUN_CURVE_FILE))
    )
    for d in [d for d in run_dirs if _set_aside(d)]:
        run_dirs.remove(d)
        issues.append(DataIssue(f"baseline:{d.name}", None, f"{d.name}: an interrupted run set aside"))
    if (root / RUN_SUMMARY_FILE).exists():  # --baseline pointed at a single run folder
        run_dirs = [root]
    if not run_dirs:
        issues.append(DataIssue("baseline", None, f"no run folders (with {RUN_SUMMARY_FILE}) in {root}"))
    runs = []
    for d in run_dirs:
        match = _RUN_TASK.search(d.name)
        run = _load_run(
            d, d.name, "baseline", f"baseline:{d.name}", issues, task_hint=int(match[1]) if match else None
        )
        runs.append(run)
    return runs


def _load_run(
    folder: Path, name: str, expected_kind: str, who: str, issues: list[DataIssue], task_hint: int | None
) -> RunData:
    summary: dict[str, Any] = {}
    spath = folder / RUN_SUMMARY_FILE
    if not spath.is_file():
        issues.append(DataIssue(who, task_hint, f"{name}: {RUN_SUMMARY_FILE} missing"))
    else:
        try:
            loaded = json.loads(spath.read_text(encoding="utf-8"))
            summary = loaded if isinstance(loaded, dict) else {}
        except (OSError, ValueError) as exc:
            issues.append(
                DataIssue(who, task_hint, f"{name}: {RUN_SUMMARY_FILE} unreadable: {one_line(exc)}")
            )
        if RETIRED_NAME in summary:  # neither endpoint can be read from it: both are left empty
            issues.append(
                DataIssue(
                    who,
                    task_hint,
                    f"{name}: {RUN_SUMMARY_FILE} has the retired {RETIRED_NAME!r}; its endpoints are left "
                    "empty (rerun it with this version)",
                )
            )
        missing = [k for k in RUN_SUMMARY_KEYS if k not in summary]
        if summary and missing:
            issues.append(
                DataIssue(who, task_hint, f"{name}: {RUN_SUMMARY_FILE} lacks keys {', '.join(missing)}")
            )
    kind = str(summary.get("kind", "")) if summary else ""
    if kind and kind != expected_kind:
        issues.append(
            DataIssue(who, task_hint, f"{name}: summary kind is {kind!r}, expected {expected_kind!r}")
        )
    task = as_int(summary.get("task"))
    if task is None:
        task = task_hint
    elif task_hint is not None and task != task_hint and expected_kind == "retrain":
        issues.append(
            DataIssue(who, task_hint, f"{name}: summary task {task} differs from folder task {task_hint}")
        )

    curve = pd.DataFrame({c: pd.Series(dtype=float) for c in RUN_CURVE_COLUMNS})
    cpath = folder / RUN_CURVE_FILE
    if not cpath.is_file():
        issues.append(DataIssue(who, task, f"{name}: {RUN_CURVE_FILE} missing"))
    else:
        try:
            raw = pd.read_csv(cpath)
            missing = [c for c in RUN_CURVE_COLUMNS if c not in raw.columns]
            if missing:
                issues.append(
                    DataIssue(who, task, f"{name}: {RUN_CURVE_FILE} lacks columns {', '.join(missing)}")
                )
                for c in missing:
                    raw[c] = np.nan
            curve = raw[RUN_CURVE_COLUMNS].copy()
            for c in RUN_CURVE_COLUMNS:
                if c == "success":
                    curve[c] = curve[c].map(as_bool).astype(object)
                else:
                    curve[c] = pd.to_numeric(curve[c], errors="coerce").astype(float)
            curve = curve.dropna(subset=["episode"]).sort_values("episode").reset_index(drop=True)
        except pd.errors.EmptyDataError:
            issues.append(DataIssue(who, task, f"{name}: {RUN_CURVE_FILE} is empty"))
        except (OSError, ValueError) as exc:
            issues.append(DataIssue(who, task, f"{name}: {RUN_CURVE_FILE} unreadable: {one_line(exc)}"))
    tpath = folder / RUN_TRACE_FILE
    if not tpath.is_file():
        issues.append(DataIssue(who, task, f"{name}: {RUN_TRACE_FILE} missing"))
    return RunData(
        name=name,
        path=folder,
        kind=kind,
        task=task,
        seed=as_int(summary.get("seed")),
        summary=summary,
        curve=curve,
        trace_path=tpath if tpath.is_file() else None,
    )
