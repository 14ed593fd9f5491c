"""Issue 8, bad input: a clear one-line error naming the thing and the reason, exit status 2 for
a user's mistake, no traceback, and no crash of a running node. One test per kind not covered
elsewhere (command-line flags: test_cli_errors.py; more parameter values per node: the
packages' node tests; damaged bags at the library level: aj_bag/test/test_bag.py).

- every node executable refuses an out-of-range parameter (one value each, all eight), and a
  wrong type, an unknown choice or a broken cross-field rule, in one line of one form:
  `error: <node>: parameter '<name>': <reason>`;
- every kind of malformed world file, through the env node (`-p world:=FILE`);
- commands with an unknown direction, stale ticks and far-future ticks sent into a running
  lockstep graph: warned and counted by the env, which runs on; the run is unchanged (equal
  to its in-process twin);
- a truncated, a corrupted, a garbage and an incomplete bag given to `aj report` and
  `aj replay` (which checks the whole bag first and publishes nothing).
"""

from pathlib import Path
import re
import subprocess

import pytest
import yaml

from graphkit import Graph, ROOT, aj, child_env, env_summary, figures, probe_node, wait_until

INSTALL = ROOT / 'ros2_ws' / 'install'


def exe(package: str, name: str) -> str:
    return str(INSTALL / package / 'lib' / package / name)


def run_node(package, name, *params, timeout=30) -> subprocess.CompletedProcess:
    args = [exe(package, name), '--ros-args']
    for p in params:
        args += ['-p', p]
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout,
                          env=child_env())


def one_error_line(out: subprocess.CompletedProcess) -> str:
    """The single line of output of a refused start (rclpy's logger may prefix it)."""
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert 'Traceback' not in out.stderr, out.stderr
    assert len(lines) == 1, lines
    assert 'error:' in lines[0], lines[0]
    return lines[0]


# -- parameters -------------------------------------------------------------------------------

#: The one line every node prints for a refused parameter (aj_ros.node_main), the recorder
#: included.
PARAMETER_ERROR = re.compile(r"^error: (?P<node>[\w/]+): parameter '(?P<name>\w+)': "
                             r'(?P<reason>.+)$')


@pytest.mark.parametrize('package,name,param,reason', [
    ('aj_sim', 'env', 'rtf:=0.0', 'must be in [0.001, 10000], got 0.0'),
    ('aj_agent', 'tactician', 'epsilon:=1.5', 'must be in [0, 1], got 1.5'),
    ('aj_agent', 'strategist', 'gamma:=-0.1', 'must be in [0, 1], got -0.1'),
    ('aj_agent', 'root', 'alpha:=1.5', 'must be in [0, 1], got 1.5'),
    ('aj_agent', 'flat', 'gamma:=2.0', 'must be in [0, 1], got 2.0'),
    ('aj_agent', 'random', 'seed:=-3', 'must be in [0, 2147483647], got -3'),
    ('aj_judge', 'judge', 'phi:=-0.5', 'must be in [0, 1], got -0.5'),
    ('aj_bag', 'recorder', 'queue_depth:=0', 'must be in [1, 100000], got 0'),
])
def test_every_node_refuses_an_out_of_range_parameter(tmp_path, ros_domain, package, name,
                                                      param, reason):
    extra = [f'output:={tmp_path / "bag"}'] if name == 'recorder' else []
    out = run_node(package, name, param, *extra)
    assert out.returncode == 2, out
    line = one_error_line(out)
    assert line == f"error: {name}: parameter '{param.split(':=')[0]}': {reason}", line
    assert not (tmp_path / 'bag').exists()  # the recorder refused before it opened a bag


