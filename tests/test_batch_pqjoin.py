"""One Parquet file from the workers' Parquet parts (recopt.batch.pqjoin).

Reference: pyarrow's own ``ParquetWriter`` writing the same tables one after another,
one row group each, as the batch's merge did before the workers encoded their parts:
the joined file must equal its output byte for byte (the same pages, offsets, row-group
ordinals and footer), and read back as the same table.
"""

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from helpers import problem_path
from recopt.batch import BatchOptions, load_sweep
from recopt.batch.parts import output_table, parquet_part
from recopt.batch.pqjoin import ParquetJoin, ThriftError, row_groups
from recopt.batch.vector import chunk_table


def _tables(n_parts, size=7):
    sweep = load_sweep(problem_path("sweeps/rpv_lhs_small.toml"))
    n = min(sweep.size, n_parts * size)
    return [chunk_table(sweep, range(a, min(a + size, n)), BatchOptions())
            for a in range(0, n, size)]


def _reference(path, tables, schema):
    with pq.ParquetWriter(path, schema) as writer:
        for table in tables:
            writer.write_table(table)
    return path.read_bytes()


def _join(path, parts, schema, layouts=None):
    join = ParquetJoin(str(path), parquet_part(pa.Table.from_batches([], schema=schema)))
    for k, data in enumerate(parts):
        join.append(data, None if layouts is None else layouts[k])
    join.close()
    return path.read_bytes()


@pytest.mark.parametrize("units", ["report", "si"])
def test_joined_parts_equal_pyarrows_writer_byte_for_byte(tmp_path, units):
    # 17 parts: the footer's list of row groups past 14 takes the long list header
    tables = [output_table(t, units) for t in _tables(17, 2)]
    assert len(tables) == 17
    schema = tables[0].schema
    parts = [parquet_part(t) for t in tables]
    joined = _join(tmp_path / "j.parquet", parts, schema)
    assert joined == _reference(tmp_path / "r.parquet", tables, schema)
    back = pq.read_table(tmp_path / "j.parquet")
    assert back.equals(pa.concat_tables(tables))
    meta = pq.ParquetFile(tmp_path / "j.parquet").metadata
    assert meta.num_rows == back.num_rows and meta.num_row_groups == 17


def test_layouts_found_elsewhere_give_the_same_file(tmp_path):
    tables = _tables(3)
    parts = [parquet_part(t) for t in tables]
    schema = tables[0].schema
    assert (_join(tmp_path / "a.parquet", parts, schema, [row_groups(p) for p in parts])
            == _join(tmp_path / "b.parquet", parts, schema))


def test_no_parts_is_the_writers_empty_file(tmp_path):
    schema = _tables(1)[0].schema
    assert _join(tmp_path / "e.parquet", [], schema) == _reference(tmp_path / "r.parquet",
                                                                    [], schema)
    assert pq.read_table(tmp_path / "e.parquet").schema == schema


