"""The base of every protocol model: frozen, no unknown fields, validated on construction."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class StrictModel(BaseModel):
    """A frozen pydantic model that refuses unknown fields (typos in a protocol are errors)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
