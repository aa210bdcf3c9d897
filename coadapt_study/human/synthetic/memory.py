"""What the synthetic participant carries from one episode to the next.

**Per task** (:class:`TaskMemory`): it remembers the input that made the rumble strongest (exponential
memory, ``learning.memory_weight``; 0 N after a successful let-go) and how strong the rumble felt there, and
starts from it, less ``handover.fade_fraction`` (it tries a little less each episode, to let the robot take
over). Without any rumble its guess of the needed press random-walks (``explore_sd_n``: no error signal).
It starts lower (hands over) only after an episode that ended, as it perceived it, with the target held
(:func:`~coadapt_study.human.synthetic.judgement.ended_on_target`: a strong rumble at the end, or, never
having felt one, the contact marker on throughout the end). From the display it estimates the
robot's press ``H·C/(1-C)`` and lowers its start by the robot's gain between episodes (``easing_gain``)
when that gain is noticeable (``robot_gain_jnd``). It remembers the press at which a lost contact came back
as a floor for the next episode's start.

**Across tasks** (:class:`Beliefs`): once it has felt a rumble (the training demonstration or an episode) it
knows the rumble exists; if it never felt one, its expectation of a rumble decays
(``expectation_decay``), so it stops sweeping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coadapt_study.human.synthetic.episode import EpisodeOutcome
from coadapt_study.protocol.synthetic import HandoverConfig, LearningConfig


@dataclass(slots=True)
class TaskMemory:
    """What the participant carries from one episode of a task to the next (forces in N)."""

    guess_n: float  # its current guess of the needed press, used while it has no rumble memory
    remembered_n: float | None = None  # input that made the rumble strongest (exponential memory)
    robot_estimate_n: float | None = None  # the robot's press estimated from the last episode's display
    robot_trend_n: float = 0.0  # change of that estimate between the last two episodes, N
    dominance: float | None = None  # the last episode's dominance as read off the gauge
    episodes: int = 0  # episodes of the task finished
    felt: bool = False  # it has felt a rumble in this task (then it judges by the rumble, else the gauge)
    target_feel: float | None = None  # remembered rumble while holding its best input (0..1)
    peak_input_n: float = 0.0  # the largest input that made the rumble strongest in an episode, N
    top_dominance: float | None = None  # the highest dominance at an episode's end (end_early.late_s)
    end_streak: int = 0  # consecutive episodes in which it judged that the robot does it alone
    episode_ticks: int | None = None  # length of the last episode, ticks (it expects the next to match)
    contact_n: float | None = None  # the press at which it last saw the lost contact come back, N
    perceived_success: bool = False  # the last episode ended with the target held, as far as it perceives


@dataclass(slots=True)
class Beliefs:
    """What it believes about the rumble across tasks."""

    expectation: float  # belief that searching will reveal a rumble (0..1)
    felt_ever: bool = False  # felt a rumble (training demonstration or an episode): it knows it exists

    def felt_outside(self) -> None:
        """It felt the rumble outside an episode (the training demonstration)."""
        self.expectation = 1.0
        self.felt_ever = True


class TaskMemories:
    """One :class:`TaskMemory` per task, made at the task's first episode with a prior guess.

    Args:
        learning: the prior guess (``prior_guess_mean_n``, ``prior_guess_sd_n``).
        force_max_n: full-scale press force, N (guesses are clipped to ``0 .. force_max_n``).
        rng: the strategy stream (the prior guess is drawn from it when a task is first recalled).
    """

    def __init__(self, learning: LearningConfig, force_max_n: float, rng: np.random.Generator) -> None:
        self.learning = learning
        self.force_max_n = float(force_max_n)
        self.rng = rng
        self._by_task: dict[int, TaskMemory] = {}

    def get(self, task: int) -> TaskMemory | None:
        """The memory of ``task``, None before its first episode."""
        return self._by_task.get(task)

    def recall(self, task: int) -> TaskMemory:
        """The memory of ``task``, made (drawing its prior guess) if it has none yet."""
        mem = self._by_task.get(task)
        if mem is None:
            lc = self.learning
            guess = float(self.rng.normal(lc.prior_guess_mean_n, lc.prior_guess_sd_n))
            mem = TaskMemory(guess_n=clip(guess, self.force_max_n))
            self._by_task[task] = mem
        return mem


def clip(value_n: float, force_max_n: float) -> float:
    """``value_n`` clipped to ``0 .. force_max_n``, N."""
    return min(max(value_n, 0.0), force_max_n)


def start_input(mem: TaskMemory, handover: HandoverConfig) -> float:
    """The input it starts the next episode of the task with, N (not yet clipped to the stick's range).

    Its remembered best input, else its guess; from ``handover.from_episode`` on, after an episode that
    ended (as it perceived) with the target held, ``fade_fraction`` less (it tries a little less than last
    time); never below the press at which a lost contact came back (less than that lost it).
    """
    start = mem.remembered_n if mem.remembered_n is not None else mem.guess_n
    if mem.episodes + 1 >= handover.from_episode and mem.perceived_success:
        start *= 1.0 - handover.fade_fraction
    if mem.contact_n is not None:
        start = max(start, mem.contact_n)
    return start


def learn(
    mem: TaskMemory,
    beliefs: Beliefs,
    outcome: EpisodeOutcome,
    learning: LearningConfig,
    rng: np.random.Generator,
    force_max_n: float,
) -> None:
    """Update the task memory and the beliefs from a finished episode (see the module docstring).

    A felt rumble updates the remembered best input (0 N if it let go and the rumble stayed) and feel; no
    rumble makes the guess wander (and, if it never felt one, its expectation fade); the contact floor,
    the easing off by the robot's gain and the robot's estimate follow.
    """
    lc = learning
    if outcome.felt_ticks > 0 and outcome.best_n is not None:
        mem.felt = True
        # let go and the rumble stayed: the input that works is none (the robot does it)
        best = 0.0 if outcome.let_go else outcome.best_n
        mem.peak_input_n = max(mem.peak_input_n, outcome.best_n)
        mem.remembered_n = (
            best
            if mem.remembered_n is None
            else (1.0 - lc.memory_weight) * mem.remembered_n + lc.memory_weight * best
        )
        feel = outcome.holding_feel
        mem.target_feel = (
            feel
            if mem.target_feel is None
            else (1.0 - lc.memory_weight) * mem.target_feel + lc.memory_weight * feel
        )
        beliefs.expectation = 1.0
    elif not beliefs.felt_ever:  # it has never felt a rumble: its belief in one fades
        beliefs.expectation *= lc.expectation_decay
        mem.guess_n = clip(mem.guess_n + float(rng.normal(0.0, lc.explore_sd_n)), force_max_n)
    else:  # it knows the rumble exists and felt none: the guess wanders (no error signal)
        mem.guess_n = clip(mem.guess_n + float(rng.normal(0.0, lc.explore_sd_n)), force_max_n)
    if outcome.regained_n is not None:
        mem.contact_n = outcome.regained_n
    elif not outcome.lost_contact and outcome.let_go:
        mem.contact_n = None  # let go and the contact stayed: the robot makes it alone
    robot = outcome.robot_n
    # Easing off: the robot's press read off the gauge went up noticeably -> give up that gain.
    if (
        robot is not None
        and mem.robot_estimate_n is not None
        and robot >= (1.0 + lc.robot_gain_jnd) * mem.robot_estimate_n
    ):
        eased = lc.easing_gain * (robot - mem.robot_estimate_n)
        mem.guess_n = clip(mem.guess_n - eased, force_max_n)
        if mem.remembered_n is not None:
            mem.remembered_n = clip(mem.remembered_n - eased, force_max_n)
    if robot is not None:
        if mem.robot_estimate_n is not None:
            mem.robot_trend_n = robot - mem.robot_estimate_n
        mem.robot_estimate_n = robot
    mem.dominance = outcome.dominance
    mem.episodes += 1
    mem.episode_ticks = outcome.ticks
