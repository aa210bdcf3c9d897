"""Print-ready figures: each one as a vector PDF and a PNG at :data:`DPI` dpi, side by side.

Drawn on bare :class:`matplotlib.figure.Figure` objects with the Agg canvas: no pyplot and no global
backend switch, so importing this module changes no matplotlib state.

Each function takes already computed data that is not empty (the caller skips a figure without data
and says so in the report), writes ``<name>.png`` and ``<name>.pdf`` and returns the PNG path.

Colours are fixed throughout: one per feedback condition (Okabe-Ito, colour-blind safe, in the
protocol's condition order), PPO-only in black, retrained models in bluish green. Curves show the
median across participants (or seeds) with the interquartile range as a band.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from coadapt_study.analysis.curves import CurveBand, RetrainCurve, smooth
from coadapt_study.analysis.dominance import DominanceMatrix
from coadapt_study.analysis.force_error import BASELINE, HUMAN, RETRAIN, TestTrace, error_band
from coadapt_study.analysis.likert import LEVELS, group_label
from coadapt_study.analysis.stats import quantile_band
from coadapt_study.recording.atomic import atomic_write_with

DPI = 300  # PNG resolution; the PDF is vector
BASELINE_COLOUR = "black"
RETRAIN_COLOUR = "#009E73"  # bluish green (far from every condition colour)
THRESHOLD_COLOUR = "0.55"  # grey: the success band
#: Okabe-Ito colours for the feedback conditions, in the protocol's order.
CONDITION_PALETTE = ["#0072B2", "#E69F00", "#CC79A7", "#56B4E9", "#F0E442", "#8C510A"]
UNKNOWN_COLOUR = "0.5"
#: Diverging colours of the answers 1 (strongly disagree) .. 5 (strongly agree), ColorBrewer RdBu.
LIKERT_LEVEL_COLOURS = ["#ca0020", "#f4a582", "#d9d9d9", "#92c5de", "#0571b0"]
LIKERT_LEVEL_LABELS = ["strongly disagree", "disagree", "neutral", "agree", "strongly agree"]
ITEM_WRAP = 42  # characters per line of a wrapped Likert item text


def condition_colours(conditions: Sequence[str]) -> dict[str, str]:
    """One fixed colour per condition id, in the given (protocol) order."""
    return {c: CONDITION_PALETTE[i % len(CONDITION_PALETTE)] for i, c in enumerate(conditions)}


def _figure(width: float, height: float, ncols: int = 1, sharey: bool = False):
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, sharey=sharey, squeeze=False)[0]
    return fig, axes


def _save(fig: Figure, path: Path) -> Path:
    """Write ``path`` (PNG, :data:`DPI` dpi) and the same figure as a vector PDF beside it, each atomically
    (a derived file: a rerun replaces it; a full disk leaves no partial figure, RecordingError naming it)."""
    path = path.with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_with(path, lambda tmp: fig.savefig(tmp, dpi=DPI, format="png"), replace=True)
    fig.set_layout_engine("none")  # keep the layout just computed; the PDF need not solve it again
    atomic_write_with(path.with_suffix(".pdf"), lambda tmp: fig.savefig(tmp, format="pdf"), replace=True)
    return path


def _integer_episodes(ax, episodes: np.ndarray) -> None:
    if episodes.size and np.nanmax(episodes) <= 25:
        ax.set_xticks(np.arange(1, int(np.nanmax(episodes)) + 1))
    else:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def _median_iqr(ax, x, median, q25, q75, colour, label, lw=2.0, ls="-") -> None:
    ok = np.isfinite(median)
    ax.fill_between(np.asarray(x)[ok], q25[ok], q75[ok], color=colour, alpha=0.2, lw=0)
    ax.plot(np.asarray(x)[ok], median[ok], color=colour, lw=lw, ls=ls, label=label)


# --- Likert -------------------------------------------------------------------------------------------


def likert_figure(
    levels: pd.DataFrame,
    items: pd.DataFrame,
    labels: dict[str, str],
    path: Path,
) -> Path:
    """Diverging stacked bars, one row per item and one panel per condition: the answers 1..5 as shares
    of that condition's answers, the neutral share centred on 0, disagreement to the left.

    ``levels``: :func:`coadapt_study.analysis.likert.level_table`; ``items``: item, group, text in
    questionnaire order. Item texts are shown in full, wrapped; items are grouped under a bold header.
    """
    conditions = [
        c for c in dict.fromkeys(levels["condition"]) if levels.loc[levels["condition"] == c, "n"].any()
    ]
    ypos, yticks, ylabels, headers = {}, [], [], []
    y = 0.0
    for group, g in items.groupby("group", sort=False):
        headers.append((y, group_label(str(group))))
        y += 0.9
        for row in g.itertuples(index=False):
            text = textwrap.fill(str(row.text), ITEM_WRAP)
            lines = text.count("\n") + 1
            y += 0.25 * (lines - 1)
            ypos[row.item] = y
            yticks.append(y)
            ylabels.append(text)
            y += 1 + 0.25 * (lines - 1)
        y += 0.3
    height = max(2.8, 0.3 * y + 1.3)
    fig, axes = _figure(2.9 * len(conditions) + 3.4, height, ncols=len(conditions), sharey=True)
    for ax, cond in zip(axes, conditions, strict=True):
        sub = levels.loc[(levels["condition"] == cond) & levels["item"].isin(list(ypos))]
        ax.set_title(f"{labels.get(cond, cond)} (n ≤ {int(sub['n'].max())})", fontsize=9)
        ax.axvline(0, color="0.3", lw=0.8, zorder=3)
        ax.set_xlim(-100, 100)
        ax.set_xticks([-100, -50, 0, 50, 100], ["100", "50", "0", "50", "100"])
        ax.set_xlabel("% of answers (disagree ← | → agree)", fontsize=8)
        ax.tick_params(axis="x", labelsize=7)
        ys = sub["item"].map(ypos).to_numpy(dtype=float)
        pct = np.nan_to_num(sub[[f"pct_{v}" for v in LEVELS]].to_numpy(dtype=float))
        left = -(pct[:, 0] + pct[:, 1] + pct[:, 2] / 2)
        for k, (colour, name) in enumerate(zip(LIKERT_LEVEL_COLOURS, LIKERT_LEVEL_LABELS, strict=True)):
            ax.barh(
                ys,
                pct[:, k],
                left=left,
                height=0.72,
                color=colour,
                edgecolor="white",
                linewidth=0.4,
                label=f"{k + 1} {name}",
            )
            left = left + pct[:, k]
        for yv, n in zip(ys, sub["n"], strict=True):
            if n == 0:
                ax.text(0, yv, "not answered", ha="center", va="center", fontsize=6.5, color="0.35")
            else:
                ax.text(
                    1.01,
                    yv,
                    f"n = {n}",
                    ha="left",
                    va="center",
                    fontsize=6,
                    color="0.25",
                    transform=ax.get_yaxis_transform(),
                )
        ax.tick_params(axis="y", length=0, labelsize=7)
        ax.grid(axis="x", alpha=0.3)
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
    axes[0].set_ylim(y, -0.8)
    handles = [
        Patch(color=c, label=f"{k + 1} {n}")
        for k, (c, n) in enumerate(zip(LIKERT_LEVEL_COLOURS, LIKERT_LEVEL_LABELS, strict=True))
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=5, fontsize=7.5, frameon=False)
    return _save(fig, path)


# --- dominance ----------------------------------------------------------------------------------------


def dominance_figure(
    matrix: DominanceMatrix, labels: dict[str, str], colours: dict[str, str], path: Path
) -> Path:
    """C per episode: one thin line per participant, the median and IQR per condition (its colour)."""
    fig, (ax,) = _figure(6.4, 3.8)
    ax.set_title(f"Task {matrix.task}: dominance score per training episode", fontsize=10)
    ax.set_xlabel("human-guided training episode")
    ax.set_ylabel("dominance C (0 human, 1 robot)")
    ax.set_ylim(-0.02, 1.05)
    alpha = max(0.12, min(0.5, 3.0 / len(matrix.participants)))
    conds = list(dict.fromkeys(matrix.conditions))
    for cond in conds:
        rows = np.array([c == cond for c in matrix.conditions])
        colour = colours.get(cond, UNKNOWN_COLOUR)
        for row in matrix.values[rows]:
            ax.plot(matrix.episodes, row, color=colour, lw=0.6, alpha=alpha)
        median, q25, q75, _ = quantile_band(matrix.values[rows])
        _median_iqr(
            ax,
            matrix.episodes,
            median,
            q25,
            q75,
            colour,
            f"{labels.get(cond, cond)}: median, IQR (n = {int(rows.sum())})",
        )
    _integer_episodes(ax, matrix.episodes)
    ax.legend(fontsize=7, loc="lower right", frameon=False)
    ax.grid(alpha=0.3)
    return _save(fig, path)


# --- learning curves ----------------------------------------------------------------------------------


def curves_figure(
    task: int,
    participant_curves: pd.DataFrame,
    human: dict[str, CurveBand],
    baseline: CurveBand,
    retrain: list[RetrainCurve],
    markers: dict[str, float],
    labels: dict[str, str],
    colours: dict[str, str],
    path: Path,
) -> Path:
    """Left: the human phase (participants thin, per-condition median and IQR, the PPO-only median over
    seeds for the same episodes dashed). Right, only when there is a baseline or a retrain run: the whole
    horizon on a log axis with the PPO-only median and IQR over seeds, retrain curves appended after the
    human phase, vertical lines at the mean episodes to success."""
    human = {c: b for c, b in human.items() if not b.empty}
    long_view = not baseline.empty or bool(retrain)
    fig, axes = _figure(12.5 if long_view else 6.8, 4.0, ncols=2 if long_view else 1)
    fig.suptitle(f"Task {task}: episode return", fontsize=10)
    left = axes[0]
    left.set_title("human-guided phase", fontsize=9)
    left.set_xlabel("episode")
    left.set_ylabel("episode return")
    if human:
        n_curves = sum(b.curves for b in human.values())
        alpha = max(0.12, min(0.5, 3.0 / max(n_curves, 1)))
        for (_, cond), g in participant_curves.groupby(["participant", "condition"], dropna=False):
            left.plot(g["episode"], g["return"], color=colours.get(cond, UNKNOWN_COLOUR), lw=0.6, alpha=alpha)
        for cond, b in human.items():
            _median_iqr(
                left,
                b.episode,
                b.median,
                b.q25,
                b.q75,
                colours.get(cond, UNKNOWN_COLOUR),
                f"{labels.get(cond, cond)}: median, IQR (n = {b.curves})",
            )
        last = max(float(np.nanmax(b.episode)) for b in human.values())
        if not baseline.empty:
            upto = baseline.episode <= last
            left.plot(
                baseline.episode[upto],
                baseline.median[upto],
                color=BASELINE_COLOUR,
                ls="--",
                lw=1.4,
                label=f"PPO-only median ({baseline.curves} seed(s)), same episodes",
            )
        _integer_episodes(left, np.concatenate([b.episode for b in human.values()]))
        left.legend(fontsize=7, frameon=False)
    else:
        left.text(
            0.5,
            0.5,
            "no human-guided episodes",
            ha="center",
            va="center",
            transform=left.transAxes,
            color="0.4",
        )
    left.grid(alpha=0.3)
    if long_view:
        _horizon(axes[1], human, baseline, retrain, markers, labels, colours)
    return _save(fig, path)


def _horizon(ax, human, baseline, retrain, markers, labels, colours) -> None:
    ax.set_title("full training horizon (log scale)", fontsize=9)
    ax.set_xlabel("episode (log)")
    ax.set_xscale("log")
    if not baseline.empty:
        window = max(1, baseline.episode.size // 60)
        m, lo, hi = (smooth(v, window) for v in (baseline.median, baseline.q25, baseline.q75))
        _median_iqr(
            ax,
            baseline.episode,
            m,
            lo,
            hi,
            BASELINE_COLOUR,
            f"PPO-only median, IQR ({baseline.curves} seed(s))",
            lw=1.5,
        )
    else:
        ax.text(0.02, 0.02, "no PPO-only baseline given", transform=ax.transAxes, fontsize=7, color="0.4")
    for cond, b in human.items():
        _median_iqr(
            ax,
            b.episode,
            b.median,
            b.q25,
            b.q75,
            colours.get(cond, UNKNOWN_COLOUR),
            f"{labels.get(cond, cond)}: median",
        )
    for i, rc in enumerate(retrain):
        window = max(1, rc.value.size // 40)
        ax.plot(
            rc.episode,
            smooth(rc.value, window),
            color=RETRAIN_COLOUR,
            lw=1.2,
            alpha=0.9,
            label="retrained after human phase" if i == 0 else None,
        )
    styles = {"PPO-only": BASELINE_COLOUR, "human-guided": "0.35", "human-guided + retrain": RETRAIN_COLOUR}
    for name, x in markers.items():
        if np.isfinite(x) and x > 0:
            ax.axvline(x, color=styles.get(name, "0.4"), ls=":", lw=1.2, label=f"{name}: success at ~{x:.0f}")
    ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)


# --- force error in the test episode ------------------------------------------------------------------


def force_error_figure(
    task: int,
    traces: list[TestTrace],
    threshold: float | None,
    labels: dict[str, str],
    colours: dict[str, str],
    path: Path,
) -> Path:
    """e = f_ref - f_meas over the test episode: per condition, the successful human-guided models'
    median and IQR and the unsuccessful ones as thin dotted lines; PPO-only median over seeds black
    dashed; retrained bluish green. The shaded band is ± ``threshold`` x the mean reference force: an
    episode whose mean |e| stays inside it meets the success criterion."""
    fig, (ax,) = _figure(6.8, 3.9)
    ax.set_title(f"Task {task}: force error in the test episode", fontsize=10)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force error f_ref − f_meas (N)")
    ax.axhline(0, color="0.6", lw=0.8)
    task_traces = [t for t in traces if t.task == task]
    refs = [t.ref_mean_n for t in task_traces if np.isfinite(t.ref_mean_n)]
    if threshold is not None and refs:
        half = threshold * float(np.median(refs))
        ax.axhspan(
            -half,
            half,
            color=THRESHOLD_COLOUR,
            alpha=0.18,
            lw=0,
            label=f"±{100 * threshold:.0f} % of mean reference force (±{half:.1f} N)",
        )
    human = [t for t in task_traces if t.source == HUMAN]
    for cond in dict.fromkeys(t.condition for t in human):
        colour, name = colours.get(cond, UNKNOWN_COLOUR), labels.get(cond, cond or "unknown")
        bad = [t for t in human if t.condition == cond and t.success is False]
        for i, t in enumerate(bad):
            ax.plot(
                t.t_s,
                t.error_n,
                color=colour,
                lw=0.6,
                ls=":",
                alpha=0.8,
                label=f"{name}, unsuccessful (n = {len(bad)})" if i == 0 else None,
            )
        band = error_band([t for t in human if t.condition == cond and t.success is not False])
        if band is not None:
            _median_iqr(
                ax,
                band.t_s,
                band.median,
                band.q25,
                band.q75,
                colour,
                f"{name}, successful: median, IQR (n = {band.traces})",
                lw=1.5,
            )
    base = error_band([t for t in task_traces if t.source == BASELINE])
    if base is not None:
        ax.plot(
            base.t_s,
            base.median,
            color=BASELINE_COLOUR,
            ls="--",
            lw=1.3,
            label=f"PPO-only median ({base.traces} seed{'s' if base.traces != 1 else ''})",
        )
    for i, t in enumerate(t for t in task_traces if t.source == RETRAIN):
        ax.plot(t.t_s, t.error_n, color=RETRAIN_COLOUR, lw=1.2, label="retrained" if i == 0 else None)
    ax.legend(fontsize=6.5, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    return _save(fig, path)


def power_figure(power: pd.DataFrame, path: Path) -> Path:
    """Power (share of resampled cohorts with p_adj < alpha) against the cohort size n per condition: one
    panel per planned test, one line per outcome with its Clopper-Pearson 95 % CI as error bars; the
    title names the importance rule the sessions trained with (``power.csv``'s ``rule``)."""
    tests = list(dict.fromkeys(power["test"]))
    fig, axes = _figure(3.3 * len(tests) + 1.0, 4.4, ncols=len(tests), sharey=True)
    rules = ", ".join(str(r) for r in dict.fromkeys(power["rule"]) if str(r)) if "rule" in power else ""
    title = "In-silico power of the planned tests (synthetic participants; two-sided, α = 0.05)"
    if rules:
        title += f"\nimportance rule: {rules}; episodes to success at each endpoint, one line each"
    fig.suptitle(title, fontsize=10)
    for ax, test in zip(axes, tests, strict=True):
        ax.set_title(textwrap.fill(test, 34), fontsize=8)
        ax.set_xlabel("participants per condition (n)", fontsize=8)
        ax.set_ylim(-0.02, 1.02)
        ax.axhline(0.8, color="0.5", ls="--", lw=0.8)
        sub = power.loc[power["test"] == test]
        step = 0.2 / max(sub["outcome"].nunique(), 1)  # small x offsets keep the error bars apart
        for i, (outcome, g) in enumerate(sub.groupby("outcome", sort=False)):
            g = g.sort_values("n")
            colour = CONDITION_PALETTE[i % len(CONDITION_PALETTE)] if i < len(CONDITION_PALETTE) else f"C{i}"
            yerr = np.vstack([g["power"] - g["ci_low"], g["ci_high"] - g["power"]])
            ax.errorbar(
                g["n"] + step * i,
                g["power"],
                yerr=yerr,
                color=colour,
                marker="o",
                ms=3,
                lw=1.1,
                capsize=2,
                label=textwrap.shorten(str(outcome), 44, placeholder="…"),
            )
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=5.5, frameon=False, loc="upper left")
    axes[0].set_ylabel("power (share of cohorts with p_adj < 0.05)", fontsize=8)
    return _save(fig, path)
