"""The arm runs of a comparison, checked once: who succeeded when, and where each run was censored.

Input is a ``comparison.csv`` table (:data:`COMPARISON_COLUMNS`; ``seed``, ``condition``, ``success`` and
``episodes_run`` are optional) or a ``sweep.csv`` table, which adds grid-key columns. One row is one arm
run of one unit in one task. ``episodes_to_success`` is the 1-based training episode after which the
first successful test came (empty when the run never succeeded within its cap).

Censoring: a run that never succeeded is right-censored at the last episode it was observed, which is
its cap (``caps``: per (arm, task), or one number for all) unless ``episodes_run`` says it stopped
earlier. A success after the cap is an error, not a censoring: the caps given must be the ones the runs
were made with.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from coadapt_study.errors import AnalysisError

#: Columns of ``comparison.csv`` (``coadapt compare``), in file order.
COMPARISON_COLUMNS: tuple[str, ...] = (
    "arm", "task", "unit", "seed", "condition", "episodes_to_success", "success", "episodes_run",
)  # fmt: skip
#: Columns every comparison table must have; the others are optional.
REQUIRED_COLUMNS: tuple[str, ...] = ("arm", "task", "unit", "episodes_to_success")
#: The episode cap of each (arm, task), or one cap for every arm and task.
Caps = int | Mapping[tuple[str, int], int]
#: The condition of a unit that has none (the PPO-only and scripted arms).
NO_CONDITION = "none"

#: The tables these functions read, by the names their errors use: the arms' runs and a sweep's cells.
COMPARISON_FILE, SWEEP_FILE = "comparison.csv", "sweep.csv"


@dataclass(frozen=True, slots=True)
class ArmRuns:
    """The runs of one arm in one task, one entry per unit (sorted by ``pair_key``).

    ``durations`` are episodes (float): the success episode where ``events`` is True, else the episode
    the run was censored at. ``pair_key`` is the value the units are paired on across arms (``unit``).
    """

    arm: str
    task: int
    cap: int
    units: np.ndarray
    pair_key: np.ndarray
    conditions: np.ndarray
    durations: np.ndarray
    events: np.ndarray

    @property
    def n(self) -> int:
        """Number of units."""
        return int(self.units.size)

    @property
    def successes(self) -> int:
        """Units that succeeded within the cap."""
        return int(self.events.sum())

    def at_cap(self, cap: float) -> np.ndarray:
        """Episodes to success with every failure counted as ``cap`` (the IQM's and PoI's scores)."""
        return np.where(self.events, np.minimum(self.durations, cap), float(cap))

    def truncated(self, cap: float) -> tuple[np.ndarray, np.ndarray]:
        """(durations, events) as if every run had been stopped at ``cap`` episodes."""
        events = self.events & (self.durations <= cap)
        return np.minimum(self.durations, float(cap)), events


def cap_of(caps: Caps, arm: str, task: int) -> int:
    """The cap of ``arm`` in ``task``; one-line error when ``caps`` has none for it."""
    if isinstance(caps, int | np.integer):
        cap = int(caps)
    else:
        key = (arm, int(task))
        if key not in caps:
            known = ", ".join(f"{a}/task {t}" for a, t in sorted(caps)) or "none"
            raise AnalysisError(f"no episode cap for arm {arm!r} in task {task} (caps given for: {known})")
        cap = int(caps[key])
    if cap < 1:
        raise AnalysisError(f"the episode cap of arm {arm!r} in task {task} must be ≥ 1 (got {cap})")
    return cap


def check_columns(frame: pd.DataFrame, source: str, required: Iterable[str] = REQUIRED_COLUMNS) -> None:
    """One-line error naming ``source`` and the first missing column."""
    for column in required:
        if column not in frame.columns:
            raise AnalysisError(
                f"{source}: missing column {column!r} (has: {', '.join(map(str, frame.columns))})"
            )


def grid_keys(frame: pd.DataFrame) -> list[str]:
    """The columns of a ``sweep.csv`` table that are not comparison columns: the cell id and grid keys."""
    return [c for c in frame.columns if c not in COMPARISON_COLUMNS]


def arm_runs(
    frame: pd.DataFrame,
    caps: Caps,
    *,
    source: str = COMPARISON_FILE,
    pair_on: str = "unit",
) -> dict[tuple[str, int], ArmRuns]:
    """Every (arm, task) of ``frame`` as :class:`ArmRuns`, in the order the arms first appear.

    Raises:
        AnalysisError: a missing column, a unit twice in one arm and task, an episode count that is not
            a positive whole number, a success after the cap, or a ``success`` that contradicts
            ``episodes_to_success``; each message names ``source``, the row's arm, task and unit.
    """
    check_columns(frame, source, (*REQUIRED_COLUMNS, pair_on))
    out: dict[tuple[str, int], ArmRuns] = {}
    if frame.empty:
        return out
    tasks = _whole_numbers(frame["task"], source, "task", frame)
    for (arm, task), rows in frame.assign(task=tasks).groupby(["arm", "task"], sort=False):
        out[(str(arm), int(task))] = _one_arm(rows, str(arm), int(task), caps, source, pair_on)
    return out


def _one_arm(rows: pd.DataFrame, arm: str, task: int, caps: Caps, source: str, pair_on: str) -> ArmRuns:
    cap = cap_of(caps, arm, task)
    keys = rows[pair_on].astype(str).to_numpy()
    dup = pd.Series(keys).duplicated()
    if dup.any():
        unit = keys[int(np.flatnonzero(dup.to_numpy())[0])]
        raise AnalysisError(
            f"{source}: arm {arm!r}, task {task}: {pair_on} {unit!r} appears more than once "
            "(pass one sweep cell at a time, or group by its cell)"
        )
    order = np.argsort(keys, kind="stable")
    rows, keys = rows.iloc[order], keys[order]
    first = _optional_numbers(rows["episodes_to_success"], source, "episodes_to_success", rows, arm, task)
    run = (
        _optional_numbers(rows["episodes_run"], source, "episodes_run", rows, arm, task)
        if "episodes_run" in rows
        else np.full(len(rows), np.nan)
    )
    events = np.isfinite(first)
    for i in range(len(rows)):
        where = f"{source}: arm {arm!r}, task {task}, unit {rows['unit'].iloc[i]!r}"
        if events[i] and first[i] > cap:
            raise AnalysisError(f"{where}: episodes_to_success {int(first[i])} is after the cap {cap}")
        if "success" in rows:
            flag = _truth(rows["success"].iloc[i])
            if flag == "invalid":
                raise AnalysisError(
                    f"{where}: success must be true or false (got {_shown(rows['success'].iloc[i])!r})"
                )
            if flag is not None and flag != bool(events[i]):
                raise AnalysisError(
                    f"{where}: success {_shown(rows['success'].iloc[i])!r} contradicts episodes_to_success "
                    f"{'empty' if not events[i] else int(first[i])}"
                )
    censor = np.where(np.isfinite(run), np.minimum(run, cap), cap)
    durations = np.where(events, first, censor).astype(float)
    conditions = (
        np.array([NO_CONDITION if _blank(c) else str(c) for c in rows["condition"]], dtype=object)
        if "condition" in rows
        else np.full(len(rows), NO_CONDITION)
    )
    return ArmRuns(
        arm, task, cap, rows["unit"].astype(str).to_numpy(), keys, conditions, durations, events.astype(bool)
    )


def _whole_numbers(values: pd.Series, source: str, column: str, rows: pd.DataFrame) -> np.ndarray:
    numbers = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(numbers) | (numbers != np.round(numbers))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise AnalysisError(
            f"{source}: row {i + 1}: {column} must be a whole number (got {_shown(values.iloc[i])!r})"
        )
    return numbers.astype(int)


def _optional_numbers(
    values: pd.Series, source: str, column: str, rows: pd.DataFrame, arm: str, task: int
) -> np.ndarray:
    """Positive whole numbers, NaN where empty."""
    blank = values.isna() | (values.astype(str).str.strip() == "")
    numbers = pd.to_numeric(values.where(~blank), errors="coerce").to_numpy(dtype=float)
    bad = (~blank.to_numpy() & ~np.isfinite(numbers)) | (
        np.isfinite(numbers) & (numbers != np.round(numbers))
    )
    bad |= np.isfinite(numbers) & (numbers < 1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise AnalysisError(
            f"{source}: arm {arm!r}, task {task}, unit {rows['unit'].iloc[i]!r}: {column} must be a whole "
            f"number ≥ 1 or empty (got {_shown(values.iloc[i])!r})"
        )
    return numbers


def _shown(value: object) -> object:
    """A cell value as the user wrote it (numpy scalars as plain Python numbers)."""
    return value.item() if isinstance(value, np.generic) else value


def _blank(value: object) -> bool:
    return (
        value is None
        or value is pd.NA
        or (isinstance(value, float) and math.isnan(value))
        or str(value) == ""
    )


def _truth(value: object) -> bool | str | None:
    """A CSV truth value (True/False, 1/0, 'true'/'false'); None where empty, ``"invalid"`` otherwise."""
    if value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA:
        return None
    if isinstance(value, bool | np.bool_):
        return bool(value)
    text = str(value).strip().lower()
    if text in ("true", "1", "1.0", "yes"):
        return True
    if text in ("false", "0", "0.0", "no"):
        return False
    return None if text == "" else "invalid"


def arms_in_order(runs: Mapping[tuple[str, int], ArmRuns], task: int, reference: str) -> list[str]:
    """The arms of ``task``: the reference first, then the others in the order they appear."""
    arms = [a for a, t in runs if t == task]
    return [reference, *[a for a in arms if a != reference]] if reference in arms else arms


def tasks_of(runs: Mapping[tuple[str, int], ArmRuns]) -> list[int]:
    """The tasks present, ascending."""
    return sorted({t for _, t in runs})


def paired(a: ArmRuns, b: ArmRuns) -> tuple[np.ndarray, np.ndarray]:
    """Indices into ``a`` and ``b`` of the units both have (by pair key, in key order)."""
    _, ia, ib = np.intersect1d(a.pair_key, b.pair_key, assume_unique=True, return_indices=True)
    return ia, ib
