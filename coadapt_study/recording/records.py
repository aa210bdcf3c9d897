"""The column contract of recorded data: what every file under ``participants/<ID>/`` holds.

This module is the one home of the recording format: the file names (built *and* parsed here), the
episode phases (:class:`Phase`), the columns, their types, units and meanings (:class:`StepRecord`,
:class:`EpisodeRecord` and the :class:`~coadapt_study.recording.columns.Column` tables of the other
files), the keys a manifest must hold (:data:`MANIFEST_REQUIRED_KEYS`) and the reader of committed lines
(:func:`committed_text`). The recorder writes exactly these, the analysis reads exactly these, the env's
``info`` carries the tick fields under these names (:data:`TICK_FIELDS`), and the tests check files
against them. Each column's unit and description are written once, as field metadata (the reward terms'
columns come from the table of :mod:`coadapt_study.reward_terms`); the data dictionary
(:mod:`.dictionary`) is derived from them, and so are the Parquet field metadata, the data packages and
the docs' data reference.

Units and signs (see :mod:`coadapt_study`): world frame, +z up; ``f_ai_n``, ``f_human_n`` and
``f_press_n`` are press magnitudes in N along -z (>= 0 for the human); ``f_meas_n`` and ``f_ref_n``
are the surface's normal force on the tool in N; ``force_error_n = f_ref_n - f_meas_n``. Stiffness
values are the controller's ``K_p`` diagonal in 1/s^2 (the paper calls them N/m; in eq. 2 they are
scaled by the operational-space inertia Lambda, so the physical stiffness is ``Lambda_zz * K_p``).
"""

from __future__ import annotations

import re
from dataclasses import astuple, dataclass, fields
from enum import StrEnum
from pathlib import Path
from typing import Any

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import read_regular_bytes
from coadapt_study.recording.columns import Column, column, table, with_reward_terms
from coadapt_study.reward_terms import REWARD_TERMS as TERM_TABLE
from coadapt_study.reward_terms import TERM_NAMES

#: Files of one participant folder (relative to ``participants/<ID>/``).
MANIFEST_FILE = "manifest.json"
EPISODES_FILE = "episodes.csv"
QUESTIONNAIRES_FILE = "questionnaires.csv"
EVENTS_FILE = "events.jsonl"
#: A web session's input latency, one row per agent tick of a human episode (``coadapt serve``):
#: times in ms on the server's clock; the page's send time is converted with the clock offset.
WEB_TICKS_FILE = "web_ticks.csv"
WEB_TICK_COLUMNS: tuple[str, ...] = (
    "session",
    "task",
    "episode",
    "applied_step",
    "seq",
    "client_send_ms",
    "server_recv_ms",
    "read_ms",
    "rtt_ms",
)
STEPS_DIR = "steps"  # steps/task{T}_{phase}_ep{NNN}.parquet
MODELS_DIR = "models"  # models/task{T}_ep{NNN}.zip, .state.npz (random state), each with its .sha256 record
REGISTRY_FILE = "participants.csv"  # at the data root, not in a participant folder


class Phase(StrEnum):
    """The phase of an episode (``StepRecord.phase``, ``episodes.csv``'s ``phase``), meanings in
    :data:`PHASE_MEANINGS`."""

    HUMAN = "human"
    TEST = "test"
    AUTONOMOUS = "autonomous"
    PROBE = "probe"


#: What each phase's episodes are.
PHASE_MEANINGS: dict[Phase, str] = {
    Phase.HUMAN: "co-adaptive training with the participant",
    Phase.TEST: "the scored autonomous test episode after a block",
    Phase.AUTONOMOUS: "PPO alone: a baseline or a retrain",
    Phase.PROBE: "in silico only: an autonomous test after a human episode, not trained on",
}

#: The phase whose episodes leave a checkpoint (``models/task{T}_ep{NNN}.zip``).
CHECKPOINT_PHASE = Phase.HUMAN

