"""The arm runs of a comparison, checked once: who succeeded when, and where each run was censored.

Input is a ``comparison.csv`` table (:data:`COMPARISON_COLUMNS`; ``seed``, ``condition``,
``sustain_tests``, ``success`` and ``episodes_run`` are optional, and so is the endpoint column that is
not analysed) or a ``sweep.csv`` table, which adds grid-key columns. One row is one arm run of one unit
in one task. Each analysis reads one endpoint (:data:`~coadapt_study.learning.success.ENDPOINTS`):
``episodes_to_first_success``, the 1-based training episode of the first passing test, or
``episodes_to_sustained_success``, that of the first test of a run of ``sustain_tests + 1`` passes
(:mod:`coadapt_study.learning.success`); empty where the run did not reach it within its cap. A table
with the retired column ``episodes_to_success`` is refused in one line.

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
from coadapt_study.learning.success import ENDPOINTS, FIRST_SUCCESS, SUSTAINED_SUCCESS, check_not_retired

#: Columns of ``comparison.csv`` (``coadapt compare``), in file order.
COMPARISON_COLUMNS: tuple[str, ...] = (
    "arm",
    "task",
    "unit",
    "seed",
    "condition",
    *ENDPOINTS,
    "sustain_tests",
    "success",
    "episodes_run",
)
#: Columns every comparison table must have, with the endpoint analysed; the others are optional.
REQUIRED_COLUMNS: tuple[str, ...] = ("arm", "task", "unit")
#: The episode cap of each (arm, task), or one cap for every arm and task.
Caps = int | Mapping[tuple[str, int], int]
#: The condition of a unit that has none (the PPO-only and scripted arms).
NO_CONDITION = "none"

#: The tables these functions read, by the names their errors use: the arms' runs and a sweep's cells.
COMPARISON_FILE, SWEEP_FILE = "comparison.csv", "sweep.csv"


@dataclass(frozen=True, slots=True)
class ArmRuns:
    """The runs of one arm in one task, one entry per unit (sorted by ``pair_key``).

    ``durations`` are episodes (float): the episode of the ``endpoint`` where ``events`` is True, else the
    episode the run was censored at. ``pair_key`` is the value the units are paired on across arms
    (``unit``).
    """

    arm: str
    task: int
    cap: int
    units: np.ndarray
    pair_key: np.ndarray
    conditions: np.ndarray
    durations: np.ndarray
    events: np.ndarray
    endpoint: str = FIRST_SUCCESS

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
    endpoint: str = FIRST_SUCCESS,
    source: str = COMPARISON_FILE,
    pair_on: str = "unit",
) -> dict[tuple[str, int], ArmRuns]:
    """Every (arm, task) of ``frame`` as :class:`ArmRuns` of ``endpoint`` (a name of
    :data:`~coadapt_study.learning.success.ENDPOINTS`), in the order the arms first appear.

    Raises:
        AnalysisError: the retired column ``episodes_to_success``, an unknown endpoint, a missing column,
            a unit twice in one arm and task, an episode count that is not a positive whole number, an
            endpoint after the cap, a ``success`` that contradicts ``episodes_to_first_success``, or a
            sustained success without a first success or before it; each message names ``source``,
            the row's arm, task and unit.
    """
    check_not_retired(frame.columns, source, AnalysisError)
    if endpoint not in ENDPOINTS:
        raise AnalysisError(f"{source}: unknown endpoint {endpoint!r}; valid: {', '.join(ENDPOINTS)}")
    check_columns(frame, source, (*REQUIRED_COLUMNS, endpoint, pair_on))
    out: dict[tuple[str, int], ArmRuns] = {}
    if frame.empty:
        return out
    tasks = _whole_numbers(frame["task"], source, "task", frame)
    for (arm, task), rows in frame.assign(task=tasks).groupby(["arm", "task"], sort=False):
        out[(str(arm), int(task))] = _one_arm(rows, str(arm), int(task), caps, source, pair_on, endpoint)
    return out


def _one_arm(
    rows: pd.DataFrame, arm: str, task: int, caps: Caps, source: str, pair_on: str, endpoint: str
) -> ArmRuns:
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
    first = _optional_numbers(rows[endpoint], source, endpoint, rows, arm, task)
    if FIRST_SUCCESS in rows and SUSTAINED_SUCCESS in rows:
        _check_order(rows, source, arm, task)
    run = (
        _optional_numbers(rows["episodes_run"], source, "episodes_run", rows, arm, task)
        if "episodes_run" in rows
        else np.full(len(rows), np.nan)
    )
    events = np.isfinite(first)
    for i in range(len(rows)):
        where = f"{source}: arm {arm!r}, task {task}, unit {rows['unit'].iloc[i]!r}"
        if events[i] and first[i] > cap:
            raise AnalysisError(f"{where}: {endpoint} {int(first[i])} is after the cap {cap}")
        if "success" in rows and endpoint == FIRST_SUCCESS:
            flag = _truth(rows["success"].iloc[i])
            if flag == "invalid":
                raise AnalysisError(
                    f"{where}: success must be true or false (got {_shown(rows['success'].iloc[i])!r})"
                )
            if flag is not None and flag != bool(events[i]):
                raise AnalysisError(
                    f"{where}: success {_shown(rows['success'].iloc[i])!r} contradicts {endpoint} "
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
        arm,
        task,
        cap,
        rows["unit"].astype(str).to_numpy(),
        keys,
        conditions,
        durations,
        events.astype(bool),
        endpoint,
    )


def _check_order(rows: pd.DataFrame, source: str, arm: str, task: int) -> None:
    """A sustained success needs a first success at or before it (its run of passes starts with one)."""
    first = _optional_numbers(rows[FIRST_SUCCESS], source, FIRST_SUCCESS, rows, arm, task)
    sustained = _optional_numbers(rows[SUSTAINED_SUCCESS], source, SUSTAINED_SUCCESS, rows, arm, task)
    bad = np.isfinite(sustained) & ~(np.isfinite(first) & (sustained >= first))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        shown = "empty" if not np.isfinite(first[i]) else int(first[i])
        raise AnalysisError(
            f"{source}: arm {arm!r}, task {task}, unit {rows['unit'].iloc[i]!r}: {SUSTAINED_SUCCESS} "
            f"{int(sustained[i])} needs {FIRST_SUCCESS} at or before it (got {shown})"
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
