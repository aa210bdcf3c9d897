"""The column contract of recorded data: what every file under ``participants/<ID>/`` holds.

This module is the one home of the recording format: the file names (built *and* parsed here), the
episode phases (:class:`Phase`), the columns and their types (:class:`StepRecord`,
:class:`EpisodeRecord`, :data:`EPISODE_DTYPES`), the keys a manifest must hold
(:data:`MANIFEST_REQUIRED_KEYS`) and the reader of committed lines (:func:`committed_text`). The
recorder writes exactly these, the analysis reads exactly these, the env's ``info`` carries the tick
fields under these names (:data:`TICK_FIELDS`), and the tests check files against them.

Units and signs (see :mod:`coadapt_study`): world frame, +z up; ``f_ai_n``, ``f_human_n`` and
``f_press_n`` are press magnitudes in N along -z (>= 0 for the human); ``f_meas_n`` and ``f_ref_n``
are the surface's normal force on the tool in N; ``force_error_n = f_ref_n - f_meas_n``. Stiffness
values are the controller's ``K_p`` diagonal in 1/s^2 (the paper calls them N/m; in eq. 2 they are
scaled by the operational-space inertia Lambda, so the physical stiffness is ``Lambda_zz * K_p``).
"""

from __future__ import annotations

import re
from dataclasses import astuple, dataclass, field, fields
from enum import StrEnum
from pathlib import Path
from typing import Any, NamedTuple

from coadapt_study.errors import RecordingError

#: Files of one participant folder (relative to ``participants/<ID>/``).
MANIFEST_FILE = "manifest.json"
EPISODES_FILE = "episodes.csv"
QUESTIONNAIRES_FILE = "questionnaires.csv"
EVENTS_FILE = "events.jsonl"
STEPS_DIR = "steps"  # steps/task{T}_{phase}_ep{NNN}.parquet
MODELS_DIR = "models"  # models/task{T}_ep{NNN}.zip (+ .state.pkl for RNG state)
REGISTRY_FILE = "participants.csv"  # at the data root, not in a participant folder


class Phase(StrEnum):
    """The phase of an episode (``StepRecord.phase``, ``episodes.csv``'s ``phase``)."""

    HUMAN = "human"  # co-adaptive training with the participant
    TEST = "test"  # the scored autonomous test episode after a block
    AUTONOMOUS = "autonomous"  # PPO alone: a baseline or a retrain
    PROBE = "probe"  # in silico: an autonomous test after a human episode, not trained on (block.py)


#: The phase whose episodes leave a checkpoint (``models/task{T}_ep{NNN}.zip``).
CHECKPOINT_PHASE = Phase.HUMAN

_STEPS_NAME = re.compile(r"^task(\d+)_([a-z]+)_ep(\d+)\.parquet$")
_MODEL_NAME = re.compile(r"^task(\d+)_ep(\d+)\.zip$")
_STATE_NAME = re.compile(r"^task(\d+)_ep(\d+)\.state\.pkl$")
#: Glob of the state files in ``models/`` (see :func:`state_filename`).
STATE_GLOB = "task*_ep*.state.pkl"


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
    """Pickled RNG/learner state beside a checkpoint, e.g. ``task1_ep003.state.pkl``."""
    return f"task{task}_ep{episode:03d}.state.pkl"


def parse_model_filename(name: str) -> tuple[int, int] | None:
    """(task, episode) of a :func:`model_filename` or :func:`state_filename` name; None otherwise."""
    m = _MODEL_NAME.match(name) or _STATE_NAME.match(name)
    return (int(m[1]), int(m[2])) if m else None


def model_of_state(state: Path) -> Path | None:
    """The checkpoint zip beside a state file (``task1_ep003.state.pkl`` -> ``task1_ep003.zip``); None
    when ``state`` is not named like a state file."""
    m = _STATE_NAME.match(state.name)
    return state.with_name(model_filename(int(m[1]), int(m[2]))) if m else None


