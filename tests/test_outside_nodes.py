"""Outside nodes take the roles of ours (issue 13): plain rclpy nodes with the QoS any ROS node
uses (default: reliable, volatile, depth 10; sensors: the sensor-data profile, best effort)
drive, replace and listen to our real node processes.

Each test starts the real executables on a ROS_DOMAIN_ID of its own and plays the other side
from this process (graphkit.probe_node). The QoS contract table (docs/faults-and-qos.md) is
what they check.
"""

import math
from pathlib import Path
import re
import subprocess
import time

import pytest

from graphkit import AjRun, child_env, probe_node, stop_process, wait_until

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'ros2_ws' / 'install'
ENV_EXE = INSTALL / 'aj_sim' / 'lib' / 'aj_sim' / 'env'
JUDGE_EXE = INSTALL / 'aj_judge' / 'lib' / 'aj_judge' / 'judge'
TACTICIAN_EXE = INSTALL / 'aj_agent' / 'lib' / 'aj_agent' / 'tactician'
EXECUTABLES = [ENV_EXE, JUDGE_EXE, TACTICIAN_EXE]
pytestmark = [pytest.mark.graph, pytest.mark.usefixtures('built', 'ros_domain')]

#: What a plain node gets from `create_publisher(T, topic, 10)`: reliable, volatile, depth 10.
DEFAULT = 10
#: Thrust 0.25 N on 0.42 kg [m/s^2].
ACCELERATION = 0.25 / 0.42
RIGHT, DOWN, UP = 1, 2, 0
INCOMPATIBLE = re.compile(r'incompatible qos', re.I)


class NodeProcess:
    """One of our executables in a process of its own, its output in a log file."""

    def __init__(self, exe, log: Path, params: dict, remaps: dict = (), name=None):
        args = [str(exe), '--ros-args', '-r', '__ns:=/aj']
        if name:
            args += ['-r', f'__node:={name}']
        for key, value in dict(remaps).items():
            args += ['-r', f'{key}:={value}']
        for key, value in params.items():
            value = str(value).lower() if isinstance(value, bool) else value
            args += ['-p', f'{key}:={value}']
        self.log_path = log
        self._log = open(log, 'w+')
        self.proc = subprocess.Popen(args, env=child_env(), stdout=self._log,
                                     stderr=subprocess.STDOUT)

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors='replace')

    def stop(self) -> str:
        stop_process(self.proc)
        return self.log()


class Probe:
    """A plain rclpy node in /aj (no code of ours), spun from the test."""

    def __init__(self, name: str):
        self.node, self.executor, self._close = probe_node(name)

    def spin_until(self, condition, timeout: float, procs=()) -> bool:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                return False
            for p in procs:
                assert p.proc.poll() is None, p.log()[-3000:]
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def close(self) -> None:
        self._close()


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def accelerations(readings) -> list:
    """dvx/dt between successive velocity readings [m/s^2], sim time from their stamps."""
    readings = sorted(readings)
    return [(v1 - v0) / (t1 - t0) for (t0, v0), (t1, v1) in zip(readings, readings[1:])
            if t1 > t0]


def incompatible_lines(log: str) -> list:
    return [line for line in log.splitlines() if INCOMPATIBLE.search(line)]


def env_params(**extra) -> dict:
    params = dict(world='open_room', seed=1, episodes=1, max_steps=30)
    params.update(extra)
    return params


# -- a plain controller drives the env -----------------------------------------------------
def _controller(mode: str):
    from aj_msgs.msg import PrimitiveCommand, StepEvent
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import LaserScan
    probe = Probe('controller')
    got = {'velocity': [], 'scan': [], 'step': []}
    node = probe.node
    node.create_subscription(TwistStamped, 'velocity', got['velocity'].append, DEFAULT)
    node.create_subscription(LaserScan, 'scan', got['scan'].append, DEFAULT)
    cmd = node.create_publisher(PrimitiveCommand, 'cmd', DEFAULT)

    def on_step(msg):
        got['step'].append(msg)
        if not msg.done:   # lockstep: answer every tick; realtime: the env holds the newest
            out = PrimitiveCommand(direction=RIGHT, tick=msg.tick, episode=msg.episode)
            out.header.stamp = msg.header.stamp
            cmd.publish(out)
    node.create_subscription(StepEvent, 'step', on_step, DEFAULT)
    return probe, got


