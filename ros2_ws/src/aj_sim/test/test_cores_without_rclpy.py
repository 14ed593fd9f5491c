"""The cores never import rclpy (docs/ARCHITECTURE.md): each core module, imported
alone in a fresh interpreter, leaves no ``rclpy`` in ``sys.modules``.

Node configuration that needs rclpy (QoS profiles: ``aj_sim.node_qos``; the entry point:
``aj_sim.node_main``; message conversion beside the nodes) lives in modules of its own, which the
cores do not import. The source tree's packages come first on the path, so this checks the code
as it is, not an older install.
"""

import importlib.util
import os
from pathlib import Path
import subprocess
import sys

import pytest

SRC = Path(__file__).resolve().parents[2]
PACKAGES = ('aj_sim', 'aj_agent', 'aj_judge', 'aj_bringup')

CORES = [
    'aj_sim.world', 'aj_sim.config', 'aj_sim.dynamics', 'aj_sim.sensors', 'aj_sim.battery',
    'aj_sim.env', 'aj_sim.directions', 'aj_sim.seeding', 'aj_sim.gym_env',
    'aj_agent.sarsa', 'aj_agent.discretise', 'aj_agent.checks', 'aj_agent.options',
    'aj_agent.configs', 'aj_agent.persistence', 'aj_agent.learner', 'aj_agent.random_agent',
    'aj_agent.flat_agent', 'aj_agent.tactician', 'aj_agent.strategist', 'aj_agent.root',
    'aj_agent.hierarchy', 'aj_agent.sync', 'aj_agent.tick', 'aj_agent.agent_config',
    'aj_judge.judge', 'aj_judge.level', 'aj_judge.presets', 'aj_judge.gym_wrapper',
    'aj_bringup.metrics', 'aj_bringup.presets', 'aj_bringup.batch', 'aj_bringup.gym_demo',
]

PROBE = '''
import importlib, sys
importlib.import_module(sys.argv[1])
loaded = sorted(name for name in sys.modules if name == 'rclpy' or name.startswith('rclpy.'))
print(' '.join(loaded))
'''


def rclpy_modules_after_import(module: str) -> list:
    """The rclpy modules loaded by importing `module` alone in a fresh interpreter."""
    path = os.pathsep.join([str(SRC / p) for p in PACKAGES]
                           + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
    out = subprocess.run([sys.executable, '-c', PROBE, module], capture_output=True, text=True,
                         timeout=120, env=dict(os.environ, PYTHONPATH=path))
    assert out.returncode == 0, f'import {module} failed:\n{out.stderr}'
    return out.stdout.split()


@pytest.mark.parametrize('module', CORES)
def test_a_core_module_imports_no_rclpy(module):
    assert rclpy_modules_after_import(module) == [], f'{module} pulls in rclpy'


def test_the_probe_sees_rclpy_where_it_is_imported():
    """The check is not vacuous: the QoS module (node configuration) does import rclpy."""
    assert importlib.util.find_spec('rclpy') is not None, \
        'rclpy is not installed here: activate the workspace (. ros2_ws/activate.sh)'
    assert 'rclpy' in rclpy_modules_after_import('aj_sim.node_qos')
