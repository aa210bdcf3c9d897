"""The checkpoints of a participant folder (``models/``), for :class:`~.recorder.ParticipantRecorder`:
written with their integrity records (:mod:`.integrity`), found again on resume.

A checkpoint is the SB3 model zip after a human episode and the random state beside it
(``.state.npz``, :mod:`.state_codec`); both are written before the episode's ``episodes.csv`` row, which
completes the episode (the recorder's resume rule).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import commit_file, temp_path_for
from coadapt_study.recording.integrity import TornCheckpointError, seal, verified_bytes, write_sealed
from coadapt_study.recording.records import CHECKPOINT_PHASE, MODELS_DIR, model_filename, state_filename
from coadapt_study.recording.state_codec import encode_state


@dataclass(frozen=True, slots=True)
class Checkpoint:
    """The latest usable checkpoint of a task: model after human episode ``episode``."""

    task: int
    episode: int
    model_path: Path
    state_path: Path | None  # None when no state was saved for that episode


class CheckpointFiles:
    """Saving and finding the checkpoints of the recorder's folder (mixed into the recorder)."""

    folder: Path
    _fallbacks: set[tuple[int, int]]
    _require_open: Callable[[], None]
    completed_episodes: Callable[[int, str], list[int]]
    event: Callable[..., None]

    def save_model(self, task: int, episode: int, write_fn: Callable[[Path], Any]) -> Path:
        """Save the checkpoint after human episode ``episode``: ``write_fn(tmp)`` writes it (e.g.
        ``model.save``) to a temporary ``.zip`` path, which is then fsync'd and renamed to
        ``models/task{T}_ep{NNN}.zip``, and its integrity record written (:mod:`.integrity`). Call before
        ``end_episode`` of that episode.
        """
        self._require_open()
        target = self.folder / MODELS_DIR / model_filename(task, episode)
        if target.exists():
            raise RecordingError(f"{target}: already exists; recorded data are never overwritten")
        tmp = temp_path_for(target)
        try:
            write_fn(tmp)
            if tmp.stat().st_size == 0:
                raise RecordingError(f"{target}: the model writer wrote nothing to {tmp.name}")
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        commit_file(tmp, target)
        seal(target)
        return target

    def save_state(
        self, task: int, episode: int, obj: Any, classes: Mapping[str, type] | None = None
    ) -> Path:
        """Write ``obj`` (random and learner state: plain values, tuples, dicts, bytes, NumPy arrays and
        generators, objects of ``classes``; see :mod:`.state_codec`) to
        ``models/task{T}_ep{NNN}.state.npz``, with its integrity record."""
        return self.save_state_file(state_filename(task, episode), obj, classes)

    def save_state_file(self, name: str, obj: Any, classes: Mapping[str, type] | None = None) -> Path:
        """Write the state ``obj`` to ``models/<name>`` (never over an existing file), with its record."""
        self._require_open()
        return write_sealed(self.folder / MODELS_DIR / name, encode_state(obj, classes))

    def last_checkpoint(self, task: int) -> Checkpoint | None:
        """The checkpoint of the latest completed human episode of ``task`` that is whole, or None.

        Every checkpoint is kept. A torn one (a file without its integrity record or shorter than it, see
        :mod:`.integrity`) is passed over for the one before it, and the fallback is logged as a
        ``checkpoint_fallback`` event (once per torn checkpoint and session). A file that does not match
        its record otherwise is refused: RecordingError naming it.
        """
        for episode in reversed(self.completed_episodes(task, CHECKPOINT_PHASE)):
            model = self.folder / MODELS_DIR / model_filename(task, episode)
            if not model.is_file():
                continue
            state_path = self.folder / MODELS_DIR / state_filename(task, episode)
            state = state_path if state_path.is_file() else None
            try:
                for path in (model, state) if state is not None else (model,):
                    verified_bytes(path)
            except TornCheckpointError as exc:
                reason = str(exc)
            else:
                return Checkpoint(task, episode, model, state)
            if (task, episode) not in self._fallbacks:
                self._fallbacks.add((task, episode))
                self.event("checkpoint_fallback", task=task, episode=episode, reason=reason)
        return None