@pytest.mark.parametrize('mode', ['lockstep', 'realtime'])
def test_a_default_qos_controller_drives_the_env(tmp_path, mode):
    """Thrust RIGHT from rest: 0.595 m/s^2 measured from `velocity` on sim time."""
    probe, got = _controller(mode)
    extra = (dict(mode='lockstep', sensor_rate=1.0, start_subscribers=1) if mode == 'lockstep'
             else dict(mode='realtime', rtf=4.0, sensor_rate=10.0))
    env = NodeProcess(ENV_EXE, tmp_path / 'env.log', env_params(**extra))
    try:
        moving = lambda: len([m for m in got['velocity'] if m.twist.linear.x > 0]) >= 4  # noqa
        assert probe.spin_until(moving, 40, [env]), (
            f'the env did not move: {len(got["step"])} steps, '
            f'{len(got["velocity"])} readings\n' + env.log()[-3000:])
        readings = [(stamp_s(m), m.twist.linear.x) for m in got['velocity']
                    if 0 < m.twist.linear.x < 2.9]
        slopes = accelerations(readings)
        assert len(slopes) >= 2, readings
        for a in slopes[:3]:
            assert a == pytest.approx(ACCELERATION, abs=1e-3), (slopes, readings)
        assert all(m.twist.linear.y == 0.0 for m in got['velocity'])
        scan = got['scan'][-1]
        assert len(scan.ranges) == 4 and scan.angle_increment == pytest.approx(math.pi / 2)
    finally:
        log = env.stop()
        probe.close()
    assert incompatible_lines(log) == [], log


# -- a plain node stands in for the tactician in front of our judge ------------------------
def test_a_plain_actor_in_front_of_our_judge_is_overruled_and_the_env_executes_it(tmp_path):
    from aj_msgs.msg import JudgeVerdict, PrimitiveCommand, StepEvent
    probe = Probe('outside_actor')
    node = probe.node
    steps, verdicts = [], []
    proposed = node.create_publisher(PrimitiveCommand, 'tactician/proposed', DEFAULT)

    def on_step(msg):
        steps.append(msg)
        if not msg.done:
            out = PrimitiveCommand(direction=RIGHT, option=UP, tick=msg.tick,
                                   episode=msg.episode, state_key=f'outside {msg.tick}')
            out.header.stamp = msg.header.stamp
            proposed.publish(out)
    node.create_subscription(StepEvent, 'step', on_step, DEFAULT)
    node.create_subscription(JudgeVerdict, 'tactician/verdict', verdicts.append, DEFAULT)
    # j0 = 1 and a new state every tick: every proposal but the backup (brake) is overruled
    judge = NodeProcess(JUDGE_EXE, tmp_path / 'judge.log',
                        dict(level='tactician', seed=1, j0=1.0, lower_bound=0.5),
                        remaps={'proposed': 'tactician/proposed', 'output': 'cmd',
                                'verdict': 'tactician/verdict'}, name='judge_tactician')
    env = NodeProcess(ENV_EXE, tmp_path / 'env.log',
                      env_params(mode='lockstep', sensor_rate=1.0, start_subscribers=2,
                                 max_steps=12))
    # A tick's verdict and the step that executed it come on two topics, in either order: wait
    # for six ticks that have both, rather than for a number of steps (under load the last
    # verdicts may still be on their way when the steps are in).
    def executed():
        return {(s.episode, s.tick - 1): s.command for s in steps if s.tick > 0}

    def checked():
        ticks = {(v.episode, v.tick) for v in verdicts}
        return [t for t in executed() if t in ticks]
    try:
        assert probe.spin_until(lambda: len(checked()) >= 6, 40, [env, judge]), (
            f'{len(steps)} steps, {len(verdicts)} verdicts\n' + env.log()[-2000:]
            + judge.log()[-2000:])
    finally:
        env_log, judge_log = env.stop(), judge.stop()
        probe.close()
    by_tick = {(v.episode, v.tick): v for v in verdicts}
    executed, checked = executed(), checked()
    assert len(checked) >= 6, (executed, by_tick)
    for tick in checked:
        v = by_tick[tick]
        assert v.proposed == RIGHT and v.overruled and v.judged != RIGHT, v
        assert executed[tick] == v.judged, (tick, executed[tick], v)
    assert incompatible_lines(env_log + judge_log) == []


