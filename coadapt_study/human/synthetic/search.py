"""Within an episode: the synthetic participant's search for the press that makes the rumble strongest.

Extremum seeking on the felt rumble (parameters ``search``, ``handover``, ``vision``). The stick starts
released (0 N) and moves to the start input (APPROACH). While nothing is felt it sweeps the press at
``sweep_rate_n_per_s`` (SWEEP; if it still expects a rumble, otherwise it holds its guess: HOLD). Once it
feels a rumble it hill-climbs: step, wait the reaction delay, a settling time and the integration window
(WAIT), compare; keep the direction while the rumble grows or does not change noticeably, reverse and
shrink the step when it weakens. After ``converge_reversals`` reversals, or some unchanged steps while it
feels as strong as it remembers, it holds the input where the rumble felt strongest on the whole
(CONVERGED: the judged inputs weighted by the felt rumble², not the single strongest judgement, which would
chase one burst), and climbs again if the rumble drops noticeably. If the start already feels as strong as
it remembers, it holds it.

**Handing over** (from ``handover.from_episode``): after holding for ``hold_s`` it lets go slowly
(RELEASE at ``release_rate_n_per_s``), only while the rumble it holds is strong (at least
``end_early.rumble_strong_min`` on average) and with enough of the episode left to feel whether the rumble
stays; if the rumble weakens it presses back (to where it felt strongest, including what it felt while
letting go); if it reaches 0 N and the rumble stays strong it stays let go (RELEASED: the robot holds the
target alone).

**Seeing the contact marker** (through the reaction delay): while it sees no contact and feels no rumble,
the tool is plainly off the surface, so it presses harder at ``vision.push_rate_n_per_s`` (PUSH, up to its
maximum) whatever phase it was in; when the marker comes back it judges afresh from there and searches
upward (less lost the contact), and it remembers that press as a floor for the next episode. Once it has
felt a rumble it knows the rumble exists: feeling none while in contact means the error is large, so it
searches (sweeps) instead of holding; only a participant who never felt one loses its expectation and holds
its guess.

An :class:`EpisodeSearch` is made fresh for each episode; :meth:`EpisodeSearch.close` sums it up as an
:class:`~.episode.EpisodeOutcome` for the memory and the questionnaires (its phases, timing and
outcome are :mod:`.episode`).
"""

from __future__ import annotations

import math

import numpy as np

from coadapt_study.human.synthetic.episode import EpisodeOutcome, Phase, Timing
from coadapt_study.human.synthetic.judgement import EndView, strong_level
from coadapt_study.human.synthetic.memory import Beliefs, TaskMemory
from coadapt_study.human.synthetic.perception import EpisodePercepts, Perception
from coadapt_study.protocol.synthetic import PersonaParams


