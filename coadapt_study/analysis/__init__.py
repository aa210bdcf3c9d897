"""Analysis of recorded study data: loading, Likert / dominance / learning-curve metrics, figures, report.

Reads recorded files only (see :mod:`coadapt_study.recording.records`); never imports the simulator.
Entry point: :func:`coadapt_study.analysis.api.analyze`. ``analyze``, ``AnalysisResult`` and
``DataIssue`` are also available here, imported lazily so that ``import coadapt_study.analysis``
stays cheap (matplotlib loads only when an analysis runs).
"""

from __future__ import annotations

from typing import Any

__all__ = ["AnalysisResult", "DataIssue", "analyze"]


def __getattr__(name: str) -> Any:
    if name in ("analyze", "AnalysisResult"):
        # imports pandas, matplotlib and pingouin: `import coadapt_study.analysis` stays cheap
        from coadapt_study.analysis import api

        return getattr(api, name)
    if name == "DataIssue":
        # imports pandas, which a reader of only this package's docstring does not need
        from coadapt_study.analysis.files import DataIssue

        return DataIssue
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