# -- a plain driver stands in for the env's sensors (realtime, best effort) ---------------
def test_our_tactician_acts_on_best_effort_sensors_of_an_outside_driver(tmp_path):
    from aj_agent.configs import StrategistConfig, TacticianConfig
    from aj_agent.tactician import Tactician
    from aj_msgs.msg import OptionChoice, PrimitiveCommand, StepEvent
    from aj_ros import record_msgs
    from aj_sim.ros import convert
    from aj_vocab.records import Observation
    from aj_vocab.seeding import component_rng
    from geometry_msgs.msg import TwistStamped, Vector3Stamped
    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan
    ranges, velocity, recharge = (1.8, 7.8, 7.8, 1.8), (0.4, 0.0), (3.0, -3.0)
    probe = Probe('outside_driver')
    node = probe.node
    pubs = {
        'scan': node.create_publisher(LaserScan, 'scan', qos_profile_sensor_data),
        'velocity': node.create_publisher(TwistStamped, 'velocity', qos_profile_sensor_data),
        'recharge': node.create_publisher(Vector3Stamped, 'recharge', qos_profile_sensor_data),
    }
    clock = node.create_publisher(Clock, '/clock', DEFAULT)
    step_pub = node.create_publisher(StepEvent, 'step', DEFAULT)
    strategy = node.create_publisher(OptionChoice, 'strategy', DEFAULT)
    proposals, statuses = [], []

    def on_status(msg):
        statuses.append(msg)
        out = OptionChoice(level=1, option=RIGHT, tick=msg.tick, episode=msg.episode)
        out.header.stamp = msg.header.stamp
        strategy.publish(out)
    node.create_subscription(OptionChoice, 'tactician/status', on_status, DEFAULT)
    node.create_subscription(PrimitiveCommand, 'tactician/proposed', proposals.append, DEFAULT)
    tactician = NodeProcess(TACTICIAN_EXE, tmp_path / 'tactician.log',
                            dict(mode='realtime', use_sim_time=True, seed=3))
    sim_ns, tick = 0, 0
    deadline = time.monotonic() + 40
    try:
        while len(proposals) < 3:
            assert time.monotonic() < deadline and tactician.proc.poll() is None, (
                f'{len(statuses)} statuses, {len(proposals)} proposals\n'
                + tactician.log()[-3000:])
            sim_ns += 100_000_000   # 0.1 s of sim time per round
            pubs['scan'].publish(record_msgs.scan_msg(ranges, sim_ns, 20.0))
            pubs['velocity'].publish(record_msgs.velocity_msg(velocity, sim_ns))
            pubs['recharge'].publish(record_msgs.recharge_msg(recharge, sim_ns))
            clock.publish(convert.clock_msg(sim_ns))
            if sim_ns % 1_000_000_000 == 0:
                step = StepEvent(tick=tick, episode=0, command=255, battery=100.0)
                step.header.stamp = record_msgs.time_msg(sim_ns)
                step_pub.publish(step)
                tick += 1
            probe.executor.spin_once(timeout_sec=0.02)
    finally:
        log = tactician.stop()
        probe.close()
    # what our tactician's core proposes for these readings under strategy RIGHT
    ref = Tactician(TacticianConfig(), component_rng(3, 'tactician'),
                    StrategistConfig().sarsa.gamma)
    ref.start(RIGHT, 0)
    obs = Observation(ranges=ranges, velocity=velocity, battery=100.0, recharge=recharge)
    expected = ref.propose(obs, 0, 0)
    assert statuses and proposals[0].option == RIGHT
    assert {p.state_key for p in proposals} == {expected.state_key}, proposals
    assert proposals[0].direction == expected.action
    assert incompatible_lines(log) == [], log


# -- every topic reaches a plain subscriber; no incompatible QoS in a recorded run ---------
SHRL_TOPICS = ('cmd', 'scan', 'velocity', 'battery', 'recharge', 'odom', 'step', 'episode',
               'world', '/clock', 'tactician/proposed', 'tactician/verdict',
               'tactician/status', 'strategy', 'strategist/status', 'root_option')
SENSORS = ('scan', 'velocity', 'battery', 'recharge', 'odom')


