"""Recorded training episodes as transition arrays: what an offline-RL dataset is made of.

:func:`select` checks a request (data folder, participants, phases) against what is recorded and names
the episodes to export; :func:`read_episode` turns one episode's steps file and ``episodes.csv`` row into
:class:`RecordedEpisode` arrays. Files are read through :mod:`coadapt_study.recording.readers`, so a file
that breaks the column contract is refused with the reader's one-line error.

The steps file holds, per agent tick, the observation the action was chosen on (``obs_*``), the policy's
action (``action_ai_*``), the executed action (``action_exec_*``), the reward and the human's force. An
episode of N ticks gives N transitions; the observation after the last tick is not recorded, so the
final one of the N + 1 observations repeats the last recorded one (flagged in the episode metadata).
Episodes end only when the task's duration runs out (truncated) or the simulation diverges (terminated).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coadapt_study.errors import ExportError
from coadapt_study.recording.dictionary import step_field_doc
from coadapt_study.recording.readers import read_episodes, read_events, read_manifest, read_steps
from coadapt_study.recording.records import EPISODES_FILE, Phase, vector_columns, vector_field_of

#: Per-tick fields carried in a dataset's ``infos`` (index t + 1 is tick t; index 0, the reset, is NaN).
INFO_FIELDS: tuple[str, ...] = (
    "action_ai",
    "f_human_n",
    "f_ai_n",
    "f_meas_n",
    "f_ref_n",
    "rumble",
    "dominance_running",
)
#: ``episodes.csv`` columns copied into each episode's metadata (with the identity columns).
METADATA_COLUMNS: tuple[str, ...] = (
    "steps",
    "return",
    "success",
    "dominance",
    "force_mae_ratio",
    "ended_early",
    "started_at",
)
#: The phases exported when none are asked for: the training episodes.
DEFAULT_PHASES: tuple[str, ...] = (Phase.HUMAN.value,)


@dataclass(frozen=True, slots=True)
class Participant:
    """A participant folder and what an export needs of it."""

    id: str
    folder: Path
    manifest: dict[str, Any]
    episodes: pd.DataFrame  # episodes.csv


@dataclass(frozen=True, slots=True)
class RecordedEpisode:
    """One episode as transitions: N actions, rewards, flags; N + 1 observations and infos."""

    observations: np.ndarray  # (N + 1, obs_dim) float32; the last repeats row N - 1 (not recorded)
    actions: np.ndarray  # (N, act_dim) float32: the executed (AI + human) action, normalised
    rewards: np.ndarray  # (N,) float64
    terminations: np.ndarray  # (N,) bool: True at the last tick of a diverged episode
    truncations: np.ndarray  # (N,) bool: True at the last tick of an episode that ran its duration
    infos: dict[str, Any]  # INFO_FIELDS, N + 1 entries each (action_ai an array, the scalars lists)
    metadata: dict[str, Any]  # identity, METADATA_COLUMNS, diverged, final_observation_repeated


def _split(text: str | None, what: str, allowed: Sequence[str] | None = None) -> list[str] | None:
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise ExportError(f"{what} {text!r}: give one or more, separated by commas")
    if allowed is not None:
        for item in items:
            if item not in allowed:
                raise ExportError(f"{what} {item!r}: not one of {', '.join(allowed)}")
    return list(dict.fromkeys(items))


def parse_phases(text: str | None) -> list[str]:
    """``human,test`` -> ["human", "test"] (default :data:`DEFAULT_PHASES`); a one-line error naming an
    unknown phase."""
    return _split(text, "phase", [p.value for p in Phase]) or list(DEFAULT_PHASES)


def parse_participants(text: str | None) -> list[str] | None:
    """``P01,P02`` -> ["P01", "P02"]; None (every participant) when not given."""
    return _split(text, "participant")


def find_participants(data: Path, wanted: Sequence[str] | None) -> list[Participant]:
    """The participant folders of ``data`` (those holding ``episodes.csv``), all or the ``wanted`` ones in
    that order; ExportError naming the folder or the id when there are none or one is missing."""
    data = Path(data)
    if not data.is_dir():
        raise ExportError(f"--data {data}: not a folder")
    # a participant is a folder holding an episodes.csv entry: one that is no regular file is read (and
    # refused, naming it), never skipped in silence
    found = sorted(p.name for p in data.iterdir() if p.is_dir() and _entry(p / EPISODES_FILE))
    if not found:
        raise ExportError(f"--data {data}: no recorded participants (no <ID>/{EPISODES_FILE})")
    for pid in wanted or ():
        if pid not in found:
            raise ExportError(f"participant {pid}: not recorded in {data} (found {', '.join(found)})")
    return [
        Participant(pid, data / pid, read_manifest(data / pid), read_episodes(data / pid))
        for pid in (wanted or found)
    ]


def _entry(path: Path) -> bool:
    """Whether ``path`` names something (a file, a FIFO, a symlink even when broken)."""
    return path.exists() or path.is_symlink()


#: One selected episode: its participant and its ``episodes.csv`` row as ``{column: value}``.
Selected = tuple[Participant, dict[str, Any]]


def select(participants: Sequence[Participant], phases: Sequence[str]) -> dict[int, list[Selected]]:
    """Per task, every episode of ``phases`` in participant order, then file order; ExportError
    naming a phase with no episode among the participants."""
    chosen: dict[int, list[Selected]] = {}
    for phase in phases:
        if not any((p.episodes["phase"] == phase).any() for p in participants):
            names = ", ".join(p.id for p in participants)
            raise ExportError(f"phase {phase}: no recorded episodes for {names}")
    for p in participants:
        for row in p.episodes.to_dict("records"):
            if row["phase"] in phases:
                chosen.setdefault(int(row["task"]), []).append((p, row))
    return dict(sorted(chosen.items()))


def diverged_episodes(participant: Participant) -> set[tuple[int, str, int]]:
    """(task, phase, episode) of the episodes the events name as diverged."""
    return {
        (int(e["task"]), str(e["phase"]), int(e["episode"]))
        for e in read_events(participant.folder)
        if e["event"] == "episode_diverged"
    }


def _json_value(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def read_episode(
    participant: Participant, row: dict[str, Any], dims: tuple[int, int], full_steps: int, diverged: bool
) -> RecordedEpisode:
    """One recorded episode as :class:`RecordedEpisode`; ``dims`` are the env's (observation, action)
    lengths. ``full_steps`` is the task's ticks per episode: an episode shorter than that, or one the
    events name (``diverged``), ended by divergence."""
    task, phase, episode = int(row["task"]), str(row["phase"]), int(row["episode"])
    steps = read_steps(participant.folder, task, phase, episode)
    where = f"{participant.id} task {task} {phase} episode {episode}"
    n = len(steps)
    if n == 0 or n != int(row["steps"]):
        raise ExportError(f"{where}: {EPISODES_FILE} says {row['steps']} ticks, its steps file holds {n}")
    width = Counter(v[0] for v in map(vector_field_of, steps.columns) if v is not None)
    for name, size in {"obs": dims[0], "action_ai": dims[1], "action_exec": dims[1]}.items():
        if width[name] != size:
            raise ExportError(f"{where}: {width[name]} {name} columns, the env's space has {size}")
    obs = steps[vector_columns("obs", dims[0])].to_numpy(np.float32)
    ended_by_divergence = diverged or n < full_steps
    last = np.arange(n) == n - 1
    infos: dict[str, Any] = {
        "action_ai": np.concatenate(
            [
                np.full((1, dims[1]), np.nan, np.float32),
                steps[vector_columns("action_ai", dims[1])].to_numpy(np.float32),
            ]
        )
    }
    for name in INFO_FIELDS[1:]:  # as lists: Minari's Arrow storage cannot read back 1-D info arrays
        infos[name] = [np.nan, *steps[name].to_numpy(np.float64).tolist()]
    metadata = {
        k: _json_value(row[k]) for k in ("participant", "session", "condition", "task", "phase", "episode")
    }
    metadata |= {k: _json_value(row[k]) for k in METADATA_COLUMNS}
    metadata |= {"diverged": bool(ended_by_divergence), "final_observation_repeated": True}
    return RecordedEpisode(
        observations=np.concatenate([obs, obs[-1:]]),
        actions=steps[vector_columns("action_exec", dims[1])].to_numpy(np.float32),
        rewards=steps["reward"].to_numpy(np.float64),
        terminations=last & ended_by_divergence,
        truncations=last & (not ended_by_divergence),
        infos=infos,
        metadata=metadata,
    )


def info_units() -> dict[str, str]:
    """``name: unit, description`` of each :data:`INFO_FIELDS` entry, from the data dictionary."""
    out = {}
    for name in INFO_FIELDS:
        doc = step_field_doc(f"{name}_0" if name == "action_ai" else name)
        text = doc.description.replace("element 0 of ", "") if name == "action_ai" else doc.description
        out[name] = f"{text} ({doc.unit})" if doc.unit and doc.unit != "1" else text
    return out
