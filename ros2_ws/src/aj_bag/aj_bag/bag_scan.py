"""The lenient linear scan of an MCAP file that `aj bag reindex` recovers a killed bag from.

`_scan_mcap` walks the records of a file that may have no summary, no footer and a torn last
chunk (its recorder was killed), collects schemas, channels and metadata records, hands every
message of an intact chunk to a callback and stops, saying why, at the first damage it cannot
pass; `aj_bag.bag.reindex` writes a fresh bag from what it found. `BagError` is the error of
every bag function (one line naming the file and the problem). No rclpy.
"""

from __future__ import annotations

import mmap
import os
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from rosbags.interfaces import Qos

MCAP_MAGIC = b'\x89MCAP0\r\n'
# MCAP record opcodes (https://mcap.dev/spec)
_OP_HEADER, _OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 1, 2, 3, 4, 5, 6
_OP_MESSAGE_INDEX, _OP_METADATA, _OP_DATA_END = 7, 0x0C, 0x0F


class BagError(ValueError):
    """A bag that cannot be read or recovered; the message is one line naming file and problem."""


def _one_line(err: BaseException | str) -> str:
    text = str(err) if not isinstance(err, str) else err
    return ' '.join(text.split()) or type(err).__name__


class _Truncated(Exception):
    pass


class _Corrupt(Exception):
    pass


@dataclass
class _Scan:
    """State of a lenient linear scan of an MCAP file."""

    schemas: dict[int, tuple[str, str, str]] = field(default_factory=dict)
    channels: dict[int, tuple[int, str, str, dict[str, str]]] = field(default_factory=dict)
    good_end: int = 8      # file offset after the last complete top-level record
    complete: bool = False  # reached DataEnd or Footer
    problem: str | None = None  # why the scan stopped early
    skipped: list[str] = field(default_factory=list)  # damaged chunks passed over
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)  # name -> map


def _take(buf: memoryview, pos: int, n: int) -> tuple[memoryview, int]:
    if pos + n > len(buf):
        raise _Truncated(f'needs {n} bytes at {pos}, {len(buf) - pos} left')
    return buf[pos:pos + n], pos + n


def _u(buf: memoryview, pos: int, fmt: str) -> tuple[int, int]:
    size = struct.calcsize(fmt)
    raw, pos = _take(buf, pos, size)
    return struct.unpack('<' + fmt, raw)[0], pos


def _string(buf: memoryview, pos: int) -> tuple[str, int]:
    n, pos = _u(buf, pos, 'I')
    raw, pos = _take(buf, pos, n)
    try:
        return bytes(raw).decode('utf-8'), pos
    except UnicodeDecodeError:
        raise _Corrupt('string is not UTF-8') from None


def _string_map(buf: memoryview, pos: int) -> tuple[dict[str, str], int]:
    n, pos = _u(buf, pos, 'I')
    end = pos + n
    if end > len(buf):
        raise _Truncated('map overruns its record')
    out = {}
    while pos < end:
        key, pos = _string(buf, pos)
        value, pos = _string(buf, pos)
        out[key] = value
    return out, pos


def _decompress(data: bytes, compression: str, size: int) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        try:
            from compression import zstd
        except ImportError:
            from backports import zstd
        return zstd.decompress(data)
    if compression == 'lz4':
        from lz4.frame import decompress
        return decompress(data)
    raise _Corrupt(f'unsupported chunk compression {compression!r}')


def _records(buf: memoryview, start: int, in_chunk: bool) -> Iterator[tuple[int, int, int,
                                                                         memoryview]]:
    """Yield (offset, end, opcode, body) of each record; raise _Truncated or _Corrupt."""
    pos = start
    while pos < len(buf):
        op = buf[pos]
        if op == 0 or 0x10 <= op < 0x80:
            raise _Corrupt(f'invalid record opcode 0x{op:02x}')
        if in_chunk and op not in (_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE):
            raise _Corrupt(f'record opcode 0x{op:02x} is not allowed inside a chunk')
        length, body_start = _u(buf, pos + 1, 'Q')
        if body_start + length > len(buf):
            raise _Truncated(f'record 0x{op:02x} of {length} bytes, '
                             f'{len(buf) - body_start} left')
        yield pos, body_start + length, op, buf[body_start:body_start + length]
        pos = body_start + length


