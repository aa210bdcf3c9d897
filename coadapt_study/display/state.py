"""What the participant sees besides the scene: one :class:`DisplayState` per drawn frame.

The paper's participant sees the robot, the red contact sphere, their own input and the running dominance
score (section II.D, Channel-2), not the force error; the measured and reference force are therefore drawn
only when ``show_force_readout`` is True (for experimenter / debugging runs or a protocol condition that
allows it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from coadapt_study.display.errors import DisplayError
from coadapt_study.human.percept import DisplayPercept

#: Prompts the session runner shows; ``✕`` falls back to ``X (cross)`` when the font has no glyph for it.
PROMPT_START = "Press ✕ to start"
PROMPT_RUNNING = "Episode running"
PROMPT_LEARNING = "The robot is learning…"
PROMPT_PAUSED = "Paused: press ✕ to continue"


def _finite(name: str, value: float) -> None:
    if not math.isfinite(float(value)):
        raise DisplayError(f"DisplayState.{name} must be finite, got {value}")


def _in_unit(name: str, value: float) -> None:
    _finite(name, value)
    if not 0.0 <= value <= 1.0:
        raise DisplayError(f"DisplayState.{name} must be in [0, 1], got {value}")


@dataclass(frozen=True, slots=True)
class DisplayState:
    """The panel's content for one frame (build a new one, or ``dataclasses.replace``, per frame).

    Attributes:
        human_force_n: the participant's current press force, N (>= 0; drawn clipped to ``force_max_n``).
        force_max_n: full scale of the input bar, N (the paper: 100 N).
        dominance: running dominance score C (eq. 14) in [0, 1], 0 = human, 1 = robot; None = no value yet.
        episode: the current human episode, 1-based (0 = none started yet).
        episode_limit: the block's maximum number of human episodes.
        task: the task's display name, e.g. ``"Task 1: static press"``.
        prompt: the instruction line, e.g. :data:`PROMPT_START`.
        progress: PPO-update progress in [0, 1] (drawn as a bar), None when no update is running.
        contact: the tool tip touches the surface.
        measured_force_n: measured contact force, N; drawn only with ``show_force_readout``.
        reference_force_n: the task's reference force, N; drawn only with ``show_force_readout``.
        show_force_readout: draw measured / reference force (hidden in the paper's condition).
    """

    human_force_n: float = 0.0
    force_max_n: float = 100.0
    dominance: float | None = None
    episode: int = 0
    episode_limit: int = 1
    task: str = ""
    prompt: str = ""
    progress: float | None = None
    contact: bool = False
    measured_force_n: float | None = None
    reference_force_n: float | None = None
    show_force_readout: bool = False

    def __post_init__(self) -> None:
        _finite("human_force_n", self.human_force_n)
        if self.human_force_n < 0.0:
            raise DisplayError(f"DisplayState.human_force_n must be >= 0 N, got {self.human_force_n}")
        _finite("force_max_n", self.force_max_n)
        if self.force_max_n <= 0.0:
            raise DisplayError(f"DisplayState.force_max_n must be > 0 N, got {self.force_max_n}")
        if self.dominance is not None:
            _in_unit("dominance", self.dominance)
        if self.progress is not None:
            _in_unit("progress", self.progress)
        if self.episode_limit < 1 or not 0 <= self.episode <= self.episode_limit:
            raise DisplayError(
                "DisplayState.episode must be in 0..episode_limit (>= 1), "
                f"got {self.episode} / {self.episode_limit}"
            )
        for name in ("measured_force_n", "reference_force_n"):
            value = getattr(self, name)
            if value is not None:
                _finite(name, value)

    @property
    def force_fraction(self) -> float:
        """The input bar's fill in [0, 1]: ``human_force_n / force_max_n``, clipped."""
        return min(1.0, self.human_force_n / self.force_max_n)


def running_state(percept: DisplayPercept) -> DisplayState:
    """The panel during an episode from the percept alone: own input, running dominance, contact."""
    return DisplayState(
        human_force_n=percept.human_force_n,
        dominance=percept.dominance,
        contact=percept.contact,
        prompt=PROMPT_RUNNING,
    )
