"""Drawing a synthetic cohort: persona by the configured weights, per-participant jitter, seed.

Participant ``i`` of a cohort depends only on ``(seed, i)`` (a :class:`numpy.random.SeedSequence` child),
so a larger cohort with the same seed starts with the same participants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import annotated_types
import numpy as np
from pydantic import BaseModel, ValidationError

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.synthetic import (
    DelayRange,
    JitterConfig,
    PersonaParams,
    PersonaSet,
    load_personas,
)


@dataclass(frozen=True, slots=True)
class PersonaDraw:
    """One synthetic participant of a cohort.

    Attributes:
        index: 0-based position in the cohort.
        persona: the persona's name (a key of :attr:`PersonaSet.personas`).
        params: the persona's parameters after this participant's jitter.
        seed: seed of this participant's :class:`~coadapt_study.human.synthetic.SyntheticParticipant`.
    """

    index: int
    persona: str
    params: PersonaParams
    seed: int


def _clip_to_field(model: type[BaseModel], name: str, value: float) -> float:
    """``value`` clipped into the bounds (ge/gt/le/lt) declared on ``model.name``."""
    for bound in model.model_fields[name].metadata:
        if isinstance(bound, annotated_types.Ge):
            value = max(value, float(bound.ge))
        elif isinstance(bound, annotated_types.Gt):
            value = max(value, math.nextafter(float(bound.gt), math.inf))
        elif isinstance(bound, annotated_types.Le):
            value = min(value, float(bound.le))
        elif isinstance(bound, annotated_types.Lt):
            value = min(value, math.nextafter(float(bound.lt), -math.inf))
    return value


def _jitter_section(section: BaseModel, relative_sd: float, rng: np.random.Generator) -> BaseModel:
    """Each float field times ``exp(relative_sd · z)``, clipped to its bounds.

    A range (:class:`DelayRange`) is scaled by one factor, so it stays ordered; a section whose own
    cross-field check fails after independent factors is scaled by one shared factor instead.
    """
    cls = type(section)
    names = [n for n, v in section if isinstance(v, float)]
    data: dict[str, Any] = section.model_dump()
    if cls is not DelayRange:
        factors = np.exp(relative_sd * rng.standard_normal(len(names)))
        trial = {
            **data,
            **{n: _clip_to_field(cls, n, data[n] * f) for n, f in zip(names, factors, strict=True)},
        }
        try:
            return cls.model_validate(trial)
        except ValidationError:
            pass
    shared = math.exp(relative_sd * float(rng.standard_normal()))
    return cls.model_validate({**data, **{n: _clip_to_field(cls, n, data[n] * shared) for n in names}})


def jitter_params(params: PersonaParams, jitter: JitterConfig, rng: np.random.Generator) -> PersonaParams:
    """A copy of ``params`` with the numbers of ``jitter.sections`` varied by ``jitter.relative_sd``."""
    if jitter.relative_sd == 0.0 or not jitter.sections:
        return params
    updates = {s: _jitter_section(getattr(params, s), jitter.relative_sd, rng) for s in jitter.sections}
    return params.model_copy(update=updates)


def sample_cohort(n: int, seed: int, personas: PersonaSet | None = None) -> list[PersonaDraw]:
    """``n`` synthetic participants drawn with the persona set's cohort weights, deterministic for ``seed``.

    Args:
        n: cohort size (>= 0).
        seed: root seed (>= 0).
        personas: the persona set; the shipped ``protocols/personas.yaml`` when None.

    Raises:
        ProtocolError: ``n`` or ``seed`` negative, or the persona file is invalid.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ProtocolError(f"cohort size must be an int >= 0, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ProtocolError(f"cohort seed must be an int >= 0, got {seed!r}")
    ps = personas if personas is not None else load_personas()
    names = [name for name in sorted(ps.cohort_weights) if ps.cohort_weights[name] > 0.0]
    weights = np.array([ps.cohort_weights[name] for name in names])
    weights /= weights.sum()
    draws = []
    for index, child in enumerate(np.random.SeedSequence(seed).spawn(n)):
        rng = np.random.default_rng(child)
        name = names[int(rng.choice(len(names), p=weights))]
        params = jitter_params(ps.personas[name], ps.jitter, rng)
        participant_seed = int(child.generate_state(1, dtype=np.uint32)[0])
        draws.append(PersonaDraw(index=index, persona=name, params=params, seed=participant_seed))
    return draws
