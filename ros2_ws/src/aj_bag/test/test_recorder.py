"""Issues 6 and 8: the recorder node, as a real process, against a real publisher process.

The talker (this file run as a script: `python test_recorder.py talker ...`) publishes a known
sequence on several aj_msgs topics, a best-effort LaserScan, a latched MarkerArray, /clock, and
a topic outside the namespace; it starts only once the recorder's subscriptions have matched.
Bags are read back with two independent readers: rosbags' AnyReader and mcap + mcap_ros2.
"""

import contextlib
import math
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

ROOT = os.environ.get('AJ_ROOT') or os.path.abspath(
    os.path.join(os.path.dirname(__file__), '..', '..', '..', '..'))
RECORDER = os.path.join(ROOT, 'ros2_ws', 'install', 'aj_bag', 'lib', 'aj_bag',
                        'recorder')
NS = '/aj'
DT_NS = 100_000_000  # sim time per tick [ns]
EPISODE_TICKS = 10
RELIABLE = ('/aj/step', '/aj/cmd', '/aj/tactician/verdict', '/clock')
EXPECTED_TOPICS = {'/aj/step', '/aj/cmd', '/aj/tactician/verdict', '/aj/scan', '/aj/episode',
                   '/aj/world', '/clock'}


# -- the sequence (plain values, compared with whatever reader decoded it) -------------------

def tick_values(k):
    """Field values the talker publishes at tick k, per topic (episode: only at its end)."""
    stamp = k * DT_NS
    out = {
        '/clock': {'stamp': stamp},
        '/aj/step': {'stamp': stamp, 'tick': k, 'episode': k // EPISODE_TICKS,
                     'command': k % 4, 'reward': -1.0 - (k % 3), 'collisions': k % 3,
                     'impact_speeds': [0.25 * (k % 3)] * (k % 3), 'battery': 100.0 - k * 0.5,
                     'done': k % EPISODE_TICKS == EPISODE_TICKS - 1},
        '/aj/cmd': {'stamp': stamp, 'direction': k % 4, 'tick': k, 'option': 255,
                    'state_key': f'S{k}|C,F,F,X'},
        '/aj/tactician/verdict': {'stamp': stamp, 'tick': k, 'proposed': k % 4,
                                  'judged': (k + 2) % 4 if k % 5 == 0 else k % 4,
                                  'overruled': k % 5 == 0, 'probability': 0.001 * k,
                                  'state_key': f'v{k}'},
        '/aj/scan': {'stamp': stamp, 'ranges': [float(k), k + 1.0, k + 2.0, k + 3.0]},
    }
    if k % EPISODE_TICKS == EPISODE_TICKS - 1:
        out['/aj/episode'] = {'stamp': stamp, 'episode': k // EPISODE_TICKS,
                              'steps': EPISODE_TICKS, 'episode_return': -10.0 * k}
    return out


WORLD = {'ids': [7, 8], 'ns': 'walls'}
TYPES = {'/clock': 'rosgraph_msgs/msg/Clock', '/aj/step': 'aj_msgs/msg/StepEvent',
         '/aj/cmd': 'aj_msgs/msg/PrimitiveCommand',
         '/aj/tactician/verdict': 'aj_msgs/msg/JudgeVerdict',
         '/aj/scan': 'sensor_msgs/msg/LaserScan', '/aj/episode': 'aj_msgs/msg/EpisodeSummary',
         '/aj/world': 'visualization_msgs/msg/MarkerArray'}


