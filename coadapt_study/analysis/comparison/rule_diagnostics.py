"""What each arm's importance rule did, per arm and task: a summary of ``arm_diagnostics.csv``.

``arm_diagnostics.csv`` holds one row per PPO update of every arm run with a pusher (the fields of
``coadapt_study.ppo.diagnostics.UpdateDiagnostics``, written by ``coadapt compare``). The summary keeps
the updates with at least one human-moved tick (the human phase) and gives, per arm and task, the median
over those updates of: the share of human-moved ticks; the 10th, 50th and 90th percentiles of
``r0 = pi_old(a + h|s) / pi_old(a|s)``; the share of human-moved ticks with no gradient in the first
epoch (the clipped term chosen); PPO's clip fraction and approximate KL at the first minibatch step;
and the shift of the policy mean toward the executed action (fraction of the way). The table is read
from the CSV file, never from the simulator.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from coadapt_study.analysis.comparison.runs import SWEEP_FILE
from coadapt_study.recording.records import SWEEP_CELLS_DIR

#: The per-update table of a comparison's folder.
ARM_DIAGNOSTICS_FILE = "arm_diagnostics.csv"
#: The summary a shipped result keeps in place of the per-update table (which is megabytes).
RULE_SUMMARY_FILE = "rule_diagnostics.csv"
#: The summarised columns and their headings in ``comparison.md``.
SUMMARY_COLUMNS: dict[str, str] = {
    "human_share": "human-moved share",
    "r0_q10": "r0 10 %",
    "r0_q50": "r0 median",
    "r0_q90": "r0 90 %",
    "zero_gradient_share_human": "no gradient, epoch 1",
    "clip_fraction_first_step": "clip fraction, step 1",
    "approx_kl_first_step": "approx. KL, step 1",
    "mean_shift_toward_executed": "mean shift toward a~",
}


def read_rule_diagnostics(folder: Path) -> pd.DataFrame | None:
    """``folder``'s :data:`ARM_DIAGNOSTICS_FILE`, or None when there is none (or it has no rows)."""
    path = Path(folder) / ARM_DIAGNOSTICS_FILE
    if not path.is_file() or path.stat().st_size == 0:
        return None
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return None
    return frame if len(frame) else None


def rule_summary(diagnostics: pd.DataFrame) -> pd.DataFrame:
    """Per task and arm (rows in the table's order): the human-phase updates counted and the median of
    each :data:`SUMMARY_COLUMNS` over them (NaN where no update had a human-moved tick or a column is
    missing, as in a table written before it existed)."""
    frame = diagnostics.copy()
    for column in SUMMARY_COLUMNS:
        if column not in frame:
            frame[column] = math.nan
    human = frame[frame["human_ticks"] > 0]
    keys = ["task", "arm"]
    order = frame[keys].drop_duplicates()
    medians = human.groupby(keys, sort=False)[list(SUMMARY_COLUMNS)].median()
    counts = human.groupby(keys, sort=False).size().rename("updates")
    out = order.join(counts, on=keys).join(medians, on=keys)
    out["updates"] = out["updates"].fillna(0).astype(int)
    return out.reset_index(drop=True)


def _cell(value: float) -> str:
    if not math.isfinite(value):
        return "–"
    return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"


def rule_markdown(diagnostics: pd.DataFrame | None, task: int) -> list[str]:
    """The lines of ``comparison.md``'s rule table of ``task`` (empty without diagnostics for it)."""
    if diagnostics is None:
        return []
    summary = rule_summary(diagnostics)
    rows = summary[summary["task"] == task]
    if rows.empty:
        return []
    head = "| arm | human-phase updates | " + " | ".join(SUMMARY_COLUMNS.values()) + " |"
    lines = [
        "What the importance rule did: the median over the human-phase updates of each arm (updates with a "
        "human-moved tick; `r0 = π_old(a + h|s)/π_old(a|s)`; from `arm_diagnostics.csv`).",
        "",
        head,
        "|" + "---|" * (len(SUMMARY_COLUMNS) + 2),
    ]
    for row in rows.itertuples(index=False):
        cells = [_cell(float(getattr(row, c))) for c in SUMMARY_COLUMNS]
        lines.append(f"| `{row.arm}` | {int(row.updates)} | " + " | ".join(cells) + " |")
    return [*lines, ""]


def sweep_cell_folders(sweep: Path) -> list[Path]:
    """The cell folders of sweep folder ``sweep``, in the order its ``sweep.csv`` lists the cells (the
    grid's order: a folder name such as ``x=10`` sorts before ``x=9``), then any cell folder the table
    does not name, by name."""
    folders = {p.name: p for p in (Path(sweep) / SWEEP_CELLS_DIR).glob("*") if p.is_dir()}
    table = Path(sweep) / SWEEP_FILE
    listed: list[str] = []
    if table.is_file():
        try:
            cells = pd.read_csv(table, usecols=["cell"], dtype=str, keep_default_na=False)["cell"]
        except ValueError:  # no "cell" column, or an empty file (pandas' EmptyDataError is one)
            cells = pd.Series([], dtype=str)
        listed = [c for c in dict.fromkeys(cells) if c in folders]
    rest = sorted(n for n in folders if n not in listed)
    return [folders[n] for n in (*listed, *rest)]


def summarise_rule_diagnostics(source: Path) -> pd.DataFrame | None:
    """:func:`rule_summary` of a comparison folder (columns ``task, arm, updates, ...``) or of a sweep
    folder (every ``cells/<cell>/`` summarised, a first column ``cell``, cells in the order of
    :func:`sweep_cell_folders`); None without diagnostics."""
    source = Path(source)
    frame = read_rule_diagnostics(source)
    if frame is not None:
        return rule_summary(frame)
    parts = []
    for cell in sweep_cell_folders(source):
        cell_frame = read_rule_diagnostics(cell)
        if cell_frame is not None:
            parts.append(rule_summary(cell_frame).assign(cell=cell.name))
    if not parts:
        return None
    out = pd.concat(parts, ignore_index=True)
    return out[["cell", *[c for c in out.columns if c != "cell"]]]
