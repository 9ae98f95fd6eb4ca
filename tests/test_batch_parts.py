"""The batch table on disk (recopt.batch.parts): Arrow columns built from numpy buffers,
part files, and the merge into CSV and Parquet.

References: ``pyarrow.array`` with the table's casts (float(), int(), bool(), str()) for
the columns, which must be equal value for value and null for null; pyarrow's own CSV
writer over the whole table for the merged CSV, which must be equal byte for byte.
"""

import math
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pytest

from helpers import problem_path
from recopt.batch import BatchOptions, load_sweep
from recopt.batch.case import columns
from recopt.batch.parts import (
    TableMerge,
    arrow_array,
    arrow_schema,
    column_values,
    csv_rows,
    done_ids,
    merge_parts,
    parquet_part,
    read_part,
    si_table,
    write_part,
)
from recopt.batch.vector import chunk_table

_CASTS = {"float": (float, pa.float64()), "int": (int, pa.int64()), "bool": (bool, pa.bool_()),
          "string": (str, pa.string())}
_VALUES = {
    "float": [1.5, None, math.nan, -0.0, 3, True, "2.25", 1e308, math.inf],
    "int": [1, None, 2.0, True, "7", -(2**63), 2**63 - 1],
    "bool": [True, None, 0, 1.5, "", "no", False],
    "string": ["a", None, "", "tëxt ∑", 12, 1.5, None, "x" * 1000],
}


def _key(value):
    """A value as the table holds it: NaN equal to NaN, -0.0 apart from 0.0."""
    if isinstance(value, float):
        return ("nan",) if math.isnan(value) else (value, math.copysign(1.0, value))
    return value


@pytest.mark.parametrize("kind", list(_VALUES))
@pytest.mark.parametrize("nulls", [True, False])
def test_arrow_array_equals_pyarrow_array_with_the_casts(kind, nulls):
    values = [v for v in _VALUES[kind] if nulls or v is not None]
    cast, arrow_type = _CASTS[kind]
    got = arrow_array(values, kind)
    got.validate(full=True)
    expected = pa.array([None if v is None else cast(v) for v in values], arrow_type)
    assert got.type == expected.type and got.null_count == expected.null_count
    assert [_key(v) for v in got.to_pylist()] == [_key(v) for v in expected.to_pylist()]
    assert arrow_array([], kind).equals(pa.array([], arrow_type))


_NUMPY = {"float": np.array([1.5, np.nan, -0.0, np.inf, 3.0, -1e308]),
          "int": np.array([1, -(2**63), 2**63 - 1, 0, 7, -5]),
          "bool": np.array([True, False, True, False, True, True])}


@pytest.mark.parametrize("kind", list(_NUMPY))
@pytest.mark.parametrize("layout", ["plain", "masked", "strided", "all masked"])
def test_arrow_array_of_a_numpy_column_equals_that_of_its_list(kind, layout):
    # the reference is the list path above (its values as column_values lists them, None
    # where masked): the same values, nulls and buffers, so the part files are the same
    values = _NUMPY[kind]
    column = {"plain": values, "strided": np.repeat(values, 2)[::2],
              "masked": np.ma.masked_array(values, [False, True, False, True, False, False]),
              "all masked": np.ma.masked_all(len(values), dtype=values.dtype)}[layout]
    got, expected = arrow_array(column, kind), arrow_array(column_values(column), kind)
    got.validate(full=True)
    assert got.type == expected.type and got.null_count == expected.null_count
    assert [b and b.to_pybytes() for b in got.buffers()] == \
        [b and b.to_pybytes() for b in expected.buffers()]


def test_arrow_array_refuses_what_the_cast_refuses():
    with pytest.raises(ValueError):
        arrow_array([1, "one"], "int")
    with pytest.raises(OverflowError):
        arrow_array([2**64], "int")


