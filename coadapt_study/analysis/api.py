"""``analyze``: recorded study data in; tables (CSV, ``stats.csv``), figures (PDF + PNG), report out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from coadapt_study.analysis import figures, report
from coadapt_study.analysis.curves import human_band, human_curves, retrain_curves, runs_band
from coadapt_study.analysis.datapackage import write_analysis_package
from coadapt_study.analysis.dominance import dominance_matrix, dominance_table
from coadapt_study.analysis.force_error import collect_test_traces
from coadapt_study.analysis.inference import arm_of_conditions, participant_measures, planned_tests
from coadapt_study.analysis.likert import (
    ALL_CONDITIONS,
    agreement_sentences,
    choice_counts,
    free_text_answers,
    group_agreement,
    level_table,
    likert_answers,
    likert_table,
)
from coadapt_study.analysis.loading import load_study
from coadapt_study.analysis.outcomes import (
    actions_table,
    adaptation_table,
    outcomes_table,
    retrain_table,
    success_episodes,
    success_rates,
)
from coadapt_study.analysis.result import AnalysisResult
from coadapt_study.analysis.transport import add_transport_breakdown
from coadapt_study.errors import AnalysisError
from coadapt_study.learning.success import FIRST_SUCCESS
from coadapt_study.recording.atomic import atomic_write_with

__all__ = ["AnalysisResult", "analyze"]


def analyze(data: Path, baseline: Path | None, out: Path) -> AnalysisResult:
    """Analyse the participants folder ``data`` (and PPO-only runs under ``baseline``) into ``out``.

    Raises :class:`AnalysisError` only when ``data``/``baseline`` is missing or ``out`` is unusable;
    incomplete participant data is reported in ``result.issues`` and the report.
    """
    data, out = Path(data), Path(out)
    study = load_study(data, baseline)  # a missing data folder is refused before out/ is created
    _check_out(data, out)
    issues = study.issues
    present = {p.condition for p in study.participants if p.condition}
    conditions = [c for c in study.conditions if c in present]
    labels = {c: info.label for c, info in study.conditions.items()} | {"all": "all participants"}

    episodes = study.episodes
    outcomes = outcomes_table(study)
    data_tasks = sorted(
        {int(t) for t in outcomes["task"]}
        | {r.task for r in [*study.baseline, *study.retrain_runs] if r.task is not None}
    )
    empty_tasks = [t for t in study.tasks if t not in data_tasks]
    traces = collect_test_traces(study, outcomes, issues)

    likert = likert_table(study.post_answers, study.items, conditions)
    groups = group_agreement(likert)
    retrain = retrain_table(study.retrain_runs)
    dominance = dominance_table(episodes)
    arm_of = arm_of_conditions({c: info.vibrotactile for c, info in study.conditions.items()})
    measures = participant_measures(
        outcomes, dominance, likert_answers(study.post_answers, study.items), arm_of
    )
    likert_items = [(i.id, i.text) for i in study.items if i.type == "likert"]
    result = AnalysisResult(
        out=out,
        study=study,
        tasks=data_tasks,
        empty_tasks=empty_tasks,
        issues=issues,
        likert=likert,
        likert_groups=groups,
        likert_sentences=agreement_sentences(likert, groups),
        choices=choice_counts(study.post_answers, study.items),
        free_text=free_text_answers(study.post_answers, study.items),
        dominance=dominance,
        curves=human_curves(episodes),
        outcomes=outcomes,
        success_rates=success_rates(outcomes, data_tasks, conditions),
        actions=actions_table(outcomes, data_tasks, traces, study.baseline, study.retrain_runs),
        success_episodes=success_episodes(outcomes, retrain, study.baseline, data_tasks),
        adaptation=adaptation_table(outcomes, data_tasks, conditions),
        retrain=retrain,
        traces=traces,
        stats=planned_tests(measures, data_tasks, likert_items),
    )
    _write_tables(result)
    _write_figures(result, labels, conditions)
    result.captions = report.captions(result)
    result.report = report.write_report(result)
    add_transport_breakdown(result)
    return result


def _check_out(data: Path, out: Path) -> None:
    d, o = data.resolve(), out.resolve()
    if o == d or d in o.parents:
        raise AnalysisError(f"{out}: the output folder must not be inside the data folder {data}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AnalysisError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    if not out.is_dir():
        raise AnalysisError(f"{out}: not a folder")


def _write_tables(result: AnalysisResult) -> None:
    issues = pd.DataFrame(
        [{"participant": i.participant, "task": i.task, "reason": i.reason} for i in result.issues],
        columns=["participant", "task", "reason"],
    ).astype({"task": "Int64"})  # tasks are whole numbers; an issue of no task leaves the cell empty
    traces = pd.DataFrame(
        [
            {
                "source": t.source,
                "who": t.who,
                "task": t.task,
                "condition": t.condition,
                "success": t.success,
                "mae_n": t.mae_n,
                "mae_ratio": t.mae_ratio,
                "stiffness_z_mean": t.stiffness_z_mean,
                "f_ai_mean_n": t.f_ai_mean_n,
            }
            for t in result.traces
        ],
        columns=[
            "source",
            "who",
            "task",
            "condition",
            "success",
            "mae_n",
            "mae_ratio",
            "stiffness_z_mean",
            "f_ai_mean_n",
        ],
    )
    tables = {
        "likert": result.likert,
        "likert_groups": result.likert_groups,
        "choices": result.choices,
        "free_text": result.free_text,
        "dominance": result.dominance,
        "curves": result.curves,
        "outcomes": result.outcomes,
        "success_rates": result.success_rates,
        "actions": result.actions,
        "success_episodes": result.success_episodes,
        "adaptation": result.adaptation,
        "retrain": result.retrain,
        "test_traces": traces,
        "issues": issues,
        "stats": result.stats,
    }
    for name, frame in tables.items():
        path = result.out / f"{name}.csv"
        atomic_write_with(path, lambda tmp, frame=frame: frame.to_csv(tmp, index=False), replace=True)
        result.tables[name] = path
    result.datapackage = write_analysis_package(result.out, result.tables)


def _write_figures(result: AnalysisResult, labels: dict[str, str], conditions: list[str]) -> None:
    """Every figure with data (PDF + PNG); a figure without data is skipped with the reason."""
    out, study = result.out, result.study
    colours = figures.condition_colours(list(dict.fromkeys([*study.conditions, *conditions])))
    thresholds = sorted(set(study.thresholds.values()))
    threshold = thresholds[0] if len(thresholds) == 1 else None
    human_eps = (
        result.outcomes.groupby("participant")["episodes_used"].max().to_dict()
        if len(result.outcomes)
        else {}
    )
    for task in result.tasks:
        matrix = dominance_matrix(result.dominance, task)
        name = f"dominance_task{task}"
        if matrix.values.size == 0:
            result.skipped_figures[name] = f"no human-phase episodes in task {task}"
        else:
            result.figures[name] = figures.dominance_figure(matrix, labels, colours, out / f"{name}.png")
        table = result.success_episodes  # the figure marks the first success
        ets = table.loc[(table["task"] == task) & (table["endpoint"] == FIRST_SUCCESS)]
        markers = {
            row.method: float(row.mean) for row in ets.itertuples(index=False) if np.isfinite(row.mean)
        }
        per_task_eps = {
            r.participant: int(r.episodes_used)
            for r in result.outcomes.loc[result.outcomes["task"] == task].itertuples(index=False)
        } or human_eps
        task_curves = result.curves.loc[result.curves["task"] == task]
        bands = {c: human_band(result.curves, task, c) for c in dict.fromkeys(task_curves["condition"])}
        baseline = runs_band(study.baseline, task)
        retrain = retrain_curves(study.retrain_runs, task, per_task_eps)
        name = f"curves_task{task}"
        if task_curves.empty and baseline.empty and not retrain:
            result.skipped_figures[name] = f"no episode returns in task {task}"
        else:
            result.figures[name] = figures.curves_figure(
                task, task_curves, bands, baseline, retrain, markers, labels, colours, out / f"{name}.png"
            )
        name = f"force_error_task{task}"
        if not any(t.task == task for t in result.traces):
            result.skipped_figures[name] = f"no test-episode traces in task {task}"
        else:
            result.figures[name] = figures.force_error_figure(
                task, result.traces, threshold, labels, colours, out / f"{name}.png"
            )
    levels = level_table(study.post_answers, study.items, conditions)
    if levels.empty or not levels["n"].any():
        result.skipped_figures["likert"] = "no post-questionnaire Likert answers"
    else:
        items = result.likert.loc[result.likert["condition"] == ALL_CONDITIONS, ["item", "group", "text"]]
        result.figures["likert"] = figures.likert_figure(levels, items, labels, out / "likert.png")
