"""The reproduction report of a simulated cohort: per task, the paper's number beside ours.

It reads only the analysis tables (which read only recorded files) and says, for every comparison,
whether ours agrees and by how much it differs. Episodes to success are given for both endpoints of
:mod:`coadapt_study.learning.success` (each line names its endpoint); the paper reports one number,
the episodes until a test first succeeded. Written as ``reproduction.md`` and ``reproduction.csv``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from coadapt_study.analysis.result import AnalysisResult
from coadapt_study.learning.success import ENDPOINTS
from coadapt_study.recording.atomic import atomic_write_text, atomic_write_with


@dataclass(frozen=True, slots=True)
class Comparison:
    """One line of the report."""

    task: str
    quantity: str
    paper: str
    ours: str
    verdict: str


# The paper's numbers (section III): episodes to success human-guided vs PPO-only, retrain, successes.
#: The report's files, written under the simulation's ``analysis/``.
REPRODUCTION_MD, REPRODUCTION_CSV = "reproduction.md", "reproduction.csv"

PAPER_EPISODES = {1: ("≈ 10", "≈ 600"), 2: ("15", "≈ 700"), 3: ("6 + ≈ 100", "≈ 400")}
PAPER_SUCCESS = {2: "6/10 (60 %)"}
PAPER_RETRAIN = "165 (15 human + 150 autonomous) vs 700"
PAPER_LIKERT = {
    "vibration_intuitive": 70,
    "vibration_helpful": 90,
    "vibration_engaging": 80,
    "comfortable_over_time": 90,
    "satisfied_robot_responses": 90,
    "collaboration_intuitive": 80,
    "input_contributed_success": 70,
    "in_control_most_time": 20,
}


def _fmt(x: Any, digits: int = 1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def _row(table: pd.DataFrame, **where: Any) -> pd.Series | None:
    sel = table
    for k, v in where.items():
        if k not in sel.columns:
            return None
        sel = sel[sel[k] == v]
    return None if sel.empty else sel.iloc[0]


def comparisons(result: AnalysisResult) -> list[Comparison]:
    """Every paper-vs-ours line that the data supports (missing data is stated, not skipped)."""
    out: list[Comparison] = []
    ets = result.success_episodes
    for endpoint, task in ((e, t) for e in ENDPOINTS for t in (1, 2, 3)):
        human = _row(ets, endpoint=endpoint, task=task, method="human-guided")
        ppo = _row(ets, endpoint=endpoint, task=task, method="PPO-only")
        h = None if human is None else human.get("mean")
        p = None if ppo is None else ppo.get("mean")
        paper_h, paper_p = PAPER_EPISODES[task]
        ours = f"{_fmt(h)} vs {_fmt(p)}"
        if human is not None and not pd.isna(human.get("mean")):
            ours += f" (human-guided n = {int(human['n'])}, not reached {int(human.get('not_reached', 0))})"
        medians = [
            f"{name} median {_fmt(r.get('median'), 0)} [IQR {_fmt(r.get('q1'), 0)}–{_fmt(r.get('q3'), 0)}]"
            for name, r in (("human-guided", human), ("PPO-only", ppo))
            if r is not None and not pd.isna(r.get("median"))
        ]
        if medians:
            ours += "; " + ", ".join(medians)
        if h is None or p is None or pd.isna(h) or pd.isna(p):
            verdict = "cannot compare: " + (
                "no successful participant" if h is None or pd.isna(h) else "no baseline"
            )
        else:
            ratio = p / h if h > 0 else float("inf")
            verdict = (
                f"ours: PPO-only needs {ratio:.1f}x the episodes (paper: ≈ 40-60x for Tasks 1-2, ≈ 4x for 3)"
            )
        out.append(
            Comparison(
                f"Task {task}",
                f"{endpoint}, human-guided vs PPO-only",
                f"{paper_h} vs {paper_p}",
                ours,
                verdict,
            )
        )

    rt = result.retrain
    if rt is not None and not rt.empty:
        for endpoint, (_, r) in ((e, row) for e in ENDPOINTS for row in rt.iterrows()):
            total = r.get(f"total_{endpoint}")
            ppo = _row(ets, endpoint=endpoint, task=int(r["task"]), method="PPO-only")
            p = None if ppo is None else ppo.get("mean")
            out.append(
                Comparison(
                    f"Task {int(r['task'])}",
                    f"retrain {r['participant']}: total {endpoint} vs PPO-only",
                    PAPER_RETRAIN if int(r["task"]) == 2 else "6 + ≈ 100 vs ≈ 400",
                    f"{_fmt(total, 0)} ({_fmt(r.get('prior_episodes'), 0)} human + "
                    f"{_fmt(r.get(endpoint), 0)}) vs {_fmt(p)}",
                    "reached"
                    if total is not None and not pd.isna(total)
                    else "the retrained model did not meet the criterion",
                )
            )
    else:
        out.append(
            Comparison("Task 2", "retrain total episodes", PAPER_RETRAIN, "n/a", "no retrain run recorded")
        )

    sr = result.success_rates
    for task in (1, 2, 3):
        r = _row(sr, task=task, condition="all")
        ours = (
            "n/a"
            if r is None
            else f"{int(r['successful'])}/{int(r['tested'])} ({_fmt(r['success_rate_pct'], 0)} %)"
        )
        paper = PAPER_SUCCESS.get(task, "not stated")
        verdict = ""
        if r is not None and task in PAPER_SUCCESS:
            verdict = f"{_fmt(r['success_rate_pct'] - 60.0, 0)} percentage points from the paper"
        out.append(Comparison(f"Task {task}", "share of successful participants", paper, ours, verdict))

    dom = result.dominance
    for task in (1, 2, 3):
        d = dom[dom["task"] == task] if not dom.empty else dom
        if d.empty:
            out.append(
                Comparison(f"Task {task}", "dominance over episodes", "rises toward 1", "n/a", "no data")
            )
            continue
        first = d[d["episode"] == d["episode"].min()]["dominance"].mean()
        per_p_last = d.sort_values("episode").groupby("participant").tail(1)["dominance"].mean()
        delta = per_p_last - first
        out.append(
            Comparison(
                f"Task {task}",
                "dominance C: first episode -> each participant's last episode (mean)",
                "rises toward 1 (figs. 4, 7, 11)",
                f"{first:.2f} -> {per_p_last:.2f}",
                "rises, as in the paper" if delta > 0.01 else f"does not rise ({delta:+.2f})",
            )
        )

    ad = result.adaptation
    for task in (1, 2):
        v = _row(ad, task=task, condition="vibrotactile_visual")
        w = _row(ad, task=task, condition="visual")
        if v is None or w is None:
            continue
        vm, wm = v.get("episodes_to_threshold_mean"), w.get("episodes_to_threshold_mean")
        ours = (
            f"vibrotactile {_fmt(vm)} (reached {int(v['reached'])}/{int(v['participants'])}) vs visual only "
            f"{_fmt(wm)} (reached {int(w['reached'])}/{int(w['participants'])}) "
            "episodes to a training episode within the band"
        )
        if int(v["reached"]) > int(w["reached"]) or (not pd.isna(vm) and not pd.isna(wm) and vm < wm):
            verdict = "vibrotactile faster, as in the paper"
        else:
            verdict = "vibrotactile not faster here"
        out.append(
            Comparison(
                f"Task {task}",
                "adaptation speed by feedback condition",
                "vibrotactile adapted faster",
                ours,
                verdict,
            )
        )

    lk = result.likert
    for item, pct in PAPER_LIKERT.items():
        r = _row(lk, item=item, condition="all") if lk is not None and not lk.empty else None
        if r is None or pd.isna(r.get("agree_pct")):
            continue
        diff = r["agree_pct"] - pct
        out.append(
            Comparison(
                "post-questionnaire",
                f"agree: {item}",
                f"{pct} %",
                f"{_fmt(r['agree_pct'], 0)} % (n = {int(r['n'])})",
                f"{diff:+.0f} points",
            )
        )
    return out


def write_reproduction(result: AnalysisResult, out: Path, sim: Any | None = None) -> Path:
    """Write ``reproduction.md`` and ``reproduction.csv`` under ``out``; returns the markdown path."""
    rows = comparisons(result)
    frame = pd.DataFrame([dataclasses.asdict(r) for r in rows])
    atomic_write_with(out / REPRODUCTION_CSV, lambda tmp: frame.to_csv(tmp, index=False), replace=True)
    lines = [
        "# Reproduction: the paper beside this simulated cohort",
        "",
        f"Participants: {result.n_participants}. Every number below is computed from the recorded files by "
        "`coadapt analyze`; 'n/a' means the data does not contain it. Where ours differs, the last column "
        "says "
        "by how much.",
        "",
        "| task | quantity | paper | ours | agreement |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {r.task} | {r.quantity} | {r.paper} | {r.ours} | {r.verdict} |" for r in rows]
    if sim is not None and getattr(sim, "failed", None):
        lines += ["", "## Failed jobs", ""] + [f"- {r.name}: {r.error}" for r in sim.failed]
    if sim is not None and getattr(sim, "selected", None):
        lines += [
            "",
            "Selected for Task 3 (best and worst Task-2 test): "
            + ", ".join(f"task {t}: {', '.join(p)}" for t, p in sim.selected.items()),
        ]
    path = out / REPRODUCTION_MD
    atomic_write_text(path, "\n".join(lines) + "\n", replace=True)  # derived: a rerun rewrites it
    return path