_STEPS_NAME = re.compile(r"^task(\d+)_([a-z]+)_ep(\d+)\.parquet$")
_STATE_NAME = re.compile(r"^task(\d+)_ep(\d+)\.state\.npz$")
_CHECKPOINT_FILE = re.compile(r"^task(\d+)_ep(\d+)\.(?:zip|state\.npz)(?:\.sha256)?$")
#: Glob of the state files in ``models/`` (see :func:`state_filename`).
STATE_GLOB = "task*_ep*.state.npz"
#: Glob of the state files of the pickle format, which is no longer read (a pickle can run code).
PICKLED_STATE_GLOB = "*.state.pkl"
#: The suffix of a checkpoint file's integrity record (its SHA-256 and size, :mod:`.integrity`).
RECORD_SUFFIX = ".sha256"
#: The synthetic participant's state after the training page (``models/device_training.state.npz``):
#: the device changes there (it feels the rumble demonstration) and the page is not shown again on resume.
DEVICE_TRAINING_STATE = "device_training.state.npz"


def steps_filename(task: int, phase: str, episode: int) -> str:
    """Name of the per-episode agent-tick file, e.g. ``task1_human_ep003.parquet``."""
    return f"task{task}_{phase}_ep{episode:03d}.parquet"


def parse_steps_filename(name: str) -> tuple[int, str, int] | None:
    """(task, phase, episode) of a :func:`steps_filename` name; None for any other name."""
    m = _STEPS_NAME.match(name)
    return (int(m[1]), m[2], int(m[3])) if m else None


def model_filename(task: int, episode: int) -> str:
    """Checkpoint after a human episode, e.g. ``task1_ep003.zip``."""
    return f"task{task}_ep{episode:03d}.zip"


def state_filename(task: int, episode: int) -> str:
    """The random and learner state beside a checkpoint (JSON and arrays in an ``.npz``, read without
    pickle: :mod:`.state_codec`), e.g. ``task1_ep003.state.npz``."""
    return f"task{task}_ep{episode:03d}.state.npz"


def record_filename(name: str) -> str:
    """The integrity record of the checkpoint file ``name``, e.g. ``task1_ep003.zip.sha256``."""
    return name + RECORD_SUFFIX


def parse_model_filename(name: str) -> tuple[int, int] | None:
    """(task, episode) of a :func:`model_filename` or :func:`state_filename` name, or of either's
    :func:`record_filename`; None otherwise."""
    m = _CHECKPOINT_FILE.match(name)
    return (int(m[1]), int(m[2])) if m else None


def model_of_state(state: Path) -> Path | None:
    """The checkpoint zip beside a state file (``task1_ep003.state.npz`` -> ``task1_ep003.zip``); None
    when ``state`` is not named like a state file."""
    m = _STATE_NAME.match(state.name)
    return state.with_name(model_filename(int(m[1]), int(m[2]))) if m else None


# --- each column's unit and meaning, once, as dataclass field metadata (recording/columns.py) ----------


def _phases_text() -> str:
    return "; ".join(f"{phase.value} ({meaning})" for phase, meaning in PHASE_MEANINGS.items())


#: (unit, description) of the columns that stamp whose episode a row belongs to.
_STAMPS: dict[str, tuple[str, str]] = {
    "participant": ("", "participant id (e.g. P07)"),
    "session": ("", "session number, 1-based"),
    "condition": ("", "feedback condition id (protocol study.conditions)"),
    "task": ("", "task number (1: constant force, 2: varying force, 3: planar path)"),
    "phase": ("", f"episode phase: {_phases_text()}"),
    "episode": ("", "episode number, 1-based within (task, phase)"),
}


def _stamp(name: str) -> Any:
    return column(*_STAMPS[name])


