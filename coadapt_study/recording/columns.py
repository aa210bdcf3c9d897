"""The documented column: how a recorded column's type, unit and meaning are written down once.

A record dataclass (:class:`~coadapt_study.recording.records.StepRecord`,
:class:`~coadapt_study.recording.records.EpisodeRecord`) declares each field with :func:`column`, which
keeps the unit and the description in the field's metadata; :func:`record_columns` reads them back as
:class:`Column` values. Files without a record dataclass (questionnaires, the registry, run curves) list
their :class:`Column` values directly. Everything else (the data dictionaries of ``records.py``, the
Parquet field metadata, the Frictionless descriptors, the documentation's data reference) is derived.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

#: Table-Schema type of a record field's annotation (a vector field's elements are numbers).
TABLE_TYPES: dict[str, str] = {"str": "string", "int": "integer", "float": "number", "bool": "boolean",
                               "tuple": "number"}  # fmt: skip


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
