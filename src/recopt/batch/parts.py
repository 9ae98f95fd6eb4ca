"""The batch table on disk: part files of finished chunks, resuming, the merged table."""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: layout of the part files (named by their first case id: the table, an Arrow IPC file
#: or the chunk's Parquet file in report units, beside it the chunk's rows of the CSV and
#: its Parquet file); in the batch's fingerprint, so parts of another layout never resume
PARTS_FORMAT = ("parts: named by first case id; the table an Arrow IPC file or the report-"
                "units .parquet file itself; .csv rows, .parquet files\n")

#: column kind -> (numpy type of its values, the cast of one value, the value of an empty)
_CASTS = {"float": ("float64", float, 0.0), "int": ("int64", int, 0),
          "bool": ("bool", bool, False)}


def _arrow_type(kind):
    import pyarrow as pa

    return {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(),
            "string": pa.string()}[kind]


def arrow_schema(cols: dict):
    import pyarrow as pa

    return pa.schema([(name, _arrow_type(kind)) for name, kind in cols.items()])


def arrow_array(values, kind):
    """An Arrow array of the Python ``values`` (None: empty) as a column of ``kind``
    ("float", "int", "bool", "string"), each value cast by float(), int(), bool() or str();
    or of a numpy array of numbers (a masked array: empty where masked).

    Built from numpy buffers: ``pyarrow.array`` imports pandas, when installed, to test
    for its types, a fixed cost in every worker process.
    """
    from itertools import repeat
    from operator import is_not

    import numpy as np
    import pyarrow as pa

    if isinstance(values, np.ndarray):
        if kind == "string":
            values = column_values(values)
        else:
            return _array_from_numpy(values, kind)
    n = len(values)
    valid = np.fromiter(map(is_not, values, repeat(None)), dtype=bool, count=n)
    nulls = n - int(np.count_nonzero(valid))
    bitmap = pa.py_buffer(np.packbits(valid, bitorder="little")) if nulls else None
    if kind == "string":
        buffers = [bitmap, *_text_buffers(values)]
    else:
        raw = _numbers(values, kind, nulls)
        buffers = [bitmap, pa.py_buffer(np.packbits(raw, bitorder="little") if kind == "bool"
                                        else raw)]
    return pa.Array.from_buffers(_arrow_type(kind), n, buffers, null_count=nulls)


def _array_from_numpy(values, kind):
    """:func:`arrow_array` of a numpy array of numbers: its buffer cast to the column's
    type, an empty value's slot holding what the list's would (NaN, 0, False)."""
    import numpy as np
    import pyarrow as pa

    dtype, _, empty = _CASTS[kind]
    raw, bitmap, nulls = values, None, 0
    if is_masked(values):
        empty_mask = np.ma.getmaskarray(values)
        nulls = int(np.count_nonzero(empty_mask))
        raw = np.ma.getdata(values)
    if nulls:  # a copy: the empty slots are written
        raw = np.array(raw, dtype=dtype)
        raw[empty_mask] = np.nan if kind == "float" else empty
        bitmap = pa.py_buffer(np.packbits(~empty_mask, bitorder="little"))
    raw = np.ascontiguousarray(raw, dtype=dtype)
    data = np.packbits(raw, bitorder="little") if kind == "bool" else raw
    return pa.Array.from_buffers(_arrow_type(kind), len(raw), [bitmap, pa.py_buffer(data)],
                                 null_count=nulls)


def is_masked(values) -> bool:
    """True if ``values`` is a numpy masked array, found without importing numpy.ma (no
    masked array exists before it is imported): its import, most of it building its
    functions' signatures, would cost every worker CPU in its first chunk that the
    workers cannot share."""
    ma = sys.modules.get("numpy.ma")
    return ma is not None and isinstance(values, ma.MaskedArray)


def column_values(values) -> list:
    """The Python values of a column: a list as it is; a numpy array's values as Python
    numbers (None where a masked array is masked)."""
    return values.tolist() if hasattr(values, "tolist") else values


def _numbers(values, kind, nulls):
    """The numpy array of ``values`` cast to ``kind`` (an empty value: 0 or False)."""
    import numpy as np

    dtype, cast, empty = _CASTS[kind]
    if kind == "float" or not nulls:  # numpy casts as float() / int() / bool() do
        try:  # (a None among floats: NaN, under the validity bitmap)
            return np.array(values, dtype=dtype)
        except (TypeError, ValueError, OverflowError):
            pass
    return np.fromiter((empty if v is None else cast(v) for v in values), dtype=dtype,
                       count=len(values))


def _text_buffers(values):
    """The offsets and UTF-8 data buffers of a string column."""
    import numpy as np
    import pyarrow as pa

    texts = ["" if v is None else v if type(v) is str else str(v) for v in values]
    joined = "".join(texts)
    data = joined.encode()
    sizes = map(len, texts) if len(data) == len(joined) else (len(t.encode()) for t in texts)
    offsets = np.zeros(len(texts) + 1, dtype=np.int64)
    np.cumsum(np.fromiter(sizes, dtype=np.int64, count=len(texts)), out=offsets[1:])
    if offsets[-1] > np.iinfo(np.int32).max:
        raise OverflowError("a chunk's texts exceed 2 GiB: run smaller chunks (--chunk-size)")
    return pa.py_buffer(offsets.astype(np.int32)), pa.py_buffer(data)


def table_from_columns(data, cols, schema=None):
    """A pyarrow table of ``data`` (column -> list of values, None for empty), with the
    types of ``cols`` (:func:`arrow_array`)."""
    import pyarrow as pa

    return pa.Table.from_arrays([arrow_array(data[name], kind) for name, kind in cols.items()],
                                schema=schema or arrow_schema(cols))


def to_table(rows, cols, schema=None):
    """The table of row dicts (a missing column is empty)."""
    return table_from_columns({name: [r.get(name) for r in rows] for name in cols}, cols,
                              schema)


def write_part(parts_dir, table, csv_rows=None, parquet=None, parquet_is_table=False) -> None:
    """Write a finished chunk's part files, each atomically: when given, its rows of the
    merged CSV (:func:`csv_rows`) and its Parquet file (:func:`parquet_part`), which the
    merge copies as they are, then its table, an Arrow IPC file (written and read back
    without encoding). With ``parquet_is_table`` (a Parquet file of the table in report
    units, :func:`output_table`) that file is the table, and no other is written: the
    merge, a resume and the removal of the parts then handle one copy of it, not two.
    Either way the table's file comes last, so a part whose table is there is complete."""
    import pyarrow as pa

    from recopt.output.files import write_atomic

    def write(tmp):
        with pa.OSFile(tmp, "wb") as sink, pa.ipc.new_file(sink, table.schema) as writer:
            writer.write_table(table)

    path = part_path(parts_dir, table.column("case_id")[0].as_py())
    for suffix, data in ((".csv", csv_rows), (".parquet", parquet)):
        if data is not None:
            write_atomic(path.with_suffix(suffix),
                         lambda tmp, data=data: Path(tmp).write_bytes(data))
    if parquet is None or not parquet_is_table:
        write_atomic(path, write)


def parquet_part(table, units="report", optimize=None) -> bytes:
    """``table`` (report units) in ``units`` as a Parquet file of one row group, encoded
    as the merged Parquet file holds it: the workers encode, the merge only copies
    (:class:`recopt.batch.pqjoin.ParquetJoin`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    table = output_table(table, units, optimize)
    with pq.ParquetWriter(sink, table.schema) as writer:
        if table.num_rows:
            writer.write_table(table)
    return sink.getvalue().to_pybytes()


def csv_rows(table, units="report", optimize=None) -> bytes:
    """The rows of ``table`` (report units) as the merged CSV in ``units`` holds them,
    without the header: the workers encode them, the merge only concatenates."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    sink = pa.BufferOutputStream()
    pacsv.write_csv(output_table(table, units, optimize), sink,
                    pacsv.WriteOptions(include_header=False))
    return sink.getvalue().to_pybytes()


def read_part(path, columns=None):
    """The table of a part file (an Arrow IPC file, memory-mapped, or a Parquet file of
    the table in report units), or only its ``columns``."""
    import pyarrow as pa

    if Path(path).suffix == ".parquet":
        import pyarrow.parquet as pq

        with pq.ParquetFile(path) as parquet:
            return parquet.read(columns=columns)
    with pa.ipc.open_file(pa.memory_map(str(path))) as reader:
        table = reader.read_all()
    return table if columns is None else table.select(columns)


def _part_files(parts_dir, units="report") -> list:
    """The tables of the finished parts, in case-id order (:func:`part_path`): the Arrow
    IPC files and, in a batch of report units, the Parquet files without one (in SI
    units a Parquet file is not the table: one alone is a chunk stopped before its table
    was written)."""
    parts_dir = Path(parts_dir)
    tables = {f.stem: f for f in parts_dir.glob("part-*.parquet")} if units == "report" else {}
    tables.update((f.stem, f) for f in parts_dir.glob("part-*.arrow"))
    return [tables[name] for name in sorted(tables)]


def _table_file(part) -> Path:
    """The file that holds the table of the finished part ``part`` (:func:`part_path`)."""
    return part if part.exists() else part.with_suffix(".parquet")


def chunk_ranges(total, done, size) -> list:
    """The case ids ``0 .. total - 1`` not in ``done``, as ranges of contiguous ids of at
    most ``size`` each."""
    out, start = [], 0
    for stop in sorted(done) + [total]:
        out += [range(a, min(a + size, stop)) for a in range(start, stop, size)]
        start = stop + 1
    return out


def part_path(parts_dir, first_case_id: int) -> Path:
    """The part file of the chunk that starts at ``first_case_id`` (chunks are disjoint
    runs of case ids, so the name is unique and sorts in case-id order)."""
    return Path(parts_dir) / f"part-{first_case_id:012d}.arrow"


def done_ids(parts_dir, units="report"):
    """The case ids in the finished parts of a batch in ``units``."""
    done = set()
    for f in _part_files(parts_dir, units):
        done.update(read_part(f, ["case_id"]).column("case_id").to_pylist())
    return done


def _si_value(value, kind):
    """A text of numbers in SI, as Python: a number (a swept key's value where the sweep
    lists numbers and words, as ``["mean", 0.002]`` for a density) or a JSON list or table
    of numbers (a design's drag areas, a swept list of cutter times), converted; a word as
    it is."""
    import json

    if value is None:
        return None
    try:
        return _si_numbers(float(value), kind)
    except ValueError:
        pass
    try:
        data = json.loads(value)
    except ValueError:
        return value
    return _si_numbers(data, kind) if isinstance(data, (list, dict)) else value


def _si_text(value):
    """The column's text of an :func:`_si_value`: a number as ``repr``, a list or table as
    JSON, a word as it is."""
    import json

    if isinstance(value, float):
        return repr(value)
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def _si_numbers(data, kind):
    """``data`` (a number, or lists and tables of them) with every number in SI."""
    from recopt.units import to_si

    if isinstance(data, list):
        return [_si_numbers(x, kind) for x in data]
    if isinstance(data, dict):
        return {k: _si_numbers(x, kind) for k, x in data.items()}
    if isinstance(data, (int, float)) and not isinstance(data, bool):
        return to_si(data, kind)
    return data


def si_table(table, optimize=None):
    """``table`` (report units) in SI: every column with a unit converted
    (:func:`recopt.batch.case.column_kind`; the lists of numbers too) and named with its
    unit, ``"design_q0 [Pa]"``, and each sweep case's label (:func:`_si_labels`) and the
    name made of it (:func:`_si_names`); the other columns as they are."""
    import pyarrow as pa
    import pyarrow.compute as pc

    from recopt.batch.case import column_kind
    from recopt.units import label, to_si

    arrays, names, swept = [], [], []
    for name, column in zip(table.column_names, table.columns):
        kind = column_kind(name, optimize)
        values = column
        if kind is not None and (pa.types.is_floating(column.type)
                                 or pa.types.is_integer(column.type)):  # a grid of whole numbers
            column = values = pc.multiply(column, to_si(1.0, kind))
        elif kind is not None and pa.types.is_string(column.type):
            values = [_si_value(v, kind) for v in column.to_pylist()]
            column = arrow_array([_si_text(v) for v in values], "string")
        if "." in name:  # a swept key, as the labels name it
            swept.append((name, kind, values))
        arrays.append(column)
        names.append(name if kind is None else f"{name} [{label(kind, 'si')}]")
    if swept and "case" in names:
        at = names.index("case")
        labels = arrays[at].to_pylist()
        si_labels = _si_labels(labels, swept)
        arrays[at] = arrow_array(si_labels, "string")
        if "name" in names:
            named = names.index("name")
            arrays[named] = arrow_array(_si_names(arrays[named].to_pylist(), labels,
                                                  si_labels), "string")
    return pa.Table.from_arrays(arrays, names=names)


def _si_names(names, labels, si_labels):
    """The name column of an SI table: a name made of the case's label (a base problem
    without a [problem] name is named after its source, the label:
    :func:`recopt.problem.source_name`, or that shortened) made of its SI label instead,
    shortened as a label is (:func:`recopt.util.labels.shorten`); the other names as they
    are."""
    from recopt.problem import source_name
    from recopt.util.labels import shorten

    out = []
    for name, label, si_label in zip(names, labels, si_labels):
        if label != si_label and name in (own := source_name(label), shorten(own)):
            name = shorten(source_name(si_label))
        out.append(name)
    return out


def _si_labels(labels, swept):
    """A sweep's case labels (``"table.key=value, ..."``, :func:`recopt.batch.sweep.label_piece`
    for each swept key in turn) with each number of a key that has a unit written from its
    SI values; the other values, and a label not made of those pieces, as they are.

    ``swept``: (name, unit kind, SI values) of each swept key, the values an Arrow column of
    numbers or, for a column of text, the list of its :func:`_si_value` (read once, when
    the column was converted)."""
    from recopt.batch.sweep import label_piece

    heads = [f"{name}=" for name, _, _ in swept]
    values = [None if kind is None else column if isinstance(column, list) else
              column.to_pylist() for _, kind, column in swept]
    out = []
    for row, text in enumerate(labels):
        starts = _piece_starts(text, heads)
        if starts is None:
            out.append(text)
            continue
        pieces = []
        for j, (name, kind, _) in enumerate(swept):
            piece = text[starts[j]:starts[j + 1] - 2 if j + 1 < len(swept) else len(text)]
            shown = piece[len(heads[j]):]
            if kind is not None and not shown.startswith("'"):  # a number or numbers
                table, _, key = name.partition(".")
                piece = label_piece(table, key, _rounded(values[j][row]))
            pieces.append(piece)
        out.append(", ".join(pieces))
    return out


def _piece_starts(text, heads):
    """Where each ``heads[j]`` piece of a case label starts, or None."""
    if text is None or not text.startswith(heads[0]):
        return None
    starts = [0]
    for head in heads[1:]:
        at = text.find(", " + head, starts[-1] + 1)
        if at < 0:
            return None
        starts.append(at + 2)
    return starts


def _rounded(value):
    """A swept SI value as :func:`recopt.batch.sweep.label_piece` shows it: each number
    rounded as ``%g``."""
    if isinstance(value, list):
        return [_rounded(x) for x in value]
    if isinstance(value, dict):
        return {k: _rounded(x) for k, x in value.items()}
    if isinstance(value, float):
        return float(f"{value:g}")
    return value


def output_table(table, units="report", optimize=None):
    """``table`` (report units) in ``units``: as it is, or "si" (:func:`si_table`)."""
    return si_table(table, optimize) if units == "si" else table


def merge_parts(parts_dir, out, parquet, schema, units="report", optimize=None) -> list:
    """Merge the part files, in case-id order, into the outputs (CSV ``out``, Parquet
    ``parquet``) in ``units``; each is written beside its path and moved there once both
    are complete."""
    merge = TableMerge(parts_dir, out, parquet, schema, (), units, optimize)
    try:
        return merge.close()
    except BaseException:
        merge.abort()
        raise


class TableMerge:
    """The merged outputs of a batch (CSV ``out``, Parquet ``parquet``), written while it
    runs.

    A part is appended as soon as it and every part before it in case-id order are
    finished (the parts already on disk at once), so the merge runs while the workers
    compute rather than as a serial step after the last chunk. Each output is written
    beside its path (:func:`_partial`); :meth:`close` moves both there once both are
    complete, and :meth:`abort` removes what was written (the part files stay, for a
    resume).

    Parameters
    ----------
    parts_dir : Path
        The parts directory.
    out, parquet : str or None
        The output files.
    schema : pyarrow.Schema
        The schema of the parts (report units).
    first_ids : iterable of int
        The first case ids of the parts still to come (the chunks about to run).
    units, optimize
        The units of the outputs and the batch's objective (:func:`output_table`).
    """

    def __init__(self, parts_dir, out, parquet, schema, first_ids, units="report",
                 optimize=None):
        import pyarrow as pa

        self._dir, self._units, self._optimize = Path(parts_dir), units, optimize
        on_disk = {_first_id(f): f for f in _part_files(parts_dir, units)}
        self._order = sorted(set(on_disk) | set(first_ids))
        self._ready, self._next, self._layouts = set(on_disk), 0, {}
        self._targets = [(path, path and _partial(path)) for path in (out, parquet)]
        self._csv = self._parquet = None
        out_schema = output_table(pa.Table.from_batches([], schema=schema), units,
                                  optimize).schema
        try:
            self._open(out, parquet, out_schema)
            self._append_ready()
        except BaseException:
            self.abort()
            raise

    def _open(self, out, parquet, out_schema):
        if out is not None:
            import pyarrow.csv as pacsv

            tmp = self._targets[0][1]
            pacsv.CSVWriter(tmp, out_schema).close()  # the header
            self._csv = open(tmp, "ab")  # noqa: SIM115 - closed by close() or abort()
        if parquet is not None:
            import pyarrow as pa

            from recopt.batch.pqjoin import ParquetJoin

            empty = pa.Table.from_batches([], schema=out_schema)
            self._parquet = ParquetJoin(self._targets[1][1], parquet_part(empty))

    def finished(self, first_id: int, layout=None) -> None:
        """The part that starts at case ``first_id`` is written (and ``layout``, the
        :func:`recopt.batch.pqjoin.row_groups` of its Parquet file, found by the worker
        that wrote it): append what can be."""
        self._ready.add(first_id)
        if layout is not None:
            self._layouts[first_id] = layout
        self._append_ready()

    def _append_ready(self):
        while self._next < len(self._order) and self._order[self._next] in self._ready:
            first = self._order[self._next]
            self._append(part_path(self._dir, first), self._layouts.pop(first, None))
            self._next += 1

    def _append(self, part, layout):
        """One part: its CSV rows and its Parquet row group (the worker's, else encoded
        here from the part's table)."""
        table = None
        if self._csv is not None:
            rows = part.with_suffix(".csv")
            if rows.exists():
                import shutil

                with open(rows, "rb") as source:
                    shutil.copyfileobj(source, self._csv)
            else:  # a part of a run that wrote no CSV, resumed with one
                table = read_part(_table_file(part))
                self._csv.write(csv_rows(table, self._units, self._optimize))
        if self._parquet is not None:
            encoded = part.with_suffix(".parquet")
            if encoded.exists():
                data = encoded.read_bytes()
            else:  # a part of a run that wrote no Parquet, resumed with it
                table = read_part(_table_file(part)) if table is None else table
                data, layout = parquet_part(table, self._units, self._optimize), None
            self._parquet.append(data, layout)

    def close(self) -> list:
        """Finish the outputs and move them to their paths; the paths written."""
        missing = self._order[self._next:]
        if missing:
            raise RuntimeError(f"the parts from case {missing[0]} on never finished")
        self._close_writers()
        done = [(path, tmp) for path, tmp in self._targets if path is not None]
        for path, tmp in done:
            os.replace(tmp, path)
        return [str(path) for path, _ in done]

    def abort(self) -> None:
        """Close and remove the unfinished outputs."""
        try:
            self._close_writers(finish=False)
        finally:
            for path, tmp in self._targets:
                if path is not None and os.path.exists(tmp):
                    os.unlink(tmp)

    def _close_writers(self, finish=True):
        """Close the outputs; the Parquet file with its footer if ``finish``."""
        csv, parquet, self._csv, self._parquet = self._csv, self._parquet, None, None
        try:
            if csv is not None:
                csv.close()
        finally:
            if parquet is not None and finish:
                parquet.close()
            elif parquet is not None:
                parquet.abort()


def _partial(path) -> str:
    """Where the output ``path`` grows until it is complete: a hidden file beside it, named
    without the process id, so that a run resumed after a kill writes it anew instead of
    leaving the killed run's behind."""
    folder, name = os.path.split(str(path))
    return os.path.join(folder, f".{name}.partial{os.path.splitext(name)[1]}")


def _first_id(part) -> int:
    """The first case id of a part file (its name, :func:`part_path`)."""
    return int(Path(part).stem.removeprefix("part-"))