def message_class(msgtype):
    """The rclpy class of 'pkg/msg/Type'."""
    import importlib
    pkg, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def tick_messages(k):
    """The rclpy messages of tick k, in publishing order (/clock first)."""
    from aj_msgs.msg import EpisodeSummary, JudgeVerdict, PrimitiveCommand, StepEvent
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan

    v = tick_values(k)
    stamp = k * DT_NS

    def stamped(msg):
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        msg.header.frame_id = 'map'
        return msg

    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = divmod(stamp, 1_000_000_000)
    s, c, j = v['/aj/step'], v['/aj/cmd'], v['/aj/tactician/verdict']
    out = {
        '/clock': clock,
        '/aj/step': stamped(StepEvent(
            tick=k, episode=s['episode'], command=s['command'], reward=s['reward'],
            collision=s['collisions'] > 0, collisions=s['collisions'],
            impact_speed=max(s['impact_speeds']) if s['impact_speeds'] else math.nan,
            impact_speeds=s['impact_speeds'], battery=s['battery'], done=s['done'])),
        '/aj/cmd': stamped(PrimitiveCommand(
            direction=c['direction'], tick=k, episode=k // EPISODE_TICKS, option=255,
            state_key=c['state_key'])),
        '/aj/tactician/verdict': stamped(JudgeVerdict(
            level=JudgeVerdict.TACTICIAN, tick=k, episode=k // EPISODE_TICKS,
            proposed=j['proposed'], judged=j['judged'], overruled=j['overruled'],
            enabled=True, probability=j['probability'], state_key=j['state_key'])),
        '/aj/scan': stamped(LaserScan(ranges=v['/aj/scan']['ranges'])),
    }
    if '/aj/episode' in v:
        e = v['/aj/episode']
        out['/aj/episode'] = stamped(EpisodeSummary(
            episode=e['episode'], steps=e['steps'], episode_return=e['episode_return']))
    return out


def world_message():
    """The latched MarkerArray."""
    from visualization_msgs.msg import Marker, MarkerArray
    markers = MarkerArray()
    for i in WORLD['ids']:
        marker = Marker(ns=WORLD['ns'], id=i, type=Marker.CUBE)
        marker.header.frame_id = 'map'
        markers.markers.append(marker)
    return markers


def _get(msg, name):
    if name == 'stamp':
        stamp = msg.clock if hasattr(msg, 'clock') else msg.header.stamp
        nsec = getattr(stamp, 'nanosec', None)
        return stamp.sec * 1_000_000_000 + (nsec if nsec is not None else stamp.nsec)
    value = getattr(msg, name)
    if not isinstance(value, (str, bool, int, float)):
        value = [float(x) for x in value]
    return value


def assert_matches(msg, values, where=''):
    """Every expected field of `values` equals the decoded message's (floats to 1e-6)."""
    for name, want in values.items():
        got = _get(msg, name)
        if isinstance(want, float):
            assert math.isclose(got, want, rel_tol=1e-6, abs_tol=1e-6), (where, name, got)
        elif isinstance(want, list):
            assert got == pytest.approx(want, abs=1e-6), (where, name, got)
        else:
            assert got == want, (where, name, got)


def world_ids(msg):
    return [m.id for m in msg.markers], {m.ns for m in msg.markers}


# -- the talker process -----------------------------------------------------------------------