def test_a_part_of_several_row_groups_keeps_them_in_order(tmp_path):
    tables = _tables(3)
    whole = pa.concat_tables(tables)
    sink = pa.BufferOutputStream()
    pq.write_table(whole, sink, row_group_size=4)  # one file of several row groups
    several = sink.getvalue().to_pybytes()
    _join(tmp_path / "j.parquet", [parquet_part(tables[0]), several], whole.schema)
    back = pq.read_table(tmp_path / "j.parquet")
    assert back.equals(pa.concat_tables([tables[0], whole]))
    meta = pq.ParquetFile(tmp_path / "j.parquet").metadata
    assert meta.num_row_groups == 1 + -(-whole.num_rows // 4)


def test_a_part_of_another_schema_or_no_parquet_is_refused(tmp_path):
    tables = _tables(1)
    join = ParquetJoin(str(tmp_path / "j.parquet"), parquet_part(tables[0]))
    other = parquet_part(tables[0].drop_columns(["seconds"]))
    with pytest.raises(ValueError, match="another schema"):
        join.append(other)
    for data in (b"", b"PAR1" + b"\0" * 8, b"not parquet at all", b"PAR1\xff\xff\xff\x7fPAR1",
                 b"PAR1\0\0\0\0PAR1", b"PAR1\x19\x01\0\0\0PAR1"):
        with pytest.raises(ThriftError):
            join.append(data)
    join.abort()


def test_row_group_ordinals_of_other_writers_are_numbered_on(tmp_path):
    # pyarrow writes no RowGroup.ordinal (parquet.thrift field 7, i16); a writer that
    # does gives each file's groups 0, 1, ...: joined, they must count on through the file.
    # Such a part is made here from pyarrow's by giving its row group the field (header
    # byte 0x14: field 7 after field 6, type i16), its value set by the join.
    tables = _tables(3)
    schema = tables[0].schema
    layouts = []
    for table in tables:
        layout = row_groups(parquet_part(table))
        (pieces,) = layout.groups
        assert pieces[-1][-1:] == b"\x00"  # the row group's last field, then its end
        pieces = pieces[:-1] + [pieces[-1][:-1] + b"\x14", None, b"\x00"]
        layouts.append(layout._replace(groups=[pieces]))
    _join(tmp_path / "a.parquet", [parquet_part(t) for t in tables], schema, layouts)
    first = (tmp_path / "a.parquet").read_bytes()
    assert pq.read_table(tmp_path / "a.parquet").equals(pa.concat_tables(tables))
    joined = row_groups(first)
    assert [sum(p is None for p in g) for g in joined.groups] == [1, 1, 1]
    assert _ordinals(first) == [0, 1, 2]
    again = _join(tmp_path / "b.parquet", [first, first], schema)  # joined after itself
    assert _ordinals(again) == [0, 1, 2, 3, 4, 5]
    assert pq.read_table(tmp_path / "b.parquet").equals(pa.concat_tables(tables * 2))


def _ordinals(data):
    """The RowGroup.ordinal of each row group of the Parquet file ``data``, read field by
    field with the module's compact-protocol reader."""
    from recopt.batch import pqjoin

    raw, _ = pqjoin._footer(data)
    fid = pos = 0
    while fid != 4:  # FileMetaData.row_groups
        fid, kind, value = pqjoin._field(raw, pos, fid)
        pos = pqjoin._skip(raw, value, kind)  # the end of the struct: type 0, refused
    size, _, pos = pqjoin._list_header(raw, value)
    found = []
    for _ in range(size):
        fid = 0
        while True:
            fid, kind, value = pqjoin._field(raw, pos, fid)
            if kind == 0:
                pos = value
                break
            if fid == 7:
                found.append(pqjoin._zigzag(pqjoin._varint(raw, value)[0]))
            pos = pqjoin._skip(raw, value, kind)
    return found


# A struct holding a field of every Thrift compact-protocol type, encoded by hand from the
# protocol's specification (thrift/doc/specs/thrift-compact-protocol.md): a field header
# is (id delta << 4) | type, or the type alone and the id as a zigzag varint after it
_EVERY_TYPE = b"".join([
    b"\x11", b"\x12",  # fields 1, 2: bool true, bool false (the value in the header)
    b"\x13\x7f",  # 3: byte
    b"\x14\x02", b"\x15\xac\x02",  # 4: i16 1; 5: i32 150 (a varint of two bytes)
    b"\x16" + b"\xff" * 9 + b"\x01",  # 6: i64 of ten varint bytes
    b"\x17" + bytes(8),  # 7: double
    b"\x18\x03abc",  # 8: binary of three bytes
    b"\x19\x21\x01\x02",  # 9: list of two bools (a byte each)
    b"\x1a\x25\x02\x04",  # 10: set of two i32
    b"\x1b\x02\x85\x01a\x02\x01b\x04",  # 11: map of two binary -> i32
    b"\x1c\x15\x02\x1c\x00\x00",  # 12: struct {1: i32, 2: empty struct}
    b"\x1d" + bytes(16),  # 13: uuid
    b"\x05\xc8\x01\x02",  # 100 (a field id of its own, zigzag 200): i32
    b"\x19\xfc\x0f" + b"\x00" * 15,  # 101: list of 15 empty structs (its long header)
    b"\x00",  # the end of the struct
])


def test_skipping_a_struct_of_every_type_lands_after_it():
    from recopt.batch import pqjoin

    data = _EVERY_TYPE + b"\x99"  # a byte after it, which a skip must not reach
    assert pqjoin._skip(data, 0, pqjoin._STRUCT) == len(_EVERY_TYPE)
    for end in range(len(_EVERY_TYPE) - 1):  # cut anywhere, it runs past the bytes
        with pytest.raises(IndexError):
            pqjoin._skip(_EVERY_TYPE[:end], 0, pqjoin._STRUCT)