@dataclass(slots=True)
class StepRecord:
    """One agent tick (default 50 Hz). Every row is stamped with participant, task, phase and episode."""

    participant: str
    session: int
    task: int
    phase: str  # "human" (co-adaptive training), "test" (autonomous scoring), "probe" (in silico: an
    # autonomous test after a human episode, not trained on), "autonomous" (retrain/baseline)
    episode: int  # 1-based within (task, phase)
    step: int  # 0-based agent tick within the episode
    t_s: float  # simulated time since episode start, s
    f_ai_n: float  # AI z press force, N (>= 0 presses down)
    f_human_n: float  # human z press force entering the controller this tick (unit delay applied), N
    f_press_n: float  # z press entering the controller: f_ai_n + f_human_n, clipped, after the command lag, N
    f_cmd_z_n: float  # z component of the full commanded Cartesian force F_tsk + F_AI + F_human, N (+z up)
    f_meas_n: float  # measured contact normal force, N
    f_ref_n: float  # reference contact force, N
    force_error_n: float  # f_ref_n - f_meas_n, N
    stiffness_z: float  # K_p,z applied (the agent's choice after the command lag), 1/s^2
    stiffness_x: float  # K_p,x, 1/s^2 (agent-chosen in Task 3, fixed otherwise)
    stiffness_y: float  # K_p,y, 1/s^2
    f_ai_x_n: float  # AI x force, N (Task 3; 0 otherwise)
    f_ai_y_n: float  # AI y force, N (Task 3; 0 otherwise)
    rumble: float  # vibrotactile intensity sent to the pad, 0..1 (0 when the condition has none)
    dominance_running: float  # windowed dominance score C (eq. 14), 0..1
    reward: float  # total reward of this tick
    r_force: float  # eq. 8 term (weighted)
    r_position: float  # eq. 9 term
    r_force_rate: float  # eq. 10 term
    r_velocity: float  # eq. 11 term
    r_band: float  # eq. 12 term
    tool_x_m: float  # tool tip position, m
    tool_y_m: float
    tool_z_m: float
    contact: bool  # tool tip touches the surface
    # --- learning columns (vectors, each written as <name>_0 .. <name>_{k-1}; see VECTOR_FIELDS) ---
    obs: tuple = ()  # the agent's observation the action was chosen on (start of the tick), as PPO saw it
    action_ai: tuple = ()  # the policy's action, normalised: raw sample in training (clipped to +-1 before
    # use), the deterministic action in test episodes
    action_exec: tuple = ()  # the executed (AI + human, clipped) action, normalised to [-1, 1]
    q: tuple = ()  # joint positions q_0..q_6 at the end of the tick, rad
    qd: tuple = ()  # joint velocities qd_0..qd_6 at the end of the tick, rad/s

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


#: Reward-term columns shared by step and episode files.
REWARD_TERMS: tuple[str, ...] = ("r_force", "r_position", "r_force_rate", "r_velocity", "r_band")


@dataclass(frozen=True, slots=True)
class EpisodeRecord:
    """One row of ``episodes.csv``: a finished episode. Field order is the file's column order; the
    field ``episode_return`` is the column ``return`` (a Python keyword), see :meth:`row`."""

    participant: str
    session: int
    condition: str  # feedback condition id, e.g. "vibrotactile_visual" or "visual"
    task: int
    phase: str  # a Phase: human | test | autonomous
    episode: int
    steps: int
    episode_return: float = field(metadata={"column": "return"})  # sum of the tick rewards
    r_force: float  # the reward terms (REWARD_TERMS), summed over the episode
    r_position: float
    r_force_rate: float
    r_velocity: float
    r_band: float
    dominance: float  # eq. 14 over the episode's F_AI and F_human signals (RMS); 1.0 without a human
    force_mae_n: float  # mean |f_ref - f_meas| over the episode, N
    force_mae_ratio: float  # force_mae_n / mean reference force
    success: bool  # force_mae_ratio <= the protocol's threshold (meaningful for test episodes)
    stiffness_z_mean: float  # mean K_p,z of the episode, 1/s^2
    f_ai_mean_n: float  # mean AI z press, N
    f_human_mean_n: float  # mean human z press, N
    duration_s: float  # wall-clock duration, s
    ended_early: bool  # the participant ended the task after this episode
    started_at: str  # ISO-8601 UTC
    ended_at: str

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
assert [c for c in EPISODE_COLUMNS if c.startswith("r_")] == list(REWARD_TERMS), "EpisodeRecord terms"

#: ``questionnaires.csv``, long format: one row per answered item.
QUESTIONNAIRE_COLUMNS: list[str] = ["participant", "questionnaire", "item", "value"]

#: ``participants.csv`` at the data root: the registry.
REGISTRY_COLUMNS: list[str] = ["participant", "condition", "status", "sessions", "updated_at"]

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
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None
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
RUN_CURVE_COLUMNS: list[str] = [
    "episode",  # 1-based training episode (for a retrain: counted from the start of the autonomous phase)
    "return",
    *REWARD_TERMS,  # means over the episode's ticks
    "stiffness_z_mean",
    "f_ai_mean_n",
    "test_mae_n",  # force MAE of the deterministic test episode run after this episode, N
    "test_mae_ratio",
    "success",
]

