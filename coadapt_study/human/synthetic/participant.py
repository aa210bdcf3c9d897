"""The device-facing synthetic participant: a thin façade composing its parts.

It perceives only what a participant perceives: the rumble intensity arriving through
:meth:`~coadapt_study.human.devices.base.HumanDevice.send_feedback` (0 in the visual-only condition, where
:class:`~coadapt_study.human.channel.HumanChannel` sends 0) and the display through
:meth:`SyntheticParticipant.observe` (a :class:`~coadapt_study.human.channel.DisplayPercept`: contact
marker, own input, running dominance, episode time). It never sees the force error; nothing tells it the
condition. The parts: :mod:`.perception` (what it feels and sees), :mod:`.motor` (the hand), :mod:`.search`
(within an episode, made fresh each episode), :mod:`.memory` (across episodes), :mod:`.judgement` (end
early), :mod:`.answers` (questionnaires).

Button events: a :meth:`~SyntheticParticipant.read` not preceded by ``send_feedback`` or ``observe`` since
the last read is a poll outside an episode (e.g. "Press ✕ to start"): the participant has released the
stick (0 N) and presses confirm; such a poll also closes the episode that ran before (as do
:meth:`~SyntheticParticipant.end_episode` and :meth:`~SyntheticParticipant.new_episode`). "End early" is
pressed on the tick at which it expects the episode to end (episodes of a task last as long as the previous
one), or, in a task's first episode, on the first read after it closed.

Time advances one agent tick (``tick_s``) per read. Its random streams (children of its seed's
:class:`numpy.random.SeedSequence`) are the motor noise, the strategy (reaction delay, prior guesses,
exploration, coin flips) and the questionnaire answers, so answering a questionnaire never changes a press.
Each questionnaire's answers draw from their own stream, derived from (seed, questionnaire id) alone
(:func:`answer_stream`): the answers are a function of what it experienced and of the questionnaire, not
of what it answered before, so a session resumed in the middle of a questionnaire (or after one) gives
the answers the uninterrupted session gives, with nothing to replay.

Its whole state (all of the above, its memory and the running episode) is saved with every checkpoint as
JSON and arrays (:meth:`~coadapt_study.human.devices.base.HumanDevice.snapshot`), of the classes
registered below only.
"""

from __future__ import annotations

import math
import zlib

import numpy as np

from coadapt_study.errors import DeviceError, ProtocolError
from coadapt_study.human.devices.base import HumanCommand, HumanDevice, register_snapshot_classes
from coadapt_study.human.percept import DisplayPercept
from coadapt_study.human.synthetic import answers, judgement
from coadapt_study.human.synthetic.answers import Answer, EpisodeExperience
from coadapt_study.human.synthetic.episode import Phase, Timing
from coadapt_study.human.synthetic.memory import Beliefs, TaskMemories, TaskMemory, learn, start_input
from coadapt_study.human.synthetic.motor import Motor
from coadapt_study.human.synthetic.perception import EpisodePercepts, Perception
from coadapt_study.human.synthetic.search import EpisodeSearch
from coadapt_study.protocol import synthetic as pf
from coadapt_study.protocol.human import DeviceConfig
from coadapt_study.protocol.study import Questionnaire
from coadapt_study.protocol.synthetic import AnswerSource, PersonaParams, QuestionnaireMapping, load_personas


