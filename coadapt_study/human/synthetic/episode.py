"""The vocabulary of one episode's search: its phases, a participant's fixed timing, and its outcome.

:class:`~.search.EpisodeSearch` runs the phases with the :class:`Timing`; its :class:`EpisodeOutcome` is
what :mod:`.memory` learns from and :mod:`.answers` reports.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, auto

from coadapt_study.protocol.synthetic import PersonaParams


class Phase(Enum):
    """The phases of the search within an episode."""

    APPROACH = auto()  # moving the stick from rest to the start input
    WAIT = auto()  # after a step: waiting for the rumble to respond before judging
    SWEEP = auto()  # searching: nothing felt yet
    HOLD = auto()  # holding the guess: no rumble expected
    CONVERGED = auto()  # holding the best input found, monitoring the rumble
    RELEASE = auto()  # letting go slowly: does the rumble stay strong without its input?
    RELEASED = auto()  # let go (input at 0) and the rumble stayed: monitoring it
    PUSH = auto()  # no contact marker and no rumble: the tool is off the surface, pressing harder


@dataclass(frozen=True, slots=True)
class Timing:
    """A participant's fixed search times in agent ticks and rates per tick.

    Attributes:
        tick_s: agent tick period, s.
        force_max_n: full-scale press force, N.
        slew_n: fastest change of the intended press per tick, N (the motor's).
        settle_ticks: wait after a step besides the reaction delay (``search.settle_s``).
        hold_ticks: hold of the best input before letting go (``handover.hold_s``).
        late_ticks: the end of an episode it judges (``end_early.late_s``, >= 1).
        release_step_n: letting go per tick (``handover.release_rate_n_per_s``), N.
        push_step_n: pressing harder per tick without contact (``vision.push_rate_n_per_s``), N.
    """

    tick_s: float
    force_max_n: float
    slew_n: float
    settle_ticks: int
    hold_ticks: int
    late_ticks: int
    release_step_n: float
    push_step_n: float

    @classmethod
    def of(cls, params: PersonaParams, tick_s: float, force_max_n: float, slew_n: float) -> Timing:
        """The timing of a participant with ``params`` at ``tick_s``."""
        return cls(
            tick_s=tick_s,
            force_max_n=force_max_n,
            slew_n=slew_n,
            settle_ticks=round(params.search.settle_s / tick_s),
            hold_ticks=round(params.handover.hold_s / tick_s),
            late_ticks=max(1, round(params.end_early.late_s / tick_s)),
            release_step_n=params.handover.release_rate_n_per_s * tick_s,
            push_step_n=params.vision.push_rate_n_per_s * tick_s,
        )


@dataclass(frozen=True, slots=True)
class EpisodeOutcome:
    """What one episode's search came to (the memory learns from it; the questionnaires use it).

    Attributes:
        ticks: agent ticks in the episode.
        felt_ticks: ticks with a perceivable rumble.
        start_n: the start input, N.
        best_n: the input that made the rumble strongest, N (None if it judged none and felt none).
        let_go: it let go completely and the rumble stayed (it judged the robot held the target).
        holding_feel: how strong the rumble felt at its best input, 0..1.
        regained_n: the press at which a lost contact came back, N (None if it never did).
        lost_contact: it saw the contact lost (and pressed for it) in this episode.
        robot_n: the robot's press read off the gauge (median), N (None if never read).
        late_rumble: mean felt rumble in the episode's late part (``learning.judge_fraction``), 0..1.
        dominance: mean displayed running dominance in the late part, 0..1.
        own_input_n: mean displayed own input in the late part, N.
        end_rumble: mean felt rumble over the last ``end_early.late_s``, 0..1.
        end_input_n: mean displayed own input over that last part, N.
        end_dominance: mean displayed running dominance over that last part, 0..1.
        end_contact: the contact marker over that last part, per observed tick.
    """

    ticks: int
    felt_ticks: int
    start_n: float
    best_n: float | None
    let_go: bool
    holding_feel: float
    regained_n: float | None
    lost_contact: bool
    robot_n: float | None
    late_rumble: float
    dominance: float
    own_input_n: float
    end_rumble: float
    end_input_n: float
    end_dominance: float
    end_contact: tuple[bool, ...]
