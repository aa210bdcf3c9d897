"""Who supplies the press, episode by episode: the AI's and the human's mean force in the arm runs of a
comparison or a sweep, and whether the superposition ratchets.

The human can only add downward force, and the rumble of eq. 13 says how large the force error is, not
its sign. Where the needed press is smaller than the untrained AI's press plus the human's, a rule that
stores the superposed action can absorb every press into the policy: the AI's mean press climbs, the
participant (told only "too far off") presses less, and the autonomous test overshoots.
Two tables show it, both computed from each arm run's ``learning_curve.csv``
(:data:`coadapt_study.recording.records.ARM_CURVE_FIELDS`):

- :data:`FORCES_FILE`, :func:`episode_forces`: per cell, task, arm and episode, the median over the
  units that ran that episode of the AI's mean press ``f_ai_mean_n`` (N), the human's ``f_human_mean_n``
  (N), the mean z stiffness ``stiffness_z_mean`` (1/s²) and the test's ``test_mae_ratio`` (force MAE /
  reference); ``units`` counts them (a run stops at its endpoint, so late episodes have fewer).
- :data:`RATCHET_FILE`, :func:`ratchet_summary`: per cell, task and arm, over each run's human phase
  (its episodes up to the last one with a human press), the medians over units of the AI's and the
  human's press in its first and last human-phase episode and of the tests after them (and the best
  between), and how many units overshot and ratcheted (:func:`ratchets`).

A run ratchets when, over its human phase, all three hold:

- the AI's mean press rose by more than :data:`AI_RISE_N` (50 N, half the human's full-scale press of
  100 N, ``human.device.force_max_n``: the policy took over at least half of what the human can
  supply);
- the human's mean press fell (the participant backed off while the AI pressed harder);
- the test after the last human-phase episode is worse than the best test of the human phase by more
  than :data:`WORSENING` (0.12, the width of the shipped protocol's success band,
  ``learning.evaluation.success_threshold``): with the AI's press rising, a test that gets worse is
  one pressing past the band, so the press the policy absorbed took it away from the reference.

Where the needed press is larger, the same rise is learning: the AI takes over the press it lacks, the
human backs off and the test improves. A test's MAE ratio does not carry the error's sign. A tool that
loses contact scores 1, and the brief impact of one the spring flings off (docs/regime.md) can lift that
a little, since an MAE above the reference needs ticks above twice the reference; a ratio above
:data:`OVERSHOOT_RATIO` (1 plus a band's width, 1.12) is taken as an overshoot, a press too hard.
``overshoot_units`` counts the runs with such a test in their human phase.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from coadapt_study.analysis.comparison.runs import COMPARISON_FILE, SWEEP_FILE
from coadapt_study.errors import AnalysisError
from coadapt_study.recording.atomic import atomic_write_with
from coadapt_study.recording.records import ARM_CURVE_FILE, ARM_RUNS_DIR, SWEEP_CELLS_DIR, arm_run_dirname

FORCES_FILE = "forces.csv"
RATCHET_FILE = "ratchet.csv"
#: The curve columns :data:`FORCES_FILE` keeps, with the decimals it rounds them to (N to 0.1 N, 1/s² to
#: 0.1, the MAE ratio to 0.001: finer than a test can tell, and the committed table stays small).
FORCE_COLUMNS: dict[str, int] = {
    "f_ai_mean_n": 1,
    "f_human_mean_n": 1,
    "stiffness_z_mean": 1,
    "test_mae_ratio": 3,
}
AI_RISE_N = 50.0
WORSENING = 0.12
OVERSHOOT_RATIO = 1.0 + WORSENING
#: The columns of :data:`RATCHET_FILE` after the cell keys, task and arm.
RATCHET_COLUMNS: tuple[str, ...] = (
    "units",
    "human_episodes",
    "f_ai_first_n",
    "f_ai_last_n",
    "f_human_first_n",
    "f_human_last_n",
    "test_first",
    "test_best",
    "test_last",
    "test_final",
    "overshoot_units",
    "ratchet_units",
)
_SOURCES = ((SWEEP_FILE, True), (COMPARISON_FILE, False))


def arm_runs(source: Path) -> pd.DataFrame | None:
    """The arm runs of a ``coadapt sweep`` or ``coadapt compare`` output ``source``: one row per run with
    its cell keys (a sweep's ``cell`` and grid columns; none for a comparison), ``task``, ``arm``, ``unit``
    and ``folder`` (the run's folder); None when ``source`` holds neither ``sweep.csv`` with its
    ``cells/`` nor ``comparison.csv`` with its ``arms/`` (tables copied without their runs).
    """
    source = Path(source)
    for name, is_sweep in _SOURCES:
        runs_dir = source / (SWEEP_CELLS_DIR if is_sweep else ARM_RUNS_DIR)
        if not (source / name).is_file() or not runs_dir.is_dir():
            continue
        table = pd.read_csv(source / name, dtype={"unit": str, "cell": str})
        keys = list(table.columns[: list(table.columns).index("arm")]) if is_sweep else []
        rows = table[[*keys, "task", "arm", "unit"]].copy()
        base = [runs_dir / str(c) for c in table["cell"]] if is_sweep else [source] * len(table)
        rows["folder"] = [
            b / ARM_RUNS_DIR / arm_run_dirname(int(t), str(a), str(u))
            for b, t, a, u in zip(base, table["task"], table["arm"], table["unit"], strict=True)
        ]
        return rows
    return None


def _curve(folder: Path) -> pd.DataFrame:
    path = folder / ARM_CURVE_FILE
    if not path.is_file():
        raise AnalysisError(f"{path}: the arm run's learning curve is missing")
    curve = pd.read_csv(path)
    missing = [c for c in ("episode", *FORCE_COLUMNS) if c not in curve.columns]
    if missing:
        raise AnalysisError(f"{path}: no column {missing[0]!r}")
    return curve[["episode", *FORCE_COLUMNS]]


def _keys(runs: pd.DataFrame) -> list[str]:
    return [c for c in runs.columns if c not in ("unit", "folder")]


def _curves(runs: pd.DataFrame) -> pd.DataFrame:
    frames = []
    for run in runs.to_dict("records"):  # grid keys are dotted paths, not attribute names
        curve = _curve(run["folder"])
        for key in reversed(_keys(runs)):
            curve.insert(0, key, run[key])
        curve.insert(0, "unit", run["unit"])
        frames.append(curve)
    return pd.concat(frames, ignore_index=True)


def episode_forces(runs: pd.DataFrame) -> pd.DataFrame:
    """:data:`FORCES_FILE` of the arm runs ``runs`` (:func:`arm_runs`), in run order of cells and arms.

    Raises:
        AnalysisError: a run's learning curve is missing or lacks a force column.
    """
    keys = [*_keys(runs), "episode"]
    curves = _curves(runs)
    grouped = curves.groupby(keys, sort=False)
    table = grouped[list(FORCE_COLUMNS)].median()
    table.insert(0, "units", grouped.size())
    table = table.reset_index().sort_values(keys[:-1], kind="stable", key=_order(runs, keys[:-1]))
    return table.round(FORCE_COLUMNS).reset_index(drop=True)


def _order(runs: pd.DataFrame, keys: list[str]):
    """A sort key that keeps the cells, tasks and arms in the order ``runs`` lists them."""
    first = {k: {v: i for i, v in enumerate(dict.fromkeys(runs[k]))} for k in keys}
    return lambda column: column.map(first[column.name])


def ratchets(curve: pd.DataFrame) -> dict[str, float | bool]:
    """What one run's human phase did (``curve``: its learning curve, one row per episode): the AI's and
    the human's press in the first and last episode with a human press, the tests after them, the best
    test between, the test after the run's last episode, whether a human-phase test overshot and whether
    the run ratcheted (module docstring). Without a human press: NaN and False.
    """
    pressed = curve.index[curve["f_human_mean_n"] > 0]
    final = curve["test_mae_ratio"].dropna()
    out: dict[str, float | bool] = {"test_final": float(final.iloc[-1]) if len(final) else np.nan}
    if pressed.empty:
        undefined = dict.fromkeys(RATCHET_COLUMNS[2:9], np.nan)
        return {**out, **undefined, "human_episodes": 0, "overshoot": False, "ratchet": False}
    first, last = curve.loc[pressed[0]], curve.loc[pressed[-1]]
    tests = curve.loc[pressed[0] : pressed[-1], "test_mae_ratio"].dropna()
    out |= {
        "human_episodes": int(last["episode"]),
        "f_ai_first_n": float(first["f_ai_mean_n"]),
        "f_ai_last_n": float(last["f_ai_mean_n"]),
        "f_human_first_n": float(first["f_human_mean_n"]),
        "f_human_last_n": float(last["f_human_mean_n"]),
        "test_first": float(first["test_mae_ratio"]),
        "test_best": float(tests.min()),
        "test_last": float(last["test_mae_ratio"]),
        "overshoot": bool((tests > OVERSHOOT_RATIO).any()),
    }
    out["ratchet"] = bool(
        out["f_ai_last_n"] - out["f_ai_first_n"] > AI_RISE_N
        and out["f_human_last_n"] < out["f_human_first_n"]
        and out["test_last"] - out["test_best"] > WORSENING
    )
    return out


def ratchet_summary(runs: pd.DataFrame) -> pd.DataFrame:
    """:data:`RATCHET_FILE` of the arm runs ``runs`` (:func:`arm_runs`): per cell, task and arm, the
    medians over its units of :func:`ratchets` and the number of units that ratcheted.

    Raises:
        AnalysisError: a run's learning curve is missing or lacks a force column.
    """
    keys = _keys(runs)
    rows = [{**{k: r[k] for k in keys}, **ratchets(_curve(r["folder"]))} for r in runs.to_dict("records")]
    per_run = pd.DataFrame(rows)
    grouped = per_run.groupby(keys, sort=False)
    counts = {"overshoot_units": "overshoot", "ratchet_units": "ratchet"}
    numbers = [c for c in RATCHET_COLUMNS if c != "units" and c not in counts]
    table = grouped[numbers].median()
    table.insert(0, "units", grouped.size())
    for column, flag in counts.items():
        table[column] = grouped[flag].sum().astype(int)
    table["human_episodes"] = table["human_episodes"].astype(int)
    decimals = {c: (3 if c.startswith("test") else 1) for c in numbers}
    return table.reset_index().round(decimals)[[*keys, *RATCHET_COLUMNS]]


def write_force_tables(source: Path, target: Path) -> list[Path]:
    """Write :data:`FORCES_FILE` and :data:`RATCHET_FILE` of the arm runs of ``source`` (a comparison's
    or a sweep's output folder) into ``target``; the files written (none when ``source`` holds neither
    ``sweep.csv`` nor ``comparison.csv``).

    Raises:
        AnalysisError: a listed run's learning curve is missing or lacks a force column.
    """
    runs = arm_runs(source)
    if runs is None or runs.empty:
        return []
    target = Path(target)
    files = []
    for name, table in ((FORCES_FILE, episode_forces(runs)), (RATCHET_FILE, ratchet_summary(runs))):
        atomic_write_with(target / name, lambda tmp, t=table: t.to_csv(tmp, index=False), replace=True)
        files.append(target / name)
    return files
