"""Issue 2: the workspace builds real ROS 2 packages, and the interfaces travel over DDS."""

import math
import os
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INSTALL = os.path.join(ROOT, 'ros2_ws', 'install')
PACKAGES = ('aj_msgs', 'aj_vocab', 'aj_ros', 'aj_sim', 'aj_agent', 'aj_judge', 'aj_bag',
            'aj_analysis', 'aj_bringup')
# Every executable of the graph table (docs/running.md), plus the command line; the recorder
# and replay also under aj_bringup, their package before aj_bag.
EXECUTABLES = {
    'aj_sim': ('env',),
    'aj_agent': ('random', 'flat', 'root', 'strategist', 'tactician'),
    'aj_judge': ('judge',),
    'aj_bag': ('recorder', 'replay'),
    'aj_bringup': ('aj', 'recorder', 'replay'),
}


def test_imports_in_activated_shell():
    out = subprocess.run(
        ['bash', '-c', '. ros2_ws/activate.sh && python -c "import aj_msgs.msg, rclpy; '
         'print(aj_msgs.msg.StepEvent.__name__, rclpy.__name__)" && '
         'echo "$ROS_AUTOMATIC_DISCOVERY_RANGE"'],
        cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['StepEvent', 'rclpy', 'LOCALHOST']


@pytest.mark.parametrize('package', PACKAGES)
def test_ament_index_finds_package(package):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    assert get_package_prefix(package) == os.path.join(INSTALL, package)
    assert os.path.isfile(os.path.join(get_package_share_directory(package), 'package.xml'))


@pytest.mark.parametrize('package,name', [(p, n) for p, ns in EXECUTABLES.items() for n in ns])
def test_executable_where_ros2_run_looks(package, name):
    path = os.path.join(INSTALL, package, 'lib', package, name)
    assert os.path.isfile(path) and os.access(path, os.X_OK), path


def test_ros2_run_stand_in_resolves_through_ament_index():
    out = subprocess.run(
        ['bash', '-c', '. ros2_ws/activate.sh && ros2 run aj_bringup nope; echo "rc=$?"'],
        cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert 'rc=2' in out.stdout
    assert "no executable 'nope' in package 'aj_bringup'" in out.stderr


@pytest.mark.parametrize('package', ['aj_bag', 'aj_bringup'])
def test_ros2_run_starts_the_recorder_and_replay_of_either_package(package):
    """`ros2 run aj_bringup recorder` / `replay` (the names from before aj_bag) start the same
    programs as `ros2 run aj_bag ...`: replay prints its usage, the recorder refuses a bad
    parameter in its one line (exit code 2) before it records anything."""
    out = subprocess.run(
        ['bash', '-c', f'. ros2_ws/activate.sh && ros2 run {package} replay --help && '
                       f'ros2 run {package} recorder --ros-args -p flush_messages:=0; '
                       f'echo "rc=$?"'],
        cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.stdout.startswith('usage: replay '), out.stdout + out.stderr
    assert out.stdout.rstrip().endswith('rc=2'), out.stdout + out.stderr
    assert out.stderr.strip().splitlines()[-1] == \
        "error: recorder: parameter 'flush_messages': must be in [1, 1000000], got 0"


def _samples():
    from aj_msgs.msg import (EpisodeSummary, JudgeVerdict, OptionChoice, PrimitiveCommand,
                             StepEvent)
    cmd = PrimitiveCommand(direction=PrimitiveCommand.LEFT, tick=41, episode=3,
                           option=PrimitiveCommand.NO_OPTION, state_key='S|C,F,F,X|0,+')
    cmd.header.frame_id = 'map'
    cmd.header.stamp.sec = 1234
    step = StepEvent(tick=42, episode=3, command=2, reward=-10.0, collision=True, collisions=2,
                     impact_speed=2.75, impact_speeds=[1.25, 2.75], goal_reached=False,
                     battery_depleted=True, battery=10.0, recharging=False, done=False,
                     truncated=False)
    summary = EpisodeSummary(episode=3, steps=4000, episode_return=-4567.0, collisions=123,
                             fast_collisions=45, v_safe=2.5, battery_depletions=2,
                             reached_goal=True, sim_time=4000.0)
    choice = OptionChoice(level=OptionChoice.STRATEGIST, option=OptionChoice.RECHARGE, tick=7,
                          episode=3, state_key='root|b1', terminated=True,
                          reason=OptionChoice.REASON_HANDBACK, duration=17,
                          discounted_reward=-12.5)
    verdict = JudgeVerdict(level=JudgeVerdict.ROOT, tick=9, episode=3, proposed=0, judged=1,
                           overruled=True, enabled=True, probability=0.95, state_key='b0',
                           interjections=4)
    return [cmd, step, summary, choice, verdict]


def _fields(msg):
    out = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, 'get_fields_and_field_types'):
            value = _fields(value)
        elif not isinstance(value, (str, bool, int, float)):
            value = list(value)
        out[name] = value
    return out


@pytest.mark.graph
def test_every_aj_msgs_type_crosses_processes(ros_domain):
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    samples = _samples()
    echo = subprocess.Popen([sys.executable, os.path.join(ROOT, 'tests', 'msg_echo.py')],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    context = Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('aj_msg_probe', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        received = {}
        pubs = {}
        for msg in samples:
            name = type(msg).__name__
            pubs[name] = node.create_publisher(type(msg), f'in/{name}', 10)
            node.create_subscription(type(msg), f'out/{name}',
                                     lambda m, n=name: received.setdefault(n, m), 10)
        deadline = time.monotonic() + 30.0
        while len(received) < len(samples) and time.monotonic() < deadline:
            for msg in samples:  # publish again until echoed: discovery may take seconds
                if type(msg).__name__ not in received:
                    pubs[type(msg).__name__].publish(msg)
            executor.spin_once(timeout_sec=0.2)
        assert echo.poll() is None, echo.stdout.read()
        assert sorted(received) == sorted(type(m).__name__ for m in samples)
        for msg in samples:
            got = _fields(received[type(msg).__name__])
            want = _fields(msg)
            for key, value in want.items():
                if isinstance(value, float):
                    assert math.isclose(got[key], value, rel_tol=1e-6), key
                elif isinstance(value, list) and value and isinstance(value[0], float):
                    assert got[key] == pytest.approx(value), key
                else:
                    assert got[key] == value, key
    finally:
        rclpy.try_shutdown(context=context)
        echo.terminate()
        echo.wait(timeout=10)