def _scan_records(scan: _Scan, records: Iterable, on_message) -> None:
    """Apply schema, channel and message records of one chunk (or of the top level)."""
    for _, _, op, body in records:
        if op == _OP_SCHEMA:
            sid, pos = _u(body, 0, 'H')
            name, pos = _string(body, pos)
            encoding, pos = _string(body, pos)
            n, pos = _u(body, pos, 'I')
            data, _ = _take(body, pos, n)
            scan.schemas[sid] = (name, encoding, bytes(data).decode('utf-8', 'replace'))
        elif op == _OP_CHANNEL:
            cid, pos = _u(body, 0, 'H')
            sid, pos = _u(body, pos, 'H')
            topic, pos = _string(body, pos)
            encoding, pos = _string(body, pos)
            meta, _ = _string_map(body, pos)
            scan.channels[cid] = (sid, topic, encoding, meta)
        elif op == _OP_MESSAGE:
            cid, pos = _u(body, 0, 'H')
            _, pos = _u(body, pos, 'I')
            log_time, pos = _u(body, pos, 'Q')
            _, pos = _u(body, pos, 'Q')
            on_message(cid, log_time, bytes(body[pos:]))


def _chunk(scan: _Scan, body: memoryview, on_message) -> None:
    """Apply one chunk record whole, or raise _Corrupt and apply nothing of it."""
    size, pos = _u(body, 16, 'Q')
    crc, pos = _u(body, pos, 'I')
    compression, pos = _string(body, pos)
    n, pos = _u(body, pos, 'Q')
    packed, _ = _take(body, pos, n)
    try:
        raw = _decompress(bytes(packed), compression, size)
    except _Corrupt:
        raise
    except Exception as err:  # noqa: BLE001
        raise _Corrupt(f'chunk does not decompress: {_one_line(err)}') from None
    if len(raw) != size:
        raise _Corrupt(f'chunk holds {len(raw)} bytes, its header says {size}')
    if crc and zlib.crc32(raw) != crc:
        raise _Corrupt('chunk checksum mismatch')
    schemas, channels, pending = dict(scan.schemas), dict(scan.channels), []
    try:
        _scan_records(scan, list(_records(memoryview(raw), 0, in_chunk=True)),
                      lambda *m: pending.append(m))
    except (_Truncated, _Corrupt) as err:
        scan.schemas, scan.channels = schemas, channels
        raise _Corrupt(f'chunk contents: {err}') from None
    for m in pending:
        on_message(*m)


def _scan_mcap(path: Path, scan: _Scan, on_message) -> _Scan:
    """Linear scan of the data section; keep everything up to the last complete record.

    `on_message(cid, log_time, data)` is called for every message whose chunk is complete;
    `scan.channels` already holds its channel when it is called.
    """
    try:
        with path.open('rb') as f:
            if os.fstat(f.fileno()).st_size == 0:
                raise BagError(f'{path}: empty file')
            data = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    except OSError as err:
        raise BagError(f'{path}: cannot read: {err.strerror}') from None
    try:
        if data[:8] != MCAP_MAGIC:
            raise BagError(f'{path}: not an MCAP file (bad magic at offset 0)')
        with memoryview(data) as buf:
            _scan_buffer(path, buf, scan, on_message)
    finally:
        try:
            data.close()
        except BufferError:  # a view still referenced (from a traceback): closed by the GC
            pass
    return scan


def _scan_buffer(path: Path, buf: memoryview, scan: _Scan, on_message) -> None:
    offset = 8
    try:
        for offset, end, op, body in _records(buf, 8, in_chunk=False):
            if offset == 8 and op != _OP_HEADER:
                raise _Corrupt('first record is not an MCAP header')
            if op in (_OP_DATA_END, _OP_FOOTER):
                scan.complete = True
                scan.good_end = end
                break
            if op == _OP_CHUNK:
                try:
                    _chunk(scan, body, on_message)
                except (_Corrupt, _Truncated) as err:  # framing intact: skip this chunk only
                    scan.skipped.append(f'chunk at offset {offset} skipped: {err}')
            elif op == _OP_METADATA:
                name, pos = _string(body, 0)
                scan.metadata[name], _ = _string_map(body, pos)
            elif op in (_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE):
                _scan_records(scan, [(offset, end, op, body)], on_message)
            scan.good_end = end
    except _Truncated as err:
        scan.problem = f'truncated record at offset {offset}: {err}'
    except _Corrupt as err:
        scan.problem = f'corrupted record at offset {offset}: {err}'
    if scan.good_end <= 8 and scan.problem:
        raise BagError(f'{path}: no complete MCAP header record ({scan.problem})')


def _qos_of(meta: dict[str, str]) -> list[Qos]:
    from rosbags.rosbag2.metadata import parse_qos
    try:
        return parse_qos(meta.get('offered_qos_profiles', '') or [])
    except Exception:  # noqa: BLE001  a damaged QoS string only loses the QoS
        return []
