"""``report.md``: data summary, each figure with one sentence computed from the data, tables, and the
list of missing or partial data. Nothing here reads recorded files; it formats an AnalysisResult."""

from __future__ import annotations

import math
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coadapt_study.analysis.curves import human_band
from coadapt_study.analysis.dominance import dominance_matrix, dominance_trend
from coadapt_study.analysis.force_error import BASELINE, HUMAN, RETRAIN
from coadapt_study.analysis.likert import ALL_CONDITIONS
from coadapt_study.analysis.result import AnalysisResult
from coadapt_study.analysis.stats import Summary, summarize
from coadapt_study.analysis.study_data import HUMAN_PHASE, TEST_PHASE
from coadapt_study.learning.success import ENDPOINTS
from coadapt_study.recording.atomic import atomic_write_text

REPORT_FILE = "report.md"


# --- captions: one computed sentence per figure -------------------------------------------------------


def captions(result: AnalysisResult) -> dict[str, str]:
    out: dict[str, str] = {}
    for task in result.tasks:
        out[f"curves_task{task}"] = curves_caption(result, task)
        out[f"dominance_task{task}"] = dominance_trend(dominance_matrix(result.dominance, task)).sentence()
        out[f"force_error_task{task}"] = force_error_caption(result, task)
    out["likert"] = likert_caption(result)
    return out


def curves_caption(result: AnalysisResult, task: int) -> str:
    curves = result.curves.loc[result.curves["task"] == task]
    parts = []
    if curves.empty:
        parts.append(f"No human-guided episodes were recorded for task {task}.")
    else:
        band = human_band(result.curves, task)
        firsts = curves.loc[curves["episode"] == 1, "return"]
        lasts = curves.sort_values("episode").groupby("participant")["return"].last()
        last_where = "in the last episode" if band.curves == 1 else "in each participant's last episode"
        parts.append(
            f"Human-guided episode return went from {plain(summarize(firsts), 1)} in episode 1 to "
            f"{plain(summarize(lasts), 1)} {last_where} (n = {band.curves})."
        )
    table = result.success_episodes
    at_task = table.loc[table["task"] == task]
    has_ppo = bool((at_task["method"] == "PPO-only").any())
    for endpoint in ENDPOINTS if has_ppo else ():
        ets = at_task.loc[at_task["endpoint"] == endpoint].set_index("method")
        parts.append(f"`{endpoint}`: PPO-only reached it after {_ets_text(ets.loc['PPO-only'])}.")
        for method in ("human-guided", "human-guided + retrain"):
            if method in ets.index and ets.loc[method, "n"] > 0:
                row = ets.loc[method]
                ratio = row["speedup_vs_ppo"]
                ratio_text = f", {ratio:.1f}× fewer" if np.isfinite(ratio) else ""
                parts.append(f"{method.capitalize()}: {_ets_text(row)}{ratio_text}.")
    if not has_ppo and result.study.baseline_root is None:
        parts.append("No PPO-only baseline was given (--baseline).")
    elif not has_ppo:
        parts.append(f"The baseline has no run for task {task}.")
    return " ".join(parts)


def _ets_text(row: pd.Series) -> str:
    s = Summary(int(row["n"]), float(row["mean"]), float(row["sd"]))
    text = f"{s.text(1)} episodes" if s.n else "none reaching success"
    if row["not_reached"]:
        text += f" ({int(row['not_reached'])} never reached it)"
    return text


def force_error_caption(result: AnalysisResult, task: int) -> str:
    traces = [t for t in result.traces if t.task == task]
    if not traces:
        return f"No test-episode traces are available for task {task}."
    parts = []
    ok = [t for t in traces if t.source == HUMAN and t.success is not False]
    bad = [t for t in traces if t.source == HUMAN and t.success is False]
    if ok:
        ratio = plain(summarize(100 * t.mae_ratio for t in ok), 1)
        mae = plain(summarize(t.mae_n for t in ok), 2, "N")
        parts.append(f"successful human-guided models {mae} ({ratio} % of the reference, n = {len(ok)})")
    if bad:
        ratio = plain(summarize(100 * t.mae_ratio for t in bad), 1)
        mae = plain(summarize(t.mae_n for t in bad), 2, "N")
        parts.append(f"unsuccessful human-guided models {mae} ({ratio} %, n = {len(bad)})")
    for source, label in ((BASELINE, "PPO-only"), (RETRAIN, "retrained")):
        sel = [t for t in traces if t.source == source]
        if sel:
            parts.append(f"{label} {with_n(summarize(t.mae_n for t in sel), 2, 'N')}")
    return "Test-episode force MAE: " + "; ".join(parts) + "."


