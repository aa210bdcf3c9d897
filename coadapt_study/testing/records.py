"""Records with every column filled, for tests of what writes and reads recorded files: a steps row
(:func:`filled_step`) and an ``episodes.csv`` row (:func:`filled_episode_row`) that the recorder accepts.

The values are placeholders, not a simulation's: every number a constant unless given, the times a
fixed minute. Columns come from the column contract, so a column added there (a reward term, say) is
filled here too.
"""

from __future__ import annotations

from typing import Any

from coadapt_study.recording.records import EPISODE_COLUMNS, STEP_COLUMNS, StepRecord

#: The agent tick of :func:`filled_step`'s ``t_s``, s (the shipped protocol's 50 Hz).
TICK_S = 0.02


def filled_step(
    participant: str, session: int, task: int, phase: str, episode: int, step: int, **values: Any
) -> StepRecord:
    """The StepRecord of agent tick ``step``: every scalar column 0.5, ``t_s`` the tick's end, in contact
    on even ticks, empty learning vectors; ``values`` override any field (vectors included)."""
    fields: dict[str, Any] = dict.fromkeys(STEP_COLUMNS, 0.5)
    fields.update(participant=participant, session=session, task=task, phase=phase, episode=episode)
    fields.update(step=step, t_s=step * TICK_S, contact=step % 2 == 0)
    return StepRecord(**(fields | values))


def filled_episode_row(
    participant: str,
    session: int,
    condition: str,
    task: int,
    phase: str,
    episode: int,
    steps: int,
    **values: Any,
) -> dict[str, Any]:
    """An ``episodes.csv`` row (``{column: value}``, what ``ParticipantRecorder.end_episode`` takes) of an
    episode of ``steps`` ticks: every number 1.25, not a success, not ended early, a 20 s episode on
    2025-01-01; ``values`` override any column."""
    row: dict[str, Any] = dict.fromkeys(EPISODE_COLUMNS, 1.25)
    row.update(participant=participant, session=session, condition=condition, task=task, phase=phase)
    row.update(episode=episode, steps=steps, success=False, ended_early=False)
    row.update(started_at="2025-01-01T10:00:00.000+00:00", ended_at="2025-01-01T10:00:20.000+00:00")
    return row | values
