"""What a resumed session restores besides the policy: the synthetic participant exactly as it was when
the session's last committed step was recorded (:class:`~coadapt_study.study.session.run.Session` mixes
this in).

The rule that makes a resumed session record what the uninterrupted one would have, at any interruption:
the device's whole state is saved before every record that commits a step in which the device changes,
and a resume restores the state of the latest committed step.

- Consent changes nothing in the device.
- A questionnaire changes nothing either: the synthetic participant's answers to it are a function of its
  experience and of (seed, questionnaire id) alone
  (:func:`~coadapt_study.human.synthetic.participant.answer_stream`), so a questionnaire resumed in the
  middle is answered again from the same state and its remaining items get the answers they would have had.
- The training page changes it (it feels the rumble demonstration) and is not shown again once its
  ``training_done`` event is recorded: its state is saved just before that event
  (``models/device_training.state.npz``).
- A human episode changes it: its state is saved in the episode's checkpoint state, before the
  ``episodes.csv`` row that completes the episode.

So the device comes back from the latest completed episode's checkpoint; with none, from the training
page's state once training is recorded; with neither, it is the new device of the spec (nothing it did
has been committed). Every file is checked against its integrity record and read without pickle.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from coadapt_study.human.devices import HumanDevice
from coadapt_study.human.devices.base import restore_device
from coadapt_study.recording.integrity import (
    TornCheckpointError,
    record_path,
    refuse_pickled_states,
    verified_bytes,
)
from coadapt_study.recording.readers import read_episodes, read_events
from coadapt_study.recording.recorder import ParticipantRecorder
from coadapt_study.recording.records import (
    CHECKPOINT_PHASE,
    DEVICE_TRAINING_STATE,
    MANIFEST_FILE,
    MODELS_DIR,
    model_filename,
    state_filename,
)
from coadapt_study.recording.repair import set_aside, utc_stamp
from coadapt_study.study.block import load_state, state_classes
from coadapt_study.study.session.steps import TRAINING_EVENT


class ResumedDevice:
    """The session's device, restored on ``--resume`` from the state of the last committed step."""

    opts: Any  # SessionOptions
    device: HumanDevice
    folder: Path

    def _make_device(self) -> HumanDevice:
        """The session's device; on ``--resume``, a device that snapshots comes back as last saved."""
        if self.device.snapshots and self.opts.resume:
            restored = self._restore_device()
            if restored is not None:
                return restored
        return self.device

    def _snapshot_path(self) -> Path | None:
        """The state file of the most recent completed episode's whole checkpoint (any task) that holds
        the device: completed means its ``episodes.csv`` row exists, so the checkpoint of an episode a
        crash cut short (an orphan, set aside when the recorder opens) is never used; torn ones are passed
        over (the block logs the fallback); one that does not match its record is refused."""
        models = self.folder / MODELS_DIR
        if not models.is_dir() or not (self.folder / MANIFEST_FILE).exists():
            return None
        eps = read_episodes(self.folder)
        human = eps[eps["phase"] == CHECKPOINT_PHASE]
        for task, episode in reversed(list(zip(human["task"], human["episode"], strict=True))):
            state = models / state_filename(int(task), int(episode))
            model = models / model_filename(int(task), int(episode))
            if not (state.is_file() and model.is_file()):
                continue
            try:
                verified_bytes(model)
                verified_bytes(state)
            except TornCheckpointError:
                continue
            return state
        return None

    def _restore_device(self) -> HumanDevice | None:
        """The device as of the last committed step (module docstring), or None for a new one."""
        refuse_pickled_states(self.folder / MODELS_DIR)
        path = self._snapshot_path()
        if path is not None:
            snap = (load_state(path) or {}).get("device")
        elif self._training_recorded():
            path = self.folder / MODELS_DIR / DEVICE_TRAINING_STATE
            snap = _device_blob(path)
        else:
            return None
        if snap is None:
            return None
        return restore_device(snap)  # restored closed; the session opens it

    def _training_recorded(self) -> bool:
        return (self.folder / MANIFEST_FILE).exists() and any(
            e.get("event") == TRAINING_EVENT for e in read_events(self.folder)
        )

    def _save_training_state(self, rec: ParticipantRecorder, device: HumanDevice) -> None:
        """Save the device's state after the training page, before ``training_done`` commits it; one left
        by a session that stopped before that event is set aside (renamed, never deleted)."""
        if not device.snapshots:
            return
        target = rec.folder / MODELS_DIR / DEVICE_TRAINING_STATE
        stamp = utc_stamp()
        for old in (target, record_path(target)):
            if old.exists():
                set_aside(old, stamp)
        rec.save_state_file(DEVICE_TRAINING_STATE, {"device": device.snapshot()}, state_classes())


def _device_blob(path: Path) -> object | None:
    """The device snapshot in the training page's state file (checked against its record); None when the
    file is missing (a folder recorded before this state was kept: the new device of the spec)."""
    if not path.is_file():
        return None
    state = load_state(path)
    return state.get("device") if state is not None else None
