"""Issue 6: replay republishes a bag on its topics, in order, with its /clock.

The bag is written with BagWriter from the same rclpy messages the recorder test's talker sends
(record time = sim time, a latched MarkerArray, a best-effort LaserScan); the `replay`
executable runs as a real process and a subscriber in a private Context compares what arrives.
"""

import os
import subprocess
import sys
import threading
import time

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_recorder import (DT_NS, ROOT, TYPES, WORLD, assert_matches, message_class,  # noqa
                           tick_messages, tick_values, world_ids, world_message)

REPLAY = os.path.join(ROOT, 'ros2_ws', 'install', 'aj_bag', 'lib', 'aj_bag', 'replay')
TICKS = 50


def make_bag(path, ticks=TICKS, lag=False):
    """A bag as the recorder writes it: record time = the /clock value of each tick.

    `lag`: at odd ticks every other message was recorded before that tick's /clock arrived
    (record time = the previous tick's), as happens on a busy machine.
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message

    from aj_bag.bag import BagWriter
    from aj_bag.ros.qos import to_bag_qos
    reliable = to_bag_qos(QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    qos = {'/aj/world': to_bag_qos(QoSProfile(depth=1, durability=DurabilityPolicy.
                                              TRANSIENT_LOCAL)),
           '/aj/scan': to_bag_qos(QoSProfile(depth=10,
                                             reliability=ReliabilityPolicy.BEST_EFFORT))}
    writer = BagWriter(path, custom_data={'namespace': '/aj', 'preset': 'replay-test'})
    for topic, msgtype in TYPES.items():
        writer.add_topic(topic, msgtype, [qos.get(topic, reliable)])
    writer.write('/aj/world', 0, serialize_message(world_message()))
    for k in range(ticks):
        for topic, msg in tick_messages(k).items():
            late = lag and k % 2 and topic != '/clock'
            writer.write(topic, (k - 1 if late else k) * DT_NS, serialize_message(msg))
    writer.close()
    return path


class Listener:
    """Subscribes every topic of the bag (under `ns`) in a private Context; a sim-time node."""

    def __init__(self, ns='/aj'):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('listener', context=self.context)
        self.sim = rclpy.create_node(
            'sim_clock_user', context=self.context,
            parameter_overrides=[Parameter('use_sim_time', value=True)])
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.sim)
        self.got = {t: [] for t in TYPES}
        qos = {'/aj/world': QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
               '/aj/scan': QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)}
        for topic, msgtype in TYPES.items():
            name = topic if topic == '/clock' else ns + topic[len('/aj'):]
            self.node.create_subscription(
                message_class(msgtype), name,
                lambda m, t=topic: self.got[t].append((time.monotonic(), m)),
                qos.get(topic, QoSProfile(depth=1000)))

    def spin_until(self, done, timeout):
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        import rclpy
        self.executor.shutdown(timeout_sec=0.0)
        self.node.destroy_node()
        self.sim.destroy_node()
        rclpy.try_shutdown(context=self.context)


def check_received(got, ticks, rate=None):
    for topic in ('/aj/step', '/aj/cmd', '/aj/tactician/verdict'):
        msgs = [m for _, m in got[topic]]
        assert len(msgs) == ticks, (topic, len(msgs))
        for k, msg in enumerate(msgs):  # in order, field for field
            assert_matches(msg, tick_values(k)[topic], f'{topic}[{k}]')
    episodes = [v['/aj/episode'] for k in range(ticks) if '/aj/episode' in (v := tick_values(k))]
    assert len(got['/aj/episode']) == len(episodes)
    for (_, msg), want in zip(got['/aj/episode'], episodes):
        assert_matches(msg, want, '/aj/episode')
    assert len(got['/aj/scan']) >= 0.9 * ticks
    for _, msg in got['/aj/scan']:
        assert_matches(msg, tick_values(int(round(msg.ranges[0])))['/aj/scan'], '/aj/scan')
    assert len(got['/aj/world']) == 1
    assert world_ids(got['/aj/world'][0][1]) == (WORLD['ids'], {WORLD['ns']})
    # /clock: the record times, strictly increasing, every one of them
    clock = [m.clock.sec * 10 ** 9 + m.clock.nanosec for _, m in got['/clock']]
    assert clock == [k * DT_NS for k in range(ticks)]
    if rate:  # paced at rate x sim time (wall time between first and last clock)
        wall = got['/clock'][-1][0] - got['/clock'][0][0]
        want = (ticks - 1) * DT_NS / 1e9 / rate
        assert 0.8 * want <= wall <= want + 1.0, (wall, want)
    # each message arrives after the clock of its tick was sent
    clock_wall = [w for w, _ in got['/clock']]
    for k, (w, _) in enumerate(got['/aj/step']):
        assert w >= clock_wall[k] - 0.05


@pytest.mark.graph
def test_replay_process_republishes_in_order_with_clock(tmp_path, ros_domain):
    bag = make_bag(tmp_path / 'bag')
    listener = Listener()
    try:
        proc = subprocess.Popen([REPLAY, str(bag), '--rate', '2', '--wait', '60'],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        listener.spin_until(lambda: proc.poll() is not None, 120)
        listener.spin_until(lambda: False, 0.5)
        output = proc.stdout.read()
        assert proc.wait(timeout=10) == 0, output
        check_received(listener.got, TICKS, rate=2.0)
        # a use_sim_time node followed the replayed clock
        assert listener.sim.get_clock().now().nanoseconds == (TICKS - 1) * DT_NS
        assert 'replayed' in output
    finally:
        listener.close()


@pytest.mark.graph
def test_recorded_bag_replays_to_the_same_messages(tmp_path, ros_domain):
    """Record (recorder process) -> replay (in-process, other namespace, as fast as possible)."""
    import rclpy
    from rclpy.context import Context

    from aj_bag.bag import read_bag
    from aj_bag.ros.replay import replay
    from test_recorder import recording
    bag = tmp_path / 'bag'
    with recording(bag, tmp_path / 'recorder.log', 30) as (talk, rec):
        talk.wait_for('ACKED', 90)
        time.sleep(0.5)
        rec.send_signal(2)
        assert rec.wait(timeout=30) == 0
    recorded = {}
    for m in read_bag(bag):
        recorded.setdefault(m.topic, []).append(m)

    listener = Listener(ns='/again')
    context = Context()
    rclpy.init(context=context)
    result = {}
    thread = threading.Thread(target=lambda: result.update(stats=replay(
        bag, rate=0.0, namespace='/again', context=context, wait=60.0)))
    try:
        thread.start()
        listener.spin_until(lambda: not thread.is_alive(), 120)
        listener.spin_until(lambda: False, 0.5)
        thread.join()
        stats = result['stats']
        assert stats.passes == 1
        assert stats.counts['/again/step'] == len(recorded['/aj/step']) == 30
        steps = [m.tick for _, m in listener.got['/aj/step']]
        assert steps == [m.message.tick for m in recorded['/aj/step']] == list(range(30))
        clock = [m.clock.sec * 10 ** 9 + m.clock.nanosec for _, m in listener.got['/clock']]
        assert clock == sorted(set(clock))  # strictly increasing
        assert set(clock) == {m.timestamp for ms in recorded.values() for m in ms}
        assert clock == [k * DT_NS for k in range(30)]
        assert len(listener.got['/aj/world']) == 1
    finally:
        thread.join(timeout=30)
        listener.close()
        rclpy.try_shutdown(context=context)


@pytest.mark.graph
def test_every_recorded_clock_value_is_sent(tmp_path, ros_domain):
    """Regression: with messages recorded before their tick's /clock, replay used to skip the
    clock values that only the recorded /clock messages carried."""
    import rclpy
    from rclpy.context import Context

    from aj_bag.ros.replay import replay
    bag = make_bag(tmp_path / 'bag', ticks=20, lag=True)
    listener = Listener()
    context = Context()
    rclpy.init(context=context)
    result = {}
    thread = threading.Thread(target=lambda: result.update(stats=replay(
        bag, rate=0.0, context=context, wait=60.0)))
    try:
        thread.start()
        listener.spin_until(lambda: not thread.is_alive(), 120)
        listener.spin_until(lambda: False, 0.3)
        clock = [m.clock.sec * 10 ** 9 + m.clock.nanosec for _, m in listener.got['/clock']]
        assert clock == [k * DT_NS for k in range(20)]
        assert result['stats'].clock == 20
        assert [m.tick for _, m in listener.got['/aj/step']] == list(range(20))
    finally:
        thread.join(timeout=30)
        listener.close()
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('args,word', [
    (['missing-bag'], 'no such bag directory'),
    (['BAG', '--rate', '-1'], 'rate'),
    (['BAG', '--rate', 'fast'], "invalid float value: 'fast'"),
    (['BAG', '--bogus'], 'unrecognized arguments: --bogus'),
    (['KILLED'], 'reindex'),
])
def test_replay_user_errors_exit_2_with_one_line(tmp_path, ros_domain, args, word):
    bag = make_bag(tmp_path / 'bag', ticks=2)
    killed = tmp_path / 'killed'
    killed.mkdir()
    (killed / 'killed.mcap').write_bytes((bag / 'bag.mcap').read_bytes()[:200])
    args = [str(bag) if a == 'BAG' else str(killed) if a == 'KILLED' else
            str(tmp_path / a) if a == 'missing-bag' else a for a in args]
    out = subprocess.run([REPLAY] + args, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and word in lines[0], lines


def test_run_replay_returns_2_for_a_bad_bag(tmp_path, capsys):
    from aj_bag.ros.replay import run_replay
    assert run_replay(tmp_path / 'nope', 1.0) == 2
    assert capsys.readouterr().err.startswith('error: replay: ')


def test_remap_moves_only_the_recorded_namespace():
    from aj_bag.ros.replay import _remap
    assert _remap('/aj/step', '/aj', '/b') == '/b/step'
    assert _remap('/aj/tactician/verdict', '/aj', 'b/c') == '/b/c/tactician/verdict'
    assert _remap('/clock', '/aj', '/b') == '/clock'
    assert _remap('/ajx/step', '/aj', '/b') == '/ajx/step'
    assert _remap('/aj/step', '/aj', None) == '/aj/step'
