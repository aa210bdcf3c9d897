"""Figures of the median ratios over a sweep's grid (:func:`.ratio.ratio_to_reference`), PDF + 300 dpi PNG.

* :func:`ratio_heatmap`: one arm in one task over two grid keys; the colour is log2 of the ratio (blue:
  fewer episodes than the reference, red: more, white: as many), each cell lettered with the ratio and
  its 95 % CI; a hatched cell is one whose ``verdict`` is "cannot tell", a grey one has no ratio
  (neither median reached, or not run).
* :func:`ratio_lineplot`: every arm in one task along one grid key; the ratio with its CI on a log axis,
  a filled marker where the ``verdict`` is "faster" or "slower" and a hollow one where it is "cannot
  tell"; a triangle is an open-ended ratio (▲ at a lower bound, ▼ at an upper bound) and an arrow a CI
  end that is open (a bound, or not bounded at all).

A figure draws the ``verdict`` of its row of the ratios table (:func:`.ratio.ratio_to_reference`) and
never decides one itself, so that a cell is marked as a difference exactly where ``sweep_stats.csv`` and
``sweep.md`` call it one. ``caption`` (e.g. the importance rule and the endpoint the table was made with)
is printed under each title.
* :func:`sweep_figures`: all of them for a ratios table: a line plot per task for a one-key grid, a heat
  map per pair of keys, task and arm (and per value of any further key) otherwise.
"""

from __future__ import annotations

import itertools
import math
import re
import textwrap
from collections.abc import Sequence
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
from matplotlib.colors import TwoSlopeNorm
from matplotlib.patches import Rectangle

from coadapt_study.analysis.comparison.km_curves import arm_colours
from coadapt_study.analysis.comparison.ratio import (
    CANNOT_TELL,
    EXACT,
    FASTER,
    RATIO_COLUMNS,
    SLOWER,
    bound_text,
    ratio_text,
)
from coadapt_study.analysis.figures import _figure, _save
from coadapt_study.errors import AnalysisError

LOG2_LIMIT = 3.0  # the colour scale saturates at ratios of 1/8 and 8
NO_RATIO_COLOUR = "0.82"
CELL_ID = "cell"


def grid_columns(ratios: pd.DataFrame) -> list[str]:
    """The grid-key columns of a ratios table (those before :data:`RATIO_COLUMNS`, less ``cell``)."""
    return [c for c in ratios.columns if c not in RATIO_COLUMNS and c != CELL_ID]


def _values(ratios: pd.DataFrame, key: str) -> list:
    """The distinct values of ``key``, numerically sorted where they are numbers."""
    values = list(dict.fromkeys(ratios[key].tolist()))
    try:
        return sorted(values, key=float)
    except (TypeError, ValueError):
        return values


def _check_fixed(ratios: pd.DataFrame, plotted: Sequence[str], what: str) -> None:
    for key in grid_columns(ratios):
        if key not in plotted and ratios[key].nunique(dropna=False) > 1:
            raise AnalysisError(
                f"{what}: the ratios vary in {key!r} too ({ratios[key].nunique(dropna=False)} values); "
                "select one value of it first"
            )


def _select(ratios: pd.DataFrame, task: int, arm: str | None, what: str) -> pd.DataFrame:
    missing = [c for c in RATIO_COLUMNS if c not in ratios.columns]
    if missing:
        raise AnalysisError(f"{what}: the ratios table has no column {missing[0]!r}")
    bad = sorted(set(ratios["verdict"]) - {FASTER, SLOWER, CANNOT_TELL}, key=str)
    if bad:
        raise AnalysisError(f"{what}: unknown verdict {bad[0]!r} (one of {FASTER}, {SLOWER}, {CANNOT_TELL})")
    sub = ratios[(ratios["task"] == task) & ((ratios["arm"] == arm) if arm is not None else True)]
    if sub.empty:
        raise AnalysisError(f"{what}: no ratio for task {task}{f' and arm {arm!r}' if arm else ''}")
    return sub


