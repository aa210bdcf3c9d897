"""A synthetic participant: a model of a person on the PS4 pad, seeded and as fast as the CPU allows.

It perceives only what a participant perceives: the rumble intensity arriving through
:meth:`~coadapt_study.human.devices.base.HumanDevice.send_feedback` (0 in the visual-only condition, where
:class:`~coadapt_study.human.channel.HumanChannel` sends 0) and the display through :meth:`observe` (a
:class:`~coadapt_study.human.channel.DisplayPercept`: contact marker, own input, running dominance,
episode time). It never sees the force error; nothing tells it the condition.

The model (parameters: :class:`~coadapt_study.protocol.synthetic.PersonaParams`):

- **Perception**: the rumble goes through a delay line of the reaction delay (drawn per participant from
  the persona's range) and is averaged over an integration window (~0.5 s: with the untrained policy's
  exploration the rumble flickers, bursts of ~0.2 s); it is felt above an absolute threshold, and a change
  is noticed when it exceeds a Weber fraction of the reference intensity plus a fraction of the rumble's
  flicker (its sd in the window: a flickering vibration masks small changes).
- **Motor**: the intended press moves at most ``slew_limit_n_per_s``; white noise and a slow
  Ornstein-Uhlenbeck drift are added; the result is clipped to ``0 .. force_max_n``.
- **Within an episode** (extremum seeking): the stick starts released (0 N) and moves to the start input.
  While nothing is felt it sweeps the press at ``sweep_rate_n_per_s`` (if it still expects a rumble;
  otherwise it holds its guess). Once it feels a rumble it hill-climbs: step, wait the reaction delay,
  a settling time and the integration window, compare; keep the direction while the rumble grows or
  does not change noticeably, reverse and shrink the step when it weakens. After ``converge_reversals``
  reversals, or some unchanged steps while it feels as strong as it remembers, it holds the input where
  the rumble felt strongest on the whole (the judged inputs weighted by the felt rumble², not the single
  strongest judgement, which would chase one burst), and climbs again if the rumble drops noticeably.
  If the start already feels as strong as it remembers, it holds it. **Handing over** (from
  ``handover.from_episode``): after holding for ``hold_s`` it lets go slowly; if the rumble weakens it
  presses back (to where it felt strongest, including what it felt while letting go); if it reaches 0 N
  and the rumble stays strong it stays let go (the robot holds the target alone).
- **Seeing the contact marker** (through the same reaction delay): while it sees no contact and feels no
  rumble, the tool is plainly off the surface, so it presses harder at ``vision.push_rate_n_per_s`` (up
  to its maximum) whatever phase it was in; when the marker comes back it judges afresh from there and
  searches upward (less lost the contact), and it remembers that press as a floor for the next episode.
  Once it has felt a rumble (the training demonstration or an episode) it knows the rumble exists:
  feeling none while in contact means the error is large, so it searches (sweeps) instead of holding;
  only a participant who never felt one loses its expectation and holds its guess.
- **Across episodes** (per task): it remembers the input that made the rumble strongest (exponential
  memory; 0 N after a successful let-go) and how strong the rumble felt there, and starts from it, less
  ``handover.fade_fraction`` (it tries a little less each episode, to let the robot take over); without
  any rumble its guess of the needed press random-walks (no error signal), and (if it never felt one) its
  expectation of a rumble decays, so it stops sweeping. It starts lower (hands over) only after an
  episode that ended, as it perceived it, with the target held: a strong rumble at the end, or (never
  having felt one) the contact marker on throughout the end; and it tries letting go only while the
  rumble it holds is strong. From the display it estimates the robot's press
  ``H·C/(1-C)`` (own input H, dominance C) and lowers its start by the robot's gain between episodes when
  that gain is noticeable (``robot_gain_jnd``).
- **End early** (the robot can do it alone; never before ``end_early.min_episodes`` episodes of the task):
  with a rumble to go on (it felt one in this task), when over the episode's last ``late_s`` the rumble
  stays strong (``rumble_strong_fraction`` of how it felt at its best input, and at least
  ``rumble_strong_min``) while its own input there is small (``small_input_fraction`` of the largest best
  input of the task), for ``rumble_episodes`` consecutive episodes. Without one (visual only) it can judge
  only from the gauge: when the episode's dominance is high (``plateau_dominance``) and no longer rising
  (no new high by more than ``plateau_rise``) for ``plateau_episodes`` consecutive episodes. Which rule it
  uses follows from what it felt, not from the condition.

Button events: a :meth:`read` not preceded by :meth:`send_feedback` or :meth:`observe` since the last read
is a poll outside an episode (e.g. "Press ✕ to start"): the participant has released the stick (0 N) and
presses confirm; such a poll also closes the episode that ran before (as do :meth:`end_episode` and
:meth:`new_episode`). "End early" is pressed on the tick at which it expects the episode to end (episodes of
a task last as long as the previous one), or, in a task's first episode, on the first read after it closed.

Time advances one agent tick (``tick_s``) per read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum, auto
from typing import TYPE_CHECKING

import numpy as np

from coadapt_study.errors import DeviceError, ProtocolError
from coadapt_study.human.devices.base import HumanCommand, HumanDevice
from coadapt_study.protocol.human import DeviceConfig
from coadapt_study.protocol.study import ChoiceItem, FreeTextItem, LikertItem, Questionnaire
from coadapt_study.protocol.synthetic import (
    AnswerSource,
    PersonaParams,
    QuestionnaireMapping,
    load_personas,
)

if TYPE_CHECKING:
    from coadapt_study.human.channel import DisplayPercept

#: An answer: a Likert point, a choice option's text, free text, or None for a skipped optional item.
Answer = int | str | None

#: Episode dominance above which the robot's press cannot be estimated (``C/(1-C)`` blows up).
_MAX_JUDGED_DOMINANCE = 0.999


class _Phase(Enum):
    APPROACH = auto()  # moving the stick from rest to the start input
    WAIT = auto()  # after a step: waiting for the rumble to respond before judging
    SWEEP = auto()  # searching: nothing felt yet
    HOLD = auto()  # holding the guess: no rumble expected
    CONVERGED = auto()  # holding the best input found, monitoring the rumble
    RELEASE = auto()  # letting go slowly: does the rumble stay strong without its input?
    RELEASED = auto()  # let go (input at 0) and the rumble stayed: monitoring it
    PUSH = auto()  # no contact marker and no rumble: the tool is off the surface, pressing harder


@dataclass(slots=True)
class _TaskMemory:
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


@dataclass(frozen=True, slots=True)
class EpisodeExperience:
    """What the participant experienced in one episode (the basis of its questionnaire answers).

    Attributes:
        task: task number.
        ticks: agent ticks in the episode.
        felt_ticks: ticks with a perceivable rumble.
        late_rumble: mean felt rumble intensity in the episode's late part (``judge_fraction``), 0..1.
        dominance: mean displayed running dominance in the late part, 0..1.
        own_input_n: mean displayed own input in the late part, N.
        start_n: the start input it chose, N.
        best_n: the input that made the rumble strongest, N (None when nothing was felt).
        end_rumble: mean felt rumble over the episode's last ``end_early.late_s``, 0..1.
        end_input_n: mean displayed own input over that last part, N.
        end_dominance: mean displayed running dominance over that last part, 0..1.
        let_go: it let go completely and the rumble stayed (it judged the robot held the target).
        judged_alone: the episode counted towards "end early" (the robot can do it alone).
    """

    task: int
    ticks: int
    felt_ticks: int
    late_rumble: float
    dominance: float
    own_input_n: float
    start_n: float
    best_n: float | None
    end_rumble: float
    end_input_n: float
    end_dominance: float
    let_go: bool
    judged_alone: bool


class SyntheticParticipant(HumanDevice):
    """A seeded model of a participant (see the module docstring).

    Args:
        params: the persona's parameters (e.g. a :class:`~coadapt_study.human.personas.PersonaDraw`'s).
        tick_s: agent tick period, s (its time advances by this per read).
        force_max_n: full-scale press force, N (the paper: 100 N).
        seed: seed of its random streams (motor noise, strategy, questionnaire answers).
        persona: the persona's name (for :attr:`name`).
        questionnaire: how items map to answer sources; the shipped ``personas.yaml``'s when None.

    Raises:
        DeviceError: ``tick_s`` or ``force_max_n`` not positive.
    """

    # capabilities (HumanDevice): as fast as the CPU allows; consents and answers itself; its memory is
    # saved with every checkpoint and restored on resume
    paced = False
    answers_questionnaires = True
    snapshots = True

    def __init__(
        self,
        params: PersonaParams,
        tick_s: float,
        *,
        force_max_n: float = 100.0,
        seed: int = 0,
        persona: str = "custom",
        questionnaire: QuestionnaireMapping | None = None,
    ) -> None:
        super().__init__()
        if not (math.isfinite(tick_s) and tick_s > 0.0):
            raise DeviceError(f"tick_s must be > 0 s, got {tick_s}")
        if not (math.isfinite(force_max_n) and force_max_n > 0.0):
            raise DeviceError(f"force_max_n must be > 0 N, got {force_max_n}")
        self.params = params
        self.tick_s = float(tick_s)
        self.force_max_n = float(force_max_n)
        self.seed = int(seed)
        self.persona = persona
        self._mapping = questionnaire
        motor_ss, strategy_ss, answer_ss = np.random.SeedSequence(self.seed).spawn(3)
        self._rng_motor = np.random.default_rng(motor_ss)
        self._rng = np.random.default_rng(strategy_ss)
        self._rng_answer = np.random.default_rng(answer_ss)
        d = params.reaction_delay_s
        #: This participant's reaction delay, s (drawn from the persona's range).
        self.reaction_delay_s = float(self._rng.uniform(d.low_s, d.high_s))
        self.delay_ticks = round(self.reaction_delay_s / self.tick_s)
        self._integ_ticks = max(1, round(params.perception.integration_s / self.tick_s))
        self._settle_ticks = round(params.search.settle_s / self.tick_s)
        self._hold_ticks_needed = round(params.handover.hold_s / self.tick_s)
        self._release_step = params.handover.release_rate_n_per_s * self.tick_s  # N per tick
        self._late_ticks = max(1, round(params.end_early.late_s / self.tick_s))
        self._gauge_ticks = max(1, round(params.learning.gauge_settle_s / self.tick_s))
        self._steady_range = params.learning.steady_range_n
        m = params.motor
        self._drift_a = math.exp(-self.tick_s / m.drift_tau_s)
        self._drift_b = m.drift_sd_n * math.sqrt(1.0 - self._drift_a**2)
        self._slew = m.slew_limit_n_per_s * self.tick_s  # N per tick
        self._drift = float(self._rng_motor.normal(0.0, m.drift_sd_n))
        self._expectation = params.learning.rumble_expectation
        self._felt_ever = False  # felt a rumble (training demonstration or an episode): it knows it exists
        self._push_step = params.vision.push_rate_n_per_s * self.tick_s  # N per tick
        self._memories: dict[int, _TaskMemory] = {}
        self.task = 1
        #: One record per finished episode, in order.
        self.experience: list[EpisodeExperience] = []
        self._pending_end_early = False
        self._in_episode = False
        self._fed = False
        self._reset_episode_state(0.0)

    # -- HumanDevice --------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """``synthetic:<persona> (seed N)``."""
        return f"synthetic:{self.persona} (seed {self.seed})"

    def _open(self) -> None:
        pass

    def _close(self) -> None:
        pass

    def _send_feedback(self, intensity: float) -> None:
        if self._in_episode:
            self._rumble_in.append(intensity)
            self._fed = True
        elif intensity >= self.params.perception.rumble_threshold:
            self._expectation = 1.0  # felt the rumble outside an episode (the training demonstration)
            self._felt_ever = True

    def _read(self) -> HumanCommand:
        end_early = False
        if not self._fed:  # a poll between episodes: stick released, confirm the prompt
            self._finish_episode()
            end_early, self._pending_end_early = self._pending_end_early, False
            return HumanCommand(force_n=0.0, confirm=True, end_early=end_early)
        self._fed = False
        felt = self._felt_rumble()
        self._strategy(felt)
        force = self._motor()
        self._ticks += 1
        if self._pending_end_early:
            end_early, self._pending_end_early = True, False
        mem = self._memories.get(self.task)
        if mem is not None and self._ticks == mem.episode_ticks and not self._pressed_end_early:
            # the episode is about to end (it knows how long they last): judge now, press during it
            end_early = end_early or self._judge_end(mem)[1]
        self._pressed_end_early |= end_early
        return HumanCommand(force_n=force, end_early=end_early)

    # -- what it perceives and is told ------------------------------------------------------------------
    def observe(self, percept: DisplayPercept) -> None:
        """Look at the display for this agent tick (contact marker, own input, dominance, time)."""
        if not self._in_episode:
            self.new_episode()
        dominance, own = float(percept.dominance), float(percept.human_force_n)
        self._contact_seen.append(bool(percept.contact))
        self._dominance_seen.append(dominance)
        self._own_seen.append(own)
        recent = self._own_seen[-self._gauge_ticks :]
        steady = len(recent) >= self._gauge_ticks and max(recent) - min(recent) <= self._steady_range
        if steady and own > 0.0 and dominance < _MAX_JUDGED_DOMINANCE:
            # its input has been steady for the gauge to settle: C = A / (A + H)  =>  A = H C / (1 - C)
            self._robot_seen.append(own * dominance / (1.0 - dominance))
        self._fed = True

    def begin_task(self, task: int) -> None:
        """The experimenter announces task ``task``: memories are kept per task."""
        self._finish_episode()
        self.task = int(task)

    def end_episode(self) -> None:
        """The episode is over (also implied by the next :meth:`new_episode` or a poll): learn from it."""
        self._finish_episode()

    def new_episode(self) -> None:
        """An episode starts (closes the previous one): the stick is released, the start input chosen."""
        self._finish_episode()
        mem = self._memory()
        start = mem.remembered_n if mem.remembered_n is not None else mem.guess_n
        h = self.params.handover
        if mem.episodes + 1 >= h.from_episode and mem.perceived_success:
            # handing over, only after an episode that ended (as it perceived) with the target held:
            # it tries a little less than last time
            start *= 1.0 - h.fade_fraction
        if mem.contact_n is not None:
            start = max(start, mem.contact_n)  # less than this lost the contact last time
        self._reset_episode_state(start)
        self._in_episode = True

    # -- within an episode --------------------------------------------------------------------------------
    def _reset_episode_state(self, start_n: float) -> None:
        self._ticks = 0
        self._rumble_in: list[float] = []
        self._felt: list[float] = []
        self._dominance_seen: list[float] = []
        self._contact_seen: list[bool] = []
        self._own_seen: list[float] = []
        self._regained_n: float | None = None  # the press at which the lost contact came back, N
        self._peak_felt = 0.0  # the strongest rumble felt in this episode (0..1)
        self._peak_felt_u: float | None = None  # ... and the input that produced it, N
        self._lost_contact = False  # it saw the contact lost (and pressed for it) in this episode
        self._robot_seen: list[float] = []  # the robot's press read off the gauge while steady, N
        self._u = 0.0  # intended press (the stick), N
        self._start_n = min(max(start_n, 0.0), self.force_max_n)
        self._target = self._start_n
        self._phase = _Phase.APPROACH
        self._wait = 0
        self._dir = 1.0
        self._step = self.params.search.climb_step_n
        self._r_ref: float | None = None
        self._reversals = 0
        self._unchanged = 0  # consecutive steps without a noticeable change
        self._converging = False
        self._best_r = -1.0
        self._best_u: float | None = None
        self._flicker = 0.0  # sd of the delayed rumble over the integration window
        self._dwells: list[tuple[float, float]] = []  # (held input N, felt rumble) of each judgement
        self._targets: list[float] = []  # intended press per tick, N
        self._hold_ticks = 0  # ticks held at the best input (CONVERGED)
        self._hold_sum = 0.0  # felt rumble summed over them
        self._hold_feel: float | None = None  # mean felt rumble while holding the best input
        self._tried_letting_go = False
        self._release_ticks = 0  # ticks letting go (RELEASE)
        self._released_ticks = 0  # ticks let go (RELEASED)
        self._released_sum = 0.0  # felt rumble summed over them
        self._pressed_end_early = False

    def _felt_rumble(self) -> float:
        """The rumble intensity felt now: delayed by the reaction delay, averaged over the window."""
        j = len(self._rumble_in) - 1 - self.delay_ticks
        if j < 0:
            value, self._flicker = 0.0, 0.0
        else:
            window = self._rumble_in[max(0, j - self._integ_ticks + 1) : j + 1]
            value = sum(window) / len(window)
            self._flicker = math.sqrt(max(0.0, sum(x * x for x in window) / len(window) - value * value))
        self._felt.append(value)
        lag = self.delay_ticks + self._integ_ticks // 2
        if value > self._peak_felt and len(self._targets) > lag:
            # what it feels now it felt for the input of a reaction delay and half a window ago
            self._peak_felt, self._peak_felt_u = value, self._targets[-lag - 1]
        return value

    def _contact_now(self) -> bool:
        """The contact marker as seen now: the display of a reaction delay ago (touching at the start)."""
        j = len(self._contact_seen) - 1 - self.delay_ticks
        return True if j < 0 else self._contact_seen[j]

    def _push(self, felt: bool) -> bool:
        """No contact seen and no rumble felt: press harder (True: this tick's move is made)."""
        if felt or self._contact_now():
            if self._phase is _Phase.PUSH:  # the marker is back (or a rumble): judge afresh from here
                self._regained_n = self._target
                self._r_ref = None
                self._dir = 1.0  # less lost the contact: search upward from here
                self._phase, self._wait = _Phase.WAIT, self._judge_wait(0.0)
                self._targets.append(self._target)
                return True
            return False
        self._phase = _Phase.PUSH
        self._lost_contact = True
        self._target = min(self.force_max_n, self._target + self._push_step)
        self._targets.append(self._target)
        return True

    def _jnd(self, reference: float) -> float:
        """Smallest noticed change of the felt rumble: Weber fraction, masked by the rumble's flicker."""
        p = self.params.perception
        return p.weber_fraction * max(reference, p.rumble_threshold) + p.flicker_fraction * self._flicker

    def _strategy(self, r: float) -> None:
        """Update the intended press from the felt rumble ``r`` (0..1)."""
        felt = r >= self.params.perception.rumble_threshold
        if felt:
            self._felt_ever = True
        if self._push(felt):
            return
        phase = self._phase
        if phase is _Phase.APPROACH:
            if self._u == self._target:
                self._phase, self._wait = _Phase.WAIT, self._judge_wait(0.0)
        elif phase is _Phase.WAIT:
            self._wait -= 1
            if self._wait <= 0:
                self._evaluate(r, felt)
        elif phase is _Phase.SWEEP:
            if felt:  # something at last: stop and judge from here, climbing on in the sweep direction
                self._target = self._u
                self._phase, self._wait = _Phase.WAIT, self._judge_wait(0.0)
            else:
                t = self._target + self._dir * self.params.search.sweep_rate_n_per_s * self.tick_s
                if t >= self.force_max_n or t <= 0.0:
                    self._dir = -self._dir
                self._target = min(max(t, 0.0), self.force_max_n)
        elif phase is _Phase.HOLD:
            if felt:  # an unexpected rumble: start judging it
                self._phase, self._wait = _Phase.WAIT, self._judge_wait(0.0)
            elif self._felt_ever:  # it knows the rumble exists: none means far off, search
                self._start_sweep()
        elif phase is _Phase.CONVERGED:
            assert self._r_ref is not None
            self._hold_ticks += 1
            self._hold_sum += r
            if not felt and self._felt_ever and self._hold_ticks > self._integ_ticks:
                self._start_sweep()  # holding, but nothing is felt: far off the target, search
            elif self._weakened(r):
                s = self.params.search
                self._step = max(s.min_step_n, s.climb_step_n * s.step_shrink)
                self._reversals = self._unchanged = 0
                self._r_ref = r
                self._move()
            elif self._may_let_go():
                self._hold_feel = self._hold_sum / self._hold_ticks
                self._r_ref = self._hold_feel
                self._tried_letting_go = True
                self._phase = _Phase.RELEASE
        elif phase in (_Phase.RELEASE, _Phase.RELEASED):
            if phase is _Phase.RELEASED:
                self._released_ticks += 1
                self._released_sum += r
            if self._weakened(r) or (self._released_ticks >= self._late_ticks and not self._stayed_strong()):
                # the robot cannot hold it alone yet: press back to where it felt strongest (letting go
                # may have shown that less than its old best input feels stronger)
                self._released_ticks, self._released_sum = 0, 0.0
                self._hold_best()
            elif phase is _Phase.RELEASE:
                self._release_ticks += 1
                if self._release_ticks % self._integ_ticks == 0:
                    # what it feels now, it felt for the input of a reaction delay and half a window ago
                    lag = self.delay_ticks + self._integ_ticks // 2
                    if len(self._targets) > lag:
                        self._dwells.append((self._targets[-lag - 1], r))
                self._target = max(0.0, self._target - self._release_step)
                if self._target == 0.0:
                    self._phase = _Phase.RELEASED
        self._targets.append(self._target)

    def _start_sweep(self) -> None:
        """Search: nothing is felt (but it knows a rumble exists or still expects one)."""
        self._r_ref = None
        self._phase = _Phase.SWEEP
        self._dir = self._sweep_direction()

    def _stayed_strong(self) -> bool:
        """Let go, the rumble has stayed strong: its mean since letting go vs how it felt when holding."""
        if self._released_ticks == 0 or self._hold_feel is None:
            return False
        ee = self.params.end_early
        strong = max(ee.rumble_strong_fraction * self._hold_feel, ee.rumble_strong_min)
        return self._released_sum / self._released_ticks >= strong

    def _weakened(self, r: float) -> bool:
        """The felt rumble dropped noticeably (``resume_drop`` noticeable differences) below the reference."""
        assert self._r_ref is not None
        return r < self._r_ref - self.params.search.resume_drop * self._jnd(self._r_ref)

    def _may_let_go(self) -> bool:
        """Time to let go: held its best input long enough, in a late enough episode, not tried yet."""
        mem = self._memory()
        if (
            self._tried_letting_go
            or self._hold_sum < self.params.end_early.rumble_strong_min * self._hold_ticks  # not on target
            or self._hold_ticks < max(1, self._hold_ticks_needed)
            or mem.episodes + 1 < self.params.handover.from_episode
            or mem.episode_ticks is None
        ):
            return False
        # enough of the episode left to let go and then feel whether the rumble stays
        needed = math.ceil(self._target / self._release_step) + self.delay_ticks + self._late_ticks
        return mem.episode_ticks - self._ticks >= needed

    def _judge_wait(self, step_n: float) -> int:
        """Ticks from a step of ``step_n`` N until its effect can be judged: move, delay, settle, feel."""
        move = math.ceil(abs(step_n) / self._slew) if step_n != 0.0 else 0
        return move + self.delay_ticks + self._settle_ticks + self._integ_ticks

    def _move(self) -> None:
        t = self._target + self._dir * self._step
        if t >= self.force_max_n or t <= 0.0:
            self._dir = -self._dir
        self._target = min(max(t, 0.0), self.force_max_n)
        self._phase, self._wait = _Phase.WAIT, self._judge_wait(self._step)

    def _sweep_direction(self) -> float:
        """Where to search when nothing is felt: +1 press harder, -1 press less.

        Never felt in this task: from its guess towards the middle of the range (from rest: harder).
        Felt before, weaker now: the optimum moved; the robot's trend on the gauge says which way when it
        changed noticeably (``robot_gain_jnd``); else, if it started below its remembered input (handing
        over), back up; else either way.
        """
        mem = self._memory()
        floor = self._regained_n if self._regained_n is not None else mem.contact_n
        if floor is not None and self._target < floor + self.params.search.climb_step_n:
            return 1.0  # pressing (not much more than) this lost the contact: search upward
        if mem.remembered_n is not None:
            estimate = mem.robot_estimate_n
            jnd = self.params.learning.robot_gain_jnd * (estimate or 0.0)
            if estimate is not None and abs(mem.robot_trend_n) >= jnd > 0.0:
                return -1.0 if mem.robot_trend_n > 0.0 else 1.0
            if mem.remembered_n <= 0.0 or self._start_n < mem.remembered_n:
                return 1.0  # it started below its remembered input (handing over): back up
            return 1.0 if self._rng.random() < 0.5 else -1.0  # no idea which way
        return 1.0 if self._target < 0.5 * self.force_max_n else -1.0

    def _note_best(self, r: float) -> None:
        self._dwells.append((self._target, r))
        if r > self._best_r:
            self._best_r, self._best_u = r, self._target

    def _strongest_input(self) -> float:
        """Where the rumble felt strongest on the whole: the judged inputs weighted by the felt rumble².

        (The single strongest judgement would chase the rumble's flicker: one lucky burst.)
        """
        weights = [(u, r * r) for u, r in self._dwells if r >= self.params.perception.rumble_threshold]
        total = sum(w for _, w in weights)
        if total <= 0.0:
            return self._best_u if self._best_u is not None else self._target
        return sum(u * w for u, w in weights) / total

    def _evaluate(self, r: float, felt: bool) -> None:
        """Judge the held input by the felt rumble and choose the next move."""
        s = self.params.search
        if self._converging:  # back at the best input: hold it, remembering how strong it feels
            self._converging = False
            self._r_ref = r
            self._hold_ticks, self._hold_sum = 1, r
            self._phase = _Phase.CONVERGED
            return
        if self._r_ref is None:  # first judgement of this episode (or since a hold)
            if felt:
                self._r_ref = r
                self._note_best(r)
                mem = self._memory()
                feel = mem.target_feel
                if mem.remembered_n is not None and feel is not None and r >= s.plateau_feel * feel:
                    # it feels as it did at its best input last time: hold it
                    self._best_u = self._target
                    self._hold_ticks, self._hold_sum = 1, r
                    self._phase = _Phase.CONVERGED
                    return
                if mem.remembered_n is not None:
                    self._dir = self._sweep_direction()
                self._move()
            elif self._felt_ever or self._expectation >= self.params.learning.search_min_expectation:
                self._phase = _Phase.SWEEP
                self._dir = self._sweep_direction()
            else:
                self._phase = _Phase.HOLD
            return
        if felt:
            self._note_best(r)
        jnd = self._jnd(self._r_ref)
        if r > self._r_ref + jnd:  # stronger: keep going
            self._r_ref = r
            self._unchanged = 0
            self._move()
        elif r < self._r_ref - jnd:  # weaker: reverse, smaller steps
            self._r_ref = r
            self._dir = -self._dir
            self._step = max(s.min_step_n, self._step * s.step_shrink)
            self._reversals += 1
            self._unchanged = 0
            if self._reversals >= s.converge_reversals and self._best_u is not None:
                self._hold_best()
            else:
                self._move()
        else:  # no noticeable change: keep going the same way (on a plateau: settle)
            self._unchanged += 1
            feel = self._memory().target_feel
            on_plateau = feel is not None and r >= s.plateau_feel * feel
            if on_plateau and self._unchanged >= s.plateau_steps and self._best_u is not None:
                self._hold_best()
            else:
                self._move()

    def _hold_best(self) -> None:
        """Go back to the input that made the rumble strongest and hold it."""
        self._best_u = self._strongest_input()
        step = self._best_u - self._target
        self._target = self._best_u
        self._converging = True
        self._phase, self._wait = _Phase.WAIT, self._judge_wait(step)

    def _motor(self) -> float:
        """The press force of this tick: slew-limited intention + drift + noise, clipped, N."""
        du = self._target - self._u
        if du != 0.0:
            self._u = self._target if abs(du) <= self._slew else self._u + math.copysign(self._slew, du)
        m = self.params.motor
        z_drift, z_noise = self._rng_motor.standard_normal(2)
        self._drift = self._drift_a * self._drift + self._drift_b * float(z_drift)
        force = self._u + self._drift + m.noise_sd_n * float(z_noise)
        return min(max(force, 0.0), self.force_max_n)

    # -- across episodes ----------------------------------------------------------------------------------
    def _memory(self) -> _TaskMemory:
        mem = self._memories.get(self.task)
        if mem is None:
            lc = self.params.learning
            guess = float(self._rng.normal(lc.prior_guess_mean_n, lc.prior_guess_sd_n))
            mem = _TaskMemory(guess_n=min(max(guess, 0.0), self.force_max_n))
            self._memories[self.task] = mem
        return mem

    def _clip(self, value: float) -> float:
        return min(max(value, 0.0), self.force_max_n)

    def _finish_episode(self) -> None:
        """Learn from the episode that just ran (once): memory, expectation, easing, end-early judgement."""
        if not self._in_episode:
            return
        self._in_episode = False
        self._fed = False
        if self._ticks == 0:
            return
        lc = self.params.learning
        mem = self._memory()
        threshold = self.params.perception.rumble_threshold
        felt_ticks = sum(1 for r in self._felt if r >= threshold)
        counts, ends = self._judge_end(mem)
        if (
            self._phase in (_Phase.APPROACH, _Phase.WAIT, _Phase.SWEEP)
            and self._dwells
            and not self._converging
        ):
            self._best_u = self._strongest_input()  # still searching at the end: where it felt strongest
        elif self._best_u is None and self._peak_felt >= self.params.perception.rumble_threshold:
            self._best_u = self._peak_felt_u  # felt a rumble but never judged a step: where it peaked
            self._best_r = self._peak_felt
        let_go = (
            self._phase is _Phase.RELEASED
            and self._released_ticks >= self._late_ticks
            and self._stayed_strong()
        )
        if felt_ticks > 0 and self._best_u is not None:
            mem.felt = True
            # let go and the rumble stayed: the input that works is none (the robot does it)
            best = 0.0 if let_go else self._best_u
            mem.peak_input_n = max(mem.peak_input_n, self._best_u)
            mem.remembered_n = (
                best
                if mem.remembered_n is None
                else (1.0 - lc.memory_weight) * mem.remembered_n + lc.memory_weight * best
            )
            feel = self._holding_feel()
            mem.target_feel = (
                feel
                if mem.target_feel is None
                else (1.0 - lc.memory_weight) * mem.target_feel + lc.memory_weight * feel
            )
            self._expectation = 1.0
        elif not self._felt_ever:  # it has never felt a rumble: its belief in one fades
            self._expectation *= lc.expectation_decay
            mem.guess_n = self._clip(mem.guess_n + float(self._rng.normal(0.0, lc.explore_sd_n)))
        else:  # it knows the rumble exists and felt none: the guess wanders (no error signal)
            mem.guess_n = self._clip(mem.guess_n + float(self._rng.normal(0.0, lc.explore_sd_n)))
        if self._regained_n is not None:
            mem.contact_n = self._regained_n
        elif not self._lost_contact and let_go:
            mem.contact_n = None  # let go and the contact stayed: the robot makes it alone
        late = max(1, math.ceil(lc.judge_fraction * self._ticks))
        felt_late = self._felt[-late:]
        dominance, own = self._late_display()
        robot = float(np.median(self._robot_seen)) if self._robot_seen else None
        # Easing off: the robot's press read off the gauge went up noticeably -> give up that gain.
        if (
            robot is not None
            and mem.robot_estimate_n is not None
            and robot >= (1.0 + lc.robot_gain_jnd) * mem.robot_estimate_n
        ):
            eased = lc.easing_gain * (robot - mem.robot_estimate_n)
            mem.guess_n = self._clip(mem.guess_n - eased)
            if mem.remembered_n is not None:
                mem.remembered_n = self._clip(mem.remembered_n - eased)
        if robot is not None:
            if mem.robot_estimate_n is not None:
                mem.robot_trend_n = robot - mem.robot_estimate_n
            mem.robot_estimate_n = robot
        end_rumble, end_input, end_dominance = self._end_display()
        mem.perceived_success = self._ended_on_target(mem, end_rumble)
        mem.dominance = dominance
        mem.top_dominance = (
            end_dominance if mem.top_dominance is None else max(mem.top_dominance, end_dominance)
        )
        mem.end_streak = mem.end_streak + 1 if counts else 0
        mem.episodes += 1
        if ends and not self._pressed_end_early:
            self._pending_end_early = True
        mem.episode_ticks = self._ticks
        self.experience.append(
            EpisodeExperience(
                task=self.task,
                ticks=self._ticks,
                felt_ticks=felt_ticks,
                late_rumble=sum(felt_late) / len(felt_late) if felt_late else 0.0,
                dominance=dominance,
                own_input_n=own,
                start_n=self._start_n,
                best_n=self._best_u if felt_ticks > 0 else None,
                end_rumble=end_rumble,
                end_input_n=end_input,
                end_dominance=end_dominance,
                let_go=let_go,
                judged_alone=counts,
            )
        )

    def _ended_on_target(self, mem: _TaskMemory, end_rumble: float) -> bool:
        """The episode ended with the target held, as it perceives it.

        With a rumble to go on: the rumble over the last ``end_early.late_s`` was strong (as in the
        end-early rule). Without (never felt one): the contact marker stayed on over that last part.
        """
        ee = self.params.end_early
        if mem.felt:
            reference = mem.target_feel if mem.target_feel is not None else self._holding_feel()
            return end_rumble >= max(ee.rumble_strong_fraction * reference, ee.rumble_strong_min)
        late = self._contact_seen[-self._late_ticks :]
        return bool(late) and all(late)

    def _holding_feel(self) -> float:
        """How strong the rumble felt at its best input: the mean while holding it, else the best judged."""
        if self._hold_feel is not None:
            return self._hold_feel
        if self._hold_ticks > 0:
            return self._hold_sum / self._hold_ticks
        return max(self._best_r, 0.0)

    def _end_display(self) -> tuple[float, float, float]:
        """Mean felt rumble, own input (N) and dominance over the last ``end_early.late_s`` of the episode."""
        n = self._late_ticks
        felt, own, dom = self._felt[-n:], self._own_seen[-n:], self._dominance_seen[-n:]
        return (
            sum(felt) / len(felt) if felt else 0.0,
            sum(own) / len(own) if own else 0.0,
            sum(dom) / len(dom) if dom else 1.0,
        )

    def _judge_end(self, mem: _TaskMemory) -> tuple[bool, bool]:
        """Does this episode (so far) say the robot does the task alone, and is it time to end early?

        With a rumble to go on (felt in this task): the rumble at the end stays strong (relative to how it
        felt at its best input) while its own input there is a small fraction of the input that used to
        make it strongest. Without one: the dominance gauge is high and has stopped rising (no new high).
        """
        ee = self.params.end_early
        felt_now = any(r >= self.params.perception.rumble_threshold for r in self._felt)
        end_rumble, end_input, end_dominance = self._end_display()
        if mem.felt or felt_now:
            reference = mem.target_feel if mem.target_feel is not None else self._holding_feel()
            peak = max(mem.peak_input_n, self._best_u or 0.0)
            strong = max(ee.rumble_strong_fraction * reference, ee.rumble_strong_min)
            counts = end_rumble >= strong and end_input <= ee.small_input_fraction * peak
            needed = ee.rumble_episodes
        else:
            rise = 0.0 if mem.top_dominance is None else end_dominance - mem.top_dominance  # a new high?
            counts = end_dominance >= ee.plateau_dominance and rise < ee.plateau_rise
            needed = ee.plateau_episodes
        streak = mem.end_streak + 1 if counts else 0
        return counts, streak >= needed and mem.episodes + 1 >= ee.min_episodes

    def _late_display(self) -> tuple[float, float]:
        """Mean displayed dominance (0..1) and own input (N) over the late part of the episode so far."""
        late = max(1, math.ceil(self.params.learning.judge_fraction * self._ticks))
        dom_late = self._dominance_seen[-late:]
        own_late = self._own_seen[-late:]
        dominance = sum(dom_late) / len(dom_late) if dom_late else 1.0
        own = sum(own_late) / len(own_late) if own_late else 0.0
        return dominance, own

    def remembered_input_n(self, task: int | None = None) -> float | None:
        """The input it remembers as best for ``task`` (the current one by default), N; None if none yet."""
        mem = self._memories.get(self.task if task is None else task)
        return None if mem is None else mem.remembered_n

    # -- questionnaires ---------------------------------------------------------------------------------
    def source_scores(self) -> dict[AnswerSource, float | None]:
        """Each answer source in [0, 1] from traits and experience; None where it has no basis."""
        self._finish_episode()
        a = self.params.answers
        eps = self.experience
        ticks = sum(e.ticks for e in eps)
        felt = sum(e.felt_ticks for e in eps)
        felt_eps = [e for e in eps if e.felt_ticks > 0]
        guidance = felt / ticks if felt > 0 else None
        success = sum(e.late_rumble for e in eps) / len(eps) if felt_eps else None
        improvement = (
            min(1.0, max(0.0, 0.5 + eps[-1].late_rumble - eps[0].late_rumble))
            if felt_eps and len(eps) >= 2
            else None
        )
        last = eps[-3:]
        recent_dom = sum(e.dominance for e in last) / len(last) if last else None
        mean_dom = sum(e.dominance for e in eps) / len(eps) if eps else None
        control = None if recent_dom is None else 1.0 - recent_dom
        known = [v for v in (control, success) if v is not None]
        return {
            "joystick_experience": a.joystick_experience,
            "game_experience": a.game_experience,
            "robot_experience": a.robot_experience,
            "rumble_guidance": guidance,
            "perceived_success": success,
            "difficulty": None if success is None else 1.0 - success,
            "improvement": improvement,
            "control": control,
            "contribution": None if mean_dom is None else 1.0 - mean_dom,
            "trust": recent_dom,
            "overall": sum(known) / len(known) if known else None,
        }

    def answer(self, questionnaire: Questionnaire) -> dict[str, Answer]:
        """Answers to every item of ``questionnaire``: Likert 1..scale, a choice option, text, or None.

        Likert items: ``1 + (scale-1)·score + likert_bias + noise``, rounded and clipped, where the score
        comes from the item's source (``questionnaire.sources`` of the persona file); a source without a
        basis (e.g. vibration items for someone who never felt a rumble) gives ``unknown_score``.
        Optional items are skipped (None) with ``skip_optional_prob``.
        """
        mapping = self._mapping if self._mapping is not None else load_personas().questionnaire
        a = self.params.answers
        scores = self.source_scores()
        rng = self._rng_answer
        out: dict[str, Answer] = {}
        for item in questionnaire.items:
            if item.optional and rng.random() < a.skip_optional_prob:
                out[item.id] = None
                continue
            if isinstance(item, LikertItem):
                source = mapping.sources.get(item.id, mapping.default_source)
                score = scores[source]
                score = mapping.unknown_score if score is None else score
                raw = 1.0 + (item.scale - 1) * score + a.likert_bias + a.likert_noise_sd * float(rng.normal())
                out[item.id] = int(min(max(round(raw), 1), item.scale))
            elif isinstance(item, ChoiceItem):
                chosen = a.choices.get(item.id)
                out[item.id] = (
                    chosen if chosen in item.options else item.options[int(rng.integers(len(item.options)))]
                )
            else:
                assert isinstance(item, FreeTextItem)
                out[item.id] = a.comments.get(item.id, a.default_comment)[: item.max_length]
        return out


def make_synthetic_device(arg: str, cfg: DeviceConfig, tick_s: float | None) -> SyntheticParticipant:
    """The device of the spec ``synthetic[:PERSONA[:SEED]]`` (``arg`` is the part after ``synthetic:``).

    The persona defaults to the persona file's ``default`` (attentive), the seed to 0.

    Raises:
        DeviceError: missing ``tick_s``, unknown persona (the message lists the valid ones), bad seed.
        ProtocolError: the persona file is invalid.
    """
    if tick_s is None:
        raise DeviceError(f"device 'synthetic:{arg}' needs tick_s (the agent tick period in s)")
    personas = load_personas()
    name, _, seed_text = arg.partition(":")
    name = name.strip().lower() or personas.default
    try:
        params = personas.persona(name)
    except ProtocolError:
        raise DeviceError(f"unknown synthetic persona {name!r}; valid: {', '.join(personas.names)}") from None
    try:
        seed = int(seed_text) if seed_text.strip() else 0
    except ValueError:
        raise DeviceError(f"synthetic device seed must be an integer, got {seed_text!r}") from None
    if seed < 0:
        raise DeviceError(f"synthetic device seed must be >= 0, got {seed}")
    return SyntheticParticipant(
        params,
        tick_s,
        force_max_n=cfg.force_max_n,
        seed=seed,
        persona=name,
        questionnaire=personas.questionnaire,
    )
