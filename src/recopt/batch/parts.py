"""The batch table on disk: part files of finished chunks, resuming, the merged table."""

from __future__ import annotations

import os
from pathlib import Path

from recopt.problem import ProblemError

#: layout of the part files (named by their first case id); in the batch's fingerprint
PARTS_FORMAT = "parts: named by first case id\n"


def _arrow_schema(cols: dict):
    import pyarrow as pa

    kinds = {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "string": pa.string()}
    return pa.schema([(name, kinds[kind]) for name, kind in cols.items()])


def _to_table(rows, cols, schema):
    import pyarrow as pa

    data = {}
    for name, kind in cols.items():
        values = [r.get(name) for r in rows]
        if kind == "float":
            values = [None if v is None else float(v) for v in values]
        elif kind == "int":
            values = [None if v is None else int(v) for v in values]
        elif kind == "string":
            values = [None if v is None else str(v) for v in values]
        elif kind == "bool":
            values = [None if v is None else bool(v) for v in values]
        data[name] = values
    return pa.Table.from_pydict(data, schema=schema)


def table_from_columns(data, cols, schema):
    """A pyarrow table of ``data`` (column -> list of values, None for empty), with the
    types of ``cols``; values of another Python type are cast as :func:`_to_table` does."""
    import pyarrow as pa

    arrays = []
    for name, kind in cols.items():
        values = data[name]
        try:
            arrays.append(pa.array(values, type=schema.field(name).type))
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError):
            cast = {"float": float, "int": int, "string": str, "bool": bool}[kind]
            arrays.append(pa.array([None if v is None else cast(v) for v in values],
                                   type=schema.field(name).type))
    return pa.Table.from_arrays(arrays, schema=schema)


def _atomic_write_parquet(table, path):
    import pyarrow.parquet as pq

    from recopt.output.files import write_atomic

    write_atomic(path, lambda tmp: pq.write_table(table, tmp))


def _chunks(ids, size):
    """Contiguous runs of ``ids`` (sorted), cut into pieces of at most ``size``."""
    out, run = [], []
    for i in ids:
        if run and (i != run[-1] + 1 or len(run) >= size):
            out.append(run)
            run = []
        run.append(i)
    if run:
        out.append(run)
    return out


def part_path(parts_dir, first_case_id: int) -> Path:
    """The part file of the chunk that starts at ``first_case_id`` (chunks are disjoint
    runs of case ids, so the name is unique and sorts in case-id order)."""
    return Path(parts_dir) / f"part-{first_case_id:012d}.parquet"


def _done_ids(parts_dir):
    import pyarrow.parquet as pq

    done = set()
    for f in sorted(Path(parts_dir).glob("part-*.parquet")):
        done.update(pq.read_table(f, columns=["case_id"]).column("case_id").to_pylist())
    return done


def _check_folder(key, path):
    """ProblemError naming the folder of output ``path`` unless it exists and takes files."""
    import tempfile

    folder = Path(path).parent
    shown = str(folder) if str(folder) else "."
    if not folder.is_dir():
        raise ProblemError(key, str(path), f"the folder {shown!r} does not exist (create it "
                           "first)" if not folder.exists() else f"{shown!r} is not a folder")
    try:  # try it: permissions, read-only file systems and quotas all show here
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".recopt-probe-")
    except OSError as exc:
        raise ProblemError(key, str(path), f"the folder {shown!r} cannot be written "
                           f"({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)



def si_table(table, optimize=None):
    """``table`` (report units) in SI: every column with a unit converted
    (:func:`recopt.batch.case.column_kind`; the drag-area lists too) and named with its
    unit, ``"design_q0 [Pa]"``; the other columns as they are."""
    import json

    import pyarrow as pa
    import pyarrow.compute as pc

    from recopt.batch.case import column_kind
    from recopt.units import label, to_si

    arrays, names = [], []
    for name, column in zip(table.column_names, table.columns):
        kind = column_kind(name, optimize)
        if kind is not None and pa.types.is_floating(column.type):
            column = pc.multiply(column, to_si(1.0, kind))
        elif kind is not None and pa.types.is_string(column.type):  # JSON lists of numbers
            column = pa.array([None if v is None else json.dumps(
                [None if x is None else to_si(x, kind) for x in json.loads(v)])
                for v in column.to_pylist()], type=pa.string())
        arrays.append(column)
        names.append(name if kind is None else f"{name} [{label(kind, 'si')}]")
    return pa.Table.from_arrays(arrays, names=names)


def _merge_parts(parts_dir, out, parquet, schema, units="report", optimize=None) -> list:
    """Merge the part files, in case-id order, into the outputs (streamed, atomic), in
    ``units`` ("report" as the parts are, or "si": :func:`si_table`)."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    def convert(table):
        return si_table(table, optimize) if units == "si" else table

    out_schema = convert(schema.empty_table()).schema

    parts = sorted(Path(parts_dir).glob("part-*.parquet"))  # case-id order (part_path)
    written = []
    targets = []
    if out:
        targets.append(("csv", out))
    if parquet:
        targets.append(("parquet", parquet))
    writers = []
    try:
        for kind, path in targets:
            tmp = f"{path}.tmp{os.getpid()}"
            w = (pacsv.CSVWriter(tmp, out_schema) if kind == "csv"
                 else pq.ParquetWriter(tmp, out_schema))
            writers.append((w, tmp, path))
        for f in parts:
            table = convert(pq.read_table(f, schema=schema))
            for w, _, _ in writers:
                w.write_table(table)
    finally:
        for w, _, _ in writers:
            w.close()
    for _, tmp, path in writers:
        os.replace(tmp, path)
        written.append(str(path))
    return written