def _records(frame: pd.DataFrame, keys: Sequence[str]) -> list[SimpleNamespace]:
    """The rows as ``(key values, ratio fields)`` namespaces: grid keys are not identifiers."""
    return [
        SimpleNamespace(key=tuple(rec[k] for k in keys), **{c: rec[c] for c in RATIO_COLUMNS})
        for rec in frame.to_dict("records")
    ]


def _label(row: SimpleNamespace) -> str:
    if row.relation == "undefined" or not math.isfinite(float(row.ratio)):
        return "no ratio"
    low = bound_text(str(row.ci_low_relation), float(row.ci_low), ".2g")
    high = bound_text(str(row.ci_high_relation), float(row.ci_high), ".2g")
    return f"{ratio_text(row.relation, float(row.ratio))}\n[{low}, {high}]"


def differs(row: SimpleNamespace) -> bool:
    """Whether the table calls this row a difference (``verdict`` "faster" or "slower")."""
    return str(row.verdict) != CANNOT_TELL


#: Characters per title line: a longer caption line is wrapped at spaces, so that it stays inside the
#: figure (a list of every arm's importance rule is longer than the axes are wide).
TITLE_WIDTH = 90


def _title(first: str, caption: str) -> str:
    lines = [w for line in caption.splitlines() for w in textwrap.wrap(line, TITLE_WIDTH) or [""]]
    return "\n".join([first, *lines]) if caption else first


def ratio_heatmap(
    ratios: pd.DataFrame,
    x_key: str,
    y_key: str,
    task: int,
    arm: str,
    out_stem: Path | str,
    *,
    caption: str = "",
) -> Path:
    """The ratio of ``arm`` to the reference over ``x_key`` x ``y_key`` in ``task``; returns the PNG path.

    Raises:
        AnalysisError: no ratio for ``task`` and ``arm``, or another grid key varies too.
    """
    what = f"ratio heat map over ({x_key}, {y_key})"
    sub = _select(ratios, task, arm, what)
    _check_fixed(sub, (x_key, y_key), what)
    xs, ys = _values(sub, x_key), _values(sub, y_key)
    grid = np.full((len(ys), len(xs)), np.nan)
    fig, (ax,) = _figure(1.5 * len(xs) + 2.8, 1.0 * len(ys) + 1.9)
    cells = {r.key: r for r in _records(sub, (x_key, y_key))}
    for (i, y), (j, x) in itertools.product(enumerate(ys), enumerate(xs)):
        r = cells.get((x, y))
        if r is not None and r.relation != "undefined" and math.isfinite(float(r.ratio)):
            grid[i, j] = np.clip(np.log2(max(float(r.ratio), 2.0**-LOG2_LIMIT)), -LOG2_LIMIT, LOG2_LIMIT)
    ax.set_facecolor(NO_RATIO_COLOUR)
    norm = TwoSlopeNorm(vmin=-LOG2_LIMIT, vcenter=0.0, vmax=LOG2_LIMIT)
    image = ax.imshow(np.ma.masked_invalid(grid), cmap="RdBu_r", norm=norm, aspect="auto", origin="lower")
    for (i, y), (j, x) in itertools.product(enumerate(ys), enumerate(xs)):
        r = cells.get((x, y))
        if r is None:
            ax.text(j, i, "not run", ha="center", va="center", fontsize=7, color="0.3")
            continue
        if not differs(r):
            ax.add_patch(_hatch(j, i))
        ax.text(
            j,
            i,
            _label(r),
            ha="center",
            va="center",
            fontsize=7.5,
            linespacing=1.2,
            color="white" if abs(grid[i, j]) > 0.65 * LOG2_LIMIT else "black",
        )
    ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys])
    ax.set_xlabel(x_key)
    ax.set_ylabel(y_key)
    reference = str(sub["reference"].iloc[0])
    ax.set_title(
        _title(
            f"Task {task}: KM median episodes to success, {arm} / {reference}\n"
            "ratio [95 % CI]; hatched: verdict 'cannot tell' (sweep_stats.csv)",
            caption,
        ),
        fontsize=9,
    )
    bar = fig.colorbar(image, ax=ax, ticks=np.arange(-LOG2_LIMIT, LOG2_LIMIT + 1))
    bar.ax.set_yticklabels([f"{2.0**v:g}" for v in np.arange(-LOG2_LIMIT, LOG2_LIMIT + 1)])
    bar.set_label(f"ratio to {reference} (< 1: fewer episodes)", fontsize=8)
    return _save(fig, Path(f"{out_stem}.png"))


