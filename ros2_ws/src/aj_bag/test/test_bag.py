"""Issue 8: aj_bag.bag without ROS: writing, the flush policy, reading, reindex, bad bags.

Bags are built with BagWriter from messages serialised by rosbags (no rclpy), killed by copying
the directory while the writer is still open (what is on disk at that moment is what a SIGKILL
leaves), and read back with our reader and with mcap + mcap_ros2 (an independent reader).
"""

import json
import math
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from aj_bag import bag as ajbag
from aj_bag.bag import BagError, BagWriter, TypeLibrary

STEP = 'aj_msgs/msg/StepEvent'
VERDICT = 'aj_msgs/msg/JudgeVerdict'
CLOCK = 'rosgraph_msgs/msg/Clock'
WORLD = 'visualization_msgs/msg/MarkerArray'
AJ_TYPES = ('PrimitiveCommand', 'StepEvent', 'EpisodeSummary', 'OptionChoice', 'JudgeVerdict')


class Factory:
    """Serialised test messages, built with the same typestore the writer uses."""

    def __init__(self, library):
        self.lib = library
        for t in (STEP, VERDICT, CLOCK, WORLD):
            library.ensure(t)
        self.t = library.typestore.types

    def time(self, ns):
        sec, nsec = divmod(ns, 1_000_000_000)
        return self.t['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec)

    def header(self, ns):
        return self.t['std_msgs/msg/Header'](stamp=self.time(ns), frame_id='map')

    def step(self, k):
        msg = self.t[STEP](
            header=self.header(k * 10 ** 8), tick=k, episode=k // 10, command=k % 4,
            reward=-1.0 - k % 3, collision=k % 3 > 0, collisions=k % 3,
            impact_speed=0.5 if k % 3 else math.nan,
            impact_speeds=np.array([0.5] * (k % 3), dtype=np.float32),
            impact_normal_speeds=np.array([0.25] * (k % 3), dtype=np.float32),
            impact_walls=np.array([k % 4] * (k % 3), dtype=np.uint8), goal_reached=False,
            battery_depleted=False, battery=100.0 - k, recharging=False,
            velocity_x=0.25 * (k % 5), velocity_y=-0.5, done=k % 10 == 9, truncated=False)
        return self.lib.typestore.serialize_cdr(msg, STEP)

    def verdict(self, k):
        msg = self.t[VERDICT](
            header=self.header(k * 10 ** 8), level=0, tick=k, episode=k // 10, proposed=k % 4,
            judged=k % 4, overruled=False, enabled=True, probability=0.01 * k,
            state_key=f'v{k}', interjections=0)
        return self.lib.typestore.serialize_cdr(msg, VERDICT)

    def clock(self, ns):
        return self.lib.typestore.serialize_cdr(self.t[CLOCK](clock=self.time(ns)), CLOCK)


def latched_qos():
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    return Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
               QosTime(0, 0), QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)


def make_bag(path, n, flush_messages=10, close=True, **kwargs):
    """A bag of n ticks: /clock, step, verdict each tick; /aj/empty never gets a message."""
    writer = BagWriter(path, flush_messages=flush_messages,
                       custom_data={'preset': 'unit', 'namespace': '/aj'}, **kwargs)
    f = Factory(writer.library)
    writer.add_topic('/clock', CLOCK)
    writer.add_topic('/aj/step', STEP)
    writer.add_topic('/aj/tactician/verdict', VERDICT)
    writer.add_topic('/aj/empty', 'aj_msgs/msg/EpisodeSummary')
    for k in range(n):
        writer.write('/clock', k * 10 ** 8, f.clock(k * 10 ** 8))
        writer.write('/aj/step', k * 10 ** 8, f.step(k))
        writer.write('/aj/tactician/verdict', k * 10 ** 8, f.verdict(k))
    if close:
        writer.close()
    return writer


def kill_copy(src, dst):
    """What a SIGKILL would leave now: the directory as it is on disk."""
    shutil.copytree(src, dst)
    return dst


def read_with_mcap(bag_dir):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    (file,) = Path(bag_dir).glob('*.mcap')
    with open(file, 'rb') as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = {summary.channels[c].topic: n
                  for c, n in summary.statistics.channel_message_counts.items()}
        msgs = [(ch.topic, m.log_time, d) for _, ch, m, d in reader.iter_decoded_messages()]
    return msgs, counts