class EpisodeSearch:
    """One episode's search (see the module docstring); made fresh each episode.

    Args:
        start_n: the start input it chose, N (clipped to ``0 .. force_max_n``).
        params: the persona's parameters.
        perception: its senses (delay, window, thresholds).
        timing: its fixed times per tick.
        memory: what it remembers of the task (read here, learnt from after the episode).
        beliefs: its belief in a rumble (set here when it feels one).
        rng: the strategy stream (a coin flip when it has no idea which way to search).
    """

    def __init__(
        self,
        start_n: float,
        params: PersonaParams,
        perception: Perception,
        timing: Timing,
        memory: TaskMemory,
        beliefs: Beliefs,
        rng: np.random.Generator,
    ) -> None:
        self.params = params
        self.perception = perception
        self.timing = timing
        self.memory = memory
        self.beliefs = beliefs
        self.rng = rng
        #: What it senses in this episode.
        self.percepts = EpisodePercepts(perception)
        self.ticks = 0  # reads in this episode
        self.start_n = min(max(start_n, 0.0), timing.force_max_n)
        self.target = self.start_n  # intended press, N
        self.phase = Phase.APPROACH
        self.regained_n: float | None = None  # the press at which the lost contact came back, N
        self.peak_felt = 0.0  # the strongest rumble felt in this episode (0..1)
        self.peak_felt_u: float | None = None  # ... and the input that produced it, N
        self.lost_contact = False  # it saw the contact lost (and pressed for it) in this episode
        self.wait = 0  # ticks until the held input is judged (WAIT)
        self.dir = 1.0  # search direction: +1 harder, -1 less
        self.step = params.search.climb_step_n  # hill-climb step, N
        self.r_ref: float | None = None  # the felt rumble it compares with
        self.reversals = 0
        self.unchanged = 0  # consecutive steps without a noticeable change
        self.converging = False  # on its way back to the best input
        self.best_r = -1.0  # the strongest judged rumble
        self.best_u: float | None = None  # ... and its input, N
        self.dwells: list[tuple[float, float]] = []  # (held input N, felt rumble) of each judgement
        self.targets: list[float] = []  # intended press per tick, N
        self.hold_ticks = 0  # ticks held at the best input (CONVERGED)
        self.hold_sum = 0.0  # felt rumble summed over them
        self.hold_feel: float | None = None  # mean felt rumble while holding the best input
        self.tried_letting_go = False
        self.release_ticks = 0  # ticks letting go (RELEASE)
        self.released_ticks = 0  # ticks let go (RELEASED)
        self.released_sum = 0.0  # felt rumble summed over them

    # -- one tick ---------------------------------------------------------------------------------------
    def step_tick(self, u_n: float) -> float:
        """Feel this tick's rumble and choose the intended press; ``u_n`` is where the stick is now, N.

        Returns the target press for the motor, N.
        """
        r = self.percepts.feel()
        lag = self.perception.delay_ticks + self.perception.integ_ticks // 2
        if r > self.peak_felt and len(self.targets) > lag:
            # what it feels now it felt for the input of a reaction delay and half a window ago
            self.peak_felt, self.peak_felt_u = r, self.targets[-lag - 1]
        self._strategy(r, u_n)
        self.ticks += 1
        return self.target

    def _strategy(self, r: float, u_n: float) -> None:
        """Update the intended press from the felt rumble ``r`` (0..1)."""
        felt = self.perception.feels(r)
        if felt:
            self.beliefs.felt_ever = True
        if self._push(felt):
            return
        phase = self.phase
        if phase is Phase.APPROACH:
            if u_n == self.target:
                self.phase, self.wait = Phase.WAIT, self._judge_wait(0.0)
        elif phase is Phase.WAIT:
            self.wait -= 1
            if self.wait <= 0:
                self._evaluate(r, felt)
        elif phase is Phase.SWEEP:
            if felt:  # something at last: stop and judge from here, climbing on in the sweep direction
                self.target = u_n
                self.phase, self.wait = Phase.WAIT, self._judge_wait(0.0)
            else:
                t = self.target + self.dir * self.params.search.sweep_rate_n_per_s * self.timing.tick_s
                if t >= self.timing.force_max_n or t <= 0.0:
                    self.dir = -self.dir
                self.target = min(max(t, 0.0), self.timing.force_max_n)
        elif phase is Phase.HOLD:
            if felt:  # an unexpected rumble: start judging it
                self.phase, self.wait = Phase.WAIT, self._judge_wait(0.0)
            elif self.beliefs.felt_ever:  # it knows the rumble exists: none means far off, search
                self._start_sweep()
        elif phase is Phase.CONVERGED:
            assert self.r_ref is not None
            self.hold_ticks += 1
            self.hold_sum += r
            if not felt and self.beliefs.felt_ever and self.hold_ticks > self.perception.integ_ticks:
                self._start_sweep()  # holding, but nothing is felt: far off the target, search
            elif self._weakened(r):
                s = self.params.search
                self.step = max(s.min_step_n, s.climb_step_n * s.step_shrink)
                self.reversals = self.unchanged = 0
                self.r_ref = r
                self._move()
            elif self._may_let_go():
                self.hold_feel = self.hold_sum / self.hold_ticks
                self.r_ref = self.hold_feel
                self.tried_letting_go = True
                self.phase = Phase.RELEASE
        elif phase in (Phase.RELEASE, Phase.RELEASED):
            if phase is Phase.RELEASED:
                self.released_ticks += 1
                self.released_sum += r
            if self._weakened(r) or (
                self.released_ticks >= self.timing.late_ticks and not self.stayed_strong()
            ):
                # the robot cannot hold it alone yet: press back to where it felt strongest (letting go
                # may have shown that less than its old best input feels stronger)
                self.released_ticks, self.released_sum = 0, 0.0
                self._hold_best()
            elif phase is Phase.RELEASE:
                self.release_ticks += 1
                integ = self.perception.integ_ticks
                if self.release_ticks % integ == 0:
                    # what it feels now, it felt for the input of a reaction delay and half a window ago
                    lag = self.perception.delay_ticks + integ // 2
                    if len(self.targets) > lag:
                        self.dwells.append((self.targets[-lag - 1], r))
                self.target = max(0.0, self.target - self.timing.release_step_n)
                if self.target == 0.0:
                    self.phase = Phase.RELEASED
        self.targets.append(self.target)

    def _push(self, felt: bool) -> bool:
        """No contact seen and no rumble felt: press harder (True: this tick's move is made)."""
        if felt or self.percepts.contact_now():
            if self.phase is Phase.PUSH:  # the marker is back (or a rumble): judge afresh from here
                self.regained_n = self.target
                self.r_ref = None
                self.dir = 1.0  # less lost the contact: search upward from here
                self.phase, self.wait = Phase.WAIT, self._judge_wait(0.0)
                self.targets.append(self.target)
                return True
            return False
        self.phase = Phase.PUSH
        self.lost_contact = True
        self.target = min(self.timing.force_max_n, self.target + self.timing.push_step_n)
        self.targets.append(self.target)
        return True

    def _jnd(self, reference: float) -> float:
        """Smallest noticed change of the felt rumble now (Weber fraction, masked by the flicker)."""
        return self.perception.jnd(reference, self.percepts.flicker)

    def _start_sweep(self) -> None:
        """Search: nothing is felt (but it knows a rumble exists or still expects one)."""
        self.r_ref = None
        self.phase = Phase.SWEEP
        self.dir = self._sweep_direction()

    def stayed_strong(self) -> bool:
        """Let go, the rumble has stayed strong: its mean since letting go vs how it felt when holding."""
        if self.released_ticks == 0 or self.hold_feel is None:
            return False
        strong = strong_level(self.hold_feel, self.params.end_early)
        return self.released_sum / self.released_ticks >= strong

    def _weakened(self, r: float) -> bool:
        """The felt rumble dropped noticeably (``resume_drop`` noticeable differences) below the reference."""
        assert self.r_ref is not None
        return r < self.r_ref - self.params.search.resume_drop * self._jnd(self.r_ref)

    def _may_let_go(self) -> bool:
        """Time to let go: held its best input long enough, in a late enough episode, not tried yet."""
        mem = self.memory
        if (
            self.tried_letting_go
            or self.hold_sum < self.params.end_early.rumble_strong_min * self.hold_ticks  # not on target
            or self.hold_ticks < max(1, self.timing.hold_ticks)
            or mem.episodes + 1 < self.params.handover.from_episode
            or mem.episode_ticks is None
        ):
            return False
        # enough of the episode left to let go and then feel whether the rumble stays
        t = self.timing
        needed = math.ceil(self.target / t.release_step_n) + self.perception.delay_ticks + t.late_ticks
        return mem.episode_ticks - self.ticks >= needed

    def _judge_wait(self, step_n: float) -> int:
        """Ticks from a step of ``step_n`` N until its effect can be judged: move, delay, settle, feel."""
        move = math.ceil(abs(step_n) / self.timing.slew_n) if step_n != 0.0 else 0
        p = self.perception
        return move + p.delay_ticks + self.timing.settle_ticks + p.integ_ticks

    def _move(self) -> None:
        t = self.target + self.dir * self.step
        if t >= self.timing.force_max_n or t <= 0.0:
            self.dir = -self.dir
        self.target = min(max(t, 0.0), self.timing.force_max_n)
        self.phase, self.wait = Phase.WAIT, self._judge_wait(self.step)

    def _sweep_direction(self) -> float:
        """Where to search when nothing is felt: +1 press harder, -1 press less.

        Never felt in this task: from its guess towards the middle of the range (from rest: harder).
        Felt before, weaker now: the optimum moved; the robot's trend on the gauge says which way when it
        changed noticeably (``robot_gain_jnd``); else, if it started below its remembered input (handing
        over), back up; else either way.
        """
        mem = self.memory
        floor = self.regained_n if self.regained_n is not None else mem.contact_n
        if floor is not None and self.target < floor + self.params.search.climb_step_n:
            return 1.0  # pressing (not much more than) this lost the contact: search upward
        if mem.remembered_n is not None:
            estimate = mem.robot_estimate_n
            jnd = self.params.learning.robot_gain_jnd * (estimate or 0.0)
            if estimate is not None and abs(mem.robot_trend_n) >= jnd > 0.0:
                return -1.0 if mem.robot_trend_n > 0.0 else 1.0
            if mem.remembered_n <= 0.0 or self.start_n < mem.remembered_n:
                return 1.0  # it started below its remembered input (handing over): back up
            return 1.0 if self.rng.random() < 0.5 else -1.0  # no idea which way
        return 1.0 if self.target < 0.5 * self.timing.force_max_n else -1.0

    def _note_best(self, r: float) -> None:
        self.dwells.append((self.target, r))
        if r > self.best_r:
            self.best_r, self.best_u = r, self.target

    def strongest_input(self) -> float:
        """Where the rumble felt strongest on the whole: the judged inputs weighted by the felt rumble², N.

        (The single strongest judgement would chase the rumble's flicker: one lucky burst.)
        """
        weights = [(u, r * r) for u, r in self.dwells if self.perception.feels(r)]
        total = sum(w for _, w in weights)
        if total <= 0.0:
            return self.best_u if self.best_u is not None else self.target
        return sum(u * w for u, w in weights) / total

    def _evaluate(self, r: float, felt: bool) -> None:
        """Judge the held input by the felt rumble and choose the next move."""
        s = self.params.search
        if self.converging:  # back at the best input: hold it, remembering how strong it feels
            self.converging = False
            self.r_ref = r
            self.hold_ticks, self.hold_sum = 1, r
            self.phase = Phase.CONVERGED
            return
        if self.r_ref is None:  # first judgement of this episode (or since a hold)
            if felt:
                self.r_ref = r
                self._note_best(r)
                mem = self.memory
                feel = mem.target_feel
                if mem.remembered_n is not None and feel is not None and r >= s.plateau_feel * feel:
                    # it feels as it did at its best input last time: hold it
                    self.best_u = self.target
                    self.hold_ticks, self.hold_sum = 1, r
                    self.phase = Phase.CONVERGED
                    return
                if mem.remembered_n is not None:
                    self.dir = self._sweep_direction()
                self._move()
            elif (
                self.beliefs.felt_ever
                or self.beliefs.expectation >= self.params.learning.search_min_expectation
            ):
                self.phase = Phase.SWEEP
                self.dir = self._sweep_direction()
            else:
                self.phase = Phase.HOLD
            return
        if felt:
            self._note_best(r)
        jnd = self._jnd(self.r_ref)
        if r > self.r_ref + jnd:  # stronger: keep going
            self.r_ref = r
            self.unchanged = 0
            self._move()
        elif r < self.r_ref - jnd:  # weaker: reverse, smaller steps
            self.r_ref = r
            self.dir = -self.dir
            self.step = max(s.min_step_n, self.step * s.step_shrink)
            self.reversals += 1
            self.unchanged = 0
            if self.reversals >= s.converge_reversals and self.best_u is not None:
                self._hold_best()
            else:
                self._move()
        else:  # no noticeable change: keep going the same way (on a plateau: settle)
            self.unchanged += 1
            feel = self.memory.target_feel
            on_plateau = feel is not None and r >= s.plateau_feel * feel
            if on_plateau and self.unchanged >= s.plateau_steps and self.best_u is not None:
                self._hold_best()
            else:
                self._move()

    def _hold_best(self) -> None:
        """Go back to the input that made the rumble strongest and hold it."""
        self.best_u = self.strongest_input()
        step = self.best_u - self.target
        self.target = self.best_u
        self.converging = True
        self.phase, self.wait = Phase.WAIT, self._judge_wait(step)

    # -- summing up -------------------------------------------------------------------------------------
    def holding_feel(self) -> float:
        """How strong the rumble felt at its best input: the mean while holding it, else the best judged."""
        if self.hold_feel is not None:
            return self.hold_feel
        if self.hold_ticks > 0:
            return self.hold_sum / self.hold_ticks
        return max(self.best_r, 0.0)

    def end_view(self) -> EndView:
        """What the end-early judgement looks at in the episode so far."""
        end_rumble, end_input, end_dominance = self.percepts.last_means(self.timing.late_ticks)
        return EndView(
            felt_now=self.percepts.felt_any(),
            end_rumble=end_rumble,
            end_input_n=end_input,
            end_dominance=end_dominance,
            holding_feel=self.holding_feel(),
            best_n=self.best_u,
        )

    def close(self) -> EpisodeOutcome:
        """Sum up the finished episode (once; it settles on its best input if it was still searching)."""
        if self.phase in (Phase.APPROACH, Phase.WAIT, Phase.SWEEP) and self.dwells and not self.converging:
            self.best_u = self.strongest_input()  # still searching at the end: where it felt strongest
        elif self.best_u is None and self.perception.feels(self.peak_felt):
            self.best_u = self.peak_felt_u  # felt a rumble but never judged a step: where it peaked
            self.best_r = self.peak_felt
        let_go = (
            self.phase is Phase.RELEASED
            and self.released_ticks >= self.timing.late_ticks
            and self.stayed_strong()
        )
        pc = self.percepts
        late = max(1, math.ceil(self.params.learning.judge_fraction * self.ticks))
        dominance, own = pc.late_display(late)
        end_rumble, end_input, end_dominance = pc.last_means(self.timing.late_ticks)
        return EpisodeOutcome(
            ticks=self.ticks,
            felt_ticks=pc.felt_ticks(),
            start_n=self.start_n,
            best_n=self.best_u,
            let_go=let_go,
            holding_feel=self.holding_feel(),
            regained_n=self.regained_n,
            lost_contact=self.lost_contact,
            robot_n=pc.robot_press(),
            late_rumble=pc.late_rumble(late),
            dominance=dominance,
            own_input_n=own,
            end_rumble=end_rumble,
            end_input_n=end_input,
            end_dominance=end_dominance,
            end_contact=tuple(pc.contact_seen[-self.timing.late_ticks :]),
        )
