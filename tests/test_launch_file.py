"""launch/shrl.launch.py (issue 14): the graph of `aj run` for `ros2 launch` on a full ROS 2
install, built from the supervisor's own node specs.

The pip-wheel ROS here has no `launch` / `launch_ros`, so the launch file is loaded against
stand-ins of the few classes it uses, which record what they are given. The Node actions it
returns must be the supervisor's NodeSpecs (aj_bringup.graph.graph_nodes) one for one, and the
processes they describe, started as ros2 launch would (our NodeGroup, no runner), must run the
episodes and record a bag.
"""

import importlib.util
import sys
import time
import types
from pathlib import Path

import pytest
import yaml

from graphkit import ROOT, child_env, wait_until

LAUNCH = ROOT / 'ros2_ws' / 'src' / 'aj_bringup' / 'launch' / 'shrl.launch.py'


class Recorded:
    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class Config:
    """LaunchConfiguration stand-in: performs to the value the test gives."""
    values = {}

    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return self.values.get(self.name, context[self.name])


def load_launch(monkeypatch):
    stand_ins = {
        'launch': types.SimpleNamespace(LaunchDescription=Recorded),
        'launch.actions': types.SimpleNamespace(DeclareLaunchArgument=Recorded,
                                                OpaqueFunction=Recorded),
        'launch.substitutions': types.SimpleNamespace(LaunchConfiguration=Config),
        'launch_ros': types.SimpleNamespace(),
        'launch_ros.actions': types.SimpleNamespace(Node=Recorded),
    }
    for name, module in stand_ins.items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location('shrl_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def launched_nodes(monkeypatch, **values):
    module = load_launch(monkeypatch)
    description = module.generate_launch_description()
    actions = description.args[0]
    defaults = {a.args[0]: a.kwargs['default_value'] for a in actions[:-1]}
    opaque = actions[-1]
    context = dict(defaults, **{k: str(v) for k, v in values.items()})
    return opaque.kwargs['function'](context)


def test_the_launch_file_starts_the_supervisors_nodes(monkeypatch, tmp_path):
    from aj_bringup.graph import graph_nodes
    from aj_bringup.presets import RunSpec
    out = tmp_path / 'launch'
    nodes = launched_nodes(monkeypatch, out=out, episodes=3, seed=4)
    params = str((out / 'params.yaml').resolve())
    expected = graph_nodes(RunSpec(preset='shrl', episodes=3, seed=4), params,
                           str(out / 'bag'))
    assert [n.kwargs['name'] for n in nodes] == [s.name for s in expected]
    for node, spec in zip(nodes, expected):
        assert (node.kwargs['package'], node.kwargs['executable'], node.kwargs['namespace']) \
            == (spec.package, spec.executable, spec.namespace)
        assert node.kwargs['parameters'][0] == params
        assert dict(node.kwargs['remappings']) == spec.remaps
    written = yaml.safe_load((out / 'params.yaml').read_text())
    env = written['/aj/env']['ros__parameters']
    # every node but the env subscribes step; there is no runner to wait for
    assert env['start_subscribers'] == len(nodes) - 1
    assert (env['episodes'], env['seed']) == (3, 4)


def test_a_bad_launch_argument_is_refused_in_one_line(monkeypatch, tmp_path):
    with pytest.raises(ValueError, match=r"^episodes: must be an integer, got 'ten'$"):
        launched_nodes(monkeypatch, out=tmp_path / 'a', episodes='ten')
    with pytest.raises(ValueError, match=r'^preset: unknown'):
        launched_nodes(monkeypatch, out=tmp_path / 'b', preset='nope')


@pytest.mark.graph
def test_the_launched_graph_runs_its_episodes_and_records_a_bag(monkeypatch, tmp_path,
                                                                ros_domain):
    from aj_bag.bag import bag_info
    from aj_bringup.procs import NodeGroup, NodeSpec
    out = tmp_path / 'launch'
    nodes = launched_nodes(monkeypatch, out=out, episodes=2, max_steps=40, seed=2)
    specs = [NodeSpec(n.kwargs['name'], n.kwargs['package'], n.kwargs['executable'],
                      n.kwargs['namespace'], n.kwargs['parameters'][0],
                      remaps=dict(n.kwargs['remappings'])) for n in nodes]
    group = NodeGroup(specs, str(out / 'logs'), env=child_env())
    env_log = out / 'logs' / 'env.log'
    try:
        group.start()
        done = wait_until(lambda: env_log.is_file()
                          and '2 episodes done' in env_log.read_text(), 120)
        time.sleep(1.0)  # the recorder takes the last messages
    finally:
        codes = group.stop(last=('recorder',))
    assert done, env_log.read_text()[-3000:]
    assert 'starting without all peers' not in env_log.read_text()
    assert codes.get('recorder') == 0, codes
    assert bag_info(out / 'bag').message_count > 0
