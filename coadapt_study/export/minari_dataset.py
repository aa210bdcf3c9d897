"""``coadapt export --format minari``: recorded training episodes as Minari datasets.

One dataset per task (the observation and action spaces differ between tasks), with the id
``coadapt/Task<T>/<phases>-v0`` (e.g. ``coadapt/Task1/human-v0``), written through Minari's public
``create_dataset_from_buffers`` into ``out`` as a Minari datasets root: with
``MINARI_DATASETS_PATH=out``, ``minari.load_dataset("coadapt/Task1/human-v0")`` opens it. Each dataset:

- the observation and action spaces of :class:`~coadapt_study.learning.env.CoAdaptEnv`;
- as actions the executed (AI + human) actions, with the AI's action and the human's force in ``infos``
  (:data:`~coadapt_study.export.episodes.INFO_FIELDS`);
- rewards, terminations and truncations;
- the participant, the condition and the episode's ``episodes.csv`` row in the episode metadata;
- an ``env_spec`` (:func:`~coadapt_study.learning.spec.recorded_env_spec`) holding the session's
  protocol, so that ``dataset.recover_environment()`` builds the env the data was recorded in.

Everything is written into a staging folder beside ``out`` and moved into place at the end: a failed
export leaves nothing behind, and an ``out`` that is not empty is refused before anything is read.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import time
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import minari
from minari.data_collector import EpisodeBuffer

from coadapt_study import __version__
from coadapt_study.errors import ExportError
from coadapt_study.export.episodes import (
    INFO_FIELDS,
    Participant,
    Selected,
    diverged_episodes,
    find_participants,
    info_units,
    read_episode,
    select,
)
from coadapt_study.learning.spec import protocol_from_dump, recorded_env_spec
from coadapt_study.recording.records import EPISODES_FILE

#: Minari's storage format for the exported datasets (Arrow IPC files; no HDF5 library needed).
DATA_FORMAT = "arrow"
#: The environment variable Minari reads its datasets root from.
DATASETS_PATH_VAR = "MINARI_DATASETS_PATH"
_ALGORITHM = "co-adaptive PPO trained with a human participant (coadapt-study)"


@dataclass(frozen=True, slots=True)
class ExportedDataset:
    """One written dataset."""

    dataset_id: str
    task: int
    episodes: int
    steps: int


@dataclass(frozen=True, slots=True)
class ExportResult:
    """What :func:`export_minari` wrote: the datasets, their size on disk and the time it took."""

    out: Path
    datasets: tuple[ExportedDataset, ...]
    bytes_on_disk: int
    seconds: float
    skipped: tuple[str, ...] = ()  # one message per participant left out (no episode of the phases)

    @property
    def episodes(self) -> int:
        """Episodes over every dataset."""
        return sum(d.episodes for d in self.datasets)


def dataset_id(task: int, phases: Sequence[str]) -> str:
    """``coadapt/Task1/human-v0`` for Task 1's human-phase episodes."""
    return f"coadapt/Task{task}/{'-'.join(phases)}-v0"