def assert_step_prefix(steps, n):
    assert [m.tick for m in steps] == list(range(n))
    for m in steps:
        assert m.collisions == m.tick % 3
        assert list(m.impact_speeds) == [0.5] * (m.tick % 3)
        assert m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec == m.tick * 10 ** 8


# -- definitions -------------------------------------------------------------------------------

@pytest.mark.parametrize('name', AJ_TYPES)
def test_definitions_hash_like_rosidl(name):
    """The schema text rebuilds the exact type: rosbags' RIHS01 == the one rosidl generated."""
    lib = TypeLibrary()
    msgtype = f'aj_msgs/msg/{name}'
    text, rihs01 = lib.msgdef(msgtype)
    generated = json.loads(ajbag.find_msg_file(msgtype).with_suffix('.json').read_text())
    assert rihs01 == generated['type_hashes'][0]['hash_string']
    assert 'MSG: std_msgs/Header' in text and 'MSG: builtin_interfaces/Time' in text


def test_nested_standard_definitions_come_along():
    text, _ = TypeLibrary().msgdef(WORLD)
    for dep in ('visualization_msgs/Marker', 'geometry_msgs/Pose', 'geometry_msgs/Point',
                'std_msgs/ColorRGBA', 'builtin_interfaces/Duration'):
        assert f'MSG: {dep}\n' in text, dep


def test_unknown_type_is_a_bag_error():
    with pytest.raises(BagError, match='no message definition'):
        TypeLibrary().msgdef('nope_msgs/msg/Nothing')


def test_leading_stamp_reads_header_and_clock():
    f = Factory(TypeLibrary())
    assert ajbag.leading_stamp_ns(f.step(12)) == 12 * 10 ** 8
    assert ajbag.leading_stamp_ns(f.clock(1_234_567_891)) == 1_234_567_891
    assert TypeLibrary().has_header(STEP) and not TypeLibrary().has_header(CLOCK)


# -- writing and reading ---------------------------------------------------------------------

def test_roundtrip_with_both_readers(tmp_path):
    make_bag(tmp_path / 'b', 35)
    got = list(ajbag.read_bag(tmp_path / 'b'))
    assert len(got) == 105
    assert [m.timestamp for m in got] == sorted(m.timestamp for m in got)
    assert_step_prefix(ajbag.bag_step_events(tmp_path / 'b'), 35)
    assert [v.state_key for v in ajbag.bag_verdicts(tmp_path / 'b')] == [
        f'v{k}' for k in range(35)]
    info = ajbag.bag_info(tmp_path / 'b')
    assert {t: i.count for t, i in info.topics.items()} == {
        '/clock': 35, '/aj/step': 35, '/aj/tactician/verdict': 35, '/aj/empty': 0}
    assert (info.start_ns, info.end_ns) == (0, 34 * 10 ** 8)
    assert info.custom_data == {'preset': 'unit', 'namespace': '/aj'}
    msgs, counts = read_with_mcap(tmp_path / 'b')
    assert counts == {t: i.count for t, i in info.topics.items()}
    steps = [d for t, _, d in msgs if t == '/aj/step']
    assert_step_prefix(steps, 35)


def test_raw_read_gives_the_cdr_bytes_written(tmp_path):
    make_bag(tmp_path / 'b', 3)
    f = Factory(TypeLibrary())
    raw = [m.message for m in ajbag.read_bag(tmp_path / 'b', topics=['/aj/step'], decode=False)]
    assert raw == [bytes(f.step(k)) for k in range(3)]


def test_qos_is_kept(tmp_path):
    from rosbags.interfaces import QosDurability
    writer = BagWriter(tmp_path / 'b')
    writer.add_topic('/aj/world', WORLD, [latched_qos()])
    writer.close()
    qos = ajbag.bag_info(tmp_path / 'b').topics['/aj/world'].qos
    assert [q.durability for q in qos] == [QosDurability.TRANSIENT_LOCAL]


