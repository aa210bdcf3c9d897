"""``coadapt retrain``: continue a participant's final human-trained policy autonomously.

The run uses the baseline's PPO hyper-parameters and test schedule (:func:`run_autonomous`) and is
written to ``<data>/<ID>/retrain/task{T}/s{seed}/`` (a run folder: learning curve, summary, final test
trace, model). The human-phase files are only read: the checkpoint is loaded, nothing is rewritten.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

from coadapt_study.errors import ParticipantError, RecordingError
from coadapt_study.ppo.baseline import RunSummary, run_autonomous
from coadapt_study.ppo.tensorboard import training_logger
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.schema import Protocol
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.integrity import TornCheckpointError, refuse_pickled_states, verified_bytes
from coadapt_study.recording.readers import read_episodes
from coadapt_study.recording.recorder import participant_folder
from coadapt_study.recording.records import MODELS_DIR, Phase, model_filename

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
) -> RunSummary:
    """Load the participant's last loadable human-phase checkpoint of ``task`` and train it ``episodes``
    more; PPO's statistics also to ``tensorboard/<ID>-T{task}-retrain-s{seed}/`` when given.

    A torn checkpoint (its write cut short: no integrity record, or shorter than it; see
    :mod:`~coadapt_study.recording.integrity`) or one PPO cannot load is passed over for the one before
    it, with a warning line naming each file passed over (to ``warn``; by default a ``logging``
    warning); the run's ``prior_episodes`` are the human episodes the loaded model was trained on.
    ParticipantError naming the models folder when no checkpoint loads; RecordingError naming the file
    when a checkpoint does not match its integrity record or holds pickled code; a models folder of the
    pickle format is refused (nothing is unpickled).
    """
    proto = (protocol or ProtocolSource.of(None)).load()
    folder = participant_folder(data, participant)
    if not folder.is_dir():
        raise ParticipantError(f"participant {participant}: no data folder {folder}")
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
    return run_autonomous(
        trainer,
        episodes,
        retrain_folder(data, participant, task, seed),
        kind="retrain",
        prior_episodes=episode,
        on_episode=on_episode,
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
