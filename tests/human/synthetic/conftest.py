"""Persona parameters for the synthetic participant's part tests."""

from __future__ import annotations

from typing import Any

import pytest

from coadapt_study.protocol.synthetic import PersonaParams, load_personas

TICK_S = 0.02  # the protocol's 50 Hz agent tick


def with_section(params: PersonaParams, section: str, **values: Any) -> PersonaParams:
    """``params`` with some numbers of one section replaced (validated like the persona file)."""
    updated = getattr(params, section).model_copy(update=values)
    return PersonaParams.model_validate(params.model_dump() | {section: updated.model_dump()})


@pytest.fixture
def attentive() -> PersonaParams:
    return load_personas().persona("attentive")