def plain(s: Summary, digits: int = 2, unit: str = "") -> str:
    """``0.42 ± 0.10``, or just ``0.42`` for one value (the sentence states n once)."""
    if s.n == 1:
        return f"{s.mean:.{digits}f}" + (f" {unit}" if unit else "")
    return s.text(digits, unit)


def with_n(s: Summary, digits: int = 2, unit: str = "") -> str:
    """``1.62 ± 0.50 N (n = 10)``, ``0.79 N (n = 1)`` or ``no data``."""
    return s.text(digits, unit, show_n=True)


def likert_caption(result: AnalysisResult) -> str:
    pooled = result.likert.loc[(result.likert["condition"] == ALL_CONDITIONS) & (result.likert["n"] > 0)]
    if pooled.empty:
        return "No post-questionnaire Likert answers were recorded."
    best = pooled.loc[pooled["agree_pct"].idxmax()]
    worst = pooled.loc[pooled["agree_pct"].idxmin()]
    return (
        f"Across {len(pooled)} Likert items agreement ranged from {worst['agree_pct']:.0f} % "
        f"(“{worst['text']}”) to {best['agree_pct']:.0f} % (“{best['text']}”); "
        f"mean agreement over all items {pooled['agree_pct'].mean():.0f} %."
    )


def adaptation_sentences(result: AnalysisResult) -> list[str]:
    """Per task: episodes until the human-phase MAE ratio met the threshold, per condition."""
    lines = []
    conds = result.study.conditions
    for task, g in result.adaptation.groupby("task"):
        per = g.loc[g["condition"] != ALL_CONDITIONS]
        if per.empty or per["participants"].sum() == 0:
            continue
        bits = []
        for row in per.itertuples(index=False):
            s = Summary(row.reached, row.episodes_to_threshold_mean, row.episodes_to_threshold_sd)
            label = result.study.condition_label(row.condition)
            if s.n == 0:
                bits.append(f"{label}: nobody reached it (0 of {row.participants})")
            else:
                bits.append(
                    f"{label}: {plain(s, 1)} episodes ({row.reached} of {row.participants} reached it)"
                )
        line = f"Task {task}: " + "; ".join(bits) + "."
        vib = [
            r
            for r in per.itertuples(index=False)
            if conds.get(r.condition) and conds[r.condition].vibrotactile
        ]
        non = [
            r
            for r in per.itertuples(index=False)
            if conds.get(r.condition) and conds[r.condition].vibrotactile is False
        ]
        if len(vib) == 1 and len(non) == 1 and vib[0].reached and non[0].reached:
            diff = non[0].episodes_to_threshold_mean - vib[0].episodes_to_threshold_mean
            who = "with" if diff > 0 else "without"
            line += (
                f" Participants {who} vibrotactile feedback got there {abs(diff):.1f} episode(s) sooner"
                " on average"
                " (descriptive; the planned tests are under “Statistics”)."
            )
        lines.append(line)
    return lines


def actions_sentences(result: AnalysisResult) -> list[str]:
    lines = []
    for task, g in result.actions.groupby("task"):
        bits = []
        successful = g.loc[g["source"] == "human-guided, successful", "n"].sum()
        for row in g.itertuples(index=False):
            redundant = row.source == "human-guided, all tested" and row.n == successful
            if row.n == 0 or redundant:
                continue
            k = Summary(row.n, row.stiffness_z_mean, row.stiffness_z_sd)
            f = Summary(row.n, row.f_ai_mean_n, row.f_ai_sd_n)
            k_text, f_text = plain(k), plain(f)
            bits.append(f"{row.source} K_p,z = {k_text} 1/s² and AI press {f_text} N (n = {row.n})")
        if bits:
            lines.append(f"Task {task}: " + "; ".join(bits) + ".")
    return lines


