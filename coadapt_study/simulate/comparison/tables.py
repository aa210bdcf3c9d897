"""The files of an arm comparison: ``comparison.csv`` and its companions, from the arm runs' outcomes.

Both endpoints of :mod:`coadapt_study.learning.success` are columns, empty where the run did not reach
that endpoint within its cap, with ``sustain_tests`` (the ``k`` of the sustained one) beside them.

- ``comparison.csv``: one row per arm run (:data:`COMPARISON_COLUMNS`); units are paired across arms;
- ``arms_detail.csv``: the same runs with their human phase, best test and cost;
- ``arm_diagnostics.csv``: one row per PPO update of every arm run with a pusher
  (:class:`~coadapt_study.ppo.diagnostics.UpdateDiagnostics`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import pandas as pd

from coadapt_study.analysis.comparison.rule_diagnostics import ARM_DIAGNOSTICS_FILE
from coadapt_study.analysis.comparison.runs import COMPARISON_COLUMNS, COMPARISON_FILE
from coadapt_study.arms import ARMS
from coadapt_study.learning.success import ENDPOINTS
from coadapt_study.recording.atomic import atomic_write_with
from coadapt_study.simulate.comparison.run import ArmOutcome

#: The columns of ``arms_detail.csv``.
DETAIL_COLUMNS = (
    "arm",
    "task",
    "unit",
    "seed",
    "condition",
    *ENDPOINTS,
    "sustain_tests",
    "success",
    "success_in_human_phase",
    "human_episodes",
    "episodes_run",
    "best_test_ratio",
    "seconds",
    "source",
)
#: The file names of a comparison's tables.
DETAIL_FILE, DIAGNOSTICS_FILE = "arms_detail.csv", ARM_DIAGNOSTICS_FILE


def ordered(outcomes: Iterable[ArmOutcome]) -> list[ArmOutcome]:
    """Outcomes by task, then the table's arm order, then unit."""
    rank = {name: i for i, name in enumerate(ARMS)}
    return sorted(outcomes, key=lambda o: (o.task, rank.get(o.arm, len(rank)), o.unit))


def comparison_frame(outcomes: Sequence[ArmOutcome]) -> pd.DataFrame:
    """The rows of ``comparison.csv`` (an endpoint empty where the run did not reach it)."""
    frame = pd.DataFrame(
        [
            {
                "arm": o.arm,
                "task": o.task,
                "unit": o.unit,
                "seed": o.seed,
                "condition": o.condition,
                "episodes_to_first_success": o.episodes_to_first_success,
                "episodes_to_sustained_success": o.episodes_to_sustained_success,
                "sustain_tests": o.sustain_tests,
                "success": o.success,
                "episodes_run": o.episodes_run,
            }
            for o in ordered(outcomes)
        ],
        columns=list(COMPARISON_COLUMNS),
    )
    return frame.astype(dict.fromkeys(ENDPOINTS, "Int64"))


def write_tables(outcomes: Sequence[ArmOutcome], out: Path) -> Path:
    """``comparison.csv``, ``arms_detail.csv`` and ``arm_diagnostics.csv`` into ``out``; the first's path."""
    rows = ordered(outcomes)
    out.mkdir(parents=True, exist_ok=True)
    path = out / COMPARISON_FILE
    _write_csv(comparison_frame(rows), path)
    detail = pd.DataFrame(
        [
            {
                "arm": o.arm,
                "task": o.task,
                "unit": o.unit,
                "seed": o.seed,
                "condition": o.condition,
                "episodes_to_first_success": o.episodes_to_first_success,
                "episodes_to_sustained_success": o.episodes_to_sustained_success,
                "sustain_tests": o.sustain_tests,
                "success": o.success,
                "success_in_human_phase": o.success_in_human_phase,
                "human_episodes": o.human_episodes,
                "episodes_run": o.episodes_run,
                "best_test_ratio": min((r for _, r in o.tests), default=None),
                "seconds": round(o.seconds, 1),
                "source": o.source,
            }
            for o in rows
        ],
        columns=list(DETAIL_COLUMNS),
    )
    detail = detail.astype(dict.fromkeys(ENDPOINTS, "Int64"))
    _write_csv(detail, out / DETAIL_FILE)
    diag = [{"arm": o.arm, "task": o.task, "unit": o.unit, **d} for o in rows for d in o.diagnostics]
    _write_csv(pd.DataFrame(diag), out / DIAGNOSTICS_FILE)
    return path


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    """A derived table, written atomically (a rerun replaces it; a full disk leaves no partial file)."""
    atomic_write_with(path, lambda tmp: frame.to_csv(tmp, index=False), replace=True)