def _hatch(j: int, i: int) -> Rectangle:
    return Rectangle((j - 0.5, i - 0.5), 1.0, 1.0, fill=False, hatch="///", edgecolor="0.35", lw=0.0)


def ratio_lineplot(
    ratios: pd.DataFrame,
    key: str,
    task: int,
    out_stem: Path | str,
    arms: Sequence[str] | None = None,
    *,
    caption: str = "",
) -> Path:
    """Every arm's ratio to the reference along ``key`` in ``task``; returns the PNG path.

    Raises:
        AnalysisError: no ratio for ``task``, or another grid key varies too.
    """
    what = f"ratio line plot along {key}"
    sub = _select(ratios, task, None, what)
    _check_fixed(sub, (key,), what)
    arms = list(dict.fromkeys(sub["arm"])) if arms is None else list(arms)
    reference = str(sub["reference"].iloc[0])
    colours = arm_colours([reference, *arms], reference)
    xs = _values(sub, key)
    numeric = all(isinstance(v, int | float | np.number) for v in xs)
    fig, (ax,) = _figure(6.8, 4.2)
    finite = sub["ratio"].to_numpy(dtype=float)
    bounds = np.r_[finite, sub["ci_low"].to_numpy(dtype=float), sub["ci_high"].to_numpy(dtype=float)]
    bounds = bounds[np.isfinite(bounds) & (bounds > 0)]
    low = min(0.5, float(bounds.min()) / 1.5) if bounds.size else 0.1
    high = max(2.0, float(bounds.max()) * 1.5) if bounds.size else 10.0
    offsets = np.linspace(-0.08, 0.08, len(arms)) if len(arms) > 1 else [0.0]
    step = _spacing(xs) if numeric else 1.0  # the cells' spacing on the x axis
    records = _records(sub, (key,))
    for arm, offset in zip(arms, offsets, strict=True):
        line_x, line_y = [], []
        for j, x in enumerate(xs):
            for r in (r for r in records if r.arm == arm and r.key == (x,)):
                pos = (float(x) if numeric else j) + offset * step
                _point(ax, r, pos, colours[arm], low, high)
                if r.relation != "undefined" and math.isfinite(float(r.ratio)):
                    line_x.append(pos)
                    line_y.append(min(max(float(r.ratio), low), high))
        ax.plot(line_x, line_y, color=colours[arm], lw=0.9, alpha=0.6, label=arm)
    ax.axhline(1.0, color="0.3", lw=0.9, ls="--")
    ax.set_yscale("log")
    ax.set_ylim(low, high)
    ax.yaxis.set_major_formatter(lambda v, _: f"{v:g}")
    positions = [float(x) for x in xs] if numeric else list(range(len(xs)))
    ax.set_xticks(positions, [f"{v:g}" if numeric else str(v) for v in xs])
    # room for every arm's offset at the outer cells (a "?" is text, which does not widen the axes)
    ax.set_xlim(min(positions) - 0.15 * step, max(positions) + 0.15 * step)
    ax.set_xlabel(key)
    ax.set_ylabel(f"KM median ratio to {reference}\n(< 1: fewer episodes to success)")
    ax.set_title(
        _title(
            f"Task {task}: episodes to success relative to {reference} (95 % CI)\n"
            "filled: verdict faster/slower; hollow: cannot tell; ▲/▼: open-ended ratio (median not reached)",
            caption,
        ),
        fontsize=9,
    )
    ax.grid(alpha=0.3)
    fig.legend(loc="outside lower center", ncols=min(len(arms), 4), fontsize=8, frameon=False)
    return _save(fig, Path(f"{out_stem}.png"))