def test_plain_subscribers_hear_every_topic_of_a_recorded_run_without_qos_errors(tmp_path):
    from aj_msgs.msg import EpisodeSummary, JudgeVerdict, OptionChoice, PrimitiveCommand, \
        StepEvent
    from geometry_msgs.msg import TwistStamped, Vector3Stamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import BatteryState, LaserScan
    from visualization_msgs.msg import MarkerArray
    types = {'cmd': PrimitiveCommand, 'scan': LaserScan, 'velocity': TwistStamped,
             'battery': BatteryState, 'recharge': Vector3Stamped, 'odom': Odometry,
             'step': StepEvent, 'episode': EpisodeSummary, 'world': MarkerArray,
             '/clock': Clock, 'tactician/proposed': PrimitiveCommand,
             'tactician/verdict': JudgeVerdict}
    probe = Probe('listener')
    heard = {t: 0 for t in SHRL_TOPICS}
    heard_be = {t: 0 for t in SENSORS}

    def counter(table, topic):
        def count(_):
            table[topic] += 1
        return count
    # `world` is published once at the start (latched): a viewer asks for transient local, as
    # `ros2 topic echo --qos-durability transient_local` does; every other topic: default QoS.
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    for topic in SHRL_TOPICS:
        probe.node.create_subscription(types.get(topic, OptionChoice), topic,
                                       counter(heard, topic),
                                       latched if topic == 'world' else DEFAULT)
    for topic in SENSORS:
        probe.node.create_subscription(types[topic], topic, counter(heard_be, topic),
                                       qos_profile_sensor_data)
    # The listener is an outside node that the graph does not wait for: the run must outlast
    # its discovery of every node (seconds at worst), or it hears nothing of a late one. The
    # root publishes root_option only at an episode's start (no battery), so the run has six
    # episodes: with three, a loaded machine's run once ended with none of it heard.
    run = AjRun('shrl', '--episodes', 6, '--seed', 4, '--max-steps', 400, out=tmp_path / 'run')
    try:
        assert probe.spin_until(lambda: run.proc.poll() is not None, 180), run.output
        probe.spin_until(lambda: False, 0.5)
    finally:
        run.close()
        probe.close()
    assert run.proc.returncode == 0, run.output
    assert [t for t, n in heard.items() if n == 0] == [], heard
    assert [t for t, n in heard_be.items() if n == 0] == [], heard_be
    logs = sorted((tmp_path / 'run' / 'logs').glob('*.log'))
    assert len(logs) >= 6
    for path in logs:
        assert incompatible_lines(path.read_text(errors='replace')) == [], path


# -- a publisher that truly cannot match: one error line naming topic, peer and policy -----
def test_an_endpoint_that_cannot_match_gives_one_error_line_naming_it(tmp_path):
    from aj_msgs.msg import PrimitiveCommand
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import LaserScan
    env = NodeProcess(ENV_EXE, tmp_path / 'env.log',
                      env_params(mode='lockstep', episodes=0, lockstep_timeout=60.0))
    probe = Probe('mismatched')
    try:
        assert wait_until(lambda: 'env: world' in env.log(), 30), env.log()
        # best effort on `cmd` (the env needs reliable commands); transient local on `scan`
        # (sensor readings are volatile)
        probe.node.create_publisher(
            PrimitiveCommand, 'cmd',
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        probe.node.create_subscription(
            LaserScan, 'scan', lambda _: None,
            QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        assert probe.spin_until(lambda: len(incompatible_lines(env.log())) >= 2, 30, [env]), \
            env.log()
        probe.spin_until(lambda: False, 1.0)
    finally:
        log = env.stop()
        probe.close()
    lines = incompatible_lines(log)
    assert len(lines) == 2, log
    cmd_line = [line for line in lines if "'/aj/cmd'" in line]
    scan_line = [line for line in lines if "'/aj/scan'" in line]
    assert len(cmd_line) == 1 and len(scan_line) == 1, lines
    assert '[ERROR]' in cmd_line[0] and '/aj/mismatched' in cmd_line[0] and \
        'RELIABILITY' in cmd_line[0], cmd_line
    assert '[ERROR]' in scan_line[0] and '/aj/mismatched' in scan_line[0] and \
        'DURABILITY' in scan_line[0], scan_line
