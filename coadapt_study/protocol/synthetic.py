"""Parameters of the synthetic participant: personas, cohort weights, jitter, questionnaire mapping.

The numbers live in ``protocols/personas.yaml`` (every field spelled out there; these models have no
behavioural defaults). :func:`load_personas` reads and validates that file; errors name the file, the
field's location and the bad value, one per line, like the protocol loader.

Units: forces in N, times in s, rates in N/s, rumble intensities in [0, 1] (eq. 13), Likert offsets in
scale points.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, ValidationError, model_validator

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.base import Float, Int, StrictModel
from coadapt_study.protocol.files import MAX_PERSONAS_BYTES, load_yaml_file
from coadapt_study.protocol.loader import format_validation_errors, repo_protocols_dir
from coadapt_study.protocol.overrides import Override
from coadapt_study.protocol.persona_overrides import apply_persona_overrides

#: The persona file shipped beside the default protocol.
DEFAULT_PERSONAS_NAME = "personas.yaml"

Fraction = Annotated[Float, Field(ge=0.0, le=1.0)]
NonNeg = Annotated[Float, Field(ge=0.0)]
Positive = Annotated[Float, Field(gt=0.0)]

#: What a questionnaire item's answer is based on (see :mod:`coadapt_study.human.synthetic`):
#: - ``joystick_experience``, ``game_experience``, ``robot_experience``: the persona's traits;
#: - ``rumble_guidance``: fraction of episode ticks with perceivable rumble (no basis if none was felt);
#: - ``perceived_success``: mean perceived rumble in the episodes' late parts (no basis if none was felt);
#: - ``difficulty``: 1 - perceived success;
#: - ``improvement``: rise of perceived success from the first to the last episode;
#: - ``control``: 1 - dominance (eq. 14) of the last episodes (falls as the robot took over);
#: - ``contribution``: 1 - mean dominance over all episodes;
#: - ``trust``: dominance of the last episodes (the robot was seen doing the work);
#: - ``overall``: mean of control and perceived success (those with a basis).
AnswerSource = Literal[
    "joystick_experience",
    "game_experience",
    "robot_experience",
    "rumble_guidance",
    "perceived_success",
    "difficulty",
    "improvement",
    "control",
    "contribution",
    "trust",
    "overall",
]


class DelayRange(StrictModel):
    """Reaction delay: each participant's delay is drawn uniformly from ``[low_s, high_s]``, s."""

    low_s: Annotated[Float, Field(gt=0.0, le=1.0)]
    high_s: Annotated[Float, Field(gt=0.0, le=1.0)]

    @model_validator(mode="after")
    def _ordered(self) -> DelayRange:
        if self.high_s < self.low_s:
            raise ValueError(f"high_s ({self.high_s}) must be >= low_s ({self.low_s})")
        return self


class MotorConfig(StrictModel):
    """The hand on the stick: noise, slow drift and speed limit of the press force."""

    noise_sd_n: NonNeg = Field(description="white motor noise on the press force, sd per agent tick, N")
    drift_sd_n: NonNeg = Field(description="stationary sd of the slow (Ornstein-Uhlenbeck) drift, N")
    drift_tau_s: Positive = Field(description="time constant of the drift, s")
    slew_limit_n_per_s: Positive = Field(description="fastest change of the intended press force, N/s")


class PerceptionConfig(StrictModel):
    """Feeling the rumble: absolute threshold, Weber-like threshold on changes, integration time."""

    rumble_threshold: Fraction = Field(description="weakest rumble intensity felt at all (0..1)")
    weber_fraction: Fraction = Field(description="smallest noticeable change as a fraction of the rumble")
    integration_s: Positive = Field(description="the felt rumble is the mean over this window, s")
    flicker_fraction: NonNeg = Field(
        description="a change must also exceed this fraction of the rumble's flicker (its sd over the "
        "integration window) to be noticed: a flickering vibration masks small changes"
    )


class SearchConfig(StrictModel):
    """Within an episode: sweep while nothing is felt, then hill-climb on the felt rumble."""

    sweep_rate_n_per_s: Positive = Field(description="speed of the search sweep while nothing is felt, N/s")
    climb_step_n: Positive = Field(description="first hill-climb step, N")
    step_shrink: Annotated[Float, Field(gt=0.0, lt=1.0)] = Field(
        description="the step is multiplied by this at every reversal"
    )
    min_step_n: Positive = Field(description="smallest hill-climb step, N")
    settle_s: NonNeg = Field(description="wait after a step (besides the reaction delay) before judging, s")
    converge_reversals: Annotated[Int, Field(ge=1)] = Field(
        description="reversals (the rumble weakened noticeably) after which it holds its best input"
    )
    plateau_steps: Annotated[Int, Field(ge=1)] = Field(
        description="consecutive steps without a noticeable change after which it holds its best input, "
        "once the rumble feels at least plateau_feel x how it felt at its best input in earlier episodes"
    )
    plateau_feel: Fraction = Field(description="see plateau_steps")
    resume_drop: Annotated[Float, Field(ge=1.0)] = Field(
        description="while holding, a drop of this many just-noticeable differences restarts the climb"
    )

    @model_validator(mode="after")
    def _steps_ordered(self) -> SearchConfig:
        if self.min_step_n > self.climb_step_n:
            raise ValueError(f"min_step_n ({self.min_step_n}) must be <= climb_step_n ({self.climb_step_n})")
        return self