# --- ablation arm runs (``coadapt simulate --arms``) -------------------------------------------------
# An arm run folder (``arms/T1-coadaptive-P03/``) holds ARM_CURVE_FILE, appended as each episode ends,
# and ARM_OUTCOME_FILE, written last (an ArmOutcome): a folder without it is an unfinished run.
ARM_RUNS_DIR = "arms"
ARM_CURVE_FILE = RUN_CURVE_FILE  # the same name, so that the progress bar counts its rows
ARM_OUTCOME_FILE = "outcome.json"
#: An arm's ``learning_curve.csv``: a run's columns plus the human's mean press of the episode (N; 0
#: outside the human phase and in the ppo_only arm).
ARM_CURVE_COLUMNS: list[str] = [*RUN_CURVE_COLUMNS, "f_human_mean_n"]


def arm_run_dirname(task: int, arm: str, unit: str) -> str:
    """The folder name of one arm run, e.g. ``T1-coadaptive-P03``."""
    return f"T{task}-{arm}-{unit}"


#: Keys of ``summary.json`` of a run.
RUN_SUMMARY_KEYS: tuple[str, ...] = (
    "kind",  # "baseline" | "retrain"
    "task",
    "seed",
    "episodes",  # training episodes run
    "episodes_to_success",  # first test after which every later test succeeded; null if never
    "prior_episodes",  # human-phase episodes before this run (0 for a baseline)
    "total_episodes_to_success",  # prior_episodes + episodes_to_success (null if never)
    "final_test_mae_n",
    "final_test_mae_ratio",
    "final_success",
    "stiffness_z_final",  # mean K_p,z of the final test episode (deterministic policy), 1/s^2
    "f_ai_final_n",  # mean AI z press of the final test episode, N
)


# --- the data dictionary: type, unit and description of every recorded column ---------------------------


class FieldDoc(NamedTuple):
    """A column's Table-Schema type (string, integer, number, boolean), unit ('' if none) and meaning."""

    type: str
    unit: str
    description: str


_ID = {
    "participant": FieldDoc("string", "", "participant id (e.g. P07)"),
    "session": FieldDoc("integer", "", "session number, 1-based"),
    "condition": FieldDoc("string", "", "feedback condition id (protocol study.conditions)"),
    "task": FieldDoc("integer", "", "task number (1: constant force, 2: varying force, 3: planar path)"),
    "phase": FieldDoc("string", "", "human (co-adaptive training) | test (autonomous scoring) | autonomous"),
    "episode": FieldDoc("integer", "", "episode number, 1-based within (task, phase)"),
}
_REWARD_DOCS = {
    "r_force": "force-tracking reward term (eq. 8, weighted)",
    "r_position": "position reward term (eq. 9)",
    "r_force_rate": "force-rate penalty term (eq. 10)",
    "r_velocity": "velocity penalty term (eq. 11)",
    "r_band": "force-band reward term (eq. 12)",
}

#: Every scalar steps column (the vector columns are described by VECTOR_DOCS).
STEP_FIELD_DOCS: dict[str, FieldDoc] = {
    **{k: v for k, v in _ID.items() if k != "condition"},
    "step": FieldDoc("integer", "", "agent tick within the episode, 0-based"),
    "t_s": FieldDoc("number", "s", "simulated time since the episode start, at the end of the tick"),
    "f_ai_n": FieldDoc("number", "N", "AI press force along -z (>= 0 presses down)"),
    "f_human_n": FieldDoc("number", "N", "human press force entering the controller this tick (unit delay)"),
    "f_press_n": FieldDoc("number", "N", "total z press after the command lag: f_ai_n + f_human_n, clipped"),
    "f_cmd_z_n": FieldDoc("number", "N", "z component of the commanded Cartesian force (+z up)"),
    "f_meas_n": FieldDoc("number", "N", "measured contact normal force on the tool"),
    "f_ref_n": FieldDoc("number", "N", "reference contact force"),
    "force_error_n": FieldDoc("number", "N", "force error f_ref_n - f_meas_n"),
    "stiffness_z": FieldDoc("number", "1/s^2", "applied controller stiffness K_p,z (after the command lag)"),
    "stiffness_x": FieldDoc("number", "1/s^2", "controller stiffness K_p,x (agent-chosen in Task 3)"),
    "stiffness_y": FieldDoc("number", "1/s^2", "controller stiffness K_p,y"),
    "f_ai_x_n": FieldDoc("number", "N", "AI force along x (Task 3; 0 otherwise)"),
    "f_ai_y_n": FieldDoc("number", "N", "AI force along y (Task 3; 0 otherwise)"),
    "rumble": FieldDoc("number", "1", "vibrotactile intensity sent to the pad, 0..1"),
    "dominance_running": FieldDoc("number", "1", "windowed dominance score C (eq. 14), 0 human .. 1 robot"),
    "reward": FieldDoc("number", "1", "total reward of this tick"),
    **{k: FieldDoc("number", "1", v) for k, v in _REWARD_DOCS.items()},
    "tool_x_m": FieldDoc("number", "m", "tool tip x position, world frame"),
    "tool_y_m": FieldDoc("number", "m", "tool tip y position, world frame"),
    "tool_z_m": FieldDoc("number", "m", "tool tip z position, world frame (+z up)"),
    "contact": FieldDoc("boolean", "", "the tool tip touches the surface"),
}

