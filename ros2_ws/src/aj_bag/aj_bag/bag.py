"""Bags of a run: rosbag2 directories with MCAP storage, written, read and recovered.

No rclpy here (logic beside the node). The recorder node hands `BagWriter` the raw CDR
bytes it receives; `read_bag` decodes with the message definitions stored in the bag itself, so a
bag reads back on a machine without the aj_msgs build; `reindex` rebuilds a bag whose recorder was
killed (SIGKILL, power loss): such an MCAP file has no summary and no footer, and the bag
directory lacks metadata.yaml (or holds a stale one).

Format: rosbag2 version 9 metadata.yaml and one `<bag>/<bag>.mcap` file written by
`rosbags.rosbag2.Writer` (pinned 0.11.9), with one schema per type (ros2msg text with every
nested dependency, read from the installed .msg files, which Foxglove, `ros2 bag info` and the
mcap tools decode) and the publishers' offered QoS per channel. Two additions to what rosbags
writes: every chunk carries its CRC-32 (rosbags leaves it 0, so damage went unnoticed), and the
bag's custom data (preset, namespace, time source) is also written as an MCAP metadata record
right after the header, so that `reindex` restores it after a crash.

Flush policy (`BagWriter`): rosbags keeps the open chunk in memory and would write it only at
1 MiB. The writer closes (writes) the chunk and flushes the file after `flush_messages` messages,
after `flush_period` seconds with a message pending (call `poll` from a timer), or at
`chunk_size` bytes, whichever comes first. A SIGKILL loses at most that open chunk.

Every problem a user can cause or meet (missing path, truncated or corrupted file, killed
recorder) raises `BagError(ValueError)` with one line naming the file and the problem.
"""

from __future__ import annotations

import io
import os
import shutil
import struct
import time
import types
import zlib
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from rosbags.interfaces import Nodetype, Qos
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from aj_bag.bag_scan import (MCAP_MAGIC, _OP_CHUNK, _OP_MESSAGE_INDEX, _OP_METADATA, BagError,
                                 _one_line, _qos_of, _Scan, _scan_mcap)

BAG_VERSION = 9
# rosbags closes a chunk itself once it holds more than this; chunk_size can only be smaller.
MAX_CHUNK_SIZE = 2 ** 20
HEADER_TYPE = 'std_msgs/msg/Header'
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
STEP_TYPE = 'aj_msgs/msg/StepEvent'
VERDICT_TYPE = 'aj_msgs/msg/JudgeVerdict'
EPISODE_TYPE = 'aj_msgs/msg/EpisodeSummary'
CUSTOM_DATA_RECORD = 'aj_custom_data'  # MCAP metadata record with the bag's custom data



class BagMessage(NamedTuple):
    """One message of a bag, as `read_bag` yields it."""

    topic: str
    msgtype: str
    timestamp: int  # record time [ns] (sim time when the recorder followed /clock)
    message: Any    # decoded rosbags dataclass (field names as in the .msg), or CDR bytes


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    name: str
    msgtype: str
    count: int
    qos: tuple[Qos, ...]  # the publishers' offered QoS profiles at record time


@dataclass(frozen=True)
class BagInfo:
    """What `bag_info` reports about a bag directory."""

    path: Path
    files: tuple[Path, ...]
    message_count: int
    start_ns: int
    end_ns: int
    topics: dict[str, TopicInfo]
    custom_data: dict[str, str]


