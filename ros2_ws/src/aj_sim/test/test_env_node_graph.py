"""Graph test of the env node: the real executable in its own process, driven from this one.

Loopback only (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) on a DDS domain of this test run's own.
Needs the built workspace (`make build`, then `. ros2_ws/activate.sh`); without the executable
every test fails and says so.
"""

import math
import os
from pathlib import Path
import subprocess
import time

import pytest

import rclpy  # noqa: E402  (missing rclpy or aj_msgs fails the module, never skips it)
import aj_msgs  # noqa: E402,F401

from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,  # noqa: E402
                       ReliabilityPolicy)

from aj_ros import node_qos as qos, record_msgs  # noqa: E402
from aj_sim.ros import convert  # noqa: E402
from aj_sim.config import SimConfig  # noqa: E402
from aj_sim.env import UavEnv  # noqa: E402
from aj_sim.world import load_world  # noqa: E402
from aj_vocab.seeding import component_rng  # noqa: E402

from graphkit import child_env, stop_process  # noqa: E402

REPO = Path(__file__).resolve().parents[4]
EXE = REPO / 'ros2_ws' / 'install' / 'aj_sim' / 'lib' / 'aj_sim' / 'env'
EXECUTABLES = [EXE]
# a missing executable fails these tests, never skips them (the root conftest's `built`)
# and every test runs on a ROS_DOMAIN_ID of its own (the root conftest's `ros_domain`)
pytestmark = [pytest.mark.graph, pytest.mark.usefixtures('built', 'ros_domain')]

DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                  reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
BEST_EFFORT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=ReliabilityPolicy.BEST_EFFORT)


def start_env(tmp_path, **params):
    args = [str(EXE), '--ros-args', '-r', '__ns:=/aj']
    for key, value in params.items():
        value = str(value).lower() if isinstance(value, bool) else value
        args += ['-p', f'{key}:={value}']
    log = open(tmp_path / 'env.log', 'w+')
    proc = subprocess.Popen(args, env=child_env(), stdout=log, stderr=subprocess.STDOUT)
    proc.log_file = log
    return proc


def stop(proc):
    stop_process(proc)
    proc.log_file.seek(0)
    return proc.log_file.read()


