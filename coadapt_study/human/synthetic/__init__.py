"""A synthetic participant: a model of a person on the PS4 pad, seeded and as fast as the CPU allows.

The device is :class:`SyntheticParticipant` (:mod:`.participant`), a thin façade composing small parts,
each with one job (parameters: :class:`~coadapt_study.protocol.synthetic.PersonaParams`, numbers in
``protocols/personas.yaml``):

- :mod:`.perception`: what it feels (rumble through the reaction delay and integration window, absolute and
  Weber thresholds masked by flicker) and sees (contact marker, its own input, the dominance gauge);
- :mod:`.motor`: the hand (slew limit, OU drift, noise, clipping);
- :mod:`.search`: within an episode, the search state machine (sweep, hill-climb, hold, let go, push for
  contact), an :class:`~.search.EpisodeSearch` made fresh each episode;
- :mod:`.memory`: across episodes, per task (best input, feel, guess, robot estimate, contact floor) and
  across tasks (its belief in a rumble);
- :mod:`.judgement`: when the robot can do it alone ("end early") and whether an episode ended on target;
- :mod:`.answers`: questionnaire answers, a pure function of its episodes, traits and an answer stream.
"""

from coadapt_study.human.synthetic.answers import Answer, EpisodeExperience, answer, source_scores
from coadapt_study.human.synthetic.participant import SyntheticParticipant, make_synthetic_device

__all__ = [
    "Answer",
    "EpisodeExperience",
    "SyntheticParticipant",
    "answer",
    "make_synthetic_device",
    "source_scores",
]