@dataclass(frozen=True)
class ReindexResult:
    """What `reindex` recovered."""

    path: Path
    file: Path
    message_count: int
    topics: dict[str, int]   # topic -> recovered messages (topics without messages included)
    start_ns: int
    end_ns: int
    was_complete: bool       # the file had a footer before (nothing needed recovering)
    dropped_bytes: int       # bytes after the last complete record (the unfinished chunk)
    problem: str | None      # why the scan stopped early or skipped a damaged chunk, if so

    def summary(self) -> str:
        """One line for the command line."""
        state = 'was complete' if self.was_complete else 'had no index'
        text = (f'reindexed {self.path} ({state}): {self.message_count} messages on '
                f'{len(self.topics)} topics, {(self.end_ns - self.start_ns) / 1e9:.1f} s')
        if self.dropped_bytes:
            text += f'; dropped {self.dropped_bytes} bytes of an unfinished chunk'
        if self.problem:
            text += f'; {self.problem}'
        return text


# -- message definitions ----------------------------------------------------------------------


def _prefixes() -> list[Path]:
    """Install prefixes to look for interface definitions in (AMENT_PREFIX_PATH order)."""
    return [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]


def find_msg_file(msgtype: str) -> Path | None:
    """Return `<prefix>/share/<pkg>/msg/<T>.msg` for 'pkg/msg/T' (ament index order) or None."""
    parts = msgtype.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        return None
    pkg, kind, name = parts
    for prefix in _prefixes():
        marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg
        path = prefix / 'share' / pkg / kind / f'{name}.msg'
        if marker.exists() and path.is_file():
            return path
    return None


def _field_types(fields: list) -> Iterator[str]:
    """Yield the message type names that a parsed field list refers to."""
    for _, desc in fields:
        while desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            desc = desc[1][0]
        if desc[0] == Nodetype.NAME:
            yield desc[1]


class TypeLibrary:
    """A rosbags typestore filled on demand from the installed .msg files (nested deps too).

    A type without a .msg file in the ament index falls back to rosbags' built-in Jazzy store.
    """

    def __init__(self) -> None:
        self.typestore = get_typestore(Stores.EMPTY)
        self._builtin = None

    def _definition(self, msgtype: str) -> dict:
        path = find_msg_file(msgtype)
        if path is not None:
            return get_types_from_msg(path.read_text(encoding='utf-8'), msgtype)
        if self._builtin is None:
            self._builtin = get_typestore(Stores.ROS2_JAZZY)
        if msgtype in self._builtin.fielddefs:
            return {msgtype: self._builtin.fielddefs[msgtype]}
        raise BagError(f'{msgtype}: no message definition found (no .msg in the ament index '
                       f'AMENT_PREFIX_PATH and not a standard Jazzy type)')

    def ensure(self, msgtype: str) -> None:
        """Register `msgtype` and every type it depends on."""
        todo, found = [msgtype], {}
        while todo:
            name = todo.pop()
            if name in found or name in self.typestore.fielddefs:
                continue
            for key, value in self._definition(name).items():
                found[key] = value
                todo.extend(_field_types(value[1]))
        if found:
            self.typestore.register(found)

    def msgdef(self, msgtype: str) -> tuple[str, str]:
        """Return (ros2msg definition with dependencies, RIHS01 hash) for `msgtype`."""
        self.ensure(msgtype)
        text, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        return text, self.typestore.hash_rihs01(msgtype)

    def has_header(self, msgtype: str) -> bool:
        """Whether the type's first field is a std_msgs/Header (its stamp leads the CDR)."""
        self.ensure(msgtype)
        fields = self.typestore.fielddefs[msgtype][1]
        return bool(fields) and fields[0][1] == (Nodetype.NAME, HEADER_TYPE)


def leading_stamp_ns(data: bytes | memoryview) -> int | None:
    """Stamp [ns] of a CDR message that starts with a builtin_interfaces/Time.

    That is every type whose first field is a std_msgs/Header, and rosgraph_msgs/Clock.
    """
    if len(data) < 12:
        return None
    endian = '<' if data[1] == 1 else '>'
    sec, nsec = struct.unpack_from(endian + 'iI', data, 4)
    return sec * 1_000_000_000 + nsec


# -- writing ----------------------------------------------------------------------------------