class LearningConfig(StrictModel):
    """Across episodes: memory of the best input, prior guess, exploration, easing off."""

    memory_weight: Fraction = Field(description="weight of the latest best input in the remembered one")
    prior_guess_mean_n: NonNeg = Field(description="mean of the first guess of the needed press force, N")
    prior_guess_sd_n: NonNeg = Field(description="sd of that guess across participants, N")
    explore_sd_n: NonNeg = Field(description="random change of the guess after an episode without rumble, N")
    easing_gain: NonNeg = Field(description="N of own input given up per N of estimated robot press gained")
    rumble_expectation: Fraction = Field(description="initial belief that searching will reveal a rumble")
    expectation_decay: Fraction = Field(description="belief factor after an episode without any rumble felt")
    search_min_expectation: Fraction = Field(description="it sweeps only while its belief is at least this")
    judge_fraction: Annotated[Float, Field(gt=0.0, le=1.0)] = Field(
        description="late fraction of an episode used to judge the rumble and the robot's share"
    )
    gauge_settle_s: NonNeg = Field(
        description="reads the robot's press off the dominance gauge once its input was steady this long, s"
    )
    steady_range_n: NonNeg = Field(description="its input counts as steady while it varies less than this, N")
    robot_gain_jnd: Fraction = Field(
        description="smallest relative change of the robot's press read off the gauge that it believes "
        "(a rise makes it ease off by easing_gain x the rise)"
    )


class VisionConfig(StrictModel):
    """Seeing the contact marker (the red sphere where the tool touches the surface).

    The marker is seen through the same reaction delay as the rumble is felt. With no marker visible and
    no rumble felt, the tool is plainly off the surface: it presses harder at ``push_rate_n_per_s`` (up to
    its maximum) until it sees contact again, and remembers the press that brought the contact back.
    """

    push_rate_n_per_s: Positive = Field(
        description="how fast it presses harder while it sees no contact and feels no rumble, N/s"
    )


class HandoverConfig(StrictModel):
    """Handing the task over: starting a little lower each episode, and letting go (judged by the rumble)
    to see whether the robot holds the target alone."""

    from_episode: Annotated[Int, Field(ge=1)] = Field(
        description="first episode of a task in which it hands over (starts lower, tries letting go)"
    )
    fade_fraction: Fraction = Field(
        description="it starts each such episode this fraction below its remembered input or guess"
    )
    hold_s: NonNeg = Field(description="it holds its best input this long before it starts letting go, s")
    release_rate_n_per_s: Positive = Field(description="how fast it lets go, N/s")


class EndEarlyConfig(StrictModel):
    """When the participant judges that the robot can do the task alone ("end early").

    With a rumble to go on (it felt one in this task): the rumble of the episode's last ``late_s`` stays
    strong while its own input there is small. Without (it never felt one): only the gauge, when the
    episode dominance has plateaued high. Never before ``min_episodes`` episodes of the task.
    """

    min_episodes: Annotated[Int, Field(ge=1)] = Field(
        description="never ends a task before this many episodes"
    )
    late_s: Positive = Field(description="the last part of an episode it judges, s")
    rumble_strong_fraction: Fraction = Field(
        description="strong: late felt rumble >= this x the rumble it remembers at its best input"
    )
    rumble_strong_min: Fraction = Field(description="... and at least this (0..1) in any case")
    small_input_fraction: Fraction = Field(
        description="small: late own input <= this x the largest input that made the rumble strongest"
    )
    rumble_episodes: Annotated[Int, Field(ge=1)] = Field(
        description="consecutive episodes with strong rumble at small input before it ends early"
    )
    plateau_dominance: Fraction = Field(
        description="no rumble: late episode dominance (eq. 14) at least this"
    )
    plateau_rise: Fraction = Field(
        description="... and no longer rising: at most this above the highest of the earlier episodes"
    )
    plateau_episodes: Annotated[Int, Field(ge=1)] = Field(
        description="consecutive such (high, no longer rising) episodes before it ends early"
    )