@pytest.mark.slow  # a fresh interpreter that imports numpy, pyarrow and the batch: over 0.5 s
def test_a_design_chunk_imports_no_pandas():
    # pyarrow.array imports pandas (some 0.3 s of CPU) in every worker; the batch's
    # columns and part files do without it
    code = ("import sys\nfrom recopt.batch import BatchOptions, load_sweep\n"
            "from recopt.batch.parts import write_part, csv_rows, parquet_part\n"
            "from recopt.batch.vector import chunk_table\nimport tempfile\n"
            f"s = load_sweep({str(problem_path('sweeps/rpv_lhs_small.toml'))!r})\n"
            "t = chunk_table(s, range(min(s.size, 50)), BatchOptions())\n"
            "write_part(tempfile.mkdtemp(), t, csv_rows(t), parquet_part(t))\n"
            "print('pandas' in sys.modules)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip() == "False", done.stderr


@pytest.mark.parametrize("units", ["report", "si"])
def test_merge_concatenates_worker_csv_rows_as_the_csv_writer_writes(tmp_path, units):
    sweep = load_sweep(problem_path("sweeps/rpv_lhs_small.toml"))
    options = BatchOptions(units=units)
    cols = columns(sweep, options)
    schema = arrow_schema(cols)
    n = min(sweep.size, 60)
    tables = [chunk_table(sweep, range(a, min(a + 25, n)), BatchOptions()) for a in
              range(0, n, 25)]
    parts = tmp_path / "parts"
    parts.mkdir()
    for k, table in enumerate(tables):  # parts without their CSV rows or Parquet file (a
        # run that wrote no CSV or no Parquet, resumed with it): encoded at the merge
        write_part(parts, table, csv_rows(table, units) if k != 1 else None,
                   parquet_part(table, units) if k != 2 else None)
    out, parquet = tmp_path / "t.csv", tmp_path / "t.parquet"
    assert merge_parts(parts, str(out), str(parquet), schema, units) == [str(out),
                                                                         str(parquet)]
    whole = pa.concat_tables(tables)
    if units == "si":
        whole = si_table(whole)
    reference = tmp_path / "reference.csv"
    pacsv.write_csv(whole, reference)
    assert out.read_bytes() == reference.read_bytes()
    import pyarrow.parquet as pq

    assert pq.read_table(parquet).equals(whole)
    # the parts' Parquet files joined: pyarrow's writer over the same tables, byte for byte
    with pq.ParquetWriter(tmp_path / "reference.parquet", whole.schema) as writer:
        for table in tables:
            writer.write_table(si_table(table) if units == "si" else table)
    assert parquet.read_bytes() == (tmp_path / "reference.parquet").read_bytes()
    assert read_part(sorted(parts.glob("part-*.arrow"))[0]).equals(tables[0])


def test_a_report_units_parquet_part_is_the_table_and_merges_as_an_arrow_one(tmp_path):
    # reference: the same chunks as Arrow IPC parts beside their Parquet files, merged
    sweep = load_sweep(problem_path("sweeps/rpv_lhs_small.toml"))
    schema = arrow_schema(columns(sweep, BatchOptions()))
    tables = [chunk_table(sweep, range(a, a + 10), BatchOptions()) for a in (0, 10, 20)]
    outputs = {}
    for layout in ("arrow", "parquet"):
        parts = tmp_path / layout
        parts.mkdir()
        for k, table in enumerate(tables):  # the second without its CSV rows: from the table
            write_part(parts, table, csv_rows(table) if k != 1 else None, parquet_part(table),
                       parquet_is_table=layout == "parquet")
        out, parquet = tmp_path / f"{layout}.csv", tmp_path / f"{layout}.parquet"
        merge_parts(parts, str(out), str(parquet), schema)
        outputs[layout] = out.read_bytes(), parquet.read_bytes()
    parts = tmp_path / "parquet"
    assert not list(parts.glob("*.arrow")), "a second copy of the table was written"
    first = parts / "part-000000000000.parquet"
    assert read_part(first).equals(tables[0])
    assert done_ids(parts) == set(range(30))
    assert outputs["parquet"] == outputs["arrow"]
    # in SI units a Parquet file is not the table: one without its Arrow file is a chunk
    # stopped before it finished
    assert done_ids(parts, "si") == set()


def test_streamed_merge_keeps_case_order_whatever_order_the_parts_finish_in(tmp_path):
    # reference: the merge of the same parts all at once (merge_parts), byte for byte
    sweep = load_sweep(problem_path("sweeps/rpv_lhs_small.toml"))
    schema = arrow_schema(columns(sweep, BatchOptions()))
    n = min(sweep.size, 60)
    tables = [chunk_table(sweep, range(a, min(a + 10, n)), BatchOptions()) for a in
              range(0, n, 10)]
    parts = tmp_path / "parts"
    parts.mkdir()
    write_part(parts, tables[0], csv_rows(tables[0]))  # on disk before: a resumed batch
    out, parquet = tmp_path / "t.csv", tmp_path / "t.parquet"
    merge = TableMerge(parts, str(out), str(parquet), schema,
                       [t.column("case_id")[0].as_py() for t in tables[1:]])
    for table in reversed(tables[1:]):
        write_part(parts, table, csv_rows(table), parquet_part(table))
        merge.finished(table.column("case_id")[0].as_py())
    assert not out.exists() and not parquet.exists(), "outputs appear only once complete"
    assert merge.close() == [str(out), str(parquet)]
    ref_csv, ref_parquet = tmp_path / "r.csv", tmp_path / "r.parquet"
    merge_parts(parts, str(ref_csv), str(ref_parquet), schema)
    assert out.read_bytes() == ref_csv.read_bytes()
    import pyarrow.parquet as pq

    assert pq.read_table(parquet).equals(pa.concat_tables(tables))
    assert pq.read_table(parquet).equals(pq.read_table(ref_parquet))


def test_a_merge_missing_a_part_refuses_to_close_and_aborts_cleanly(tmp_path):
    sweep = load_sweep(problem_path("sweeps/rpv_lhs_small.toml"))
    schema = arrow_schema(columns(sweep, BatchOptions()))
    parts = tmp_path / "parts"
    parts.mkdir()
    out = tmp_path / "t.csv"
    merge = TableMerge(parts, str(out), None, schema, [0, 10])
    write_part(parts, chunk_table(sweep, range(10, 20), BatchOptions()))
    merge.finished(10)
    with pytest.raises(RuntimeError, match="from case 0 on"):
        merge.close()
    merge.abort()
    assert list(tmp_path.iterdir()) == [parts], "no output or temporary file is left"