@dataclass(slots=True)
@with_reward_terms(after="reward")
class StepRecord:
    """One agent tick (default 50 Hz). Every row is stamped with participant, task, phase and episode.

    Each field's unit and description are its metadata (:func:`column`); the data dictionary, the
    Parquet field metadata, the data package and the documentation's data reference are built from them.
    One float field per reward term (:data:`REWARD_TERMS`, from the table of
    :mod:`coadapt_study.reward_terms`) follows ``reward``: the term's weighted value at this tick.
    """

    participant: str = _stamp("participant")
    session: int = _stamp("session")
    task: int = _stamp("task")
    phase: str = _stamp("phase")
    episode: int = _stamp("episode")
    step: int = column("", "agent tick within the episode, 0-based")
    t_s: float = column("s", "simulated time since the episode start, at the end of the tick")
    f_ai_n: float = column("N", "AI press force along -z (>= 0 presses down)")
    f_human_n: float = column("N", "human press force entering the controller this tick (unit delay applied)")
    f_press_n: float = column(
        "N", "total z press entering the controller: f_ai_n + f_human_n, clipped, after the command lag"
    )
    f_cmd_z_n: float = column(
        "N", "z component of the full commanded Cartesian force F_tsk + F_AI + F_human (+z up)"
    )
    f_meas_n: float = column("N", "measured contact normal force on the tool")
    f_ref_n: float = column("N", "reference contact force")
    force_error_n: float = column("N", "force error f_ref_n - f_meas_n")
    stiffness_z: float = column("1/s^2", "applied controller stiffness K_p,z (the agent's, after the lag)")
    stiffness_x: float = column("1/s^2", "controller stiffness K_p,x (agent-chosen in Task 3, else fixed)")
    stiffness_y: float = column("1/s^2", "controller stiffness K_p,y")
    f_ai_x_n: float = column("N", "AI force along x (Task 3; 0 otherwise)")
    f_ai_y_n: float = column("N", "AI force along y (Task 3; 0 otherwise)")
    rumble: float = column("1", "vibrotactile intensity sent to the pad, 0..1 (0 in a condition without)")
    dominance_running: float = column("1", "windowed dominance score C (eq. 14), 0 human .. 1 robot")
    reward: float = column("1", "total reward of this tick")
    tool_x_m: float = column("m", "tool tip x position, world frame")
    tool_y_m: float = column("m", "tool tip y position, world frame")
    tool_z_m: float = column("m", "tool tip z position, world frame (+z up)")
    contact: bool = column("", "the tool tip touches the surface")
    # The learning vectors, each written as numbered columns <name>_0 .. <name>_{k-1} (VECTOR_FIELDS);
    # {i} in a description is the element index, {j} the 1-based joint number.
    obs: tuple = column(
        "1",
        "element {i} of the agent's (normalised, clipped) observation the action was chosen on "
        "(start of the tick)",
        default=(),
    )
    action_ai: tuple = column(
        "1",
        "element {i} of the policy's action, normalised: raw sample in training (clipped to +-1 "
        "before use), the deterministic action in test episodes",
        default=(),
    )
    action_exec: tuple = column(
        "1", "element {i} of the executed (AI + human, clipped) action, normalised to [-1, 1]", default=()
    )
    q: tuple = column("rad", "position of joint {j} (panda_joint{j}) at the end of the tick", default=())
    qd: tuple = column("rad/s", "velocity of joint {j} (panda_joint{j}) at the end of the tick", default=())

    @classmethod
    def columns(cls) -> list[str]:
        """Scalar column names in file order (the vector fields follow, see :func:`step_columns`)."""
        return [f.name for f in fields(cls) if f.name not in VECTOR_FIELDS]

    def as_tuple(self) -> tuple:
        """Values in field order (scalars, then the vectors)."""
        return astuple(self)


#: Vector fields of StepRecord, each expanded into numbered columns ``<name>_<i>`` after the scalars.
VECTOR_FIELDS: tuple[str, ...] = ("obs", "action_ai", "action_exec", "q", "qd")

#: The scalar columns every steps file starts with, in this order.
STEP_COLUMNS: list[str] = StepRecord.columns()

#: Fields that stamp a tick with whose and which episode it is (set by the recorder's caller).
STAMP_FIELDS: tuple[str, ...] = ("participant", "session", "task", "phase", "episode")

#: The per-tick fields of a StepRecord: the env's ``info`` carries each under this name (the human
#: channel adds ``rumble`` and ``dominance_running``), so an episode trace copies them without renaming.
TICK_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(StepRecord) if f.name not in STAMP_FIELDS)

#: Values of the channel's tick fields when no human channel ran (no rumble; the robot alone, C = 1).
CHANNEL_DEFAULTS: dict[str, float] = {"rumble": 0.0, "dominance_running": 1.0}

_VECTOR_COLUMN = re.compile(r"^(obs|action_ai|action_exec|q|qd)_(\d+)$")


def vector_columns(name: str, size: int) -> list[str]:
    """``obs_0 .. obs_{size-1}`` for the vector field ``name``."""
    if name not in VECTOR_FIELDS:
        raise ValueError(f"{name!r} is not a vector field of StepRecord ({VECTOR_FIELDS})")
    return [f"{name}_{i}" for i in range(size)]