def _record(out: io.BytesIO, opcode: int, body: bytes) -> None:
    out.write(struct.pack('<BQ', opcode, len(body)))
    out.write(body)


def _metadata_body(name: str, values: dict[str, str]) -> bytes:
    """Body of an MCAP Metadata record: name, then a string map."""
    def text(value: str) -> bytes:
        raw = value.encode('utf-8')
        return struct.pack('<I', len(raw)) + raw
    pairs = b''.join(text(k) + text(v) for k, v in values.items())
    return text(name) + struct.pack('<I', len(pairs)) + pairs


def _close_chunk_with_crc(storage) -> None:
    """rosbags' McapWriter.close_chunk (0.11.9), plus the chunk's uncompressed CRC-32."""
    chunk = storage.chunk
    raw = chunk.bio.getvalue()
    compressed = storage.compressor(raw)
    compression = storage.compression.encode()
    body = (struct.pack('<QQQI', chunk.message_start_time, chunk.message_end_time, len(raw),
                        zlib.crc32(raw))
            + struct.pack('<I', len(compression)) + compression
            + struct.pack('<Q', len(compressed)) + compressed)
    out = io.BytesIO()
    _record(out, _OP_CHUNK, body)
    chunk_start = storage.bio.tell()
    chunk_end = chunk_start + out.tell()
    offsets = []
    for cid, msgs in chunk.msgs.items():
        offsets.append((cid, chunk_start + out.tell()))
        entries = b''.join(struct.pack('<QQ', ts, offset) for ts, offset in msgs)
        _record(out, _OP_MESSAGE_INDEX,
                struct.pack('<HI', cid, len(entries)) + entries)
    storage.bio.write(out.getvalue())
    index = io.BytesIO()
    index.write(struct.pack('<QQQQI', chunk.message_start_time, chunk.message_end_time,
                            chunk_start, chunk_end - chunk_start, len(offsets) * 10))
    for cid, offset in offsets:
        index.write(struct.pack('<HQ', cid, offset))
    index.write(struct.pack('<Q', storage.bio.tell() - chunk_end))
    index.write(struct.pack('<I', len(compression)) + compression)
    index.write(struct.pack('<QQ', len(compressed), len(raw)))
    storage.chunks.append(index)
    storage.chunk = type(chunk)(2 ** 63 - 1, 0, io.BytesIO(), defaultdict(list))


