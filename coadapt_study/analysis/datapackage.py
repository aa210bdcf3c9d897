"""``datapackage.json`` of the analysis output: every CSV table as a Frictionless tabular resource.

Field units and descriptions come from the recording contract (:mod:`coadapt_study.recording.records`)
where a column has the same name and meaning there, and from :data:`ANALYSIS_FIELDS` for the derived
columns; a few names mean different things in different tables (:data:`TABLE_OVERRIDES`). Field types
are those of the values written (integer, number, boolean, string).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from coadapt_study.learning.success import ENDPOINT_SLUGS
from coadapt_study.recording.atomic import atomic_write_text
from coadapt_study.recording.columns import FieldDoc
from coadapt_study.recording.datapackage import package_json, table_package
from coadapt_study.recording.dictionary import EPISODE_FIELD_DOCS, QUESTIONNAIRE_FIELD_DOCS, STEP_FIELD_DOCS
from coadapt_study.recording.records import DATAPACKAGE_FILE

#: (unit, description) of the derived columns of the analysis tables.
ANALYSIS_FIELDS: dict[str, tuple[str, str]] = {
    "condition": ("", "feedback condition id, or 'all' for every participant pooled"),
    "source": ("", "whose test episode: human-guided (successful / all tested), PPO-only, retrained"),
    "n": ("", "number of values the row rests on"),
    "stiffness_z_sd": ("1/s^2", "sample sd of the test-episode mean K_p,z"),
    "f_ai_sd_n": ("N", "sample sd of the test-episode mean AI press"),
    "participants": ("", "participants in the group"),
    "reached": ("", "participants whose human-phase force MAE ratio met the threshold at least once"),
    "episodes_to_threshold_mean": ("1", "mean human episodes until the MAE ratio first met the threshold"),
    "episodes_to_threshold_sd": ("1", "sample sd of the episodes until the threshold was first met"),
    "final_dominance_mean": ("1", "mean dominance C of the participants' last human episode"),
    "final_dominance_sd": ("1", "sample sd of the dominance C of the last human episode"),
    "text": ("", "the item's full text (protocol)"),
    "count": ("", "number of answers with this value"),
    "method": ("", "human-guided | human-guided + retrain | PPO-only"),
    "not_reached": ("", "runs or participants that never reached success"),
    "mean": ("", "mean over the n values"),
    "sd": ("", "sample standard deviation over the n values"),
    "median": ("", "median over the n values"),
    "q1": ("", "first quartile (25th percentile, linear interpolation) over the n values"),
    "q3": ("", "third quartile (75th percentile, linear interpolation) over the n values"),
    "probes": ("", "probe tests recorded after human episodes (in silico; 0 in a real session)"),
    "speedup_vs_ppo": ("1", "PPO-only mean episodes to success / this method's mean"),
    "answer": ("", "the free-text answer"),
    "reason": ("", "what is missing or partial"),
    "group": ("", "item group of the questionnaire (protocol)"),
    "disagree_pct": ("%", "share of answers 1-2"),
    "neutral_pct": ("%", "share of answers 3"),
    "agree_pct": ("%", "share of answers 4-5"),
    "items": ("", "Likert items with answers in the group"),
    "mean_agree_pct": ("%", "mean of the items' agree percentages"),
    "episodes_used": ("1", "human-guided episodes the participant ran in the task"),
    "tested": ("", "the participant has a test episode / number of tested participants"),
    "test_mae_n": ("N", "force MAE of the test episode"),
    "test_mae_ratio": ("1", "test-episode force MAE / mean reference force"),
    "threshold": ("1", "success threshold on the MAE ratio (protocol)"),
    "first_within_threshold": ("1", "first human episode whose MAE ratio met the threshold"),
    "final_dominance": ("1", "dominance C of the last human episode"),
    "test_stiffness_z": ("1/s^2", "mean K_p,z of the test episode"),
    "test_f_ai_n": ("N", "mean AI press of the test episode"),
    "run": ("", "run folder name"),
    "prior_episodes": ("1", "human-phase episodes before the autonomous run"),
    "episodes": ("1", "autonomous training episodes run"),
    "episodes_to_first_success": ("1", "episode of the first passing test (empty: none)"),
    "episodes_to_sustained_success": (
        "1",
        "episode of the first test of a run of sustain_tests + 1 consecutive passing tests (empty: none)",
    ),
    "sustain_tests": ("1", "k of the sustained endpoint (learning.evaluation.sustain_tests)"),
    "total_episodes_to_first_success": ("1", "prior_episodes + episodes_to_first_success"),
    "total_episodes_to_sustained_success": ("1", "prior_episodes + episodes_to_sustained_success"),
    "endpoint": ("", "episodes_to_first_success or episodes_to_sustained_success"),
    "final_test_mae_n": ("N", "force MAE of the final test episode"),
    "final_test_mae_ratio": ("1", "final test force MAE / mean reference force"),
    "final_success": ("", "the final test met the threshold"),
    "transport": ("", "how the session reached the participant: local (coadapt run) or web (coadapt serve)"),
    **{
        column: entry
        for endpoint, slug in ENDPOINT_SLUGS.items()
        for column, entry in (
            (f"reached_{slug}", ("", f"participants who reached {endpoint}")),
            (f"{endpoint}_mean", ("1", f"mean human episodes to {endpoint} over those who reached it")),
            (f"{endpoint}_sd", ("1", f"sample sd of the human episodes to {endpoint}")),
            (f"{endpoint}_median", ("1", f"median human episodes to {endpoint}")),
        )
    },
    "family": ("", "family of tests (Holm correction within the likert family)"),
    "outcome": ("", "what is compared"),
    "test": ("", "the test and how its p was computed, or why it was not run"),
    "groups": ("", "the groups compared and their sizes"),
    "statistic": ("", "the test statistic (U, W or the sample odds ratio)"),
    "p": ("1", "two-sided p value"),
    "p_adj": ("1", "Holm-adjusted p (equal to p outside the likert family)"),
    "effect": ("", "effect size (see effect_name)"),
    "effect_name": ("", "which effect size and its sign convention"),
    "ci_low": ("", "lower end of the 95 % confidence interval of the effect"),
    "ci_high": ("", "upper end of the 95 % confidence interval of the effect"),
    "successful": ("", "participants whose test met the threshold"),
    "success_rate_pct": ("%", "successful / tested"),
    "who": ("", "participant id or run name"),
    "mae_n": ("N", "force MAE of the test trace"),
    "mae_ratio": ("1", "force MAE / mean reference force of the test trace"),
    "item": ("", "questionnaire item id"),
}

#: Column meanings that depend on the table.
TABLE_OVERRIDES: dict[tuple[str, str], tuple[str, str]] = {
    ("success_episodes", "mean"): ("1", "mean episodes to the endpoint over those that reached it"),
    ("success_episodes", "sd"): ("1", "sample sd of the episodes to the endpoint"),
    ("likert", "mean"): ("1", "mean answer 1..5"),
    ("outcomes", "success"): ("", "the test episode met the threshold (empty: not tested)"),
    ("test_traces", "success"): ("", "the participant's test outcome (empty for runs)"),
    ("free_text", "text"): ("", "the item's full text (protocol)"),
}


def _contract_doc(column: str) -> FieldDoc | None:
    for docs in (EPISODE_FIELD_DOCS, STEP_FIELD_DOCS, QUESTIONNAIRE_FIELD_DOCS):
        if column in docs:
            return docs[column]
    return None


def _value_type(series: pd.Series) -> str:
    if pd.api.types.is_bool_dtype(series):
        return "boolean"
    if pd.api.types.is_integer_dtype(series):
        return "integer"
    if pd.api.types.is_float_dtype(series):
        return "number"
    values = set(series.dropna().astype(str))
    return "boolean" if values and values <= {"True", "False"} else "string"


def field_doc(table: str, column: str, series: pd.Series) -> FieldDoc:
    """Type (from the written values), unit and description of one column of an analysis table."""
    kind = _value_type(series)
    if (table, column) in TABLE_OVERRIDES:
        unit, text = TABLE_OVERRIDES[(table, column)]
    elif column in ANALYSIS_FIELDS:
        unit, text = ANALYSIS_FIELDS[column]
    elif (doc := _contract_doc(column)) is not None:
        unit, text = doc.unit, doc.description
    else:
        raise KeyError(column)
    return FieldDoc(kind, unit, text)


def write_analysis_package(out: Path, tables: dict[str, Path]) -> Path:
    """Write ``out/datapackage.json`` describing every CSV table of the analysis."""
    frames = {name: pd.read_csv(path) for name, path in tables.items()}

    def docs_for(name: str):
        return lambda column: field_doc(name, column, frames[name][column])

    resources = []
    for name, path in tables.items():
        pkg = table_package(out, {name: path}, docs_for(name), "coadapt analysis", "")
        resources += pkg["resources"]
    descriptor = {
        "profile": "data-package",
        "name": "coadapt-analysis",
        "title": "Co-adaptation study: analysis tables",
        "description": (
            "Tables written by `coadapt analyze` (see report.md). stats.csv holds the planned tests; "
            "units and meanings follow the recording contract (coadapt_study.recording.records)."
        ),
        "resources": resources,
    }
    return atomic_write_text(out / DATAPACKAGE_FILE, package_json(descriptor), replace=True)