def talker(ticks, period, wait):
    """Publish the sequence; print READY, TICK k <wall>, DONE, ACKED; then idle until signalled."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node('talker', namespace=NS)
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = {t: node.create_publisher(message_class(c), t,
                                     best_effort if t == '/aj/scan' else reliable)
            for t, c in TYPES.items() if t != '/aj/world'}
    world = node.create_publisher(message_class(TYPES['/aj/world']), 'world', latched)
    ignored = node.create_publisher(String, '/other/ignored', reliable)
    world.publish(world_message())  # before the recorder exists: it gets it by latching

    deadline = time.monotonic() + wait
    waiting = list(pubs.values()) + [world]
    while any(p.get_subscription_count() < 1 for p in waiting):
        if time.monotonic() > deadline:
            print('TIMEOUT', flush=True)
            return 1
        rclpy.spin_once(node, timeout_sec=0.05)
    print(f'READY {time.time():.6f}', flush=True)

    start = time.monotonic()
    for k in range(ticks):
        for topic, msg in tick_messages(k).items():
            pubs[topic].publish(msg)
        ignored.publish(String(data=f'not recorded {k}'))
        print(f'TICK {k} {time.time():.6f}', flush=True)
        rclpy.spin_once(node, timeout_sec=0.0)
        delay = start + (k + 1) * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    print('DONE', flush=True)
    # every reliable message acknowledged by the recorder (a lost datagram is repaired only at
    # the writer's next heartbeat, seconds later on a busy machine)
    from rclpy.duration import Duration
    for pub in list(pubs.values()) + [world]:
        pub.wait_for_all_acked(Duration(seconds=30))
    print('ACKED', flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


class Talker:
    """The talker process with its output lines collected by a thread."""

    def __init__(self, ticks, period, wait=60.0):
        self.lines = []
        self.ticks = {}
        self.proc = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__), 'talker', str(ticks), str(period),
             str(wait)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        for line in self.proc.stdout:
            words = line.split()
            if words[:1] == ['TICK']:
                self.ticks[int(words[1])] = float(words[2])
            self.lines.append(line.rstrip())

    def wait_for(self, word, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if any(line.split()[:1] == [word] for line in self.lines):
                return
            assert self.proc.poll() is None, '\n'.join(self.lines[-20:])
            assert not any(line.startswith('TIMEOUT') for line in self.lines), 'no match'
            time.sleep(0.02)
        raise AssertionError(f'talker: no {word} in {timeout} s: ' + '\n'.join(self.lines[-20:]))

    def stop(self):
        from graphkit import stop_process  # here: the talker script has no tests/ on its path
        stop_process(self.proc)


@contextlib.contextmanager
def recording(bag, log_path, ticks, period=0.02):
    """A talker of `ticks` ticks every `period` s and a recorder into `bag` (log at `log_path`),
    the talker READY (it has matched the recorder); both stopped on the way out."""
    talk = Talker(ticks, period=period)
    rec, log = start_recorder(bag, log_path)
    try:
        talk.wait_for('READY', 60)
        yield talk, rec
    finally:
        if rec.poll() is None:
            rec.kill()
        talk.stop()
        log.close()


def start_recorder(bag, log_path, *params):
    args = [RECORDER, '--ros-args', '-p', f'output:={bag}', '-p', 'preset:=test']
    for p in params:
        args += ['-p', p]
    log = open(log_path, 'w')
    return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT), log


# -- the two readers ----------------------------------------------------------------------

def read_rosbags(bag):
    """{topic: [(timestamp, msg)]}, {topic: connection} with rosbags' AnyReader."""
    from pathlib import Path

    from rosbags.highlevel import AnyReader
    out, conns = {}, {}
    with AnyReader([Path(bag)]) as reader:
        for conn in reader.connections:
            out.setdefault(conn.topic, [])
            conns[conn.topic] = conn
        for conn, stamp, raw in reader.messages():
            out[conn.topic].append((stamp, reader.deserialize(raw, conn.msgtype)))
    return out, conns


