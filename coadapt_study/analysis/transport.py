"""The outcomes split by transport: participants in the lab (``local``) beside those in a browser (``web``).

Each manifest says how its session reached the participant (``transport``: ``local`` for ``coadapt run``,
``web`` for ``coadapt serve``); a manifest without the key was written by ``coadapt run`` before it
recorded one, so it counts as ``local``. Per task and transport the table gives the participants, how
many were tested and succeeded (success as in ``outcomes``: test-episode force MAE ratio <= the
protocol's threshold) and, for each endpoint of :mod:`coadapt_study.learning.success`, the human
episodes to it (how many reached it; mean, sd, median across those who did).
:func:`add_transport_breakdown` writes it as ``transport.csv`` and adds a section to the report, so a
mixed folder shows whether the web sessions differ from the local ones.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from coadapt_study.analysis.datapackage import write_analysis_package
from coadapt_study.analysis.report import markdown_table
from coadapt_study.analysis.result import AnalysisResult
from coadapt_study.analysis.study_data import StudyData
from coadapt_study.learning.success import ENDPOINT_SLUGS, ENDPOINTS
from coadapt_study.recording.atomic import atomic_write_text, atomic_write_with

#: What a manifest without ``transport`` counts as (``coadapt run`` in the lab).
DEFAULT_TRANSPORT = "local"
#: The table's file in the analysis folder.
TRANSPORT_FILE = "transport.csv"
TRANSPORT_COLUMNS = [
    "task",
    "transport",
    "participants",
    "tested",
    "successful",
    "success_rate_pct",
    *(
        f"{column}"
        for endpoint in ENDPOINTS
        for column in (
            f"reached_{ENDPOINT_SLUGS[endpoint]}",
            f"{endpoint}_mean",
            f"{endpoint}_sd",
            f"{endpoint}_median",
        )
    ),
]


def participant_transports(study: StudyData) -> dict[str, str]:
    """Participant id -> the transport its manifest records (``local`` when it records none)."""
    return {p.id: str(p.manifest.get("transport") or DEFAULT_TRANSPORT) for p in study.participants}


def transport_table(outcomes: pd.DataFrame, transports: dict[str, str], tasks: list[int]) -> pd.DataFrame:
    """Per task and transport (sorted by name): participants, success and the human episodes to each
    endpoint."""
    frame = outcomes.assign(transport=outcomes["participant"].map(transports).fillna(DEFAULT_TRANSPORT))
    rows = []
    for task in tasks:
        sub = frame.loc[frame["task"] == task]
        for name in sorted(set(transports.values())):
            g = sub.loc[sub["transport"] == name]
            tested = int(g["tested"].sum())
            ok = int((g["success"] == True).sum())  # noqa: E712 (object column of True/False/None)
            row = {
                "task": task,
                "transport": name,
                "participants": len(g),
                "tested": tested,
                "successful": ok,
                "success_rate_pct": 100.0 * ok / tested if tested else np.nan,
            }
            for endpoint in ENDPOINTS:
                ets = pd.to_numeric(g[endpoint], errors="coerce").dropna()
                row[f"reached_{ENDPOINT_SLUGS[endpoint]}"] = len(ets)
                row[f"{endpoint}_mean"] = float(ets.mean()) if len(ets) else np.nan
                row[f"{endpoint}_sd"] = float(ets.std(ddof=1)) if len(ets) > 1 else np.nan
                row[f"{endpoint}_median"] = float(ets.median()) if len(ets) else np.nan
            rows.append(row)
    return pd.DataFrame(rows, columns=TRANSPORT_COLUMNS)


def add_transport_breakdown(result: AnalysisResult) -> Path:
    """Write ``transport.csv`` into the analysis folder and append its section to the written report."""
    transports = participant_transports(result.study)
    table = transport_table(result.outcomes, transports, result.tasks)
    path = result.out / TRANSPORT_FILE
    atomic_write_with(path, lambda tmp: table.to_csv(tmp, index=False), replace=True)
    result.tables["transport"] = path
    result.datapackage = write_analysis_package(result.out, result.tables)
    counts = pd.Series(transports, dtype=object).value_counts().sort_index()
    names = ", ".join(f"{n} {name}" for name, n in counts.items()) or "no participants"
    section = [
        "## By transport",
        "",
        f"Participants by how the session reached them ({names}): `local` is `coadapt run`, "
        "`web` is `coadapt serve` in the participant's browser. "
        "Episodes to each endpoint are human episodes.",
        "",
        markdown_table(table),
        "",
    ]
    if result.report is not None:
        text = result.report.read_text(encoding="utf-8").rstrip("\n")
        atomic_write_text(result.report, text + "\n\n" + "\n".join(section), replace=True)
    return path
