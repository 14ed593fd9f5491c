"""The cores never import rclpy (docs/ARCHITECTURE.md, "The ros/ folder"): decided by folder.

In aj_vocab, aj_analysis, aj_sim, aj_judge, aj_agent, aj_bag and aj_bringup every module outside
a ``ros/`` folder is pure: imported alone in a fresh interpreter it loads neither rclpy nor a ROS
message package nor aj_ros, and no import statement of its source names one, not even inside a
function. A pure module may reach a ROS layer only by an import inside a function (the ``aj``
command line starting replay, ``aj run`` its runner node), never at its top. Each module inside
``ros/`` is the ROS layer and may import them; it does import ROS (so pure code does not sit
there). aj_ros, the node infrastructure, is ROS throughout. No module of aj_bag or aj_analysis
loads the supervisor's package. The source tree's packages come first on the path, so this
checks the code as it is, not an older install.
"""

import ast
import importlib.util
import os
from pathlib import Path
import subprocess
import sys

import pytest

SRC = Path(__file__).resolve().parents[2]
PACKAGES = ('aj_vocab', 'aj_ros', 'aj_sim', 'aj_agent', 'aj_judge', 'aj_bag', 'aj_analysis',
            'aj_bringup')
#: The packages whose ROS layer, if any, is their ros/ folder.
FOLDER_RULE = ('aj_vocab', 'aj_analysis', 'aj_sim', 'aj_judge', 'aj_agent', 'aj_bag',
               'aj_bringup')
#: Top-level names that are ROS besides the message packages (*_msgs, *_srvs, *_interfaces).
ROS_NAMES = ('rclpy', 'aj_ros', 'rosidl_runtime_py', 'launch', 'launch_ros')
#: Packages below aj_bringup: none of their modules may load the supervisor's package.
BELOW_BRINGUP = ('aj_bag', 'aj_analysis')


def package_modules(package: str) -> list:
    """The package and each of its modules and subpackages, as dotted names."""
    folder = SRC / package
    names = []
    for path in sorted((folder / package).rglob('*.py')):
        parts = path.relative_to(folder).with_suffix('').parts
        names.append('.'.join(parts[:-1] if parts[-1] == '__init__' else parts))
    return sorted(names)


def in_ros_layer(module: str) -> bool:
    """A module of a ros/ folder (or the folder's package itself)."""
    return 'ros' in module.split('.')[1:]


def is_ros(name: str) -> bool:
    """Whether an imported module name (dotted) is ROS: rclpy, a message package, aj_ros."""
    top = name.split('.')[0]
    return top in ROS_NAMES or top.endswith(('_msgs', '_srvs', '_interfaces'))


def source_of(module: str) -> Path:
    path = SRC / module.split('.')[0] / Path(*module.split('.'))
    return path / '__init__.py' if path.is_dir() else path.with_suffix('.py')


def imports_of(module: str) -> list:
    """(imported name, at the module's top) for every import statement of `module`."""
    tree = ast.parse(source_of(module).read_text(), filename=str(source_of(module)))
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, id(node) in top) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            found += [(f'{node.module}.{alias.name}', id(node) in top) for alias in node.names]
    return found


PURE = [m for p in FOLDER_RULE for m in package_modules(p) if not in_ros_layer(m)]
ROS_LAYER = [m for p in FOLDER_RULE for m in package_modules(p)
             if in_ros_layer(m) and not m.endswith('.ros')]

PROBE = '''
import importlib, sys
importlib.import_module(sys.argv[1])
print(' '.join(sorted(sys.modules)))
'''


def modules_after_import(module: str, wanted=is_ros) -> list:
    """The modules loaded by importing `module` alone in a fresh interpreter that `wanted`
    picks (by default: the ROS ones)."""
    path = os.pathsep.join([str(SRC / p) for p in PACKAGES]
                           + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
    out = subprocess.run([sys.executable, '-c', PROBE, module], capture_output=True,
                         text=True, timeout=120, env=dict(os.environ, PYTHONPATH=path))
    assert out.returncode == 0, f'import {module} failed:\n{out.stderr}'
    return [name for name in out.stdout.split() if wanted(name)]


@pytest.mark.parametrize('module', PURE)
def test_a_module_outside_ros_loads_no_ros(module):
    assert modules_after_import(module) == [], f'{module} pulls in ROS'


@pytest.mark.parametrize('module', PURE)
def test_a_module_outside_ros_names_no_ros_in_its_imports(module):
    ros = [name for name, _ in imports_of(module) if is_ros(name)]
    assert ros == [], f'{module} imports {ros}: its place is a ros/ folder'
    layer = [name for name, at_top in imports_of(module) if at_top and in_ros_layer(name)]
    assert layer == [], f'{module} imports the ROS layer {layer} at its top'


@pytest.mark.parametrize('module', ROS_LAYER)
def test_a_module_inside_ros_is_ros(module):
    """Each module of a ros/ folder imports rclpy, a message package or aj_ros, or is built on
    another module of the ROS layer (the agent nodes on node_common)."""
    assert any(is_ros(name) or in_ros_layer(name) for name, _ in imports_of(module)), \
        f'{module} imports nothing of ROS: its place is outside ros/'


def test_the_rule_finds_the_cores():
    """The rule is not vacuous either way: it takes the known cores and leaves the nodes out."""
    for module in ('aj_vocab.records', 'aj_sim.env', 'aj_judge.judge', 'aj_agent.tick',
                   'aj_agent.sync', 'aj_analysis.report', 'aj_analysis.run_folder',
                   'aj_bag.bag', 'aj_bringup.presets', 'aj_bringup.batch', 'aj_bringup.gym_demo',
                   'aj_bringup.graph'):
        assert module in PURE
    for module in ('aj_sim.ros.env_node', 'aj_sim.ros.convert', 'aj_judge.ros.judge_node',
                   'aj_agent.ros.node_common', 'aj_agent.ros.tactician_node',
                   'aj_agent.ros.convert', 'aj_bag.ros.recorder_node', 'aj_bag.ros.replay',
                   'aj_bringup.ros.runner'):
        assert module not in PURE and module in ROS_LAYER


@pytest.mark.parametrize('module', [m for p in BELOW_BRINGUP for m in package_modules(p)])
def test_the_bag_and_analysis_packages_do_not_load_the_supervisor(module):
    assert modules_after_import(module, lambda name: name.split('.')[0] == 'aj_bringup') == [], \
        f'{module} pulls in aj_bringup'


def test_the_probe_sees_rclpy_where_it_is_imported():
    """The check is not vacuous: the QoS module (node infrastructure) and a node do import
    rclpy, and the static check sees a ROS import inside a function."""
    assert importlib.util.find_spec('rclpy') is not None, \
        'rclpy is not installed here: activate the workspace (. ros2_ws/activate.sh)'
    assert 'rclpy' in modules_after_import('aj_ros.node_qos')
    assert 'rclpy' in modules_after_import('aj_judge.ros.judge_node')
    assert ('aj_msgs.msg.OptionChoice', False) in imports_of('aj_agent.ros.node_common')