@pytest.mark.parametrize('package,name,param,reason', [
    ('aj_sim', 'env', 'lockstep_timeout:=soon',
     "expected a floating-point number (e.g. 1.0), got 'soon' (string)"),
    ('aj_sim', 'env', 'mode:=fast', "must be one of lockstep, realtime, got 'fast'"),
    ('aj_sim', 'env', 'mass:=0.0', 'must be in (0, 1000], got 0.0'),
    ('aj_agent', 'tactician', 'step_cap:=1.5', "expected an integer, got '1.5' (double)"),
    ('aj_agent', 'strategist', 'mode:=fast', "must be one of lockstep, realtime, got 'fast'"),
    ('aj_agent', 'flat', 'judged:=maybe', "expected true or false, got 'maybe' (string)"),
    ('aj_judge', 'judge', 'j0:=1', "expected a floating-point number (e.g. 1.0), got '1' "
                                   '(integer)'),
    ('aj_judge', 'judge', 'level:=pilot', "must be one of tactician, strategist, root, got "
                                          "'pilot'"),
    ('aj_judge', 'judge', 'phi:=1.0', 'forgiveness factor must satisfy 0 < phi < 1, got 1.0'),
    ('aj_bag', 'recorder', 'time_source:=cpu', "must be one of sim, wall, got 'cpu'"),
    ('aj_bag', 'recorder', 'namespace:=aj', "must be absolute (start with /), got 'aj'"),
    ('aj_bag', 'recorder', 'topics:=5', "expected a list of strings, got '5' (integer)"),
])
def test_a_refused_parameter_is_one_line_of_one_form_naming_node_parameter_reason(
        ros_domain, package, name, param, reason):
    """Wrong types, unknown choices and cross-field rules: the same one-line form on every
    node (the node's name as remapped), exit status 2, no traceback."""
    node_name = f'my_{name}'
    args = [exe(package, name), '--ros-args', '-r', f'__node:={node_name}', '-p', param]
    out = subprocess.run(args, capture_output=True, text=True, timeout=30, env=child_env())
    assert out.returncode == 2, out
    line = one_error_line(out)
    match = PARAMETER_ERROR.match(line)
    assert match, line
    assert match['node'] == node_name and match['name'] == param.split(':=')[0], line
    assert match['reason'] == reason, line


# -- world files ------------------------------------------------------------------------------

GOOD = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'aj_sim' / 'config' / 'worlds' /
                       'open_room.yaml').read_text())


def _world(**changes):
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in GOOD.items()}
    for key, value in changes.items():
        if value is None:
            d.pop(key)
        elif key == 'recharge_position':
            d['recharge']['position'] = value
        else:
            d[key] = value
    return yaml.safe_dump(d)


WORLDS = {
    'missing key': (_world(goal=None), 'goal: missing key'),
    'unknown key': (_world(doors=[]), 'doors: unknown key'),
    'wrong type': (_world(size='big'), 'size:'),
    'negative size': (_world(size=[-10.0, 10.0]), 'size: width and height must be positive'),
    'degenerate wall': (_world(walls=[[3.0, 3.0, 3.0, 6.0]]), 'walls[0]: degenerate wall'),
    'wall outside the map': (_world(walls=[[8.0, 3.0, 12.0, 4.0]]), 'is outside the map'),
    'start inside a wall': (_world(walls=[[1.0, 7.0, 3.0, 9.0]]), 'start: [2.0, 8.0] is inside'),
    'start outside the map': (_world(start=[12.0, 8.0]), 'start: [12.0, 8.0] is outside'),
    'goal outside the map': (_world(goal=[8.0, 0.5, 11.0, 2.5]), 'goal: region'),
    'goal unreachable': (_world(walls=[[6.0, 0.0, 6.5, 10.0]]), 'unreachable'),
    'recharge outside the map': (_world(recharge_position=[5.0, 15.0]),
                                 'recharge.position: [5.0, 15.0] is outside'),
    'not a mapping': ('- just\n- a list\n', 'expected a mapping'),
    'invalid YAML': ('name: [unclosed\n', 'invalid YAML'),
    'empty file': ('', 'expected a mapping'),
    'missing file': (None, 'cannot read'),
}


@pytest.mark.parametrize('kind', list(WORLDS))
def test_malformed_world_is_refused_by_the_env_node(tmp_path, ros_domain, kind):
    text, problem = WORLDS[kind]
    path = tmp_path / 'world.yaml'
    if text is not None:
        path.write_text(text)
    out = run_node('aj_sim', 'env', f'world:={path}')
    assert out.returncode == 2, out
    line = one_error_line(out)
    assert line.startswith("error: env: parameter 'world': ") and str(path) in line and \
        problem in line, line


# -- commands into a running graph ------------------------------------------------------------

def _commander():
    from aj_msgs.msg import PrimitiveCommand
    from aj_ros import node_qos as qos
    node, executor, close = probe_node('bad_commander')
    return node.create_publisher(PrimitiveCommand, 'cmd', qos.COMMAND), executor, close