class Driver:
    """A test node in /aj: subscribes everything the env publishes, publishes cmd."""

    def __init__(self):
        from aj_msgs.msg import EpisodeSummary, PrimitiveCommand, StepEvent
        from geometry_msgs.msg import TwistStamped, Vector3Stamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import BatteryState, LaserScan
        from visualization_msgs.msg import MarkerArray
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        self.MarkerArray = MarkerArray
        self.context = Context()
        rclpy.init(context=self.context, args=['--ros-args', '-r', '__ns:=/aj'])
        self.node = rclpy.create_node('driver', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.got = {k: [] for k in ('scan', 'velocity', 'battery', 'odom', 'recharge', 'step',
                                    'episode', 'world', 'clock', 'scan_be')}
        for topic, kind in (('scan', LaserScan), ('velocity', TwistStamped),
                            ('battery', BatteryState), ('odom', Odometry),
                            ('recharge', Vector3Stamped)):
            self.node.create_subscription(kind, topic, self._saver(topic), DEEP)
        for topic, kind in (('step', StepEvent), ('episode', EpisodeSummary)):
            self.node.create_subscription(kind, topic, self._saver(topic), qos.EVENT)
        self.node.create_subscription(LaserScan, 'scan', self._saver('scan_be'), BEST_EFFORT)
        self.node.create_subscription(Clock, '/clock', self._saver('clock'), DEEP)
        self.cmd = self.node.create_publisher(PrimitiveCommand, 'cmd', qos.COMMAND)
        self.on_step = None

    def _saver(self, topic):
        def save(msg):
            self.got[topic].append(msg)
            if topic == 'step' and self.on_step is not None:
                self.on_step(msg)
        return save

    def subscribe_world(self):
        self.node.create_subscription(self.MarkerArray, 'world', self._saver('world'),
                                      qos.LATCHED)

    def spin_until(self, condition, timeout, proc=None):
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                return False
            if proc is not None and proc.poll() is not None:
                raise AssertionError(f'env exited with {proc.returncode}')
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def send(self, direction, episode, tick):
        self.cmd.publish(convert.command_msg(direction, episode, tick))

    def close(self):
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def driver():
    d = Driver()
    yield d
    d.close()


def wait_matched(driver, proc):
    """Discovery can take several seconds: wait until the env's cmd subscription and step
    publisher have matched ours."""
    ok = driver.spin_until(lambda: driver.cmd.get_subscription_count() >= 1
                           and driver.node.count_publishers('/aj/step') >= 1, 90.0, proc)
    assert ok, 'env and driver did not discover each other'


EPISODES = 2
MAX_STEPS = 12


def test_lockstep_topics_match_the_core(tmp_path, driver):
    proc = start_env(tmp_path, world='open_room', episodes=EPISODES, max_steps=MAX_STEPS,
                     start_subscribers=1, lockstep_timeout=60.0, seed=4)
    try:
        rng = component_rng(4, 'random')
        sent = []
        tricks = {'done': False}

        def respond(msg):
            if msg.done:
                return
            e, k = msg.episode, msg.tick
            d = int(rng.integers(4))
            if (e, k) == (0, 3) and not tricks['done']:
                tricks['done'] = True
                driver.send(2, 0, 1)     # stale: tick 1 is over
                driver.send(7, 0, 3)     # unknown direction
            sent.append((e, k, d))
            driver.send(d, e, k)

        driver.on_step = respond
        wait_matched(driver, proc)
        assert driver.spin_until(lambda: len(driver.got['episode']) >= EPISODES, 120.0, proc)
        driver.subscribe_world()    # a late subscriber still gets the latched markers
        assert driver.spin_until(lambda: driver.got['world'], 20.0, proc)
        n_steps = len(driver.got['step'])
        driver.spin_until(lambda: False, 1.0)
        assert len(driver.got['step']) == n_steps     # stopped stepping after the episodes
    finally:
        log = stop(proc)
    assert 'stale command for episode 0 tick 1 dropped' in log
    assert 'unknown direction 7' in log
    assert f'{EPISODES} episodes done' in log

    # The same commands through the core give the same step events and sensor readings.
    world = load_world('open_room')
    core = UavEnv(world, SimConfig(max_steps=MAX_STEPS))
    expected = []
    commands = iter(sent)
    for e in range(EPISODES):
        obs, info = core.reset(seed=4 if e == 0 else None)
        expected.append((info['step'], obs, info['position'], core.sim_time_ns))
        while not info['step'].done:
            ce, ck, d = next(commands)
            assert (ce, ck) == (e, core.tick)
            obs, _, _, _, info = core.step(d)
            expected.append((info['step'], obs, info['position'], core.sim_time_ns))
    steps = driver.got['step']
    assert len(steps) == len(expected) == EPISODES * (MAX_STEPS + 1)

    scans = {}
    for topic in ('scan', 'velocity', 'odom', 'recharge', 'battery'):
        for msg in driver.got[topic]:
            scans.setdefault((topic, record_msgs.stamp_ns(msg.header.stamp)), []).append(msg)
    for msg, (step, obs, position, ns) in zip(steps, expected):
        got = record_msgs.step_info(msg)
        assert msg.header.frame_id == 'map'
        assert record_msgs.stamp_ns(msg.header.stamp) == ns
        assert got.sim_time == pytest.approx(step.sim_time, abs=1e-9)
        for field in ('tick', 'episode', 'command', 'reward', 'collisions', 'impact_speeds',
                      'goal_reached', 'battery_depleted', 'battery', 'done', 'truncated'):
            assert getattr(got, field) == getattr(step, field), field
        assert got.impact_speed == step.impact_speed or (math.isnan(got.impact_speed)
                                                         and math.isnan(step.impact_speed))
        # The last tick of an episode and tick 0 of the next share a stamp: both readings come.
        (scan,) = [m for m in scans[('scan', ns)]
                   if record_msgs.ranges_from_scan(m) == obs.ranges] or [None]
        assert scan is not None, f'no scan with the core ranges at {ns} ns'
        (odom,) = [m for m in scans[('odom', ns)]
                   if (m.pose.pose.position.x, m.pose.pose.position.y) == position][:1]
        assert (odom.twist.twist.linear.x, odom.twist.twist.linear.y) == obs.velocity
        assert any(record_msgs.velocity_from_msg(m) == obs.velocity
                   for m in scans[('velocity', ns)])
        assert any((m.vector.x, m.vector.y) == obs.recharge for m in scans[('recharge', ns)])

    scan = driver.got['scan'][0]
    assert scan.header.frame_id == 'base_link' and len(scan.ranges) == 4
    assert scan.angle_min == 0.0 and scan.angle_increment == pytest.approx(math.pi / 2)
    assert scan.range_max == pytest.approx(20.0) and scan.range_min == 0.0
    # Beam order right, up, left, down: at the start (2, 8) of open_room: 7.8, 1.8, 1.8, 7.8.
    assert list(scan.ranges) == pytest.approx([7.8, 1.8, 1.8, 7.8], abs=1e-6)
    assert driver.got['scan_be'], 'a best-effort subscriber matches too'
    vel = driver.got['velocity'][0]
    assert vel.header.frame_id == 'map'
    odom = driver.got['odom'][0]
    assert (odom.header.frame_id, odom.child_frame_id) == ('map', 'base_link')
    bat = driver.got['battery'][0]
    assert bat.percentage == pytest.approx(1.0) and bat.header.frame_id == 'base_link'

    clock = [record_msgs.stamp_ns(m.clock) for m in driver.got['clock']]
    assert clock == sorted(clock), 'sim time is monotonic, across episodes too'
    assert clock[-1] == expected[-1][3]
    # /clock at the sensor rate (10 Hz sim): ~10 per interval, not 100 (one per substep).
    intervals = EPISODES * MAX_STEPS
    assert 5 * intervals <= len(clock) <= 12 * intervals + 10
    stamps = [record_msgs.stamp_ns(m.header.stamp) for m in driver.got['scan']]
    assert stamps == sorted(stamps)

    summaries = driver.got['episode']
    assert [s.episode for s in summaries] == list(range(EPISODES))
    for s in summaries:
        ticks = [record_msgs.step_info(m) for m in steps if m.episode == s.episode and m.tick > 0]
        assert s.steps == MAX_STEPS and not s.reached_goal
        assert s.episode_return == pytest.approx(sum(t.reward for t in ticks))
        assert s.collisions == sum(t.collisions for t in ticks)
        assert s.sim_time == pytest.approx(MAX_STEPS * 1.0)
        assert s.header.frame_id == 'map'
    # Episode 1 starts where episode 0 ended.
    first_of_1 = [m for m in steps if m.episode == 1 and m.tick == 0][0]
    assert record_msgs.stamp_ns(first_of_1.header.stamp) == MAX_STEPS * 1_000_000_000

    markers = driver.got['world'][0].markers
    ns_counts = {}
    for m in markers:
        ns_counts[m.ns] = ns_counts.get(m.ns, 0) + 1
        assert m.header.frame_id == 'map'
    assert ns_counts == {'border': 4, 'goal': 1, 'recharge': 1, 'start': 1}   # no walls


def test_lockstep_timeout_holds_the_last_command(tmp_path, driver):
    proc = start_env(tmp_path, world='open_room', episodes=1, max_steps=4,
                     start_subscribers=1, lockstep_timeout=0.5)
    try:
        def respond(msg):
            if msg.tick == 0:
                driver.send(1, msg.episode, 0)   # RIGHT once, then silence
        driver.on_step = respond
        wait_matched(driver, proc)
        assert driver.spin_until(lambda: driver.got['episode'], 30.0, proc)
    finally:
        log = stop(proc)
    assert 'holding the last command RIGHT' in log
    commands = [m.command for m in driver.got['step'][1:]]
    assert commands == [1, 1, 1, 1]


def test_realtime_runs_without_waiting(tmp_path, driver):
    rtf = 20.0
    proc = start_env(tmp_path, world='open_room', mode='realtime', rtf=rtf, episodes=0,
                     start_subscribers=1)
    received = []
    try:
        wait_matched(driver, proc)
        assert driver.spin_until(lambda: len(driver.got['step']) >= 3, 30.0, proc)
        driver.send(1, 0, 0)   # RIGHT, held from now on
        n0 = len(driver.got['clock'])
        t_end = time.monotonic() + 3.0
        while time.monotonic() < t_end:
            driver.executor.spin_once(timeout_sec=0.01)
            while n0 < len(driver.got['clock']):
                received.append((time.monotonic(), driver.got['clock'][n0]))
                n0 += 1
    finally:
        stop(proc)
    # Rate over the last 2 s (the first second lets this process drain its backlog).
    late = [(t, record_msgs.stamp_ns(m.clock) * 1e-9) for t, m in received if t > t_end - 2.0]
    rate = (late[-1][1] - late[0][1]) / (late[-1][0] - late[0][0])
    assert 0.7 * rtf <= rate <= 1.3 * rtf
    vx = [m.twist.linear.x for m in driver.got['velocity']]
    assert max(vx) > 1.0    # accelerated by the held command (then rests at the wall)
    assert [m.command for m in driver.got['step']][:2] == [255, 255]   # idle before it
    assert 1 in [m.command for m in driver.got['step']]


@pytest.mark.parametrize('param,problem', [
    ('restitution:=2.0', "parameter 'restitution': must be in [0, 1], got 2.0"),
    ('mode:=fast', "parameter 'mode': must be one of lockstep, realtime, got 'fast'"),
    ('world:=/nonexistent.yaml', "parameter 'world': /nonexistent.yaml: ")])
def test_bad_parameter_exits_2_with_one_line(param, problem):
    out = subprocess.run([str(EXE), '--ros-args', '-p', param], env=child_env(),
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 2
    # Fast DDS may print transport diagnostics of its own (RTPS_...); ours is one line.
    lines = [line for line in (out.stdout + out.stderr).splitlines()
             if line.strip() and 'RTPS_' not in line]
    assert len(lines) == 1 and lines[0].startswith(f'error: env: {problem}'), lines
    assert 'Traceback' not in out.stderr