def _refuse_used_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise ExportError(f"--out {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        held = sorted(p.parent.parent.relative_to(out).as_posix() for p in out.rglob("data/metadata.json"))
        what = f"holds a Minari dataset ({held[0]})" if held else "is not empty"
        raise ExportError(f"--out {out}: {what}; give an empty or new folder")


@contextmanager
def _datasets_root(root: Path) -> Iterator[None]:
    """Point Minari's datasets root at ``root`` while writing: ``create_dataset_from_buffers`` reads it
    from the environment and takes no path."""
    before = os.environ.get(DATASETS_PATH_VAR)
    os.environ[DATASETS_PATH_VAR] = str(root)
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(DATASETS_PATH_VAR, None)
        else:
            os.environ[DATASETS_PATH_VAR] = before


def _description(task: int, phases: Sequence[str], participants: Sequence[str]) -> str:
    infos = "; ".join(f"{k}: {v}" for k, v in info_units().items())
    return (
        f"Task {task} of a human-robot co-adaptation study (coadapt-study {__version__}): the "
        f"{', '.join(phases)} episodes of {', '.join(participants)}. Actions are the executed (AI + human) "
        "actions, normalised to [-1, 1]; observations are what the policy saw. The recorder keeps the "
        "observation each action was chosen on, so each episode's final observation repeats its last "
        f"recorded one. infos (index t + 1 is tick t, index 0 the reset, NaN): {infos}. Episode metadata: "
        "participant, condition, session, task, phase, episode and its episodes.csv row."
    )


def _protocol_of(rows: Sequence[Selected], task: int) -> dict:
    """The protocol dump every participant of a dataset ran; ExportError when two differ."""
    first = rows[0][0]
    for p, _ in rows:
        if p.manifest.get("protocol") != first.manifest.get("protocol"):
            sha = p.manifest.get("protocol_sha256"), first.manifest.get("protocol_sha256")
            raise ExportError(
                f"task {task}: {p.id} ran another protocol than {first.id} (protocol_sha256 {sha[0]} vs "
                f"{sha[1]}); export them with separate --participants"
            )
    dump = first.manifest.get("protocol")
    if not isinstance(dump, dict):
        raise ExportError(f"{first.folder}/manifest.json: no protocol recorded")
    protocol_from_dump(dump, source=f"{first.folder}/manifest.json: protocol")  # valid, or a one-line error
    return dump


def _write_dataset(task: int, rows: Sequence[Selected], phases: Sequence[str]) -> ExportedDataset:
    env = gym.make(recorded_env_spec(task, _protocol_of(rows, task)))
    try:
        base = env.unwrapped
        dims = (base.observation_space.shape[0], base.action_space.shape[0])
        diverged: dict[str, set[tuple[int, str, int]]] = {}
        buffers, metadata = [], []
        for p, row in rows:
            if p.id not in diverged:
                diverged[p.id] = diverged_episodes(p)
            key = (task, str(row["phase"]), int(row["episode"]))
            ep = read_episode(p, row, dims, base.episode_steps, key in diverged[p.id])
            buffers.append(
                EpisodeBuffer(
                    id=len(buffers),
                    observations=ep.observations,
                    actions=ep.actions,
                    rewards=ep.rewards,
                    terminations=ep.terminations,
                    truncations=ep.truncations,
                    infos=ep.infos,
                )
            )
            metadata.append(ep.metadata)
        participants = list(dict.fromkeys(p.id for p, _ in rows))
        name = dataset_id(task, phases)
        with warnings.catch_warnings():
            warnings.filterwarnings(
                "ignore", message=r"`(author|author_email|code_permalink|eval_env)` is set to None"
            )
            dataset = minari.create_dataset_from_buffers(
                name,
                buffers,
                env=env,
                algorithm_name=_ALGORITHM,
                description=_description(task, phases, participants),
                requirements=[f"coadapt-study=={__version__}"],
                data_format=DATA_FORMAT,
            )
        dataset.storage.update_episode_metadata(metadata, range(len(metadata)))
        return ExportedDataset(name, task, len(buffers), sum(len(b) for b in buffers))
    finally:
        env.close()


def _size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def remove_stale_staging(out: Path) -> list[Path]:
    """Remove the staging folders (``.<name>.partial-*`` beside ``out``) an export killed mid-way left;
    returns them. Only for a caller that holds ``out``'s output lock (``coadapt export`` does): no other
    export of ``out`` can be writing one."""
    out = Path(os.path.abspath(out))
    stale = sorted(out.parent.glob(f".{out.name}.partial-*")) if out.parent.is_dir() else []
    for folder in stale:
        shutil.rmtree(folder, ignore_errors=True)
    return stale


def _refuse_out_in_data(data: Path, out: Path) -> None:
    if out.resolve().is_relative_to(Path(data).resolve()):
        raise ExportError(f"--out {out}: the output folder must not be inside the data folder {data}")


def _missing_ancestors(path: Path) -> list[Path]:
    """``path``'s missing ancestors, deepest first (the export creates them, and removes them on failure)."""
    missing = []
    for parent in path.parents:
        if parent.exists():
            break
        missing.append(parent)
    return missing


def export_minari(
    data: Path, out: Path, participants: Sequence[str] | None = None, phases: Sequence[str] = ("human",)
) -> ExportResult:
    """Export the recorded episodes of ``phases`` (of ``participants``, default all) under ``data`` as one
    Minari dataset per task into the datasets root ``out`` (new or empty). Nothing is left in ``out``, nor
    any parent folder the export created, when an error is raised; a participant without an episode of
    ``phases`` is named in :attr:`ExportResult.skipped`.

    ``out`` is made absolute first: Minari joins a relative datasets root onto its own paths.
    """
    t0 = time.perf_counter()
    out = Path(os.path.abspath(out))
    _refuse_used_out(out)
    _refuse_out_in_data(data, out)
    found: list[Participant] = find_participants(Path(data), participants)
    per_task = select(found, phases)
    chosen = {p.id for rows in per_task.values() for p, _ in rows}
    skipped = tuple(
        f"{p.id}: no {'/'.join(phases)} episodes in {p.folder / EPISODES_FILE}; not exported"
        for p in found
        if p.id not in chosen
    )
    created = _missing_ancestors(out)
    staging: Path | None = None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
        with _datasets_root(staging):
            written = tuple(_write_dataset(task, rows, phases) for task, rows in per_task.items())
        size = _size(staging)
        if out.is_dir():
            out.rmdir()  # empty (checked above): the staging folder takes its place
        staging.rename(out)
    except BaseException as exc:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        for folder in created:
            with contextlib.suppress(OSError):
                folder.rmdir()
        if isinstance(exc, OSError):
            raise ExportError(f"--out {out}: cannot write the datasets: {exc.strerror or exc}") from None
        raise
    return ExportResult(out, written, size, time.perf_counter() - t0, skipped)


__all__ = ["INFO_FIELDS", "ExportResult", "ExportedDataset", "dataset_id", "export_minari"]
