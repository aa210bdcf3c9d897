"""columns.py: a record field's unit and description live in its metadata and are read back from there."""

from __future__ import annotations

from dataclasses import dataclass

from coadapt_study.recording.columns import Column, FieldDoc, column, record_columns, table


@dataclass(frozen=True, slots=True)
class _Row:
    who: str = column("", "who it was")
    force_n: float = column("N", "a force")
    total: float = column("1", "a sum", column="sum")
    flags: tuple = column("1", "element {i}", default=())
    bare: int = 0


def test_record_columns_read_the_metadata_back_in_field_order_under_the_file_names():
    cols = record_columns(_Row)
    assert [c.name for c in cols] == ["who", "force_n", "sum", "flags", "bare"]
    assert cols[1] == Column("force_n", "number", "N", "a force")
    assert cols[0].type == "string" and cols[3].type == "number" and cols[4].type == "integer"
    assert cols[2].doc == FieldDoc("number", "1", "a sum")


def test_a_field_declared_without_column_has_no_description():
    bare = record_columns(_Row)[-1]
    assert bare.description == "" and bare.unit == ""


def test_column_keeps_dataclass_defaults_and_a_required_field_stays_required():
    assert _Row("x", 1.0, 2.0).flags == ()
    assert _Row("x", 1.0, 2.0, (1.0,)).flags == (1.0,)


def test_table_builds_columns_from_tuples():
    assert table(("a", "integer", "", "an a")) == (Column("a", "integer", "", "an a"),)
