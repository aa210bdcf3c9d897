"""The end-early judgement: when the synthetic participant decides that the robot can do the task alone.

Never before ``end_early.min_episodes`` episodes of the task. With a rumble to go on (it felt one in this
task): when over the episode's last ``late_s`` the rumble stays strong (``rumble_strong_fraction`` of how
it felt at its best input, and at least ``rumble_strong_min``) while its own input there is small
(``small_input_fraction`` of the largest best input of the task), for ``rumble_episodes`` consecutive
episodes. Without one (visual only) it can judge only from the gauge: when the episode's dominance is high
(``plateau_dominance``) and no longer rising (no new high by more than ``plateau_rise``) for
``plateau_episodes`` consecutive episodes. Which rule it uses follows from what it felt, not from the
condition.

The same "strong rumble" decides whether an episode ended, as it perceives it, with the target held
(:func:`ended_on_target`: then it hands over in the next one) and whether the rumble stayed when it let go.
All functions here are pure: the streak and the highest dominance live in the task's
:class:`~coadapt_study.human.synthetic.memory.TaskMemory` (:func:`remember`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from coadapt_study.human.synthetic.memory import TaskMemory
from coadapt_study.protocol.synthetic import EndEarlyConfig


@dataclass(frozen=True, slots=True)
class EndView:
    """What the judgement looks at in the episode so far.

    Attributes:
        felt_now: a rumble was perceivable at some tick of this episode.
        end_rumble: mean felt rumble over the last ``end_early.late_s``, 0..1.
        end_input_n: mean displayed own input over that part, N.
        end_dominance: mean displayed running dominance over that part, 0..1.
        holding_feel: how strong the rumble felt at its best input in this episode, 0..1.
        best_n: the input that made the rumble strongest in this episode, N (None if none judged).
    """

    felt_now: bool
    end_rumble: float
    end_input_n: float
    end_dominance: float
    holding_feel: float
    best_n: float | None


def strong_level(reference: float, ee: EndEarlyConfig) -> float:
    """The felt rumble (0..1) that counts as strong, relative to how it felt at its best input."""
    return max(ee.rumble_strong_fraction * reference, ee.rumble_strong_min)


def judge_end(mem: TaskMemory, view: EndView, ee: EndEarlyConfig) -> tuple[bool, bool]:
    """Does this episode (so far) say the robot does the task alone, and is it time to end early?

    With a rumble to go on (felt in this task): the rumble at the end stays strong (relative to how it
    felt at its best input) while its own input there is a small fraction of the input that used to make
    it strongest. Without one: the dominance gauge is high and has stopped rising (no new high).

    Returns:
        ``(counts, ends)``: the episode counts towards the streak; the streak (with it) is long enough and
        the task has had ``min_episodes`` episodes (with it).
    """
    if mem.felt or view.felt_now:
        reference = mem.target_feel if mem.target_feel is not None else view.holding_feel
        peak = max(mem.peak_input_n, view.best_n or 0.0)
        strong = strong_level(reference, ee)
        counts = view.end_rumble >= strong and view.end_input_n <= ee.small_input_fraction * peak
        needed = ee.rumble_episodes
    else:
        rise = 0.0 if mem.top_dominance is None else view.end_dominance - mem.top_dominance  # a new high?
        counts = view.end_dominance >= ee.plateau_dominance and rise < ee.plateau_rise
        needed = ee.plateau_episodes
    streak = mem.end_streak + 1 if counts else 0
    return counts, streak >= needed and mem.episodes + 1 >= ee.min_episodes


def ended_on_target(
    mem: TaskMemory, end_rumble: float, holding_feel: float, end_contact: Sequence[bool], ee: EndEarlyConfig
) -> bool:
    """The episode ended with the target held, as it perceives it.

    With a rumble to go on (``mem.felt``): the rumble over the last ``end_early.late_s`` was strong.
    Without (never felt one): the contact marker stayed on over that last part (``end_contact``).
    """
    if mem.felt:
        reference = mem.target_feel if mem.target_feel is not None else holding_feel
        return end_rumble >= strong_level(reference, ee)
    return bool(end_contact) and all(end_contact)


def remember(mem: TaskMemory, counts: bool, end_dominance: float, perceived_success: bool) -> None:
    """Carry the judgement of a finished episode into the task's memory: streak, highest dominance."""
    mem.perceived_success = perceived_success
    mem.top_dominance = end_dominance if mem.top_dominance is None else max(mem.top_dominance, end_dominance)
    mem.end_streak = mem.end_streak + 1 if counts else 0