#: The learning vectors: (unit, description) of each element ``<name>_<i>``.
VECTOR_DOCS: dict[str, tuple[str, str]] = {
    "obs": ("1", "element {i} of the agent's (normalised, clipped) observation the action was chosen on"),
    "action_ai": (
        "1",
        "element {i} of the policy's action, normalised: raw sample in training (clipped to "
        "+-1 before use), deterministic action in test episodes",
    ),
    "action_exec": ("1", "element {i} of the executed AI + human action, normalised to [-1, 1]"),
    "q": ("rad", "position of joint {j} (panda_joint{j}) at the end of the tick"),
    "qd": ("rad/s", "velocity of joint {j} (panda_joint{j}) at the end of the tick"),
}

#: Every episodes.csv column.
EPISODE_FIELD_DOCS: dict[str, FieldDoc] = {
    **_ID,
    "steps": FieldDoc("integer", "", "agent ticks in the episode"),
    "return": FieldDoc("number", "1", "sum of the tick rewards"),
    **{k: FieldDoc("number", "1", f"{v}, summed over the episode") for k, v in _REWARD_DOCS.items()},
    "dominance": FieldDoc("number", "1", "dominance score C (eq. 14) over the episode; 1.0 without a human"),
    "force_mae_n": FieldDoc("number", "N", "mean |f_ref - f_meas| over the episode"),
    "force_mae_ratio": FieldDoc("number", "1", "force_mae_n / mean reference force"),
    "success": FieldDoc("boolean", "", "force_mae_ratio <= the protocol's success threshold"),
    "stiffness_z_mean": FieldDoc("number", "1/s^2", "mean K_p,z over the episode"),
    "f_ai_mean_n": FieldDoc("number", "N", "mean AI z press over the episode"),
    "f_human_mean_n": FieldDoc("number", "N", "mean human z press over the episode"),
    "duration_s": FieldDoc("number", "s", "wall-clock duration of the episode"),
    "ended_early": FieldDoc("boolean", "", "the participant ended the task after this episode"),
    "started_at": FieldDoc("string", "", "episode start, ISO-8601 UTC"),
    "ended_at": FieldDoc("string", "", "episode end, ISO-8601 UTC"),
}

#: Every questionnaires.csv column.
QUESTIONNAIRE_FIELD_DOCS: dict[str, FieldDoc] = {
    "participant": _ID["participant"],
    "questionnaire": FieldDoc("string", "", "questionnaire id (protocol study questionnaires)"),
    "item": FieldDoc("string", "", "item id within the questionnaire"),
    "value": FieldDoc("string", "", "the answer as text (Likert 1..5, choice, free text); empty = skipped"),
}

#: Every participants.csv (registry) column.
REGISTRY_FIELD_DOCS: dict[str, FieldDoc] = {
    "participant": _ID["participant"],
    "condition": _ID["condition"],
    "status": FieldDoc("string", "", "registered | in_progress | interrupted | completed"),
    "sessions": FieldDoc("integer", "", "sessions started"),
    "updated_at": FieldDoc("string", "", "last change, ISO-8601 UTC"),
}


def step_field_doc(column: str) -> FieldDoc:
    """The FieldDoc of any steps column, scalar or numbered learning column (KeyError if unknown)."""
    if column in STEP_FIELD_DOCS:
        return STEP_FIELD_DOCS[column]
    vec = vector_field_of(column)
    if vec is None:
        raise KeyError(column)
    unit, text = VECTOR_DOCS[vec[0]]
    return FieldDoc("number", unit, text.format(i=vec[1], j=vec[1] + 1))


#: Descriptions of the files of a participant folder (for the data package).
FILE_DESCRIPTIONS: dict[str, str] = {
    MANIFEST_FILE: "session metadata: protocol, seeds, software versions, condition, start/end",
    EPISODES_FILE: "one row per finished episode",
    QUESTIONNAIRES_FILE: "questionnaire answers, long format: one row per answered item",
    EVENTS_FILE: "the session's event log, one JSON object per line (time, participant, session, event)",
    STEPS_DIR: "one Parquet file per finished episode, one row per agent tick",
}
DATAPACKAGE_FILE = "datapackage.json"