def step_columns(sizes: dict[str, int] | None = None) -> list[str]:
    """Every column of a steps file: STEP_COLUMNS, then each vector field's numbered columns."""
    sizes = sizes or {}
    return [*STEP_COLUMNS, *(c for name in VECTOR_FIELDS for c in vector_columns(name, sizes.get(name, 0)))]


def vector_field_of(column: str) -> tuple[str, int] | None:
    """(field, index) of a numbered learning column such as ``obs_12``; None for any other column."""
    m = _VECTOR_COLUMN.match(column)
    return (m[1], int(m[2])) if m else None


#: Reward-term columns shared by the steps, episode and run files: the names of the reward-term table's
#: rows (:mod:`coadapt_study.reward_terms`), in its order.
REWARD_TERMS: tuple[str, ...] = TERM_NAMES


@dataclass(frozen=True, slots=True)
@with_reward_terms(after="episode_return", suffix=", summed over the episode")
class EpisodeRecord:
    """One row of ``episodes.csv``: a finished episode. Field order is the file's column order; the
    field ``episode_return`` is the column ``return`` (a Python keyword), see :meth:`row`. Units and
    descriptions are field metadata, as in :class:`StepRecord`. One float field per reward term
    (:data:`REWARD_TERMS`) follows ``episode_return``: the term summed over the episode."""

    participant: str = _stamp("participant")
    session: int = _stamp("session")
    condition: str = _stamp("condition")
    task: int = _stamp("task")
    phase: str = _stamp("phase")
    episode: int = _stamp("episode")
    steps: int = column("", "agent ticks in the episode")
    episode_return: float = column("1", "sum of the tick rewards", column="return")
    dominance: float = column(
        "1", "dominance score C (eq. 14) over the episode's F_AI and F_human signals (RMS); 1.0 without human"
    )
    force_mae_n: float = column("N", "mean |f_ref - f_meas| over the episode")
    force_mae_ratio: float = column("1", "force_mae_n / mean reference force")
    success: bool = column(
        "", "force_mae_ratio <= the protocol's success threshold (meaningful for test episodes)"
    )
    stiffness_z_mean: float = column("1/s^2", "mean K_p,z over the episode")
    f_ai_mean_n: float = column("N", "mean AI z press over the episode")
    f_human_mean_n: float = column("N", "mean human z press over the episode")
    duration_s: float = column("s", "wall-clock duration of the episode")
    ended_early: bool = column("", "the participant ended the task after this episode")
    started_at: str = column("", "episode start, ISO-8601 UTC")
    ended_at: str = column("", "episode end, ISO-8601 UTC")

    @staticmethod
    def column_of(name: str) -> str:
        """The ``episodes.csv`` column of field ``name``."""
        return _EPISODE_FIELD_COLUMN.get(name, name)

    def row(self) -> dict[str, Any]:
        """The row as ``{column: value}`` in file order (what ``ParticipantRecorder.end_episode`` takes)."""
        return {self.column_of(f.name): getattr(self, f.name) for f in fields(self)}


_EPISODE_FIELD_COLUMN = {
    f.name: f.metadata["column"] for f in fields(EpisodeRecord) if "column" in f.metadata
}
_PANDAS_DTYPES = {"str": "str", "int": "int64", "float": "float64", "bool": "bool"}

#: One row per finished episode in ``episodes.csv``: the columns of EpisodeRecord, in order.
EPISODE_COLUMNS: list[str] = [EpisodeRecord.column_of(f.name) for f in fields(EpisodeRecord)]

#: pandas dtypes of the ``episodes.csv`` columns (from EpisodeRecord's annotations).
EPISODE_DTYPES: dict[str, str] = {
    EpisodeRecord.column_of(f.name): _PANDAS_DTYPES[str(f.type)] for f in fields(EpisodeRecord)
}

#: Registry statuses (``participants.csv``'s ``status``) and what each means.
REGISTRY_STATUSES: dict[str, str] = {
    "assigned": "registered and given a condition, no session started",
    "in_progress": "a session is running, or a partial session can be resumed",
    "interrupted": "a session stopped before it finished",
    "completed": "every block of the protocol was run",
    "withdrawn": "withdrew; does not count against the condition's cap",
}