class SyntheticParticipant(HumanDevice):
    """A seeded model of a participant (see the module docstring and its parts).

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
        motor_ss, strategy_ss, _answers_ss = np.random.SeedSequence(self.seed).spawn(3)
        self._rng = np.random.default_rng(strategy_ss)
        d = params.reaction_delay_s
        #: This participant's reaction delay, s (drawn from the persona's range).
        self.reaction_delay_s = float(self._rng.uniform(d.low_s, d.high_s))
        self.delay_ticks = round(self.reaction_delay_s / self.tick_s)
        self._perception = Perception(params.perception, params.learning, self.delay_ticks, self.tick_s)
        self._motor = Motor(params.motor, self.tick_s, self.force_max_n, np.random.default_rng(motor_ss))
        self._timing = Timing.of(params, self.tick_s, self.force_max_n, self._motor.slew_n)
        self._beliefs = Beliefs(expectation=params.learning.rumble_expectation)
        self._memories = TaskMemories(params.learning, self.force_max_n, self._rng)
        self.task = 1
        #: One record per finished episode, in order.
        self.experience: list[EpisodeExperience] = []
        self._search: EpisodeSearch | None = None  # the running (or last) episode's search
        self._pending_end_early = False  # press "end early" at the next read
        self._pressed_end_early = False  # pressed it in this episode
        self._in_episode = False
        self._fed = False  # rumble or display arrived since the last read (else a read is a poll)

    # -- HumanDevice --------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """``synthetic:<persona> (seed N)``."""
        return f"synthetic:{self.persona} (seed {self.seed})"

    def _open(self) -> None:
        pass

    def _close(self) -> None:
        pass

    def _episode(self) -> EpisodeSearch:
        assert self._search is not None, "no episode has started"
        return self._search

    def _send_feedback(self, intensity: float) -> None:
        if self._in_episode:
            self._episode().percepts.receive(intensity)
            self._fed = True
        elif self._perception.feels(intensity):
            self._beliefs.felt_outside()  # felt the rumble outside an episode (the training demonstration)

    def _read(self) -> HumanCommand:
        end_early = False
        if not self._fed:  # a poll between episodes: stick released, confirm the prompt
            self._finish_episode()
            end_early, self._pending_end_early = self._pending_end_early, False
            return HumanCommand(force_n=0.0, confirm=True, end_early=end_early)
        self._fed = False
        search = self._episode()
        force = self._motor.press(search.step_tick(self._motor.u))
        if self._pending_end_early:
            end_early, self._pending_end_early = True, False
        mem = self._memories.get(self.task)
        if mem is not None and search.ticks == mem.episode_ticks and not self._pressed_end_early:
            # the episode is about to end (it knows how long they last): judge now, press during it
            end_early = end_early or judgement.judge_end(mem, search.end_view(), self.params.end_early)[1]
        self._pressed_end_early |= end_early
        return HumanCommand(force_n=force, end_early=end_early)

    # -- what it perceives and is told ------------------------------------------------------------------
    def observe(self, percept: DisplayPercept) -> None:
        """Look at the display for this agent tick (contact marker, own input, dominance, time)."""
        if not self._in_episode:
            self.new_episode()
        self._episode().percepts.see(
            bool(percept.contact), float(percept.human_force_n), float(percept.dominance)
        )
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
        mem = self._memories.recall(self.task)
        start = start_input(mem, self.params.handover)
        self._motor.release()
        self._search = EpisodeSearch(
            start, self.params, self._perception, self._timing, mem, self._beliefs, self._rng
        )
        self._pressed_end_early = False
        self._in_episode = True

    # -- across episodes ----------------------------------------------------------------------------------
    def _finish_episode(self) -> None:
        """Learn from the episode that just ran (once): memory, expectation, easing, end-early judgement."""
        if not self._in_episode:
            return
        self._in_episode = False
        self._fed = False
        search = self._episode()
        if search.ticks == 0:
            return
        ee = self.params.end_early
        mem = self._memories.recall(self.task)
        counts, ends = judgement.judge_end(mem, search.end_view(), ee)
        outcome = search.close()
        learn(mem, self._beliefs, outcome, self.params.learning, self._rng, self.force_max_n)
        success = judgement.ended_on_target(
            mem, outcome.end_rumble, outcome.holding_feel, outcome.end_contact, ee
        )
        judgement.remember(mem, counts, outcome.end_dominance, success)
        if ends and not self._pressed_end_early:
            self._pending_end_early = True
        self.experience.append(
            EpisodeExperience(
                task=self.task,
                ticks=outcome.ticks,
                felt_ticks=outcome.felt_ticks,
                late_rumble=outcome.late_rumble,
                dominance=outcome.dominance,
                own_input_n=outcome.own_input_n,
                start_n=outcome.start_n,
                best_n=outcome.best_n if outcome.felt_ticks > 0 else None,
                end_rumble=outcome.end_rumble,
                end_input_n=outcome.end_input_n,
                end_dominance=outcome.end_dominance,
                let_go=outcome.let_go,
                judged_alone=counts,
            )
        )

    def remembered_input_n(self, task: int | None = None) -> float | None:
        """The input it remembers as best for ``task`` (the current one by default), N; None if none yet."""
        mem = self._memories.get(self.task if task is None else task)
        return None if mem is None else mem.remembered_n

    # -- questionnaires ---------------------------------------------------------------------------------
    def source_scores(self) -> dict[AnswerSource, float | None]:
        """Each answer source in [0, 1] from traits and experience; None where it has no basis."""
        self._finish_episode()
        return answers.source_scores(self.experience, self.params.answers)

    def answer(self, questionnaire: Questionnaire) -> dict[str, Answer]:
        """Answers to every item of ``questionnaire``: Likert 1..scale, a choice option, text, or None.

        Likert items: ``1 + (scale-1)·score + likert_bias + noise``, rounded and clipped, where the score
        comes from the item's source (``questionnaire.sources`` of the persona file); a source without a
        basis (e.g. vibration items for someone who never felt a rumble) gives ``unknown_score``.
        Optional items are skipped (None) with ``skip_optional_prob`` (see :mod:`.answers`).
        """
        mapping = self._mapping if self._mapping is not None else load_personas().questionnaire
        self._finish_episode()
        rng = answer_stream(self.seed, questionnaire.id)
        return answers.answer(self.experience, self.params.answers, rng, questionnaire, mapping)


#: The index of the answer stream among the seed's children (motor 0, strategy 1, answers 2).
ANSWER_STREAM = 2


def answer_stream(seed: int, questionnaire: str) -> np.random.Generator:
    """The answer noise of ``questionnaire``: a child of the answer stream (the seed's third child),
    keyed by the CRC-32 of the questionnaire id, so it depends on (seed, questionnaire) only."""
    key = (ANSWER_STREAM, zlib.crc32(questionnaire.encode("utf-8")))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def make_synthetic_device(arg: str, cfg: DeviceConfig, tick_s: float | None) -> SyntheticParticipant:
    """The device of the spec ``synthetic[:PERSONA[:SEED]]`` (``arg`` is the part after ``synthetic:``).

    The persona defaults to the persona file's ``default`` (attentive), the seed to 0; a ``:`` given
    with an empty part around it (``synthetic::``, ``synthetic:average:``) is refused, not read as a
    default.

    Raises:
        DeviceError: missing ``tick_s``, unknown persona (the message lists the valid ones), bad seed.
        ProtocolError: the persona file is invalid.
    """
    if tick_s is None:
        raise DeviceError(f"device 'synthetic:{arg}' needs tick_s (the agent tick period in s)")
    personas = load_personas()
    name, colon, seed_text = arg.partition(":")
    if colon and not (name.strip() and seed_text.strip()):
        raise DeviceError(
            f"device 'synthetic:{arg}': expected synthetic[:PERSONA[:SEED]] (a ':' is followed by a persona "
            f"and a seed); personas: {', '.join(personas.names)}"
        )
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


#: What a snapshot of the synthetic participant holds (its parts and the persona file's models).
register_snapshot_classes(
    SyntheticParticipant,
    EpisodeExperience,
    Phase,
    Timing,
    Beliefs,
    TaskMemories,
    TaskMemory,
    Motor,
    EpisodePercepts,
    Perception,
    EpisodeSearch,
    PersonaParams,
    QuestionnaireMapping,
    pf.AnswerTendency,
    pf.DelayRange,
    pf.EndEarlyConfig,
    pf.HandoverConfig,
    pf.LearningConfig,
    pf.MotorConfig,
    pf.PerceptionConfig,
    pf.SearchConfig,
    pf.VisionConfig,
)