# --- markdown -----------------------------------------------------------------------------------------


def markdown_table(frame: pd.DataFrame, digits: int = 2) -> str:
    """A pipe table; a float column whose values are all whole numbers is shown without decimals."""
    if frame.empty:
        return "_(no rows)_"
    cols = list(frame.columns)
    whole = {c: _whole_numbers(frame[c]) for c in cols}
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join(" --- " for _ in cols) + "|"]
    for row in frame.itertuples(index=False):
        cells = [_cell(v, 0 if whole[c] else digits) for c, v in zip(cols, row, strict=True)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _whole_numbers(column: pd.Series) -> bool:
    values = pd.to_numeric(column, errors="coerce") if column.dtype == object else column
    if not pd.api.types.is_float_dtype(values):
        return False
    finite = values[np.isfinite(values)]
    return bool(len(finite)) and bool(np.all(finite == np.round(finite)))


def _cell(value: Any, digits: int) -> str:
    if value is None or value is pd.NA:
        return "–"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, float | np.floating):
        return "–" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value).replace("|", "\\|").replace("\n", " ")


def render(result: AnalysisResult) -> str:
    study = result.study
    out: list[str] = ["# Co-adaptation study: analysis report", ""]
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    base = (
        f", PPO-only baseline from `{study.baseline_root}`"
        if study.baseline_root
        else ", no PPO-only baseline"
    )
    out += [f"Generated {stamp} from `{study.root}`{base}.", ""]
    out += _data_section(result)
    for task in result.tasks:
        out += [f"## Task {task}", ""]
        for key, title in (
            ("curves", "Learning curves"),
            ("dominance", "Dominance score"),
            ("force_error", "Force error in the test episode"),
        ):
            name = f"{key}_task{task}"
            if name in result.figures:
                out += [f"### {title}", "", *_figure_lines(result, name, f"{title}, task {task}")]
            elif name in result.skipped_figures:
                out += [f"### {title}", "", f"No figure: {result.skipped_figures[name]}.", ""]
    for task in result.empty_tasks:
        out += [f"## Task {task}", "", f"No participant or run has data for task {task}.", ""]
    out += _outcomes_section(result)
    out += _statistics_section(result)
    out += _questionnaire_section(result)
    out += _issues_section(result)
    out += [
        "## Notes",
        "",
        "- Force error e = f_ref − f_meas (N). AI press force is a magnitude along −z (≥ 0 presses down); "
        "the paper reports the same action as a negative z force. Stiffness is the controller's K_p,z in "
        "1/s² (the paper's "
        "“N/m”).",
        "- mean ± sd is the sample standard deviation across participants (or seeds); a single value is "
        "shown "
        "as “(n = 1)”. Percentages are of the valid answers to each item.",
        "- Success: test-episode force MAE ≤ threshold × mean reference force (threshold from each "
        "manifest's protocol).",
        "",
    ]
    return "\n".join(out)


