"""One Parquet file from Parquet files of one schema, by copying their row groups.

A Parquet file is the magic ``PAR1``, the column chunks of its row groups, and a footer:
the file's metadata (a Thrift compact-protocol ``FileMetaData``), its length in four
bytes, and ``PAR1`` again. The metadata locates every column chunk by its absolute offset
in the file; nothing in the pages refers to where they sit. So the row groups of several
files, their bytes laid one after another, form one file once the offsets in their
metadata are moved by where their bytes land, with one footer that lists them all. The
pages are copied as the writer encoded them: joining costs a copy of the bytes and a walk
over each part's metadata (:func:`row_groups`), no decoding and no encoding of values.

pyarrow has no public call for this (``FileMetaData.append_row_groups`` joins metadata
for a ``_metadata`` file beside a dataset's files, whose offsets stay per file), so the
few Thrift fields it needs are read and written here, by field id, from the Parquet
format's ``parquet.thrift``; every other field is copied byte for byte.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

__all__ = ["ParquetJoin", "Layout", "row_groups", "ThriftError"]

MAGIC = b"PAR1"

# Thrift compact protocol: the type of a field (the low nibble of its header byte)
_TRUE, _FALSE, _BYTE, _I16, _I32, _I64, _DOUBLE, _BINARY, _LIST, _SET, _MAP, _STRUCT = \
    range(1, 13)
_UUID = 13
_FIXED = {_BYTE: 1, _DOUBLE: 8, _UUID: 16}
_VARINTS = frozenset((_I16, _I32, _I64))

# parquet.thrift field ids (FileMetaData 3, 4; RowGroup 1, 5, 7; ColumnChunk 2, 3, 4, 6;
# ColumnMetaData 9, 10, 11, 14): the row groups, and every absolute file offset in them
_NUM_ROWS, _ROW_GROUPS = 3, 4
_SHIFT = "shift"  # an i64 offset in the file (0 or absent: none)
_ORDINAL = "ordinal"  # RowGroup.ordinal, the row group's place in the file (i16)
_COLUMN_META = {9: _SHIFT, 10: _SHIFT, 11: _SHIFT, 14: _SHIFT}
_COLUMN_CHUNK = {2: _SHIFT, 3: _COLUMN_META, 4: _SHIFT, 6: _SHIFT}
_ROW_GROUP = {1: _COLUMN_CHUNK, 5: _SHIFT, 7: _ORDINAL}


class ThriftError(ValueError):
    """Bytes that are not the Thrift compact encoding of a Parquet footer."""


def _varint(buf, pos):
    shift = value = 0
    while True:
        if shift > 63:
            raise ThriftError(f"varint too long at byte {pos}")
        b = buf[pos]
        pos += 1
        value |= (b & 0x7F) << shift
        if b < 0x80:
            return value, pos
        shift += 7


def _zigzag(value):
    return (value >> 1) ^ -(value & 1)


def _write_varint(value) -> bytes:
    out = bytearray()
    while value > 0x7F:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def _write_i64(value) -> bytes:
    return _write_varint((value << 1) ^ (value >> 63))


def _field(buf, pos, last):
    """(field id, type, position of its value) of the field header at ``pos``; type 0
    is the end of the struct."""
    b = buf[pos]
    pos += 1
    kind, delta = b & 0x0F, b >> 4
    if kind == 0:
        return 0, 0, pos
    if delta:
        return last + delta, kind, pos
    fid, pos = _varint(buf, pos)
    return _zigzag(fid), kind, pos


def _list_header(buf, pos):
    """(size, element type, position of the first element) of a list or set."""
    b = buf[pos]
    pos += 1
    size, kind = b >> 4, b & 0x0F
    if size == 15:
        size, pos = _varint(buf, pos)
    return size, kind, pos


def _skip(buf, pos, kind):
    """The position after a value of ``kind`` at ``pos``."""
    if kind == _STRUCT:
        return _skip_struct(buf, pos)
    if kind in _VARINTS:
        return _skip_varint(buf, pos)
    if kind == _BINARY:
        size, pos = _varint(buf, pos)
        return pos + size
    if kind in (_TRUE, _FALSE):  # a field's bool is in its header; a list's is a byte
        return pos
    if kind in _FIXED:
        return pos + _FIXED[kind]
    if kind in (_LIST, _SET):
        size, elem, pos = _list_header(buf, pos)
        if elem in (_TRUE, _FALSE):
            return pos + size
        if elem == _STRUCT:
            for _ in range(size):
                pos = _skip_struct(buf, pos)
        else:
            for _ in range(size):
                pos = _skip(buf, pos, elem)
        return pos
    if kind == _MAP:
        size, pos = _varint(buf, pos)
        if size:
            keys, values = buf[pos] >> 4, buf[pos] & 0x0F
            pos += 1
            for _ in range(size):
                pos = _skip(buf, _skip(buf, pos, keys), values)
        return pos
    raise ThriftError(f"unknown Thrift type {kind} at byte {pos}")


def _skip_varint(buf, pos):
    """The position after the varint at ``pos``."""
    while buf[pos] & 0x80:
        pos += 1
    return pos + 1


def _skip_struct(buf, pos):
    """The position after the struct whose first field header is at ``pos``: the fields
    of the kinds most footers hold (numbers, binaries, structs) skipped here, in one
    loop, as skipping them takes most of the time :func:`row_groups` takes."""
    while True:
        header = buf[pos]
        kind = header & 0x0F
        pos += 1
        if kind == 0:
            return pos
        if header < 0x10:  # a field id of its own (a zigzag varint) after the header
            pos = _skip_varint(buf, pos)
        if kind in _VARINTS:
            pos = _skip_varint(buf, pos)
        elif kind == _BINARY:
            size, pos = _varint(buf, pos)
            pos += size
        elif kind == _STRUCT:
            pos = _skip_struct(buf, pos)
        else:
            pos = _skip(buf, pos, kind)


def _struct_pieces(buf, pos, rules, pieces):
    """Walk the struct at ``pos`` (its fields by ``rules``), appending to ``pieces`` the
    bytes to copy and, between them, the offsets to move (ints) and the ordinals to set
    (None); the position after the struct."""
    fid, start = 0, pos
    while True:
        header = buf[pos]
        kind = header & 0x0F
        if kind == 0:
            pieces.append(buf[start:pos + 1])
            return pos + 1
        if header >= 0x10:  # the field id's delta in the header (:func:`_field`)
            fid, value = fid + (header >> 4), pos + 1
        else:
            fid, kind, value = _field(buf, pos, fid)
        rule = rules.get(fid)
        if rule is None:
            pos = _skip(buf, value, kind)
        elif rule == _SHIFT or rule == _ORDINAL:
            if kind != (_I64 if rule == _SHIFT else _I16):
                raise ThriftError(f"field {fid} at byte {pos}: type {kind}")
            raw, pos = _varint(buf, value)
            pieces += [buf[start:value], _zigzag(raw) if rule == _SHIFT else None]
            start = pos
        elif kind == _STRUCT:
            pieces.append(buf[start:value])
            pos = start = _struct_pieces(buf, value, rule, pieces)
        elif kind == _LIST:
            size, elem, first = _list_header(buf, value)
            if elem != _STRUCT:
                raise ThriftError(f"field {fid} at byte {pos}: a list of type {elem}")
            pieces.append(buf[start:first])
            pos = first
            for _ in range(size):
                pos = _struct_pieces(buf, pos, rule, pieces)
            start = pos
        else:
            raise ThriftError(f"field {fid} at byte {pos}: type {kind}")


def _footer(data):
    """(the metadata's bytes, where they start) of the Parquet file ``data``."""
    if len(data) < 12 or data[:4] != MAGIC or data[-4:] != MAGIC:
        raise ThriftError("not a Parquet file (no PAR1 at its start and end)")
    size = struct.unpack("<I", data[-8:-4])[0]
    start = len(data) - 8 - size
    if not 4 <= start:
        raise ThriftError(f"a footer of {size} bytes in a file of {len(data)}")
    return bytes(data[start:len(data) - 8]), start


class Layout(NamedTuple):
    """Where the row groups of a Parquet file are, and what its footer says of them."""

    rows: int  #: the number of rows
    start: int  #: where the column chunks start (after the first ``PAR1``)
    end: int  #: where they end (the footer's start)
    groups: list  #: per row group, its metadata in pieces (:func:`_struct_pieces`)
    head: dict  #: the footer's other fields: field id -> (type, bytes of the value)


def row_groups(data) -> Layout:
    """The :class:`Layout` of the Parquet file ``data`` (bytes), to join it to others.

    The metadata of each row group is kept as the bytes to copy and, between them, the
    file offsets to move (ints, as they are in ``data``) and the ordinal to set (None);
    the other fields (schema, Arrow schema, writer, column orders) show that the files
    joined have one schema.
    """
    meta, start = _footer(data)
    try:
        return _layout(meta, start)
    except IndexError:  # a field that runs past the footer's end
        raise ThriftError("a truncated Parquet footer") from None


def _layout(meta, start) -> Layout:
    """The Layout of a file whose footer's metadata ``meta`` starts at ``start``: its
    fields in one walk, the row groups' in pieces, the others' bytes as they are."""
    head, rows, groups, fid, pos = {}, None, [], 0, 0
    while True:
        fid, kind, value = _field(meta, pos, fid)
        if kind == 0:
            break
        if fid == _ROW_GROUPS:
            if kind != _LIST:
                raise ThriftError("FileMetaData.row_groups is not a list")
            size, elem, pos = _list_header(meta, value)
            if size and elem != _STRUCT:
                raise ThriftError("FileMetaData.row_groups is not a list of structs")
            for _ in range(size):
                pieces = []
                pos = _struct_pieces(meta, pos, _ROW_GROUP, pieces)
                groups.append(pieces)
            continue
        pos = _skip(meta, value, kind)
        if fid == _NUM_ROWS and kind == _I64:
            rows = _zigzag(_varint(meta, value)[0])
        else:
            head[fid] = (kind, meta[value:pos])
    if rows is None:
        raise ThriftError("FileMetaData has no num_rows")
    return Layout(rows, len(MAGIC), start, groups, head)


def _group_bytes(pieces, shift, ordinal) -> bytes:
    out = []
    for piece in pieces:
        if isinstance(piece, bytes):
            out.append(piece)
        elif piece is None:  # an i16 (pyarrow writes no ordinals: files of other writers)
            if ordinal > 0x7FFF:
                raise ValueError("more than 32,767 row groups that carry their ordinal")
            out.append(_write_i64(ordinal))  # zigzag varint, as an i64's
        else:
            out.append(_write_i64(piece + shift if piece > 0 else piece))
    return b"".join(out)


class ParquetJoin:
    """A Parquet file written as the row groups of other Parquet files, appended in order.

    Parameters
    ----------
    path : str
        The file written.
    template : bytes
        A Parquet file of the schema (no rows needed): its metadata's fields other than
        the row groups (schema, Arrow schema, writer, column orders) are the joined file's,
        and every file appended must have the same.
    """

    def __init__(self, path, template: bytes):
        self._head = row_groups(template).head
        self._file = open(path, "wb")  # noqa: SIM115 - closed by close()
        self._file.write(MAGIC)
        self._pos, self._rows, self._groups = len(MAGIC), 0, []

    def append(self, data: bytes, layout: Layout | None = None) -> None:
        """Append the row groups of the Parquet file ``data`` (bytes), whose
        :func:`row_groups` may be given (computed where the file was written)."""
        layout = row_groups(data) if layout is None else layout
        if layout.head != self._head:
            raise ValueError("a Parquet part of another schema or writer")
        shift = self._pos - layout.start
        self._groups += [_group_bytes(g, shift, len(self._groups) + i)
                         for i, g in enumerate(layout.groups)]
        self._file.write(memoryview(data)[layout.start:layout.end])
        self._pos += layout.end - layout.start
        self._rows += layout.rows

    def close(self) -> None:
        """Write the footer and close the file."""
        head = dict(self._head)
        head[_NUM_ROWS] = (_I64, None)
        head[_ROW_GROUPS] = (_LIST, None)
        meta, last = [], 0
        for fid in sorted(head):
            kind, raw = head[fid]
            meta.append(_header(fid, last, kind))
            if fid == _NUM_ROWS:
                meta.append(_write_i64(self._rows))
            elif fid == _ROW_GROUPS:
                n = len(self._groups)
                meta.append(bytes([(n << 4) | _STRUCT]) if n < 15
                            else bytes([0xF0 | _STRUCT]) + _write_varint(n))
                meta += self._groups
            else:
                meta.append(raw)
            last = fid
        meta.append(b"\x00")
        footer = b"".join(meta)
        self._file.write(footer + struct.pack("<I", len(footer)) + MAGIC)
        self._file.close()

    def abort(self) -> None:
        """Close the file unfinished (the caller removes it)."""
        self._file.close()


def _header(fid, last, kind) -> bytes:
    """The compact-protocol header of field ``fid`` after field ``last``."""
    if 0 < fid - last <= 15:
        return bytes([((fid - last) << 4) | kind])
    return bytes([kind]) + _write_varint((fid << 1) ^ (fid >> 15))
