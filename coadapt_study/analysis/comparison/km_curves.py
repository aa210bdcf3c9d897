"""``km_taskT_<endpoint>.png`` / ``.pdf``: Kaplan–Meier curves of the fraction of units that have not yet
reached an endpoint (:mod:`coadapt_study.learning.success`; the title names it), per arm.

One step curve per arm (lifelines' estimate and its 95 % pointwise band, drawn on a bare matplotlib
``Figure`` like every figure of the analysis), a tick mark where a unit was censored (it never
succeeded up to its cap, or stopped earlier; ``×k`` where k units share the mark), a dotted line at one
half (the median). The episode axis is logarithmic when it runs past :data:`LOG_FROM` episodes and the
first success came before a :data:`LOG_SPAN`-th of that (e.g. a 600-episode PPO-only cap beside
successes at episode 3), linear otherwise. The reference arm is black; the others take the Okabe-Ito
colours in the order they appear.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.ticker import FuncFormatter, MaxNLocator

from coadapt_study.analysis.comparison import survival
from coadapt_study.analysis.comparison.arm_stats import episodes_text, median_text
from coadapt_study.analysis.comparison.runs import COMPARISON_FILE, ArmRuns, Caps, arm_runs, arms_in_order
from coadapt_study.analysis.figures import BASELINE_COLOUR, CONDITION_PALETTE, _figure, _save
from coadapt_study.arms import REFERENCE_ARM
from coadapt_study.errors import AnalysisError
from coadapt_study.learning.success import FIRST_SUCCESS, endpoint_words

#: Line styles after the reference's solid line: arms whose curves coincide (e.g. none succeeded) stay
#: visible through each other's gaps.
ARM_DASHES = ("-", (0, (5, 2)), (0, (1, 1.5)), (0, (6, 2, 1, 2)), (0, (3, 1, 1, 1, 1, 1)))
LEGEND_COLUMN_CHARS = 46  # legend labels longer than this get one column
LOG_FROM = 100.0  # a logarithmic episode axis needs curves that run past this many episodes ...
LOG_SPAN = 20.0  # ... and a first success before 1/LOG_SPAN of the last plotted episode
BAND_ALPHA = 0.10
#: Arm colours after the reference's black: Okabe-Ito, then two more of its set.
ARM_PALETTE = (*CONDITION_PALETTE[:3], "#D55E00", "#009E73", *CONDITION_PALETTE[3:])


def arm_colours(arms: list[str], reference: str = REFERENCE_ARM) -> dict[str, str]:
    """One fixed colour per arm: the reference black, the others in order."""
    others = [a for a in arms if a != reference]
    colours = {a: ARM_PALETTE[i % len(ARM_PALETTE)] for i, a in enumerate(others)}
    if reference in arms:
        colours[reference] = BASELINE_COLOUR
    return colours


def km_figure(
    frame: pd.DataFrame,
    caps: Caps,
    task: int,
    out_stem: Path | str,
    *,
    reference: str = REFERENCE_ARM,
    log_x: bool | None = None,
    source: str = COMPARISON_FILE,
    endpoint: str = FIRST_SUCCESS,
    sustain_tests: int | None = None,
) -> Path:
    """Write ``<out_stem>.png`` (300 dpi) and ``<out_stem>.pdf`` for ``task``; returns the PNG path.

    ``log_x``: force the episode axis logarithmic (True) or linear (False); None decides by
    :data:`LOG_SPAN`. ``endpoint``: the column drawn (a name of
    :data:`~coadapt_study.learning.success.ENDPOINTS`); ``sustain_tests``: its ``k``, for the title.

    Raises:
        AnalysisError: no run of ``task`` in ``frame``, or bad input (see :func:`.runs.arm_runs`).
    """
    runs = arm_runs(frame, caps, endpoint=endpoint, source=source)
    arms = arms_in_order(runs, task, reference)
    if not arms:
        raise AnalysisError(
            f"{source}: no run of task {task} to draw (tasks: {sorted({t for _, t in runs})})"
        )
    colours = arm_colours(arms, reference)
    all_runs = [runs[(a, task)] for a in arms]
    right = max(float(r.durations.max()) for r in all_runs)
    first = min((float(r.durations[r.events].min()) for r in all_runs if r.successes), default=right)
    logarithmic = log_x if log_x is not None else right > LOG_FROM and right / max(first, 1.0) > LOG_SPAN
    labels = {r.arm: _label(r) for r in all_runs}
    ncols = 1 if max(len(v) for v in labels.values()) > LEGEND_COLUMN_CHARS else 2
    fig, (ax,) = _figure(7.2, 4.2 + 0.22 * -(-len(arms) // ncols))
    for i, r in enumerate(all_runs):
        _draw_arm(ax, r, colours[r.arm], ARM_DASHES[i % len(ARM_DASHES)], labels[r.arm], logarithmic)
    ax.axhline(0.5, color="0.4", lw=0.8, ls=":", zorder=1)
    ax.text(
        1.0,
        0.5,
        " median ",
        transform=ax.get_yaxis_transform(),
        ha="right",
        va="bottom",
        fontsize=7,
        color="0.35",
    )
    ax.set_ylim(-0.02, 1.04)
    ax.set_ylabel("fraction of units not yet successful")
    if logarithmic:
        ax.set_xscale("log")
        ax.set_xlim(0.9, right * 1.15)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.set_xlabel("training episode (log scale)")
    else:
        ax.set_xlim(0, right * 1.03)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("training episode")
    ax.set_title(
        f"Task {task}: {endpoint_words(endpoint, sustain_tests)}\n"
        f"Kaplan–Meier estimate of {endpoint}, 95 % CI band\n| = unit censored (not reached by then)",
        fontsize=9.5,
    )
    ax.grid(alpha=0.3)
    fig.legend(
        loc="outside lower center",
        ncols=ncols,
        fontsize=7.5,
        frameon=False,
        title="arm: units succeeded, KM median episode [95 % CI]",
        title_fontsize=7.5,
    )
    return _save(fig, Path(f"{out_stem}.png"))


def _label(r: ArmRuns) -> str:
    """``arm (cap C): successes/units, median [CI]``; the CI left out when neither bound is reached."""
    km = survival.km_median(r.durations, r.events)
    ci = "" if not math.isfinite(km.ci_low) else f" [{episodes_text(km.ci_low)}, {episodes_text(km.ci_high)}]"
    return f"{r.arm} (cap {r.cap}): {r.successes}/{r.n}, {median_text(km)}{ci}"


def _draw_arm(ax, r: ArmRuns, colour: str, dashes, label: str, logarithmic: bool) -> None:
    kmf = survival.fit(r.durations, r.events, label=r.arm)
    t = kmf.survival_function_.index.to_numpy(dtype=float)
    s = kmf.survival_function_.iloc[:, 0].to_numpy(dtype=float)
    band = kmf.confidence_interval_.to_numpy(dtype=float)
    if logarithmic:  # the curve is 1 before the first episode; a log axis starts at episode 1
        t = np.where(t < 1.0, 1.0, t)
    end = float(r.durations.max())
    t_step, s_step = np.r_[t, end], np.r_[s, s[-1]]
    lo, hi = np.r_[band[:, 0], band[-1, 0]], np.r_[band[:, 1], band[-1, 1]]
    ax.fill_between(t_step, lo, hi, step="post", color=colour, alpha=BAND_ALPHA, lw=0)
    ax.step(t_step, s_step, where="post", color=colour, lw=1.8, ls=dashes, label=label)
    times, counts = np.unique(r.durations[~r.events], return_counts=True)
    if times.size:
        level = s[np.clip(np.searchsorted(t, times, side="right") - 1, 0, s.size - 1)]
        ax.plot(times, level, ls="none", marker="|", ms=9, mew=1.6, color=colour)
        for x, y, k in zip(times, level, counts, strict=True):
            if k > 1:
                ax.annotate(
                    f"×{k}", (x, y), xytext=(3, 3), textcoords="offset points", fontsize=6.5, color=colour
                )
