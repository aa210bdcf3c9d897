"""The synthetic participant's questionnaire answers: a pure function of what it experienced.

Each :data:`~coadapt_study.protocol.synthetic.AnswerSource` gets a score in [0, 1] from the persona's traits
(``answers``: joystick, game and robot experience) or from its episodes (:func:`source_scores`; the sources'
meanings are listed in :mod:`coadapt_study.protocol.synthetic`); a source without a basis (e.g. vibration
items for someone who never felt a rumble) has none and gives ``unknown_score``. A Likert item's answer is
``1 + (scale-1)·score + likert_bias + noise``, rounded and clipped to the scale; a choice item takes the
persona's option (a random one if it has none that fits); free text is the persona's comment. Optional
items are skipped (None) with ``skip_optional_prob``.

:func:`answer` keeps no state: the same experience, parameters and generator state give the same answers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from coadapt_study.protocol.study import ChoiceItem, FreeTextItem, LikertItem, Questionnaire
from coadapt_study.protocol.synthetic import AnswerSource, AnswerTendency, QuestionnaireMapping

#: An answer: a Likert point, a choice option's text, free text, or None for a skipped optional item.
Answer = int | str | None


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


def source_scores(
    experience: Sequence[EpisodeExperience], params: AnswerTendency
) -> dict[AnswerSource, float | None]:
    """Each answer source in [0, 1] from traits and experience; None where it has no basis."""
    a = params
    eps = experience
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


def answer(
    experience: Sequence[EpisodeExperience],
    params: AnswerTendency,
    rng: np.random.Generator,
    questionnaire: Questionnaire,
    mapping: QuestionnaireMapping,
) -> dict[str, Answer]:
    """Answers to every item of ``questionnaire``: Likert 1..scale, a choice option, text, or None.

    Args:
        experience: its episodes so far, in order.
        params: its traits and response style.
        rng: the answer stream (response noise, skips, random choices); the only thing it changes.
        questionnaire: the items.
        mapping: which source each Likert item's answer is based on.
    """
    a = params
    scores = source_scores(experience, params)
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