@pytest.mark.graph
def test_bad_commands_into_a_running_graph_are_counted_and_change_nothing(tmp_path,
                                                                         ros_domain):
    from aj_bringup.presets import RunSpec
    from aj_sim.ros import convert
    spec = RunSpec(preset='flat', episodes=2, seed=9, max_steps=150)
    twin = aj('experiment', 'flat', '--episodes', 2, '--seed', 9, '--max-steps', 150,
              '--trials', 1, '--workers', 1, '--out', tmp_path / 'batch')
    assert twin.returncode == 0, twin.stderr
    graph = Graph(spec, tmp_path / 'graph', record=False)
    pub, executor, close = _commander()
    unknown = [(7, 0, 20), (255, 0, 21), (4, 1, 0), (99, 0, 0)]    # direction, episode, tick
    stale = [(0, 0, 1), (1, 0, 2), (2, 0, 3)]
    future = [(3, 999, 0), (2, 50, 7)]     # kept (bounded) for ticks that never come
    try:
        graph.start()
        assert wait_until(lambda: graph.spin(0.05) or graph.runner.ticks >= 30, 90), \
            graph.out.getvalue()
        assert wait_until(lambda: executor.spin_once(timeout_sec=0.0) or
                          pub.get_subscription_count() >= 1, 30)
        for direction, episode, tick in unknown + stale + future:
            pub.publish(convert.command_msg(direction, episode, tick))
        graph.run(120, every=lambda: executor.spin_once(timeout_sec=0.0), period=0.0)
        graph.finish()
    finally:
        graph.close()
        close()
    assert graph.codes['env'] == 0, graph.codes   # it ran on and stopped cleanly on SIGINT
    log = graph.log('env')
    assert 'Traceback' not in log
    assert 'cmd: unknown direction 7 (episode 0, tick 20) rejected' in log, log[-3000:]
    assert 'cmd: stale command for episode 0 tick 1 dropped' in log, log[-3000:]
    summary = env_summary(log)
    assert summary == {'episodes': 2, 'step_events': summary['step_events'],
                       'stale': len(stale), 'rejected': len(unknown), 'held': 0}, summary
    assert (tmp_path / 'graph' / 'episodes.csv').read_text() == \
        (tmp_path / 'batch' / 'trial_1' / 'episodes.csv').read_text()
    figures(f'bad commands: {len(unknown)} unknown directions rejected, {len(stale)} stale '
            f'dropped, {len(future)} far-future kept; run == in-process twin; env: {summary}')


# -- damaged bags -----------------------------------------------------------------------------

def _bag(path: Path) -> Path:
    """A small bag of two 30-step episodes, chunks of 10 messages."""
    from aj_bag.bag import BagWriter
    from aj_msgs.msg import StepEvent
    from rclpy.serialization import serialize_message
    writer = BagWriter(path, flush_messages=10)
    writer.add_topic('/aj/step', 'aj_msgs/msg/StepEvent')
    for episode in range(2):
        for tick in range(31):
            msg = StepEvent(episode=episode, tick=tick, done=tick == 30)
            msg.header.stamp.sec = 100 * episode + tick
            writer.write('/aj/step', (100 * episode + tick) * 10 ** 9, serialize_message(msg))
    writer.close()
    return path


def _damage(bag: Path, kind: str) -> str:
    """Damage the bag; return a word the error must contain."""
    (file,) = bag.glob('*.mcap')
    data = bytearray(file.read_bytes())
    if kind == 'truncated':
        file.write_bytes(bytes(data[:len(data) // 2]))
        return 'no footer'
    if kind == 'corrupted chunk':
        from mcap.reader import make_reader
        with open(file, 'rb') as f:
            index = make_reader(f).get_summary().chunk_indexes[2]
        data[index.chunk_start_offset + index.chunk_length - 20] ^= 0x5A
        file.write_bytes(bytes(data))
        return 'checksum mismatch'
    if kind == 'garbage':
        file.write_bytes(b'PK\x03\x04 a zip file, not an MCAP one' * 10)
        return 'not an MCAP file'
    if kind == 'mcap missing':
        file.unlink()
        return 'missing'
    raise ValueError(kind)


@pytest.mark.parametrize('command', ['report', 'replay'])
@pytest.mark.parametrize('kind', ['truncated', 'corrupted chunk', 'garbage', 'mcap missing'])
def test_damaged_bag_is_one_error_line_and_status_2(tmp_path, ros_domain, command, kind):
    bag = _bag(tmp_path / 'bag')
    word = _damage(bag, kind)
    args = [command, bag] + (['--out', tmp_path / 'report'] if command == 'report' else
                             ['--rate', 1000])
    out = aj(*args, timeout=60)
    assert out.returncode == 2, out
    assert 'Traceback' not in out.stderr
    errors = [line for line in out.stderr.splitlines() if line.startswith('error:')]
    assert len(errors) == 1, out.stderr
    assert str(bag) in errors[0] and word in errors[0], errors[0]
    others = [line for line in (out.stdout + out.stderr).splitlines()
              if line.strip() and not line.startswith('error:') and '[INFO]' not in line]
    assert not others, others
    if command == 'report':
        assert not (tmp_path / 'report' / 'episodes.csv').exists()
    else:   # refused before anything was published (replay logs this before the first one)
        assert 'replaying' not in out.stdout + out.stderr, out.stdout + out.stderr
