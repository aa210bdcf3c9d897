"""The loaded study: what :func:`~coadapt_study.analysis.loading.load_study` returns and its typed tables.

:class:`StudyData` holds every participant's :class:`ParticipantData` (manifest, typed episode rows,
questionnaire answers, step files, retraining runs), the PPO-only baseline runs, what the protocols
declare (conditions, questionnaire items, task blocks) and every :class:`~.files.DataIssue` found on the
way. Episode rows are typed by the column contract (:data:`~coadapt_study.recording.records.EPISODE_DTYPES`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from coadapt_study.analysis.files import DataIssue, as_bool
from coadapt_study.analysis.runs import RunData
from coadapt_study.recording.records import EPISODE_COLUMNS, EPISODE_DTYPES, QUESTIONNAIRE_COLUMNS, Phase

#: Phases of ``episodes.csv`` rows the analysis reads (records.Phase).
HUMAN_PHASE = Phase.HUMAN
TEST_PHASE = Phase.TEST
PROBE_PHASE = Phase.PROBE

#: Label used in :class:`DataIssue.participant` for problems not tied to one participant.
REGISTRY_LABEL = "registry"

#: Episode columns by contract type (``EPISODE_DTYPES``): whole numbers, flags, text; the rest: floats.
INT_EPISODE_COLUMNS = tuple(c for c, t in EPISODE_DTYPES.items() if t == "int64")
BOOL_EPISODE_COLUMNS = tuple(c for c, t in EPISODE_DTYPES.items() if t == "bool")


# --- public entry point -------------------------------------------------------------------------------
TEXT_EPISODE_COLUMNS = tuple(c for c, t in EPISODE_DTYPES.items() if t == "str")


def type_episodes(frame: pd.DataFrame) -> pd.DataFrame:
    """Numbers as floats/ints, flags as booleans (pandas infers neither reliably from CSV with gaps)."""
    out = frame.copy()
    for c in EPISODE_COLUMNS:
        if c in TEXT_EPISODE_COLUMNS:
            out[c] = out[c].astype(object).where(out[c].notna(), None)
        elif c in BOOL_EPISODE_COLUMNS:
            out[c] = out[c].map(as_bool).astype(object)
        elif c in INT_EPISODE_COLUMNS:
            out[c] = pd.to_numeric(out[c], errors="coerce").astype("Float64").astype("Int64")
        else:
            out[c] = pd.to_numeric(out[c], errors="coerce").astype(float)
    return out


@dataclass(frozen=True, slots=True)
class ConditionInfo:
    """A feedback condition as the protocol declares it (``study.conditions``)."""

    id: str
    label: str
    vibrotactile: bool | None


@dataclass(frozen=True, slots=True)
class ItemSpec:
    """A questionnaire item (``study.post_questionnaire.items``); ``type`` is likert, free_text or choice."""

    id: str
    text: str
    group: str
    type: str


@dataclass(frozen=True, slots=True)
class TaskBlockInfo:
    """A task block of the protocol (``study.blocks``): its human-episode limit and whether it is
    run only for participants the experimenter selects (Task 3)."""

    task: int
    max_episodes: int | None
    selected_only: bool


@dataclass(slots=True)
class ParticipantData:
    """Everything recorded for one participant folder."""

    id: str
    path: Path
    condition: str | None
    manifest: dict[str, Any]
    threshold: float
    sustain_tests: int  # k of the sustained endpoint (learning.evaluation.sustain_tests)
    episodes: pd.DataFrame  # EPISODE_COLUMNS, typed (ints, bools, floats)
    questionnaires: pd.DataFrame  # QUESTIONNAIRE_COLUMNS, value kept as text
    step_files: dict[tuple[int, str, int], Path]
    retrain: list[RunData] = field(default_factory=list)
    post_questionnaire: str | None = None  # protocol.study.post_questionnaire.id

    @property
    def post_answers(self) -> pd.DataFrame:
        """Rows of the post-questionnaire (by the protocol's id; else any questionnaire named ``post*``)."""
        q = self.questionnaires
        if self.post_questionnaire:
            return q.loc[q["questionnaire"] == self.post_questionnaire]
        return q.loc[q["questionnaire"].map(is_post_questionnaire)]

    def step_path(self, task: int, phase: str, episode: int) -> Path | None:
        """Path of a step file if it exists on disk."""
        return self.step_files.get((task, phase, episode))


@dataclass(slots=True)
class StudyData:
    """A loaded data root (and optional baseline root) plus every problem found on the way."""

    root: Path
    baseline_root: Path | None
    participants: list[ParticipantData]
    baseline: list[RunData]
    issues: list[DataIssue]
    conditions: dict[str, ConditionInfo]
    items: list[ItemSpec]
    protocol_tasks: list[int]
    thresholds: dict[str, float]  # participant -> success threshold
    blocks: dict[int, TaskBlockInfo] = field(default_factory=dict)

    @property
    def episodes(self) -> pd.DataFrame:
        """All participants' episode rows, with the participant's condition in ``condition``."""
        frames = [p.episodes.assign(condition=p.condition) for p in self.participants if len(p.episodes)]
        if not frames:
            return empty_episodes()
        return pd.concat(frames, ignore_index=True)

    @property
    def questionnaires(self) -> pd.DataFrame:
        """All participants' questionnaire answers, with a ``condition`` column."""
        frames = [p.questionnaires.assign(condition=p.condition) for p in self.participants]
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame(columns=[*QUESTIONNAIRE_COLUMNS, "condition"])
        return pd.concat(frames, ignore_index=True)

    @property
    def post_answers(self) -> pd.DataFrame:
        """All participants' post-questionnaire answers, with a ``condition`` column."""
        frames = [p.post_answers.assign(condition=p.condition) for p in self.participants]
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame(columns=[*QUESTIONNAIRE_COLUMNS, "condition"])
        return pd.concat(frames, ignore_index=True)

    @property
    def retrain_runs(self) -> list[RunData]:
        return [run for p in self.participants for run in p.retrain]

    @property
    def tasks(self) -> list[int]:
        """Tasks named by the protocol or present in any participant's or run's data, ascending."""
        found = set(self.protocol_tasks)
        for p in self.participants:
            found.update(int(t) for t in p.episodes["task"].dropna().unique())
        for run in [*self.baseline, *self.retrain_runs]:
            if run.task is not None:
                found.add(run.task)
        return sorted(found)

    def participant(self, pid: str) -> ParticipantData | None:
        return next((p for p in self.participants if p.id == pid), None)

    def condition_label(self, cid: str | None) -> str:
        if cid is None:
            return "unknown condition"
        info = self.conditions.get(cid)
        return info.label if info else cid


def empty_episodes() -> pd.DataFrame:
    return type_episodes(pd.DataFrame({c: pd.Series(dtype=object) for c in EPISODE_COLUMNS}))


def is_post_questionnaire(name: Any) -> bool:
    """``post``, ``post_questionnaire``, ``post-task2`` ...: the questionnaire the Likert analysis uses."""
    return str(name).strip().lower().startswith("post")
