"""What a resumed session restores besides the policy: the synthetic participant as it was after the last
completed episode (:class:`~coadapt_study.study.session.Session` mixes this in).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from coadapt_study.human.devices import HumanDevice
from coadapt_study.human.devices.base import restore_device
from coadapt_study.recording.readers import read_episodes
from coadapt_study.recording.records import (
    CHECKPOINT_PHASE,
    MANIFEST_FILE,
    MODELS_DIR,
    model_filename,
    state_filename,
)
from coadapt_study.recording.repair import torn_reason
from coadapt_study.study.block import load_state


class ResumedDevice:
    """The session's device, restored from its last completed episode's snapshot on ``--resume``."""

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
        """The state file of the most recent completed episode's whole checkpoint (any task), for
        restoring a synthetic participant: completed means its ``episodes.csv`` row exists, so the
        checkpoint of an episode a crash or a failed write cut short (an orphan, set aside when the
        recorder opens) is never used; torn ones are passed over (the block logs the fallback)."""
        models = self.folder / MODELS_DIR
        if not models.is_dir() or not (self.folder / MANIFEST_FILE).exists():
            return None

        eps = read_episodes(self.folder)
        human = eps[eps["phase"] == CHECKPOINT_PHASE]
        for task, episode in reversed(list(zip(human["task"], human["episode"], strict=True))):
            state = models / state_filename(int(task), int(episode))
            model = models / model_filename(int(task), int(episode))
            if state.is_file() and model.is_file() and torn_reason(model, state) is None:
                return state
        return None

    def _restore_device(self) -> HumanDevice | None:
        """The device saved with the most recent whole checkpoint, or None if there is none."""
        path = self._snapshot_path()
        if path is None:
            return None
        snap = (load_state(path) or {}).get("device")
        if snap is None:
            return None
        return restore_device(snap)  # restored closed (HumanDevice.__getstate__); the session opens it