def test_chunks_carry_a_crc(tmp_path):
    make_bag(tmp_path / 'b', 20)
    from mcap.reader import make_reader
    (file,) = (tmp_path / 'b').glob('*.mcap')
    with open(file, 'rb') as f:
        reader = make_reader(f, validate_crcs=True)
        chunks = reader.get_summary().chunk_indexes
        assert len(chunks) >= 6
        for index in chunks:  # the chunk record's uncompressed_crc field is set
            f.seek(index.chunk_start_offset + 9 + 24)
            assert int.from_bytes(f.read(4), 'little') != 0


# -- flush policy: what a kill leaves ----------------------------------------------------------

def test_flush_every_n_messages(tmp_path):
    writer = make_bag(tmp_path / 'b', 25, flush_messages=10, close=False,
                      flush_period=3600.0)  # 75 messages: 7 chunks on disk, 5 pending
    killed = kill_copy(tmp_path / 'b', tmp_path / 'killed')
    writer.close()
    assert not (killed / 'metadata.yaml').exists()
    with pytest.raises(BagError, match=r'no metadata\.yaml .*reindex'):
        ajbag.bag_info(killed)
    result = ajbag.reindex(killed)
    assert result.message_count == 70 and not result.was_complete
    assert 'had no index): 70 messages on 4 topics' in result.summary()
    assert result.topics['/aj/empty'] == 0  # a topic without messages survives too
    assert ajbag.bag_info(killed).custom_data['preset'] == 'unit'  # restored from the file
    msgs, counts = read_with_mcap(killed)
    assert sum(counts.values()) == 70 == len(msgs)


def test_flush_after_period(tmp_path):
    # A period far longer than any stall of a loaded machine, and explicit poll times: the
    # test does not depend on how fast the writes run.
    writer = BagWriter(tmp_path / 'b', flush_messages=10 ** 6, flush_period=60.0)
    f = Factory(writer.library)
    writer.add_topic('/aj/step', STEP)
    for k in range(5):
        writer.write('/aj/step', k, f.step(k))
    now = time.monotonic()
    assert not writer.poll(now)  # younger than the period: still pending
    kill_copy(tmp_path / 'b', tmp_path / 'early')
    assert writer.poll(now + 60.5)
    kill_copy(tmp_path / 'b', tmp_path / 'late')
    writer.close()
    assert ajbag.reindex(tmp_path / 'early').message_count == 0
    assert ajbag.reindex(tmp_path / 'late').message_count == 5
    assert_step_prefix(ajbag.bag_step_events(tmp_path / 'late'), 5)


def test_reindex_replaces_a_stale_metadata_file(tmp_path):
    writer = make_bag(tmp_path / 'b', 40, close=False)  # 120 messages, all flushed
    make_bag(tmp_path / 'other', 3)
    killed = kill_copy(tmp_path / 'b', tmp_path / 'killed')
    writer.close()
    shutil.copy(tmp_path / 'other' / 'metadata.yaml', killed / 'metadata.yaml')
    shutil.copy(killed / 'b.mcap', killed / 'other.mcap')  # what the stale file names
    (killed / 'b.mcap').unlink()
    with pytest.raises(BagError, match='no footer'):
        list(ajbag.read_bag(killed))
    result = ajbag.reindex(killed)
    assert result.message_count == 120
    assert ajbag.bag_info(killed).message_count == 120
    assert_step_prefix(ajbag.bag_step_events(killed), 40)


def test_reindex_of_a_complete_bag_keeps_everything(tmp_path):
    make_bag(tmp_path / 'b', 12)
    before = [(m.topic, m.timestamp, m.message) for m in
              ajbag.read_bag(tmp_path / 'b', decode=False)]
    result = ajbag.reindex(tmp_path / 'b')
    assert result.was_complete and result.problem is None and result.dropped_bytes == 0
    after = [(m.topic, m.timestamp, m.message) for m in
             ajbag.read_bag(tmp_path / 'b', decode=False)]
    assert after == before
    assert ajbag.bag_info(tmp_path / 'b').custom_data == {'preset': 'unit', 'namespace': '/aj'}
    assert not list((tmp_path / 'b').glob('.reindex-*'))


# -- damaged bags: one clear line, never a traceback -------------------------------------------