def _stamp_column(name: str, kind: str) -> tuple[str, str, str, str]:
    return (name, kind, *_STAMPS[name])


#: ``questionnaires.csv``, long format: one row per answered item.
QUESTIONNAIRE_FIELDS: tuple[Column, ...] = table(
    _stamp_column("participant", "string"),
    ("questionnaire", "string", "", "questionnaire id (protocol study questionnaires)"),
    ("item", "string", "", "item id within the questionnaire"),
    ("value", "string", "", "the answer as text (Likert 1..5, choice, free text); empty = skipped"),
)
QUESTIONNAIRE_COLUMNS: list[str] = [c.name for c in QUESTIONNAIRE_FIELDS]

#: ``participants.csv`` at the data root: the registry.
REGISTRY_FIELDS: tuple[Column, ...] = table(
    _stamp_column("participant", "string"),
    _stamp_column("condition", "string"),
    ("status", "string", "", "; ".join(f"{k} ({v})" for k, v in REGISTRY_STATUSES.items())),
    ("sessions", "integer", "", "sessions started"),
    ("updated_at", "string", "", "last change, ISO-8601 UTC"),
)
REGISTRY_COLUMNS: list[str] = [c.name for c in REGISTRY_FIELDS]

#: Keys every line of ``events.jsonl`` carries (plus event-specific ones).
EVENT_KEYS: tuple[str, ...] = ("time", "participant", "session", "event")

#: Manifest keys the recorder stamps in itself (``ParticipantRecorder.create``): every manifest it wrote
#: holds them, so the strict reader (``readers.read_manifest``) refuses a manifest without one.
MANIFEST_STAMPED_KEYS: tuple[str, ...] = ("participant", "session", "condition", "started_at")

#: Keys a study session's manifest holds: the stamped ones plus what the session adds and the analysis
#: needs (the protocol it ran, the seeds, the device). The analysis reports any that is missing.
MANIFEST_REQUIRED_KEYS: tuple[str, ...] = (*MANIFEST_STAMPED_KEYS, "protocol", "seeds", "device")


def committed_text(path: Path, *, errors: str = "strict") -> tuple[str, str]:
    """The file's committed lines (up to the last newline) and the partial tail after it ("" if none).

    An append-only file's partial last line is a record a crash cut short; it is not committed. Raises
    RecordingError naming the file when it cannot be read, or (with ``errors="strict"``) is not UTF-8
    text; ``errors="replace"`` decodes bad bytes as U+FFFD instead (the tolerant analysis reader).
    """
    data = read_regular_bytes(path)  # a regular file of bounded size, or a one-line RecordingError
    cut = data.rfind(b"\n") + 1
    try:
        return data[:cut].decode("utf-8", errors=errors), data[cut:].decode("utf-8", errors="replace")
    except UnicodeDecodeError as exc:
        raise RecordingError(f"{path}: not UTF-8 text: {exc.reason} at byte {exc.start}") from None


# --- autonomous training runs (PPO-only baseline, retraining) ------------------------------------------
# A run folder (``runs/T1-s0/`` for a baseline, ``participants/P07/retrain/task2/`` for a retrain) holds:
RUN_CURVE_FILE = "learning_curve.csv"  # one row per training episode, RUN_CURVE_COLUMNS
RUN_SUMMARY_FILE = "summary.json"  # RunSummary fields
#: Markers in the names of files and folders set aside (kept, never analysed): ``.incomplete-<stamp>``
#: a run folder a crash left unfinished, ``.orphan-<stamp>`` a file of an uncompleted episode,
#: ``.truncated-<stamp>`` the partial last line of an append-only file.
SET_ASIDE_MARKERS: tuple[str, ...] = (".incomplete-", ".orphan-", ".truncated-")
RUN_TRACE_FILE = "test_trace.parquet"  # the final test episode's agent ticks, STEP_COLUMNS
RUN_MODEL_FILE = "model.zip"  # SB3 PPO model, loadable with PPO.load

