"""The steps Parquet file of one episode: the scalar step columns typed as the contract says, then each
vector field as float64 columns ``<name>_0 ..``, every field carrying its unit and description as
field metadata (from :mod:`.records`)."""

from __future__ import annotations

import io
from dataclasses import fields
from operator import attrgetter

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from coadapt_study.errors import RecordingError
from coadapt_study.recording.dictionary import step_field_doc
from coadapt_study.recording.records import STEP_COLUMNS, VECTOR_FIELDS, StepRecord

_ARROW_TYPES = {"str": pa.string(), "int": pa.int64(), "float": pa.float64(), "bool": pa.bool_()}
#: A StepRecord's values in file order: the scalar columns, then the vector fields.
step_values = attrgetter(*STEP_COLUMNS, *VECTOR_FIELDS)


def _documented(name: str, type_: pa.DataType) -> pa.Field:
    """A Parquet field carrying the contract's unit and description as field metadata."""
    doc = step_field_doc(name)
    return pa.field(name, type_, metadata={"unit": doc.unit, "description": doc.description})


def arrow_schema() -> pa.Schema:
    """Parquet schema of the scalar step columns, from StepRecord's annotations, with units."""
    try:
        return pa.schema(
            [
                _documented(f.name, _ARROW_TYPES[str(f.type)])
                for f in fields(StepRecord)
                if f.name in STEP_COLUMNS
            ]
        )
    except KeyError as exc:
        raise RecordingError(f"records.StepRecord: field type {exc} has no Parquet mapping") from None


def steps_parquet_bytes(rows: list[tuple] | list[StepRecord]) -> bytes:
    """A steps Parquet file from StepRecords or their value tuples (scalars, then the vector fields):
    STEP_COLUMNS typed, then each vector field as float64 columns ``<name>_0 ..``, all with units."""
    tuples = [step_values(r) if isinstance(r, StepRecord) else r for r in rows]
    schema = arrow_schema()
    n_scalar = len(STEP_COLUMNS)
    width = n_scalar + len(VECTOR_FIELDS)
    if any(len(t) != width for t in tuples):
        raise RecordingError(f"steps rows must have {width} values (scalars and vectors)")
    columns = list(zip(*tuples, strict=True)) if tuples else [[] for _ in range(width)]
    arrays = [pa.array(columns[i], type=schema.field(i).type) for i in range(n_scalar)]
    out_fields = list(schema)
    for name, values in zip(VECTOR_FIELDS, columns[n_scalar:], strict=True):
        try:
            matrix = np.asarray(values, dtype=np.float64).reshape(len(values), -1) if len(values) else None
        except ValueError:
            raise RecordingError(f"steps column {name}: the vectors differ in length between ticks") from None
        if matrix is None or matrix.shape[1] == 0:
            continue
        for k in range(matrix.shape[1]):
            out_fields.append(_documented(f"{name}_{k}", pa.float64()))
            arrays.append(pa.array(matrix[:, k]))
    table = pa.Table.from_arrays(arrays, schema=pa.schema(out_fields))
    buf = io.BytesIO()
    pq.write_table(table, buf)
    return buf.getvalue()
