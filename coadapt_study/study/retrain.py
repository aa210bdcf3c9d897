"""``coadapt retrain``: continue a participant's final human-trained policy autonomously.

The run uses the baseline's PPO hyper-parameters and test schedule (:func:`run_autonomous`) and is
written to ``<data>/<ID>/retrain/task{T}/s{seed}/`` (a run folder: learning curve, summary, final test
trace, model, and a ``manifest.json`` saying which protocol it ran and which checkpoint it started from).
The human-phase files are only read: the checkpoint is loaded, nothing is rewritten.

A retrain continues the participant's policy in the environment the participant trained in, so it runs
the protocol the participant was recorded with: a ``--protocol`` or ``--set`` whose SHA-256 differs from
``manifest.protocol_sha256`` is refused, naming the fields that differ, unless ``other_protocol`` says
the change is on purpose (and the run's manifest records both hashes).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

from coadapt_study import __version__
from coadapt_study.errors import ParticipantError, RecordingError
from coadapt_study.ppo.baseline import RunSummary, run_autonomous
from coadapt_study.ppo.tensorboard import training_logger
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.atomic import atomic_write_text
from coadapt_study.recording.integrity import TornCheckpointError, refuse_pickled_states, verified_bytes
from coadapt_study.recording.readers import read_episodes, read_manifest
from coadapt_study.recording.recorder import participant_folder, utc_now_iso
from coadapt_study.recording.records import MANIFEST_FILE, MODELS_DIR, Phase, model_filename
from coadapt_study.study.session.checks import changed_fields

RETRAIN_DIR = "retrain"
_log = logging.getLogger(__name__)


def retrain_folder(data: Path, participant: str, task: int, seed: int) -> Path:
    """Where the retrain run of (participant, task, seed) is written."""
    return participant_folder(data, participant) / RETRAIN_DIR / f"task{task}" / f"s{seed}"


def retrain_participant(
    participant: str,
    task: int,
    episodes: int,
    *,
    seed: int = 0,
    data: Path = Path("participants"),
    protocol: ProtocolSource | None = None,
    on_episode: Callable[[int, dict[str, Any]], None] | None = None,
    tensorboard: Path | None = None,
    warn: Callable[[str], None] | None = None,
    other_protocol: bool = False,
) -> RunSummary:
    """Load the participant's last loadable human-phase checkpoint of ``task`` and train it ``episodes``
    more; PPO's statistics also to ``tensorboard/<ID>-T{task}-retrain-s{seed}/`` when given.

    A torn checkpoint (its write cut short: no integrity record, or shorter than it; see
    :mod:`~coadapt_study.recording.integrity`) or one PPO cannot load is passed over for the one before
    it, with a warning line naming each file passed over (to ``warn``; by default a ``logging``
    warning); the run's ``prior_episodes`` are the human episodes the loaded model was trained on.
    ParticipantError naming the models folder when no checkpoint loads; RecordingError naming the file
    when a checkpoint does not match its integrity record or holds pickled code; a models folder of the
    pickle format is refused (nothing is unpickled). ParticipantError naming the protocol when it is not
    the recorded one and ``other_protocol`` is False.
    """
    source = protocol or ProtocolSource.of(None)
    proto = source.load()
    folder = participant_folder(data, participant)
    if not folder.is_dir():
        raise ParticipantError(f"participant {participant}: no data folder {folder}")
    recorded = read_manifest(folder)
    _check_recorded_protocol(source, proto, recorded, participant, other_protocol)
    eps = read_episodes(folder)
    human = eps[(eps["task"] == task) & (eps["phase"] == Phase.HUMAN)]
    if human.empty:
        raise ParticipantError(
            f"participant {participant}: no human-phase episodes of task {task} in {folder}"
        )
    log = (
        None
        if tensorboard is None
        else training_logger(tensorboard, f"{participant}-T{task}-retrain-s{seed}")
    )
    episodes_done = sorted(set(human["episode"]))
    trainer, episode = _last_loadable(proto, task, seed, folder, episodes_done, log, warn or _log.warning)
    out = retrain_folder(data, participant, task, seed)
    started = utc_now_iso()
    summary = run_autonomous(
        trainer,
        episodes,
        out,
        kind="retrain",
        prior_episodes=episode,
        on_episode=on_episode,
    )
    manifest = {
        "kind": "retrain",
        "participant": participant,
        "task": task,
        "seed": seed,
        "episodes": episodes,
        "checkpoint": model_filename(task, episode),
        "prior_episodes": episode,
        "protocol_file": str(source.path),
        "protocol_overrides": source.override_texts,
        "protocol_sha256": source.sha256(),
        "recorded_protocol_sha256": recorded.get("protocol_sha256"),
        "other_protocol": other_protocol,
        "package_version": __version__,
        "started_at": started,
        "ended_at": utc_now_iso(),
    }
    atomic_write_text(out / MANIFEST_FILE, json.dumps(manifest, indent=2) + "\n")
    return summary


def _check_recorded_protocol(
    source: ProtocolSource, proto: Protocol, recorded: dict[str, Any], participant: str, other: bool
) -> None:
    """ParticipantError unless ``source`` is the protocol (file and overrides, by content) the participant
    was recorded with, or ``other`` says a different one is meant."""
    before, now = recorded.get("protocol_sha256"), source.sha256()
    if other or before is None or before == now:
        return
    changed = changed_fields(recorded.get("protocol"), proto.model_dump(mode="json"))
    what = (
        f"changed: {', '.join(changed[:3])}{' ...' if len(changed) > 3 else ''}"
        if changed
        else ("the same values; only comments or formatting differ")
    )
    raise ParticipantError(
        f"{source.describe()}: not the protocol {participant} was recorded with (sha256 {str(before)[:12]}, "
        f"now {now[:12]}; {what}); retrain with the recorded protocol and --set, or give --other-protocol "
        "to retrain under this one on purpose"
    )


def _last_loadable(
    protocol: Protocol,
    task: int,
    seed: int,
    folder: Path,
    episodes: list[int],
    log: Any,
    warn: Callable[[str], None],
) -> tuple[EpisodeTrainer, int]:
    """A trainer on the latest checkpoint of ``task`` that is whole and loads, and its episode."""
    models = folder / MODELS_DIR
    refuse_pickled_states(models)
    reasons: list[str] = []
    for episode in reversed(episodes):
        model = models / model_filename(task, int(episode))
        if not model.is_file():
            reasons.append(f"{model.name} missing")
            continue
        try:
            verified_bytes(model)  # a file that is not the one the study wrote: RecordingError, no fallback
            trainer = EpisodeTrainer(protocol, task, seed, model_path=model, log=log)
        except TornCheckpointError as exc:
            reasons.append(str(exc))
        except RecordingError:
            raise
        except Exception as exc:  # SB3 raises assertion, key and value errors on a checkpoint it cannot read
            reasons.append(f"{model.name}: cannot be loaded ({type(exc).__name__})")
        else:
            for reason in reasons:  # said only when a fallback happens; else the error names them
                warn(f"warning: {models}/{reason}; retraining from {model.name} instead")
            return trainer, int(episode)
    shown = "; ".join(reasons[:2]) + (" ..." if len(reasons) > 2 else "")
    raise ParticipantError(f"{models}: no loadable checkpoint of task {task} ({shown})")