#: ``learning_curve.csv``: test columns are empty except on the episodes after which a test ran.
RUN_CURVE_FIELDS: tuple[Column, ...] = table(
    (
        "episode",
        "integer",
        "",
        "training episode, 1-based (for a retrain: counted from the start of the autonomous phase)",
    ),
    ("return", "number", "1", "sum of the episode's tick rewards"),
    *((t.name, "number", t.unit, f"{t.description}, mean over the episode's ticks") for t in TERM_TABLE),
    ("stiffness_z_mean", "number", "1/s^2", "mean K_p,z over the episode"),
    ("f_ai_mean_n", "number", "N", "mean AI z press over the episode"),
    ("test_mae_n", "number", "N", "force MAE of the deterministic test episode run after this episode"),
    ("test_mae_ratio", "number", "1", "test_mae_n / mean reference force"),
    ("success", "boolean", "", "that test met the success threshold (empty: no test after this episode)"),
)
RUN_CURVE_COLUMNS: list[str] = [c.name for c in RUN_CURVE_FIELDS]

# --- ablation arm runs (``coadapt simulate --arms``) -------------------------------------------------
# An arm run folder (``arms/T1-coadaptive-P03/``) holds ARM_CURVE_FILE, appended as each episode ends,
# and ARM_OUTCOME_FILE, written last (an ArmOutcome): a folder without it is an unfinished run.
ARM_RUNS_DIR = "arms"
#: A sweep's folder of cells: ``<out>/cells/<cell>/`` is one comparison folder per cell of the grid.
SWEEP_CELLS_DIR = "cells"
ARM_CURVE_FILE = RUN_CURVE_FILE  # the same name, so that the progress bar counts its rows
#: Under a ``coadapt simulate`` output folder: every job's result (JSON list) and the analysis of the
#: simulated study (``coadapt analyze``'s tables, the reproduction report and the arms' comparison).
SIMULATION_JOBS_FILE, SIMULATION_ANALYSIS_DIR = "jobs.json", "analysis"
ARM_OUTCOME_FILE = "outcome.json"
#: An arm's ``learning_curve.csv``: a run's columns plus the human's mean press of the episode.
ARM_CURVE_FIELDS: tuple[Column, ...] = (
    *RUN_CURVE_FIELDS,
    Column(
        "f_human_mean_n",
        "number",
        "N",
        "mean human z press over the episode (0 outside the human phase and in an arm without a pusher)",
    ),
)
ARM_CURVE_COLUMNS: list[str] = [c.name for c in ARM_CURVE_FIELDS]


def arm_run_dirname(task: int, arm: str, unit: str) -> str:
    """The folder name of one arm run, e.g. ``T1-coadaptive-P03``."""
    return f"T{task}-{arm}-{unit}"


#: Keys of ``summary.json`` of a run (JSON values; ``null`` where a number is undefined).
RUN_SUMMARY_FIELDS: tuple[Column, ...] = table(
    ("kind", "string", "", "baseline | retrain"),
    ("task", "integer", "", _STAMPS["task"][1]),
    ("seed", "integer", "", "the run's seed"),
    ("episodes", "integer", "", "training episodes run"),
    ("episodes_to_first_success", "integer", "", "episode of the first passing test; null if none"),
    (
        "episodes_to_sustained_success",
        "integer",
        "",
        "episode of the first test of a run of sustain_tests + 1 consecutive passing tests; null if none",
    ),
    ("sustain_tests", "integer", "", "k of the sustained endpoint (learning.evaluation.sustain_tests)"),
    ("prior_episodes", "integer", "", "human-phase episodes before this run (0 for a baseline)"),
    (
        "total_episodes_to_first_success",
        "integer",
        "",
        "prior_episodes + episodes_to_first_success (null if none)",
    ),
    (
        "total_episodes_to_sustained_success",
        "integer",
        "",
        "prior_episodes + episodes_to_sustained_success (null if none)",
    ),
    ("final_test_mae_n", "number", "N", "force MAE of the final test episode"),
    ("final_test_mae_ratio", "number", "1", "final_test_mae_n / mean reference force"),
    ("final_success", "boolean", "", "the final test met the success threshold"),
    ("stiffness_z_final", "number", "1/s^2", "mean K_p,z of the final test episode (deterministic policy)"),
    ("f_ai_final_n", "number", "N", "mean AI z press of the final test episode"),
)
RUN_SUMMARY_KEYS: tuple[str, ...] = tuple(c.name for c in RUN_SUMMARY_FIELDS)


#: The data package descriptor written into a participant folder.
DATAPACKAGE_FILE = "datapackage.json"
