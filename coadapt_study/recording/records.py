"""The column contract of recorded data: what every file under ``participants/<ID>/`` holds.

This module is the single source of truth for column names. The recorder writes exactly these
columns, the analysis reads exactly these, and the tests check files against them.

Units and signs (see :mod:`coadapt_study`): world frame, +z up; ``f_ai_n``, ``f_human_n`` and
``f_press_n`` are press magnitudes in N along -z (>= 0 for the human); ``f_meas_n`` and ``f_ref_n``
are the surface's normal force on the tool in N; ``force_error_n = f_ref_n - f_meas_n``. Stiffness
values are the controller's ``K_p`` diagonal in 1/s^2 (the paper calls them N/m; in eq. 2 they are
scaled by the operational-space inertia Lambda, so the physical stiffness is ``Lambda_zz * K_p``).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields

#: Files of one participant folder (relative to ``participants/<ID>/``).
MANIFEST_FILE = "manifest.json"
EPISODES_FILE = "episodes.csv"
QUESTIONNAIRES_FILE = "questionnaires.csv"
EVENTS_FILE = "events.jsonl"
STEPS_DIR = "steps"  # steps/task{T}_{phase}_ep{NNN}.parquet
MODELS_DIR = "models"  # models/task{T}_ep{NNN}.zip (+ .state.pkl for RNG state)
REGISTRY_FILE = "participants.csv"  # at the data root, not in a participant folder


def steps_filename(task: int, phase: str, episode: int) -> str:
    """Name of the per-episode agent-tick file, e.g. ``task1_human_ep003.parquet``."""
    return f"task{task}_{phase}_ep{episode:03d}.parquet"


@dataclass(slots=True)
class StepRecord:
    """One agent tick (default 50 Hz). Every row is stamped with participant, task, phase and episode."""

    participant: str
    session: int
    task: int
    phase: str  # "human" (co-adaptive training), "test" (autonomous scoring), "autonomous" (retrain/baseline)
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

    @classmethod
    def columns(cls) -> list[str]:
        """Column names in file order."""
        return [f.name for f in fields(cls)]

    def as_tuple(self) -> tuple:
        """Values in column order."""
        return astuple(self)


STEP_COLUMNS: list[str] = StepRecord.columns()

#: Reward-term columns shared by step and episode files.
REWARD_TERMS: tuple[str, ...] = ("r_force", "r_position", "r_force_rate", "r_velocity", "r_band")

#: One row per finished episode in ``episodes.csv``.
EPISODE_COLUMNS: list[str] = [
    "participant",
    "session",
    "condition",  # feedback condition id, e.g. "vibrotactile_visual" or "visual"
    "task",
    "phase",  # human | test | autonomous
    "episode",
    "steps",
    "return",  # sum of the tick rewards
    *REWARD_TERMS,  # sums over the episode
    "dominance",  # eq. 14 over the episode's F_AI and F_human signals (RMS); 1.0 without a human
    "force_mae_n",  # mean |f_ref - f_meas| over the episode, N
    "force_mae_ratio",  # force_mae_n / mean reference force
    "success",  # force_mae_ratio <= the protocol's threshold (meaningful for test episodes)
    "stiffness_z_mean",  # mean K_p,z of the episode, 1/s^2
    "f_ai_mean_n",  # mean AI z press, N
    "f_human_mean_n",  # mean human z press, N
    "duration_s",  # wall-clock duration, s
    "ended_early",  # the participant ended the task after this episode
    "started_at",  # ISO-8601 UTC
    "ended_at",
]

#: ``questionnaires.csv``, long format: one row per answered item.
QUESTIONNAIRE_COLUMNS: list[str] = ["participant", "questionnaire", "item", "value"]

#: ``participants.csv`` at the data root: the registry.
REGISTRY_COLUMNS: list[str] = ["participant", "condition", "status", "sessions", "updated_at"]

#: Keys every line of ``events.jsonl`` carries (plus event-specific ones).
EVENT_KEYS: tuple[str, ...] = ("time", "participant", "session", "event")

# --- autonomous training runs (PPO-only baseline, retraining) ------------------------------------------
# A run folder (``runs/T1-s0/`` for a baseline, ``participants/P07/retrain/task2/`` for a retrain) holds:
RUN_CURVE_FILE = "learning_curve.csv"  # one row per training episode, RUN_CURVE_COLUMNS
RUN_SUMMARY_FILE = "summary.json"  # RunSummary fields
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