def _mcap(bag_dir):
    (file,) = Path(bag_dir).glob('*.mcap')
    return file


def test_truncated_file(tmp_path):
    make_bag(tmp_path / 'b', 50)
    file = _mcap(tmp_path / 'b')
    data = file.read_bytes()
    file.write_bytes(data[:len(data) // 2])
    with pytest.raises(BagError) as err:
        list(ajbag.read_bag(tmp_path / 'b'))
    text = str(err.value)
    assert str(file) in text and 'no footer' in text and '\n' not in text
    result = ajbag.reindex(tmp_path / 'b')
    assert 'truncated record at offset' in result.problem and result.dropped_bytes > 0
    n = len(ajbag.bag_step_events(tmp_path / 'b'))
    assert 10 <= n < 50
    assert_step_prefix(ajbag.bag_step_events(tmp_path / 'b'), n)
    assert len(read_with_mcap(tmp_path / 'b')[0]) == result.message_count


def test_corrupted_chunk_is_detected_and_skipped(tmp_path):
    from mcap.reader import make_reader
    make_bag(tmp_path / 'b', 30)  # 9 chunks of 10 messages
    file = _mcap(tmp_path / 'b')
    with open(file, 'rb') as f:
        index = make_reader(f).get_summary().chunk_indexes[3]
    data = bytearray(file.read_bytes())
    data[index.chunk_start_offset + index.chunk_length - 30] ^= 0x5A  # inside message data
    file.write_bytes(bytes(data))
    with pytest.raises(BagError) as err:
        list(ajbag.read_bag(tmp_path / 'b'))
    assert str(file) in str(err.value) and 'checksum' in str(err.value)
    result = ajbag.reindex(tmp_path / 'b')
    assert 'skipped: chunk checksum mismatch' in result.problem
    assert result.message_count == 80
    steps = ajbag.bag_step_events(tmp_path / 'b')
    assert len(steps) >= 26 and [s.tick for s in steps] == sorted(s.tick for s in steps)


@pytest.mark.parametrize('content,problem', [
    (b'', 'empty file'),
    (b'PK\x03\x04 not an mcap at all, a zip perhaps', 'not an MCAP file'),
    (b'\x89MCAP0\r\n\x00\x00', 'invalid record opcode 0x00'),
    (b'\x89MCAP0\r\n\x01\xff\xff', 'truncated record'),
])
def test_garbage_files(tmp_path, content, problem):
    d = tmp_path / 'b'
    d.mkdir()
    (d / 'b.mcap').write_bytes(content)
    for action in (lambda: list(ajbag.read_bag(d)), lambda: ajbag.reindex(d)):
        with pytest.raises(BagError) as err:
            action()
        text = str(err.value)
        assert str(d) in text and '\n' not in text
    with pytest.raises(BagError, match=problem):
        ajbag.reindex(d)


def test_paths_that_are_not_bags(tmp_path):
    with pytest.raises(BagError, match='no such bag directory'):
        ajbag.bag_info(tmp_path / 'missing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagError, match=r'no \.mcap file'):
        ajbag.reindex(tmp_path / 'empty')
    (tmp_path / 'file.txt').write_text('x')
    with pytest.raises(BagError, match='not a bag directory'):
        ajbag.bag_info(tmp_path / 'file.txt')
    make_bag(tmp_path / 'b', 2)
    (tmp_path / 'b' / 'metadata.yaml').write_text('just: [a, list')
    with pytest.raises(BagError, match='metadata.yaml: not a rosbag2 metadata file'):
        ajbag.bag_info(tmp_path / 'b')
    assert ajbag.reindex(tmp_path / 'b').message_count == 6  # reindex repairs that too
    assert issubclass(BagError, ValueError)


def test_writer_refuses_to_overwrite_and_bad_settings(tmp_path):
    make_bag(tmp_path / 'b', 1)
    with pytest.raises(BagError, match='exists already'):
        BagWriter(tmp_path / 'b')
    for kwargs in ({'flush_messages': 0}, {'flush_period': 0.0}, {'chunk_size': 2 ** 21}):
        with pytest.raises(BagError):
            BagWriter(tmp_path / 'c', **kwargs)
    assert not os.path.exists(tmp_path / 'c')