class BagWriter:
    """A rosbag2 (MCAP) bag written message by message, flushed often (see module docstring)."""

    def __init__(self, path: str | os.PathLike, *, flush_messages: int = 500,
                 flush_period: float = 0.5, chunk_size: int = MAX_CHUNK_SIZE,
                 custom_data: dict[str, str] | None = None,
                 library: TypeLibrary | None = None) -> None:
        if flush_messages < 1:
            raise BagError(f'flush_messages: must be >= 1, got {flush_messages}')
        if not flush_period > 0.0:
            raise BagError(f'flush_period: must be > 0 s, got {flush_period}')
        if not 1024 <= chunk_size <= MAX_CHUNK_SIZE:
            raise BagError(f'chunk_size: must be in [1024, {MAX_CHUNK_SIZE}] bytes, '
                           f'got {chunk_size}')
        self.path = Path(path)
        self.flush_messages = flush_messages
        self.flush_period = flush_period
        self.chunk_size = chunk_size
        self.library = library or TypeLibrary()
        self.counts: dict[str, int] = {}
        self.types: dict[str, str] = {}
        self._connections: dict[str, Any] = {}
        self._pending = 0
        self._last_flush = time.monotonic()
        self._last_stamp = 0
        self._first_stamp = None
        if self.path.exists():
            raise BagError(f'{self.path}: exists already (a bag is never overwritten)')
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(str(key), str(value))
        try:
            self._writer.open()
        except Exception as err:  # noqa: BLE001  (rosbags WriterError, OSError)
            raise BagError(f'{self.path}: cannot create bag: {err}') from None
        storage = self._writer.storage
        if not all(hasattr(storage, a) for a in ('chunk', 'close_chunk', 'bio', 'chunks',
                                                  'compressor', 'compression')):
            raise BagError('rosbags: McapWriter internals changed (pin rosbags==0.11.9)')
        # rosbags leaves the chunk CRC 0 (unchecked): write chunks with their CRC-32 instead,
        # so that every reader (and reindex) detects a damaged chunk.
        storage.close_chunk = types.MethodType(_close_chunk_with_crc, storage)
        self.file = Path(storage.path)
        # The custom data also goes into the file right away (rosbags writes it only at
        # close), so that reindex can restore it after a crash.
        self._early_custom = dict(self._writer.custom_data)
        if self._early_custom:
            _record(storage.bio, _OP_METADATA, _metadata_body(CUSTOM_DATA_RECORD,
                                                              self._early_custom))
        storage.bio.flush()  # the header is on disk: even an early kill leaves an MCAP file

    @property
    def stamps(self) -> tuple[int, int]:
        """(first, last) record time written [ns]; (0, 0) before the first message."""
        if self._first_stamp is None:
            return (0, 0)
        return (self._first_stamp, self._last_stamp)

    @property
    def is_open(self) -> bool:
        """False once closed."""
        return self._writer is not None and self._writer.storage is not None

    def add_topic(self, topic: str, msgtype: str, qos: Iterable[Qos] = (),
                  msgdef: tuple[str, str] | None = None) -> None:
        """Add a channel (schema on first use of the type); a topic keeps its first type.

        `msgdef`: (ros2msg text, RIHS01 hash); default: from the installed .msg files.
        """
        if topic in self._connections:
            if self.types[topic] != msgtype:
                raise BagError(f'{topic}: recorded as {self.types[topic]}, not {msgtype}')
            return
        text, rihs01 = msgdef or self.library.msgdef(msgtype)
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, msgdef=text, rihs01=rihs01, offered_qos_profiles=list(qos))
        self.types[topic] = msgtype
        self.counts[topic] = 0

    def set_custom_data(self, key: str, value: str) -> None:
        """Set one key of the bag's custom data (metadata.yaml and the MCAP metadata)."""
        self._writer.set_custom_data(str(key), str(value))

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Append one serialised message (CDR) with its record time [ns]."""
        self._writer.write(self._connections[topic], int(timestamp_ns), bytes(data))
        self.counts[topic] += 1
        self._pending += 1
        self._last_stamp = max(self._last_stamp, int(timestamp_ns))
        if self._first_stamp is None or timestamp_ns < self._first_stamp:
            self._first_stamp = int(timestamp_ns)
        if (self._pending >= self.flush_messages
                or self._writer.storage.chunk.bio.tell() >= self.chunk_size):
            self.flush()

    def poll(self, now: float | None = None) -> bool:
        """Flush if a message has waited `flush_period` [s] (wall); call it from a timer."""
        now = time.monotonic() if now is None else now
        if self._pending and now - self._last_flush >= self.flush_period:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """Write the open chunk (with its message index) and flush the file to the OS."""
        storage = self._writer.storage
        chunk = storage.chunk
        if chunk.bio.tell():
            if not chunk.msgs:  # only schema/channel records: give the chunk sane times
                chunk.message_start_time = chunk.message_end_time = self._last_stamp
            storage.close_chunk()
        storage.bio.flush()
        self._pending = 0
        self._last_flush = time.monotonic()

    def close(self) -> dict[str, int]:
        """Write the summary, footer and metadata.yaml; return messages per topic."""
        if self.is_open:
            storage = self._writer.storage
            if storage.chunk.bio.tell() and not storage.chunk.msgs:
                storage.chunk.message_start_time = self._last_stamp
                storage.chunk.message_end_time = self._last_stamp
            self._writer.close()
        return dict(self.counts)

    def abort(self) -> None:
        """Close the file without summary (what a crash leaves; for tests and errors)."""
        if self.is_open:
            self.flush()
            self._writer.abort()


# -- reading ----------------------------------------------------------------------------------


def _bag_dir(path: str | os.PathLike) -> Path:
    path = Path(path)
    if path.is_file() and path.suffix == '.mcap':
        return path.parent
    if not path.exists():
        raise BagError(f'{path}: no such bag directory')
    if not path.is_dir():
        raise BagError(f'{path}: not a bag directory (expected a folder with metadata.yaml '
                       'and an .mcap file)')
    return path


def _load_metadata(bag: Path) -> dict | None:
    meta = bag / 'metadata.yaml'
    if not meta.is_file():
        return None
    import yaml
    try:
        data = yaml.safe_load(meta.read_text(encoding='utf-8'))
        info = data['rosbag2_bagfile_information']
        if not isinstance(info, dict):
            raise TypeError('not a mapping')
        return info
    except Exception as err:  # noqa: BLE001
        raise BagError(f'{meta}: not a rosbag2 metadata file ({type(err).__name__}: '
                       f'{_one_line(err)})') from None


def _mcap_files(bag: Path, meta: dict | None) -> list[Path]:
    if meta and meta.get('relative_file_paths'):
        files = [bag / p for p in meta['relative_file_paths']]
        missing = [f for f in files if not f.is_file()]
        if missing:
            raise BagError(f'{missing[0]}: listed in metadata.yaml but missing')
        return files
    files = sorted(bag.glob('*.mcap'))
    if not files:
        raise BagError(f'{bag}: no .mcap file in the bag directory')
    return files


def _check_mcap(path: Path) -> None:
    """Cheap structural check: magic at both ends, so a killed bag gets a clear message."""
    size = path.stat().st_size
    if size == 0:
        raise BagError(f'{path}: empty file')
    with path.open('rb') as f:
        head = f.read(8)
        if head != MCAP_MAGIC:
            raise BagError(f'{path}: not an MCAP file (bad magic at offset 0)')
        f.seek(max(0, size - 8))
        tail = f.read(8)
    if size < 8 + 9 + 37 or tail != MCAP_MAGIC:
        raise BagError(f'{path}: MCAP file has no footer (truncated: was the recorder killed?); '
                       f'recover it with `aj bag reindex {path.parent}`')


def _open_reader(path: str | os.PathLike):
    """Return an opened rosbags AnyReader, every failure turned into a BagError."""
    from rosbags.highlevel import AnyReader
    bag = _bag_dir(path)
    meta = _load_metadata(bag)
    if meta is None:
        hint = ' (was the recorder killed?)' if list(bag.glob('*.mcap')) else ''
        raise BagError(f'{bag}: no metadata.yaml{hint}; recover it with '
                       f'`aj bag reindex {bag}`')
    files = _mcap_files(bag, meta)
    for f in files:
        if f.suffix != '.mcap':
            raise BagError(f'{f}: storage {f.suffix or "?"} is not supported (MCAP only)')
        _check_mcap(f)
    reader = AnyReader([bag])
    try:
        reader.open()
    except Exception as err:  # noqa: BLE001  (rosbags reader, typesys and OS errors)
        raise BagError(f'{files[0]}: cannot read bag: {_one_line(err)}') from None
    return reader, files


def bag_info(path: str | os.PathLike) -> BagInfo:
    """Topics (type, count, QoS), time range and custom data of a bag."""
    reader, files = _open_reader(path)
    try:
        topics: dict[str, TopicInfo] = {}
        for conn in reader.connections:
            qos = tuple(getattr(conn.ext, 'offered_qos_profiles', ()) or ())
            old = topics.get(conn.topic)
            count = conn.msgcount + (old.count if old else 0)
            topics[conn.topic] = TopicInfo(conn.topic, conn.msgtype, count, qos)
        meta = _load_metadata(_bag_dir(path)) or {}
        custom = {str(k): str(v) for k, v in (meta.get('custom_data') or {}).items()}
        count = sum(t.count for t in topics.values())
        return BagInfo(_bag_dir(path), tuple(files), count,
                       reader.start_time if count else 0, reader.end_time - 1 if count else 0,
                       topics, custom)
    finally:
        reader.close()


def read_bag(path: str | os.PathLike, topics: Iterable[str] | None = None,
             decode: bool = True) -> Iterator[BagMessage]:
    """Yield every message of a bag in record-time order: (topic, msgtype, timestamp_ns, msg).

    `topics` restricts to those topic names. Messages are decoded with the definitions stored
    in the bag (rosbags dataclasses), or returned as CDR bytes when `decode` is False.
    """
    reader, files = _open_reader(path)
    try:
        wanted = set(topics) if topics is not None else None
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        index = 0
        try:
            for conn, stamp, raw in reader.messages(connections=conns):
                index += 1
                msg = raw
                if decode:
                    try:
                        msg = reader.deserialize(raw, conn.msgtype)
                    except Exception as err:  # noqa: BLE001
                        raise BagError(f'{files[0]}: message {index} on {conn.topic} '
                                       f'({conn.msgtype}) at {stamp} ns does not decode: '
                                       f'{_one_line(err)}; `aj bag reindex` keeps the '
                                       'intact chunks') from None
                yield BagMessage(conn.topic, conn.msgtype, stamp, msg)
        except BagError:
            raise
        except Exception as err:  # noqa: BLE001  (corrupted chunk, truncated record, ...)
            raise BagError(f'{files[0]}: corrupted after message {index}: '
                           f'{_one_line(err)}; `aj bag reindex` keeps the intact chunks'
                           ) from None
    finally:
        reader.close()


def verify_bag(path: str | os.PathLike) -> int:
    """Read every message of a bag once, undecoded (every chunk's checksum and records), and
    return how many there are; BagError naming the file and the first damage otherwise.

    `aj replay` calls it before it publishes anything: a damaged bag is refused whole rather
    than half replayed (`aj bag reindex` keeps its intact chunks as a bag of their own).
    """
    return sum(1 for _ in read_bag(path, decode=False))


def bag_messages_of_type(path: str | os.PathLike, msgtype: str) -> list[BagMessage]:
    """Every message of one type (on any topic), in record order."""
    info = bag_info(path)
    names = [t.name for t in info.topics.values() if t.msgtype == msgtype]
    return list(read_bag(path, topics=names)) if names else []


def bag_step_events(path: str | os.PathLike) -> list[Any]:
    """The aj_msgs/StepEvent messages of a bag, in record order."""
    return [m.message for m in bag_messages_of_type(path, STEP_TYPE)]


def bag_verdicts(path: str | os.PathLike) -> list[Any]:
    """The aj_msgs/JudgeVerdict messages of a bag (every level; see `level`), in record order."""
    return [m.message for m in bag_messages_of_type(path, VERDICT_TYPE)]


def bag_episodes(path: str | os.PathLike) -> list[Any]:
    """The aj_msgs/EpisodeSummary messages of a bag, in record order."""
    return [m.message for m in bag_messages_of_type(path, EPISODE_TYPE)]


# -- recovery ---------------------------------------------------------------------------------



def reindex(path: str | os.PathLike) -> ReindexResult:
    """Rebuild the bag at `path` (directory or its .mcap file) in place from a linear scan.

    Keeps every message up to the last complete chunk, writes a fresh MCAP (summary, index,
    footer) and a metadata.yaml with correct counts; custom data of an old metadata.yaml is kept.
    Also works on a complete bag (it is rewritten with the same content).
    """
    bag = _bag_dir(path)
    old_meta = None
    try:
        old_meta = _load_metadata(bag)
    except BagError:
        old_meta = None  # a damaged metadata.yaml is exactly what reindex replaces
    files = sorted(bag.glob('*.mcap'))
    if not files:
        raise BagError(f'{bag}: no .mcap file in the bag directory')
    if len(files) > 1:
        raise BagError(f'{bag}: {len(files)} .mcap files (split bags are not supported)')
    src = files[0]
    was_complete = True
    try:
        _check_mcap(src)
    except BagError:
        was_complete = False

    tmp_root = bag / f'.reindex-{os.getpid()}'
    if tmp_root.exists():
        shutil.rmtree(tmp_root)
    tmp_root.mkdir()
    out_dir = tmp_root / src.stem
    custom = {str(k): str(v) for k, v in ((old_meta or {}).get('custom_data') or {}).items()}
    custom.pop('reindexed', None)
    big = 2 ** 62
    scan = _Scan()
    state: dict[str, Any] = {'topics': {}, 'hashes': {}, 'unknown': 0, 'clash': 0}

    def topic_of(cid: int) -> str | None:
        if cid in state['topics']:
            return state['topics'][cid]
        sid, topic, _, meta = scan.channels[cid]
        name, encoding, text = scan.schemas.get(sid, ('', '', ''))
        if encoding != 'ros2msg':
            raise BagError(f'{src}: channel {topic}: schema encoding {encoding!r} is not '
                           'supported (ros2msg only)')
        if name not in state['hashes']:
            store = get_typestore(Stores.EMPTY)
            try:
                store.register(get_types_from_msg(text, name))
                state['hashes'][name] = store.hash_rihs01(name)
            except Exception as err:  # noqa: BLE001
                raise BagError(f'{src}: schema {name}: bad message definition: '
                               f'{_one_line(err)}') from None
        if writer.types.get(topic, name) != name:
            state['topics'][cid] = None  # a second type on one topic: not kept
        else:
            writer.add_topic(topic, name, _qos_of(meta), (text, state['hashes'][name]))
            state['topics'][cid] = topic
        return state['topics'][cid]

    def on_message(cid: int, log_time: int, data: bytes) -> None:
        if cid not in scan.channels:
            state['unknown'] += 1
            return
        topic = topic_of(cid)
        if topic is None:
            state['clash'] += 1
            return
        writer.write(topic, log_time, data)

    writer = BagWriter(out_dir, flush_messages=big, flush_period=float(big),
                       custom_data=custom)
    try:
        _scan_mcap(src, scan, on_message)
        for cid in scan.channels:  # topics that got no message yet
            topic_of(cid)
        for key, value in scan.metadata.get(CUSTOM_DATA_RECORD, {}).items():
            if key not in custom:
                writer.set_custom_data(key, value)
        n = sum(writer.counts.values())
        if not was_complete:
            writer.set_custom_data('reindexed', f'recovered {n} messages, dropped '
                                   f'{max(0, src.stat().st_size - scan.good_end)} bytes')
        writer.close()
    except BaseException:
        writer.abort()
        shutil.rmtree(tmp_root, ignore_errors=True)
        raise
    dropped = 0 if scan.complete else max(0, src.stat().st_size - scan.good_end)
    new_file = out_dir / f'{src.stem}.mcap'
    os.replace(new_file, src)
    os.replace(out_dir / 'metadata.yaml', bag / 'metadata.yaml')
    shutil.rmtree(tmp_root, ignore_errors=True)
    problems = ([scan.problem] if scan.problem else []) + scan.skipped
    if state['unknown']:
        problems.append(f'{state["unknown"]} messages without a channel record were dropped')
    if state['clash']:
        problems.append(f'{state["clash"]} messages of a second type on one topic were dropped')
    stamps = writer.stamps
    return ReindexResult(bag, src, n, dict(writer.counts), stamps[0], stamps[1], was_complete,
                         dropped, '; '.join(problems) or None)
