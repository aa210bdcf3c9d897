"""Figures as PNG files, drawn on bare :class:`matplotlib.figure.Figure` objects with the Agg canvas.

No pyplot and no global backend switch: importing this module changes no matplotlib state.

Each function takes already computed data, writes one file and returns its path. Colours: one per
feedback condition, PPO-only in black (dashed for test traces), retrained models in red.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from coadapt_study.analysis.curves import CurveBand, RetrainCurve, smooth
from coadapt_study.analysis.dominance import DominanceMatrix
from coadapt_study.analysis.force_error import BASELINE, HUMAN, RETRAIN, TestTrace, error_band
from coadapt_study.analysis.likert import ALL_CONDITIONS, group_label

DPI = 100
HUMAN_COLOUR = "tab:blue"
BASELINE_COLOUR = "black"
RETRAIN_COLOUR = "tab:red"
LIKERT_COLOURS = {"disagree": "#d6604d", "neutral": "#bababa", "agree": "#4393c3"}
_CONDITION_PALETTE = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink"]


def condition_colours(conditions: Sequence[str]) -> dict[str, str]:
    return {c: _CONDITION_PALETTE[i % len(_CONDITION_PALETTE)] for i, c in enumerate(conditions)}


def _figure(width: float, height: float, ncols: int = 1, sharey: bool = False):
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, sharey=sharey, squeeze=False)[0]
    return fig, axes


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def _note(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")


# --- Likert -------------------------------------------------------------------------------------------


def likert_figure(table: pd.DataFrame, labels: dict[str, str], path: Path) -> Path:
    """Diverging stacked bars per item: disagree left of 0, neutral centred on 0, agree right; one panel
    per condition plus the pooled panel, items grouped with a bold group header."""
    conditions = list(dict.fromkeys(table["condition"])) if len(table) else [ALL_CONDITIONS]
    pooled = table.loc[table["condition"] == ALL_CONDITIONS] if len(table) else table
    items = pooled[["item", "group", "text"]].drop_duplicates("item") if len(pooled) else pooled
    # Row layout: a header row per group, then its items; y grows downwards.
    ypos, yticks, ylabels, headers = {}, [], [], []
    y = 0.0
    for group, g in items.groupby("group", sort=False):
        headers.append((y, group_label(str(group))))
        y += 1
        for row in g.itertuples(index=False):
            ypos[row.item] = y
            yticks.append(y)
            ylabels.append(textwrap.shorten(str(row.text), 48, placeholder="…"))
            y += 1
        y += 0.4
    height = max(2.5, 0.32 * max(y, 1) + 1.4)
    fig, axes = _figure(3.2 * len(conditions) + 3.2, height, ncols=len(conditions), sharey=True)
    for ax, cond in zip(axes, conditions, strict=True):
        sub = table.loc[table["condition"] == cond]
        n_max = int(sub["n"].max()) if len(sub) else 0
        ax.set_title(f"{labels.get(cond, cond)} (n ≤ {n_max})", fontsize=9)
        ax.axvline(0, color="0.3", lw=0.8)
        ax.set_xlim(-100, 100)
        ax.set_xticks([-100, -50, 0, 50, 100], ["100", "50", "0", "50", "100"])
        ax.set_xlabel("% of answers", fontsize=8)
        if not ypos:
            _note(ax, "no Likert answers")
            continue
        rows = sub.loc[sub["item"].isin(list(ypos))].fillna(
            {"disagree_pct": 0, "neutral_pct": 0, "agree_pct": 0}
        )
        ys = rows["item"].map(ypos).to_numpy()
        dis, neu, agr = (rows[c].to_numpy(dtype=float) for c in ("disagree_pct", "neutral_pct", "agree_pct"))
        kw = {"height": 0.75, "edgecolor": "white", "linewidth": 0.4}
        ax.barh(ys, dis, left=-neu / 2 - dis, color=LIKERT_COLOURS["disagree"], label="disagree (1–2)", **kw)
        ax.barh(ys, neu, left=-neu / 2, color=LIKERT_COLOURS["neutral"], label="neutral (3)", **kw)
        ax.barh(ys, agr, left=neu / 2, color=LIKERT_COLOURS["agree"], label="agree (4–5)", **kw)
        for yv, n in zip(ys, rows["n"], strict=True):
            if n == 0:
                ax.text(0, yv, "no answers", ha="center", va="center", fontsize=6, color="0.4")
        ax.tick_params(axis="y", length=0, labelsize=7)
    axes[0].set_yticks(yticks, ylabels)
    for yh, label in headers:
        axes[0].text(
            -0.02,
            yh,
            label,
            transform=axes[0].get_yaxis_transform(),
            ha="right",
            va="center",
            fontsize=8,
            fontweight="bold",
        )
    axes[0].set_ylim(max(y, 1), -1)
    handles, names = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, names, loc="outside lower center", ncols=3, fontsize=8, frameon=False)
    return _save(fig, path)


# --- dominance ----------------------------------------------------------------------------------------


def dominance_figure(
    matrix: DominanceMatrix, labels: dict[str, str], colours: dict[str, str], path: Path
) -> Path:
    """C per episode: one thin line per participant (coloured by condition), mean +- sd bold with band."""
    fig, (ax,) = _figure(6.4, 3.8)
    ax.set_title(f"Task {matrix.task}: dominance score per training episode", fontsize=10)
    ax.set_xlabel("human-guided training episode")
    ax.set_ylabel("dominance C (0 human, 1 robot)")
    ax.set_ylim(-0.02, 1.05)
    if matrix.values.size == 0:
        _note(ax, "no human-phase episodes")
        return _save(fig, path)
    alpha = max(0.15, min(0.6, 3.0 / len(matrix.participants)))
    seen = set()
    for row, cond in zip(matrix.values, matrix.conditions, strict=True):
        label = labels.get(cond, cond) if cond not in seen else None
        seen.add(cond)
        ax.plot(matrix.episodes, row, color=colours.get(cond, "0.5"), lw=0.8, alpha=alpha, label=label)
    mean, sd, n = matrix.band
    ok = n > 0
    ax.fill_between(matrix.episodes[ok], (mean - sd)[ok], (mean + sd)[ok], color="0.2", alpha=0.18, lw=0)
    ax.plot(
        matrix.episodes[ok],
        mean[ok],
        color="black",
        lw=2.2,
        label=f"mean ± sd (n = {len(matrix.participants)})",
    )
    _integer_episodes(ax, matrix.episodes)
    ax.legend(fontsize=7, loc="lower right", frameon=False)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _integer_episodes(ax, episodes: np.ndarray) -> None:
    if episodes.size and episodes.max() <= 25:
        ax.set_xticks(np.arange(1, int(episodes.max()) + 1))
    else:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))


# --- learning curves ----------------------------------------------------------------------------------


def curves_figure(
    task: int,
    participant_curves: pd.DataFrame,
    human: CurveBand,
    baseline: CurveBand,
    retrain: list[RetrainCurve],
    markers: dict[str, float],
    path: Path,
) -> Path:
    """Left: the human phase (participants thin, mean +- sd bold, PPO-only's first episodes dashed).
    Right: the whole horizon on a log axis with PPO-only mean +- sd over seeds and retrain curves
    appended after the human phase; vertical lines mark mean episodes to success."""
    fig, (left, right) = _figure(12.5, 4.0, ncols=2)
    fig.suptitle(f"Task {task}: episode return", fontsize=10)
    left.set_title("human-guided phase", fontsize=9)
    left.set_xlabel("episode")
    left.set_ylabel("episode return")
    if human.empty:
        _note(left, "no human-phase episodes")
    else:
        alpha = max(0.15, min(0.6, 3.0 / max(human.curves, 1)))
        for _, g in participant_curves.groupby("participant"):
            left.plot(g["episode"], g["return"], color=HUMAN_COLOUR, lw=0.7, alpha=alpha)
        left.fill_between(
            human.episode, human.mean - human.sd, human.mean + human.sd, color=HUMAN_COLOUR, alpha=0.2, lw=0
        )
        left.plot(
            human.episode,
            human.mean,
            color=HUMAN_COLOUR,
            lw=2.2,
            label=f"human-guided mean ± sd (n = {human.curves})",
        )
        if not baseline.empty:
            upto = baseline.episode <= human.episode.max()
            left.plot(
                baseline.episode[upto],
                baseline.mean[upto],
                color=BASELINE_COLOUR,
                ls="--",
                lw=1.4,
                label="PPO-only, same episodes",
            )
        _integer_episodes(left, human.episode)
        left.legend(fontsize=7, frameon=False)
    left.grid(alpha=0.3)

    right.set_title("full training horizon (log scale)", fontsize=9)
    right.set_xlabel("episode (log)")
    right.set_xscale("log")
    if not baseline.empty:
        window = max(1, baseline.episode.size // 60)
        m, s = smooth(baseline.mean, window), smooth(baseline.sd, window)
        right.fill_between(baseline.episode, m - s, m + s, color="0.5", alpha=0.25, lw=0)
        right.plot(
            baseline.episode,
            m,
            color=BASELINE_COLOUR,
            lw=1.5,
            label=f"PPO-only mean ± sd ({baseline.curves} seed(s))",
        )
    if not human.empty:
        right.fill_between(
            human.episode, human.mean - human.sd, human.mean + human.sd, color=HUMAN_COLOUR, alpha=0.2, lw=0
        )
        right.plot(human.episode, human.mean, color=HUMAN_COLOUR, lw=2.2, label="human-guided mean")
    for i, rc in enumerate(retrain):
        window = max(1, rc.value.size // 40)
        right.plot(
            rc.episode,
            smooth(rc.value, window),
            color=RETRAIN_COLOUR,
            lw=1.2,
            alpha=0.9,
            label="retrained after human phase" if i == 0 else None,
        )
    styles = {
        "PPO-only": BASELINE_COLOUR,
        "human-guided": HUMAN_COLOUR,
        "human-guided + retrain": RETRAIN_COLOUR,
    }
    for name, x in markers.items():
        if np.isfinite(x) and x > 0:
            right.axvline(
                x, color=styles.get(name, "0.4"), ls=":", lw=1.2, label=f"{name}: success at ~{x:.0f}"
            )
    if baseline.empty and human.empty and not retrain:
        _note(right, "no data")
    elif baseline.empty:
        right.text(
            0.02, 0.02, "no PPO-only baseline given", transform=right.transAxes, fontsize=7, color="0.4"
        )
    right.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    right.grid(alpha=0.3)
    return _save(fig, path)


# --- force error in the test episode ------------------------------------------------------------------


def force_error_figure(task: int, traces: list[TestTrace], path: Path) -> Path:
    """e = f_ref - f_meas over the test episode: successful human-guided models as mean +- sd (blue),
    unsuccessful ones as thin grey lines, PPO-only black dashed (mean over seeds), retrained red."""
    fig, (ax,) = _figure(6.8, 3.8)
    ax.set_title(f"Task {task}: force error in the test episode", fontsize=10)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force error f_ref − f_meas (N)")
    ax.axhline(0, color="0.6", lw=0.8)
    task_traces = [t for t in traces if t.task == task]
    if not task_traces:
        _note(ax, "no test traces")
        return _save(fig, path)
    human_ok = [t for t in task_traces if t.source == HUMAN and t.success is not False]
    human_bad = [t for t in task_traces if t.source == HUMAN and t.success is False]
    for i, t in enumerate(human_bad):
        ax.plot(
            t.t_s,
            t.error_n,
            color="0.55",
            lw=0.6,
            alpha=0.7,
            label=f"human-guided, unsuccessful (n = {len(human_bad)})" if i == 0 else None,
        )
    band = error_band(human_ok)
    if band is not None:
        ax.fill_between(
            band.t_s, band.mean - band.sd, band.mean + band.sd, color=HUMAN_COLOUR, alpha=0.25, lw=0
        )
        ax.plot(
            band.t_s,
            band.mean,
            color=HUMAN_COLOUR,
            lw=1.6,
            label=f"human-guided mean ± sd (n = {band.traces})",
        )
    base = error_band([t for t in task_traces if t.source == BASELINE])
    if base is not None:
        ax.plot(
            base.t_s,
            base.mean,
            color=BASELINE_COLOUR,
            ls="--",
            lw=1.4,
            label=f"PPO-only ({base.traces} seed{'s' if base.traces != 1 else ''})",
        )
    for i, t in enumerate(t for t in task_traces if t.source == RETRAIN):
        ax.plot(t.t_s, t.error_n, color=RETRAIN_COLOUR, lw=1.3, label="retrained" if i == 0 else None)
    ax.legend(fontsize=7, frameon=False, loc="upper right")
    ax.grid(alpha=0.3)
    return _save(fig, path)