class AnswerTendency(StrictModel):
    """Traits and response style for the questionnaires."""

    joystick_experience: Fraction
    game_experience: Fraction
    robot_experience: Fraction
    likert_bias: Annotated[Float, Field(ge=-2.0, le=2.0)] = Field(description="offset, scale points")
    likert_noise_sd: NonNeg = Field(description="response noise, scale points")
    skip_optional_prob: Fraction = Field(description="probability of skipping an optional item")
    choices: dict[str, str] = Field(default_factory=dict, description="item id -> option text")
    comments: dict[str, str] = Field(default_factory=dict, description="item id -> free-text answer")
    default_comment: Annotated[str, Field(min_length=1)]


class PersonaParams(StrictModel):
    """One persona: every parameter of a :class:`~coadapt_study.human.synthetic.SyntheticParticipant`."""

    description: Annotated[str, Field(min_length=1)]
    reaction_delay_s: DelayRange
    motor: MotorConfig
    perception: PerceptionConfig
    search: SearchConfig
    vision: VisionConfig
    learning: LearningConfig
    handover: HandoverConfig
    end_early: EndEarlyConfig
    answers: AnswerTendency


#: Sections of :class:`PersonaParams` whose numbers may be jittered per participant.
JitterSection = Literal[
    "reaction_delay_s",
    "motor",
    "perception",
    "search",
    "vision",
    "learning",
    "handover",
    "end_early",
    "answers",
]


class JitterConfig(StrictModel):
    """Per-participant variation: each float of the listed sections times ``exp(relative_sd · z)``."""

    relative_sd: Annotated[Float, Field(ge=0.0, le=1.0)]
    sections: list[JitterSection]


class QuestionnaireMapping(StrictModel):
    """Which :data:`AnswerSource` each Likert item's answer is based on."""

    sources: dict[str, AnswerSource] = Field(description="item id -> source")
    default_source: AnswerSource = Field(description="source of Likert items not listed")
    unknown_score: Fraction = Field(
        description="score (0..1) when a source has no basis, e.g. never felt rumble"
    )


class PersonaSet(StrictModel):
    """All personas, the cohort mix and the per-participant jitter (``protocols/personas.yaml``)."""

    default: str = Field(description="persona of the plain 'synthetic' device")
    personas: dict[str, PersonaParams] = Field(min_length=1)
    cohort_weights: dict[str, NonNeg]
    jitter: JitterConfig
    questionnaire: QuestionnaireMapping

    @model_validator(mode="after")
    def _names_known(self) -> PersonaSet:
        names = sorted(self.personas)
        if self.default not in self.personas:
            raise ValueError(f"default persona {self.default!r} is not one of {names}")
        unknown = sorted(set(self.cohort_weights) - set(self.personas))
        if unknown:
            raise ValueError(f"cohort_weights names unknown personas {unknown}; valid: {names}")
        if sum(self.cohort_weights.values()) <= 0.0:
            raise ValueError("cohort_weights must have a positive sum")
        return self

    @property
    def names(self) -> list[str]:
        """Persona names, sorted."""
        return sorted(self.personas)

    def persona(self, name: str) -> PersonaParams:
        """The persona called ``name``; :class:`ProtocolError` naming it and the valid names otherwise."""
        try:
            return self.personas[name]
        except KeyError:
            raise ProtocolError(f"unknown persona {name!r}; valid: {', '.join(self.names)}") from None


def default_personas_path() -> Path:
    """``personas.yaml`` in the protocols folder (beside the default protocol)."""
    return repo_protocols_dir() / DEFAULT_PERSONAS_NAME


def load_personas(path: str | Path | None = None, overrides: Sequence[Override] = ()) -> PersonaSet:
    """Read and validate a persona file (the shipped one when ``path`` is None), with the persona
    overrides ``overrides`` (``--set personas.NAME.SECTION.FIELD=VALUE``,
    :mod:`~coadapt_study.protocol.persona_overrides`) written in before validation.

    Raises:
        ProtocolError: missing or unreadable file, invalid YAML, a malformed override, or a value out of
            range (one line per error: ``file: field.location: message (got value)``; with overrides,
            the file is named with them).
    """
    p = Path(path) if path is not None else default_personas_path()
    data = load_yaml_file(p, limit=MAX_PERSONAS_BYTES, what="persona file")
    if not isinstance(data, dict):
        raise ProtocolError(f"{p}: the top level must be a mapping, got {type(data).__name__}")
    data = apply_persona_overrides(data, overrides, str(p))
    where = " ".join([str(p), *(o.label for o in overrides)])
    try:
        return PersonaSet.model_validate(data)
    except ValidationError as exc:
        lines = format_validation_errors(where, exc)
        if overrides:  # an override for ``all`` fails once per persona: say it once
            lines = list({line.split(": ", 2)[-1]: line for line in reversed(lines)}.values())[::-1]
        raise ProtocolError("\n".join(lines)) from None