def _data_section(result: AnalysisResult) -> list[str]:
    study = result.study
    lines = ["## Data", ""]
    n = len(study.participants)
    counts = pd.Series([p.condition or "unknown" for p in study.participants]).value_counts()
    if n:
        per = ", ".join(
            f"{counts.get(c, 0)} in *{info.label}* (`{c}`)" for c, info in study.conditions.items()
        )
        if "unknown" in counts:
            per += f", {counts['unknown']} with unknown condition"
        lines.append(f"- {n} participant{'s' if n != 1 else ''}: {per}.")
    else:
        lines.append("- No participant data.")
    thresholds = sorted(set(study.thresholds.values()))
    if thresholds:
        lines.append(
            "- Success threshold (force MAE / reference): "
            + ", ".join(f"{100 * t:.0f} %" for t in thresholds)
            + "."
        )
    lines.append(f"- {len(result.issues)} data issue(s), listed under “Missing or partial data”.")
    lines.append("")
    ep = study.episodes
    rows = []
    for task in [*result.tasks, *result.empty_tasks]:
        sub = ep.loc[ep["task"] == task]
        human = sub.loc[sub["phase"] == HUMAN_PHASE]
        by_cond = human.groupby("condition")["participant"].nunique()
        rows.append(
            {
                "task": task,
                "participants": int(human["participant"].nunique()),
                "per condition": ", ".join(f"{c}: {k}" for c, k in by_cond.items()) or "–",
                "human episodes": len(human),
                "test episodes": int((sub["phase"] == TEST_PHASE).sum()),
                "baseline runs": sum(1 for r in study.baseline if r.task == task),
                "retrain runs": sum(1 for r in study.retrain_runs if r.task == task),
                "status": "no data" if task in result.empty_tasks else "",
            }
        )
    lines += [markdown_table(pd.DataFrame(rows)), ""]
    return lines


def _outcomes_section(result: AnalysisResult) -> list[str]:
    lines = [
        "## Outcomes",
        "",
        "### Success rates (test episode after each task block)",
        "",
        markdown_table(result.success_rates),
        "",
    ]
    lines += [
        "### Episodes to success, per endpoint",
        "",
        "`episodes_to_first_success`: the first passing test; `episodes_to_sustained_success`: the first "
        "test of a run of `sustain_tests` + 1 consecutive passes (`learning.evaluation.sustain_tests`). "
        "Human-guided: from the probe tests and the block's test (human episodes); human-guided + "
        "retrain: prior human episodes plus autonomous episodes; PPO-only: from the baseline summaries "
        "(means over runs that reached the endpoint). `speedup_vs_ppo` = PPO-only mean / method mean.",
        "",
        markdown_table(result.success_episodes, 1),
        "",
    ]
    lines += ["### Learned stiffness and force actions (test episode means)", ""]
    lines += [f"- {s}" for s in actions_sentences(result)] or ["- No test episodes."]
    lines += ["", markdown_table(result.actions), ""]
    lines += [
        "### Adaptation by feedback condition",
        "",
        "Episodes until a participant's human-phase force MAE ratio first met the success threshold.",
        "",
    ]
    lines += [f"- {s}" for s in adaptation_sentences(result)] or ["- No human-phase episodes."]
    lines += ["", markdown_table(result.adaptation), ""]
    if len(result.retrain):
        lines += ["### Retrained models", "", markdown_table(result.retrain), ""]
    lines += [
        "### Per participant and task",
        "",
        markdown_table(result.outcomes.drop(columns=["threshold"])),
        "",
    ]
    return lines


def _p_text(p: float) -> str:
    return "p < 0.001" if p < 0.001 else f"p = {p:.3f}"


def _ci_text(row: Any, digits: int = 2) -> str:
    if not (np.isfinite(row.ci_low) and np.isfinite(row.ci_high)):
        return ""
    return f" (95 % CI {row.ci_low:.{digits}f} to {row.ci_high:.{digits}f})"


def stats_sentences(frame: pd.DataFrame) -> list[str]:
    """One plain sentence per planned test of ``stats.csv`` (median rows are left to the table)."""
    lines = []
    for row in frame.loc[frame["family"] != "median"].itertuples(index=False):
        if not np.isfinite(row.p):
            lines.append(f"{row.outcome}: {row.test} ({row.groups}).")
            continue
        adj = f", Holm-adjusted {_p_text(row.p_adj)}" if row.family == "likert" else ""
        if row.family == "success_rate":
            effect = (
                f"odds ratio {row.effect:.2f}{_ci_text(row)}"
                if np.isfinite(row.effect)
                else "odds ratio undefined (nobody or everybody succeeded)"
            )
            lines.append(f"{row.outcome}: {row.groups}; Fisher's exact {_p_text(row.p)}; {effect}.")
        elif row.family == "dominance":
            lines.append(
                f"{row.outcome}: Wilcoxon W = {row.statistic:g}, {_p_text(row.p)} ({row.groups}); "
                f"matched-pairs rank-biserial r = {row.effect:.2f}{_ci_text(row)}."
            )
        else:
            lines.append(
                f"{row.outcome}: Mann–Whitney U = {row.statistic:g}, {_p_text(row.p)}{adj} ({row.groups}); "
                f"rank-biserial r = {row.effect:.2f}{_ci_text(row)}."
            )
    return lines


