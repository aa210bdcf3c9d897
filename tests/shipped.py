"""Protocol sections for tests: the shipped protocol's, with a few settings changed and validated again."""

from __future__ import annotations

from typing import Any, TypeVar

from pydantic import BaseModel

M = TypeVar("M", bound=BaseModel)


def changed(section: M, **changes: Any) -> M:
    """``section`` (e.g. ``shipped_protocol().human.feedback``) with ``changes`` applied and validated, as a
    protocol file differing in those fields would give it (a protocol section has no defaults to fill)."""
    return type(section).model_validate(section.model_dump() | changes)
