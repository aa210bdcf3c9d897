"""The documented column: how a recorded column's type, unit and meaning are written down once.

A record dataclass (:class:`~coadapt_study.recording.records.StepRecord`,
:class:`~coadapt_study.recording.records.EpisodeRecord`) declares each field with :func:`column`, which
keeps the unit and the description in the field's metadata; :func:`record_columns` reads them back as
:class:`Column` values. Files without a record dataclass (questionnaires, the registry, run curves) list
their :class:`Column` values directly. The reward terms' columns are the rows of the reward-term table
(:mod:`coadapt_study.reward_terms`), inserted into a record by :func:`with_reward_terms`. Everything
else (the data dictionary of ``dictionary.py``, the Parquet field metadata, the Frictionless
descriptors, the documentation's data reference) is derived.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

from coadapt_study.reward_terms import REWARD_TERMS

#: Table-Schema type of a record field's annotation (a vector field's elements are numbers).
TABLE_TYPES: dict[str, str] = {
    "str": "string",
    "int": "integer",
    "float": "number",
    "bool": "boolean",
    "tuple": "number",
}


class FieldDoc(NamedTuple):
    """A column's Table-Schema type (string, integer, number, boolean), unit ('' if none) and meaning."""

    type: str
    unit: str
    description: str


@dataclass(frozen=True, slots=True)
class Column:
    """One documented column of a recorded file.

    ``unit`` is '' for a column without one (ids, counts, flags, text) and '1' for a dimensionless
    quantity (a ratio, a normalised value, a reward).
    """

    name: str
    type: str
    unit: str
    description: str

    @property
    def doc(self) -> FieldDoc:
        """The column's type, unit and description."""
        return FieldDoc(self.type, self.unit, self.description)


def column(unit: str, description: str, **options: Any) -> Any:
    """A record dataclass field documenting its column: ``unit`` and ``description`` go into the field's
    metadata, as does ``column=`` (the file's column name, where it differs from the field's name); other
    ``options`` (``default=``) go to :func:`dataclasses.field`."""
    metadata = {"unit": unit, "description": description}
    if "column" in options:
        metadata["column"] = options.pop("column")
    return field(metadata=metadata, **options)


def with_reward_terms(after: str, suffix: str = "") -> Callable[[type], type]:
    """Insert one float field per row of the reward-term table (:mod:`coadapt_study.reward_terms`, in its
    order) after the field ``after`` of the decorated class, before ``dataclass`` reads its fields: each
    documented with the term's unit and description, plus ``suffix`` (how the file aggregates it)."""

    def insert(cls: type) -> type:
        annotations: dict[str, Any] = {}
        for name, kind in cls.__annotations__.items():
            annotations[name] = kind
            if name == after:
                for term in REWARD_TERMS:
                    annotations[term.name] = "float"
                    setattr(cls, term.name, column(term.unit, term.description + suffix))
        cls.__annotations__ = annotations
        return cls

    return insert


def record_columns(record: type) -> tuple[Column, ...]:
    """The documented columns of a record dataclass in field order, named as in the file. A field
    declared without :func:`column` gets an empty unit and description (a test catches that)."""
    return tuple(
        Column(
            f.metadata.get("column", f.name),
            TABLE_TYPES.get(str(f.type), str(f.type)),
            f.metadata.get("unit", ""),
            f.metadata.get("description", ""),
        )
        for f in fields(record)
    )


def table(*columns: tuple[str, str, str, str]) -> tuple[Column, ...]:
    """Columns from ``(name, type, unit, description)`` tuples (a file without a record dataclass)."""
    return tuple(Column(*c) for c in columns)