def _spacing(xs: list) -> float:
    values = np.asarray(xs, dtype=float)
    return float(np.min(np.diff(values))) if values.size > 1 else 1.0


def _point(ax, r: SimpleNamespace, x: float, colour: str, low: float, high: float) -> None:
    ratio = float(r.ratio)
    if r.relation == "undefined" or not math.isfinite(ratio):
        ax.text(x, 1.0, "?", ha="center", va="center", color=colour, fontsize=9)
        return
    # an open end (a bound, or unbounded) is drawn to the axis edge with an arrow
    bottom = float(r.ci_low) if r.ci_low_relation == EXACT else low
    top = float(r.ci_high) if r.ci_high_relation == EXACT else high
    ax.plot([x, x], [max(bottom, low), min(top, high)], color=colour, lw=1.3)
    if r.ci_high_relation != EXACT:
        ax.annotate("", (x, high), (x, high / 1.3), arrowprops={"arrowstyle": "->", "color": colour})
    if r.ci_low_relation != EXACT or bottom <= low:
        ax.annotate("", (x, low), (x, low * 1.3), arrowprops={"arrowstyle": "->", "color": colour})
    marker = {"=": "o", ">": "^", "<": "v"}[r.relation]
    face = colour if differs(r) else "white"
    ax.plot([x], [min(max(ratio, low), high)], marker=marker, ms=7, mfc=face, mec=colour, mew=1.5, ls="none")


def _slug(text: object) -> str:
    return re.sub(r"[^A-Za-z0-9_+-]+", "-", str(text)).strip("-")


def sweep_figures(
    ratios: pd.DataFrame,
    out_dir: Path | str,
    keys: Sequence[str] | None = None,
    stem: str = "sweep",
    *,
    caption: str = "",
) -> list[Path]:
    """Every ratio figure of a sweep into ``out_dir``, each captioned ``caption``; returns the PNG paths.

    One grid key: ``<stem>_taskT_<key>.png``, all arms. Two or more: ``<stem>_taskT_<arm>_<x>_x_<y>.png``
    per pair of keys (with ``_<other>-<value>`` for each further key's value).
    """
    out_dir = Path(out_dir)
    keys = grid_columns(ratios) if keys is None else list(keys)
    if not keys:
        raise AnalysisError("sweep figures: the ratios have no grid-key column")
    paths: list[Path] = []
    for task in sorted(set(ratios["task"].astype(int))):
        at_task = ratios[ratios["task"] == task]
        if len(keys) == 1:
            name = f"{stem}_task{task}_{_slug(keys[0])}"
            paths.append(ratio_lineplot(at_task, keys[0], task, out_dir / name, caption=caption))
            continue
        for arm in dict.fromkeys(at_task["arm"]):
            for x_key, y_key in itertools.combinations(keys, 2):
                others = [k for k in keys if k not in (x_key, y_key)]
                combos = at_task[others].drop_duplicates().itertuples(index=False) if others else [()]
                for combo in combos:
                    sel = at_task[at_task["arm"] == arm]
                    for k, v in zip(others, combo, strict=True):
                        sel = sel[sel[k] == v]
                    suffix = "".join(f"_{_slug(k)}-{_slug(v)}" for k, v in zip(others, combo, strict=True))
                    name = f"{stem}_task{task}_{_slug(arm)}_{_slug(x_key)}_x_{_slug(y_key)}{suffix}"
                    paths.append(ratio_heatmap(sel, x_key, y_key, task, arm, out_dir / name, caption=caption))
    return paths