def read_mcap(bag):
    """{topic: [(log_time, msg)]} and the summary's counts, with mcap + mcap_ros2 (indexed)."""
    import glob

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    files = glob.glob(os.path.join(str(bag), '*.mcap'))
    assert len(files) == 1, files
    out = {}
    with open(files[0], 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        counts = {summary.channels[cid].topic: n
                  for cid, n in summary.statistics.channel_message_counts.items()}
        for channel in summary.channels.values():
            out.setdefault(channel.topic, [])
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            out[channel.topic].append((message.log_time, decoded))
    return out, counts


def check_prefix(messages, topic, n=None):
    """The topic's messages are ticks 0..n-1 of the sequence (all of them when n is None)."""
    got = messages[topic]
    if n is not None:
        assert len(got) == n, (topic, len(got), n)
    for i, (_, msg) in enumerate(got):
        assert_matches(msg, tick_values(i)[topic], f'{topic}[{i}]')


def check_bag(messages, ticks, complete=True):
    """Topics, counts and field values of a bag recorded from the talker."""
    assert set(messages) == EXPECTED_TOPICS, sorted(messages)
    n = ticks if complete else None
    for topic in RELIABLE:
        check_prefix(messages, topic, n)
    if complete:
        episodes = [v['/aj/episode'] for k in range(ticks) for t, v in [(k, tick_values(k))]
                    if '/aj/episode' in v]
        assert len(messages['/aj/episode']) == len(episodes)
        for (_, msg), want in zip(messages['/aj/episode'], episodes):
            assert_matches(msg, want, '/aj/episode')
        # best effort over loopback UDP: (almost) all, and each one intact
        assert len(messages['/aj/scan']) >= 0.9 * ticks
        assert len(messages['/aj/world']) == 1
        assert world_ids(messages['/aj/world'][0][1]) == (WORLD['ids'], {WORLD['ns']})
    for _, msg in messages['/aj/scan']:
        k = int(round(msg.ranges[0]))
        assert_matches(msg, tick_values(k)['/aj/scan'], '/aj/scan')
    # record time is sim time: /clock at its own value, the rest within a few ticks of theirs
    for stamp, msg in messages['/clock']:
        assert stamp == _get(msg, 'stamp')
    for topic in ('/aj/step', '/aj/cmd', '/aj/tactician/verdict'):
        for stamp, msg in messages[topic]:
            assert abs(stamp - _get(msg, 'stamp')) <= 3 * DT_NS, (topic, stamp)
    stamps = [s for topic in messages for s, _ in messages[topic]]
    assert max(stamps) < 10 ** 12, 'record time must be sim time, not wall time'


# -- tests ------------------------------------------------------------------------------------

def test_bad_parameters_exit_2_with_one_line(tmp_path, ros_domain):
    cases = [('flush_period:=-1.0', 'flush_period'), ('time_source:=gps', 'time_source'),
             ('chunk_size:=10', 'chunk_size'), ('namespace:=aj', 'must be absolute'),
             ('flush_messages:=many', 'flush_messages')]
    for param, word in cases:
        out = subprocess.run([RECORDER, '--ros-args', '-p', f'output:={tmp_path}/b', '-p',
                              param], capture_output=True, text=True, timeout=60)
        assert out.returncode == 2, (param, out.stderr)
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith('error: ') and word in lines[0], lines
    # a typo in a name is only a warning (parameter files have wildcard sections)
    out = subprocess.run(['timeout', '-s', 'INT', '3', RECORDER, '--ros-args', '-p',
                          f'output:={tmp_path}/typo', '-p', 'ouput:=x'],
                         capture_output=True, text=True, timeout=60)
    assert "unknown parameter 'ouput' ignored" in out.stderr, out.stderr
    assert (tmp_path / 'typo' / 'metadata.yaml').is_file()
    (tmp_path / 'exists').mkdir()
    out = subprocess.run([RECORDER, '--ros-args', '-p', f'output:={tmp_path}/exists'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and 'exists already' in out.stderr


def test_qos_rules_follow_the_publishers():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rosbags.interfaces import QosDurability, QosReliability

    from aj_bag.ros import qos
    rel = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)
    be = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    tl = QoSProfile(depth=3, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert qos.subscription_for([rel]).reliability == ReliabilityPolicy.RELIABLE
    assert qos.subscription_for([rel, be]).reliability == ReliabilityPolicy.BEST_EFFORT
    sub = qos.subscription_for([tl])
    assert sub.durability == DurabilityPolicy.TRANSIENT_LOCAL and sub.depth >= 3
    assert qos.subscription_for([tl, rel]).durability == DurabilityPolicy.VOLATILE
    assert qos.matches(qos.subscription_for([rel, be]), be)
    assert not qos.matches(sub, rel)
    bag_tl = qos.to_bag_qos(tl)
    assert (bag_tl.durability, bag_tl.reliability, bag_tl.depth) == (
        QosDurability.TRANSIENT_LOCAL, QosReliability.RELIABLE, 3)
    out = qos.publisher_for([bag_tl])
    assert out.durability == DurabilityPolicy.TRANSIENT_LOCAL and out.depth == 3
    assert qos.publisher_for([qos.to_bag_qos(be)]).reliability == ReliabilityPolicy.BEST_EFFORT
    assert qos.publisher_for([]).reliability == ReliabilityPolicy.RELIABLE


@pytest.mark.graph
def test_in_process_topics_parameter_and_late_weaker_publisher(tmp_path, ros_domain):
    """`topics` restricts what is written; a later volatile publisher on a latched topic is
    recorded too (the recorder resubscribes with the weaker QoS)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String

    from aj_bag.bag import bag_info, read_bag
    from aj_bag.ros.recorder_node import Recorder
    contexts, executors = [Context(), Context()], []
    for c in contexts:
        rclpy.init(context=c)
        executors.append(SingleThreadedExecutor(context=c))
    try:
        rec = Recorder(context=contexts[0], parameter_overrides=[
            Parameter('output', value=str(tmp_path / 'bag')),
            Parameter('topics', value=['latched', 'kept', '/clock']),
            Parameter('discovery_period', value=0.1)])
        executors[0].add_node(rec)
        pub_node = rclpy.create_node('pubs', namespace='/aj', context=contexts[1])
        executors[1].add_node(pub_node)
        tl = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        first = pub_node.create_publisher(String, 'latched', tl)
        kept = pub_node.create_publisher(String, 'kept', 10)
        dropped = pub_node.create_publisher(String, 'dropped', 10)

        def spin(cond, timeout=30.0):
            deadline = time.monotonic() + timeout
            while not cond() and time.monotonic() < deadline:
                for e in executors:
                    e.spin_once(timeout_sec=0.01)
            assert cond()

        first.publish(String(data='latched 1'))
        spin(lambda: first.get_subscription_count() and kept.get_subscription_count())
        spin(lambda: rec.counts.get('/aj/latched') == 1)
        second = pub_node.create_publisher(String, 'latched', 10)  # volatile
        spin(lambda: second.get_subscription_count() > 0)
        for i in range(5):
            second.publish(String(data=f'volatile {i}'))
            kept.publish(String(data=f'kept {i}'))
            dropped.publish(String(data=f'dropped {i}'))
        spin(lambda: rec.counts.get('/aj/latched', 0) >= 6
             and rec.counts['/aj/kept'] == 5)
        counts = rec.close()
        rec.destroy_node()
        pub_node.destroy_node()
    finally:
        for c in contexts:
            rclpy.try_shutdown(context=c)
    assert set(counts) == {'/aj/latched', '/aj/kept'}
    info = bag_info(tmp_path / 'bag')
    assert set(info.topics) == {'/aj/latched', '/aj/kept'}
    texts = [m.message.data for m in read_bag(tmp_path / 'bag', topics=['/aj/latched'])]
    assert texts[0] == 'latched 1' and texts[-5:] == [f'volatile {i}' for i in range(5)]
    assert info.custom_data['time_source'] == 'sim'


@pytest.mark.graph
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_signal_closes_a_complete_bag(tmp_path, ros_domain, sig):
    from aj_bag.bag import bag_info, read_bag
    from rosbags.interfaces import QosDurability, QosReliability
    ticks = 60
    bag = tmp_path / 'bag'
    with recording(bag, tmp_path / 'recorder.log', ticks) as (talk, rec):
        talk.wait_for('ACKED', 90)
        time.sleep(0.5)  # acknowledged by DDS: give the recorder's executor time to write
        assert rec.poll() is None
        rec.send_signal(sig)
        assert rec.wait(timeout=30) == 0
    output = (tmp_path / 'recorder.log').read_text()
    assert (bag / 'metadata.yaml').is_file()

    by_rosbags, conns = read_rosbags(bag)
    check_bag(by_rosbags, ticks)
    by_mcap, mcap_counts = read_mcap(bag)
    check_bag(by_mcap, ticks)
    assert {t: len(m) for t, m in by_mcap.items()} == mcap_counts
    assert {t: len(m) for t, m in by_rosbags.items()} == mcap_counts
    # the recorder's log names every topic with its count
    for topic, n in mcap_counts.items():
        assert f'{topic}: {n} [' in output, output
    # QoS recorded as offered, and the schema carries nested definitions for other tools
    world_qos = conns['/aj/world'].ext.offered_qos_profiles
    assert [q.durability for q in world_qos] == [QosDurability.TRANSIENT_LOCAL]
    scan_qos = conns['/aj/scan'].ext.offered_qos_profiles
    assert [q.reliability for q in scan_qos] == [QosReliability.BEST_EFFORT]
    assert 'MSG: std_msgs/Header' in conns['/aj/step'].msgdef.data
    # our own reader agrees
    info = bag_info(bag)
    assert info.custom_data['preset'] == 'test' and info.custom_data['time_source'] == 'sim'
    assert {t: i.count for t, i in info.topics.items()} == mcap_counts
    steps = [m.message.tick for m in read_bag(bag, topics=['/aj/step'])]
    assert steps == list(range(ticks))


@pytest.mark.graph
def test_sigkill_then_reindex_recovers_what_was_flushed(tmp_path, ros_domain):
    from aj_bag.bag import BagError, read_bag, reindex
    from rosbags.rosbag2 import Reader
    ticks, period, kill_at = 500, 0.01, 320
    margin = 2.0  # [s] flush_period is 0.5 s: everything older than this must be on disk
    bag = tmp_path / 'bag'
    with recording(bag, tmp_path / 'recorder.log', ticks, period) as (talk, rec):
        while kill_at not in talk.ticks:
            assert talk.proc.poll() is None, talk.lines[-5:]
            time.sleep(0.005)
        rec.send_signal(signal.SIGKILL)
        killed = time.time()
        rec.wait(timeout=10)
    assert not (bag / 'metadata.yaml').exists()
    # indexed reading fails, with a clear message from ours
    with pytest.raises(BagError, match='reindex'):
        list(read_bag(bag))
    mcap_file = next(bag.glob('*.mcap'))
    with pytest.raises(Exception):
        with Reader(mcap_file) as reader:  # rosbags, on the file itself: no footer
            list(reader.messages())

    result = reindex(bag)
    published = sum(1 for w in talk.ticks.values() if w < killed)
    flushed = sum(1 for w in talk.ticks.values() if w < killed - margin)
    assert not result.was_complete
    assert flushed > 100
    by_rosbags, _ = read_rosbags(bag)
    by_mcap, mcap_counts = read_mcap(bag)
    for messages in (by_rosbags, by_mcap):
        check_bag(messages, ticks, complete=False)
        for topic in RELIABLE:
            n = len(messages[topic])
            assert flushed <= n <= published, (topic, n, flushed, published)
    assert mcap_counts == result.topics
    assert result.message_count == sum(result.topics.values())
    lost = published - len(by_mcap['/aj/step'])
    print(f'SIGKILL: {published} ticks published before the kill, {flushed} more than '
          f'{margin} s before it, {len(by_mcap["/aj/step"])} recovered (lost {lost}: '
          f'{lost * period:.2f} s of publishing)')


if __name__ == '__main__':
    if sys.argv[1:2] == ['talker']:
        sys.exit(talker(int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])))
    sys.exit(f'usage: {sys.argv[0]} talker TICKS PERIOD WAIT')
