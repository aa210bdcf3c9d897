"""The base of every protocol model and its number types: frozen, no unknown fields, strict, finite.

- Unknown fields are refused (a typo in a protocol is an error, not an ignored key).
- Numbers are strict (:data:`Float`, :data:`Int`, :data:`Bool`, pydantic's ``Strict``): a quoted
  ``"0.0003"`` or a ``true`` where a number belongs is refused, never coerced; a YAML integer where a
  float belongs is a float (``87`` N m is ``87.0``), a YAML float where an integer belongs is refused.
- ``allow_inf_nan=False`` rejects ``.nan`` and ``.inf`` in every float field (nested tuples and lists
  included): a NaN passes every comparison-based bound (``nan > 0`` and ``nan <= 1`` are both False, so
  ``Field(gt=0)`` alone would not catch ``nan`` in every check) and makes ``min(1.0, nan)`` 1.0.
- Every number has an upper bound from physics or the study (see each section's docstring).
- Every field has a description (with its unit), which the JSON Schema carries to the user's editor.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Strict

#: A protocol float: an int or a float in the file, never a string or a truth value.
Float = Annotated[float, Strict()]
#: A protocol integer: an int in the file, never a float, a string or a truth value.
Int = Annotated[int, Strict()]
#: A protocol truth value: ``true`` or ``false`` in the file, never ``1`` or ``"yes"``.
Bool = Annotated[bool, Strict()]


class StrictModel(BaseModel):
    """A frozen pydantic model that refuses unknown fields (typos in a protocol are errors)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
