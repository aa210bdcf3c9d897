"""``coadapt retrain``: continue a participant's final human-trained policy autonomously.

The run uses the baseline's PPO hyper-parameters and test schedule (:func:`run_autonomous`) and is
written to ``<data>/<ID>/retrain/task{T}/s{seed}/`` (a run folder: learning curve, summary, final test
trace, model). The human-phase files are only read: the checkpoint is loaded, nothing is rewritten.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from coadapt_study.errors import ParticipantError
from coadapt_study.ppo.baseline import RunSummary, run_autonomous
from coadapt_study.ppo.tensorboard import training_logger
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.recording.readers import read_episodes
from coadapt_study.recording.recorder import participant_folder
from coadapt_study.recording.records import MODELS_DIR, Phase, model_filename

RETRAIN_DIR = "retrain"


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
    protocol_path: Path | None = None,
    on_episode: Callable[[int, dict[str, Any]], None] | None = None,
    tensorboard: Path | None = None,
) -> RunSummary:
    """Load the participant's last human-phase checkpoint of ``task`` and train it ``episodes`` more;
    PPO's statistics also to ``tensorboard/<ID>-T{task}-retrain-s{seed}/`` when given."""
    protocol = load_protocol(protocol_path)
    folder = participant_folder(data, participant)
    if not folder.is_dir():
        raise ParticipantError(f"participant {participant}: no data folder {folder}")
    eps = read_episodes(folder)
    human = eps[(eps["task"] == task) & (eps["phase"] == Phase.HUMAN)]
    if human.empty:
        raise ParticipantError(
            f"participant {participant}: no human-phase episodes of task {task} in {folder}"
        )
    last = int(human["episode"].max())
    model = folder / MODELS_DIR / model_filename(task, last)
    if not model.is_file():
        raise ParticipantError(f"participant {participant}: checkpoint {model} is missing")
    log = (
        None
        if tensorboard is None
        else training_logger(tensorboard, f"{participant}-T{task}-retrain-s{seed}")
    )
    trainer = EpisodeTrainer(protocol, task, seed, model_path=model, log=log)
    return run_autonomous(
        trainer,
        episodes,
        retrain_folder(data, participant, task, seed),
        kind="retrain",
        prior_episodes=len(human),
        on_episode=on_episode,
    )
