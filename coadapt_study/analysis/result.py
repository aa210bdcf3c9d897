"""What :func:`coadapt_study.analysis.api.analyze` returns: the tables, the figure texts and every path."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from coadapt_study.analysis.files import DataIssue
from coadapt_study.analysis.force_error import TestTrace
from coadapt_study.analysis.study_data import StudyData


@dataclass(slots=True)
class AnalysisResult:
    """Tables (pandas, also written as CSV), figure paths, and the one-sentence finding under each figure."""

    out: Path
    study: StudyData
    tasks: list[int]  # tasks with any data
    empty_tasks: list[int]  # tasks the protocol names but nobody has data for
    issues: list[DataIssue]
    likert: pd.DataFrame
    likert_groups: pd.DataFrame
    likert_sentences: list[str]
    choices: pd.DataFrame
    free_text: pd.DataFrame
    dominance: pd.DataFrame
    curves: pd.DataFrame
    outcomes: pd.DataFrame
    success_rates: pd.DataFrame
    actions: pd.DataFrame
    success_episodes: pd.DataFrame  # per endpoint (analysis.outcomes.success_episodes)
    adaptation: pd.DataFrame
    retrain: pd.DataFrame
    traces: list[TestTrace]
    stats: pd.DataFrame  # the planned tests, STATS_COLUMNS of analysis.inference (stats.csv)
    tables: dict[str, Path] = field(default_factory=dict)  # name -> CSV path
    figures: dict[str, Path] = field(default_factory=dict)  # name (e.g. "dominance_task1") -> PNG path
    skipped_figures: dict[str, str] = field(default_factory=dict)  # name -> why it has no figure
    captions: dict[str, str] = field(default_factory=dict)  # figure name -> computed finding
    report: Path | None = None
    datapackage: Path | None = None  # datapackage.json describing the tables

    @property
    def n_participants(self) -> int:
        return len(self.study.participants)

    @property
    def written(self) -> list[Path]:
        """Every file this analysis wrote."""
        pdfs = [p.with_suffix(".pdf") for p in self.figures.values()]
        paths = [*self.tables.values(), *self.figures.values(), *pdfs]
        paths += [p for p in (self.datapackage, self.report) if p is not None]
        return paths
