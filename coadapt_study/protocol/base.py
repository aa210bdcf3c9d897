"""The base of every protocol model: frozen, no unknown fields, finite numbers, validated on construction.

``allow_inf_nan=False`` rejects ``.nan`` and ``.inf`` in every float field (nested tuples and lists
included): a NaN passes every comparison-based bound (``nan > 0`` and ``nan <= 1`` are both False, so
``Field(gt=0)`` alone would not catch ``nan`` in every check) and makes ``min(1.0, nan)`` 1.0.
Every field also has an upper bound from physics or the study (see each section's docstring).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, model_validator


class StrictModel(BaseModel):
    """A frozen pydantic model that refuses unknown fields (typos in a protocol are errors)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_truth_value_for_a_number(cls, data: Any) -> Any:
        """``true``/``false`` where a number belongs is a typo, not 1 or 0 (pydantic would coerce it)."""
        if isinstance(data, dict):
            for name, value in data.items():
                field = cls.model_fields.get(name) if isinstance(name, str) else None
                if isinstance(value, bool) and field is not None and field.annotation in (float, int):
                    raise ValueError(f"{name}: expected a number, got {str(value).lower()}")
        return data