def _statistics_section(result: AnalysisResult) -> list[str]:
    lines = [
        "## Statistics",
        "",
        "Vibrotactile + visual vs visual-only feedback, every planned test with its effect size "
        "(all in `stats.csv`): Fisher's exact test on test success per task (odds ratio with exact CI); "
        "Mann–Whitney U on episodes to first and to sustained success and on each Likert item (exact p "
        "for small samples; rank-biserial r, which equals Cliff's δ, with a bootstrap CI; Holm-adjusted "
        "across the Likert items); Wilcoxon signed-rank on each participant's first vs last dominance; "
        "bootstrap 95 % CIs of the medians per arm. Tests are two-sided. With samples this small a p "
        "above 0.05 is not evidence of no difference: read the effect sizes and their intervals.",
        "",
    ]
    sentences = stats_sentences(result.stats)
    lines += [f"- {s}" for s in sentences] or ["- No test could be set up (no conditions with data)."]
    medians = result.stats.loc[result.stats["family"] == "median"]
    if len(medians):
        table = medians[["outcome", "groups", "effect", "ci_low", "ci_high", "test"]].rename(
            columns={"effect": "median"}
        )
        lines += ["", "### Medians per arm (bootstrap 95 % CI)", "", markdown_table(table), ""]
    return [*lines, ""]


def _questionnaire_section(result: AnalysisResult) -> list[str]:
    lines = ["## Post-questionnaire", ""]
    if "likert" in result.figures:
        lines += _figure_lines(result, "likert", "Likert items")
    elif "likert" in result.skipped_figures:
        lines += [f"No Likert figure: {result.skipped_figures['likert']}.", ""]
    lines += [f"- {s}" for s in result.likert_sentences] or ["- No Likert answers."]
    lines += ["", "### Agreement per item group", "", markdown_table(result.likert_groups, 1), ""]
    pooled = result.likert.loc[result.likert["condition"] == ALL_CONDITIONS].drop(columns=["condition"])
    lines += ["### Likert items (all participants)", "", markdown_table(pooled, 1), ""]
    if len(result.choices):
        lines += ["### Choice items", "", markdown_table(result.choices), ""]
    if len(result.free_text):
        lines += ["### Free-text answers", ""]
        lines += [
            f"- {r.participant} ({r.item}): “{r.answer}”" for r in result.free_text.itertuples(index=False)
        ]
        lines.append("")
    return lines


def _issues_section(result: AnalysisResult) -> list[str]:
    lines = ["## Missing or partial data", ""]
    if not result.issues:
        return [*lines, "None: every file the contract expects was found and readable.", ""]
    frame = pd.DataFrame(
        [
            {"participant": i.participant, "task": i.task if i.task is not None else "–", "reason": i.reason}
            for i in result.issues
        ]
    )
    return [
        *lines,
        f"{len(result.issues)} issue(s); the analyses above use whatever data is present.",
        "",
        markdown_table(frame),
        "",
    ]


def _figure_lines(result: AnalysisResult, name: str, alt: str) -> list[str]:
    png = result.figures[name]
    pdf = _rel(png.with_suffix(".pdf"), result.out)
    return [
        f"![{alt}]({_rel(png, result.out)})",
        "",
        f"{result.captions.get(name, '')} (Vector version: [{png.stem}.pdf]({pdf}).)",
        "",
    ]


def _rel(path: Path, base: Path) -> str:
    try:
        return path.relative_to(base).as_posix()
    except ValueError:
        return path.as_posix()


def write_report(result: AnalysisResult) -> Path:
    path = result.out / REPORT_FILE
    atomic_write_text(path, render(result), replace=True)  # derived: a rerun rewrites it
    return path
