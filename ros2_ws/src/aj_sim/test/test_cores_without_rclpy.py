"""The cores never import rclpy (docs/ARCHITECTURE.md): each core module, imported alone in a
fresh interpreter, leaves no ``rclpy`` in ``sys.modules``.

Which modules are cores is decided by package and name, not by a hand-kept list: every module of
the vocabulary package (aj_vocab), and every module of aj_sim, aj_judge and aj_agent except
their ROS layer (the nodes ``*_node``, ``node_common``, the message conversion ``convert``).
Every module of aj_analysis (run folders, measures, reports) is pure too. The node
infrastructure (aj_ros) is the one place rclpy plumbing is shared. aj_bag (the bag library and its
nodes) and aj_bringup (the supervisor, runners and CLI) mix ROS code with pure code, so their pure
modules are named below. The source tree's packages come
first on the path, so this checks the code as it is, not an older install.
"""

from fnmatch import fnmatch
import importlib.util
import os
from pathlib import Path
import subprocess
import sys

import pytest

SRC = Path(__file__).resolve().parents[2]
PACKAGES = ('aj_vocab', 'aj_ros', 'aj_sim', 'aj_agent', 'aj_judge', 'aj_bag', 'aj_analysis',
            'aj_bringup')
#: Every module of these packages is a core (pure: no rclpy, no messages).
PURE_PACKAGES = ('aj_vocab', 'aj_analysis')
#: Every module of these packages is a core, except the ROS layer (ROS_MODULE).
CORE_PACKAGES = ('aj_sim', 'aj_judge', 'aj_agent')
#: The ROS layer of a core package, by module name.
ROS_MODULE = ('convert', 'node_common', '*_node')
#: The pure modules of aj_bag (the rest: the recorder, replay and their QoS) and of aj_bringup
#: (the rest: the supervisor and the CLI).
NAMED_CORES = ('aj_bag.bag', 'aj_bag.bag_scan', 'aj_bringup.presets', 'aj_bringup.batch',
               'aj_bringup.gym_demo')
#: Packages below aj_bringup: none of their modules may load the supervisor's package.
BELOW_BRINGUP = ('aj_bag', 'aj_analysis')


def package_modules(package: str) -> list:
    """The package and each of its modules, as dotted names."""
    folder = SRC / package / package
    return [package] + sorted(f'{package}.{p.stem}' for p in folder.glob('*.py')
                              if p.stem != '__init__')


def is_ros_layer(module: str) -> bool:
    return any(fnmatch(module.rsplit('.', 1)[-1], pattern) for pattern in ROS_MODULE)


CORES = ([m for p in PURE_PACKAGES for m in package_modules(p)]
         + [m for p in CORE_PACKAGES for m in package_modules(p) if not is_ros_layer(m)]
         + list(NAMED_CORES))

PROBE = '''
import importlib, sys
importlib.import_module(sys.argv[1])
loaded = sorted(name for name in sys.modules if name.split('.')[0] == sys.argv[2])
print(' '.join(loaded))
'''


def modules_after_import(module: str, package: str = 'rclpy') -> list:
    """The modules of `package` loaded by importing `module` alone in a fresh interpreter."""
    path = os.pathsep.join([str(SRC / p) for p in PACKAGES]
                           + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
    out = subprocess.run([sys.executable, '-c', PROBE, module, package], capture_output=True,
                         text=True, timeout=120, env=dict(os.environ, PYTHONPATH=path))
    assert out.returncode == 0, f'import {module} failed:\n{out.stderr}'
    return out.stdout.split()


@pytest.mark.parametrize('module', CORES)
def test_a_core_module_imports_no_rclpy(module):
    assert modules_after_import(module) == [], f'{module} pulls in rclpy'


def test_the_rule_finds_the_cores():
    """The rule is not vacuous either way: it takes the known cores and leaves the nodes out."""
    for module in ('aj_vocab.records', 'aj_sim.env', 'aj_judge.judge', 'aj_agent.tick',
                   'aj_analysis.report', 'aj_analysis.run_folder', 'aj_bag.bag'):
        assert module in CORES
    for module in ('aj_sim.ros.env_node', 'aj_sim.ros.convert', 'aj_judge.ros.judge_node',
                   'aj_agent.ros.node_common', 'aj_agent.ros.tactician_node',
                   'aj_bag.ros.recorder_node', 'aj_bag.ros.replay', 'aj_bringup.graph'):
        assert module not in CORES


@pytest.mark.parametrize('module', [m for p in BELOW_BRINGUP for m in package_modules(p)])
def test_the_bag_and_analysis_packages_do_not_load_the_supervisor(module):
    assert modules_after_import(module, 'aj_bringup') == [], f'{module} pulls in aj_bringup'


def test_the_probe_sees_rclpy_where_it_is_imported():
    """The check is not vacuous: the QoS module (node infrastructure) does import rclpy."""
    assert importlib.util.find_spec('rclpy') is not None, \
        'rclpy is not installed here: activate the workspace (. ros2_ws/activate.sh)'
    assert 'rclpy' in modules_after_import('aj_ros.node_qos')
