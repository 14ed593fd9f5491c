"""Sim settings files (--sim-config): the same physics in-process and in the node graph.

A lockstep graph run with non-default drag and restitution writes the same files as its
in-process twin (the env node reads the file's keys through params.yaml), and differs from a
run with the defaults (the keys really reach the integrator). run.json records the file's keys.
Bad files are one `error:` line, status 2.
"""

import json
import os
import subprocess
import sys

import pytest

from aj_bringup import graph
from aj_bringup.batch import make_env, run_batch
from aj_bringup.presets import RunSpec
from aj_sim.world import world_path
from graphkit import graph_equals_batch, refuses_settings_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PHYSICS = 'drag: 0.198\nrestitution: 0.3\ncontact_speed: 0.1\n'


def aj(*args, timeout=600):
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def physics(tmp_path):
    path = tmp_path / 'physics.yaml'
    path.write_text(PHYSICS)
    return str(path)


def test_params_file_and_run_json_carry_the_keys(physics):
    spec = RunSpec(preset='shrl', sim_config=physics, max_steps=300)
    env = graph.graph_params(spec, None, 4)[f'{graph.NAMESPACE}/env']['ros__parameters']
    assert (env['drag'], env['restitution'], env['contact_speed']) == (0.198, 0.3, 0.1)
    assert env['max_steps'] == 300 and env['battery'] is False
    default = graph.graph_params(RunSpec(preset='shrl'), None, 4)
    assert 'drag' not in default[f'{graph.NAMESPACE}/env']['ros__parameters']
    assert spec.meta()['sim_config'] == {'drag': 0.198, 'restitution': 0.3,
                                         'contact_speed': 0.1}
    assert RunSpec(preset='shrl').meta()['sim_config'] is None
    config = make_env(spec).config  # the in-process env reads the same keys
    assert (config.drag, config.restitution, config.contact_speed, config.max_steps) == \
        (0.198, 0.3, 0.1, 300)


def test_in_process_runs_follow_the_keys(physics):
    kw = dict(episodes=2, seed=3, max_steps=300)
    default = run_batch(RunSpec(preset='random', **kw))
    dragged = run_batch(RunSpec(preset='random', sim_config=physics, **kw))
    rows = [[(r.steps, r.collisions, r.fast_collisions) for r in m.finished()]
            for m in (default, dragged)]
    assert rows[0] != rows[1]


@pytest.mark.graph
def test_lockstep_graph_with_a_sim_settings_file_equals_in_process(tmp_path, ros_domain,
                                                                  physics):
    graph_equals_batch(tmp_path, '--sim-config', physics, 'collisions.csv')
    for meta in (tmp_path / 'graph' / 'run.json', tmp_path / 'batch' / 'trial_1' / 'run.json'):
        assert json.loads(meta.read_text())['sim_config'] == \
            {'drag': 0.198, 'restitution': 0.3, 'contact_speed': 0.1}
    params = (tmp_path / 'graph' / 'params.yaml').read_text()
    assert 'drag: 0.198' in params and 'restitution: 0.3' in params


@pytest.mark.parametrize('command', ['run', 'experiment'])
@pytest.mark.parametrize('text,needle', [
    ('restitution: 1.5\n', 'SimConfig.restitution: must be in [0, 1], got 1.5'),
    ('drag: fast\n', "SimConfig.drag: expected a number, got 'fast'"),
    ('drag: -0.1\n', 'SimConfig.drag: must be in [0, 100]'),
    ('contact_speed: -1\n', 'SimConfig.contact_speed: must be in [0, 100]'),
    ('restitutionn: 0.3\n', 'restitutionn: unknown SimConfig field'),
    ('battery: true\n', 'battery: set by --battery'),
    ('drag: [0.1\n', 'invalid YAML'),
])
def test_bad_sim_settings_file_is_one_error_line(tmp_path, command, text, needle):
    refuses_settings_file(tmp_path, command, '--sim-config', text, needle)
    missing = aj(command, 'shrl', '--sim-config', str(tmp_path / 'none.yaml'))
    assert missing.returncode == 2 and 'no such file' in missing.stderr


def test_experiment_report_lists_the_physics_it_ran_with(tmp_path, physics):
    from aj_bringup.experiment import run_experiment
    out = tmp_path / 'exp'
    assert run_experiment('random', episodes=2, trials=1, seed=3, workers=1, max_steps=200,
                          sim_config=physics, out=str(out), quiet=True) == 0
    report = (out / 'REPORT.md').read_text()
    assert 'Physics of this experiment** (`--sim-config`, over the defaults above): ' \
        'contact_speed 0.1, drag 0.198, restitution 0.3.' in report
    assert json.loads((out / 'experiment.json').read_text())['sim_config']['drag'] == 0.198


@pytest.fixture
def world_with_physics(tmp_path):
    """The building with its own physics (drag 0.198, restitution 0.3)."""
    import yaml
    from aj_sim.world import load_world
    d = load_world('building').to_dict()
    d.update(name='building_dragged', physics={'drag': 0.198, 'restitution': 0.3})
    path = tmp_path / 'building_dragged.yaml'
    path.write_text(yaml.safe_dump(d))
    return str(path)


def test_a_world_s_physics_is_under_the_sim_settings_file(tmp_path, world_with_physics):
    spec = RunSpec(preset='random', world=world_with_physics, max_steps=300)
    assert (spec.sim.drag, spec.sim.restitution) == (0.198, 0.3)
    assert make_env(spec).config.drag == 0.198
    assert spec.meta()['world_physics'] == {'drag': 0.198, 'restitution': 0.3}
    hall = str(world_path('hall'))  # a world without physics of its own
    assert 'world_physics' not in RunSpec(preset='random', world=hall).meta()
    over = tmp_path / 'over.yaml'
    over.write_text('restitution: 0.5\n')
    both = RunSpec(preset='random', world=world_with_physics, sim_config=str(over))
    assert (both.sim.drag, both.sim.restitution) == (0.198, 0.5)
    # the env node reads the world's physics from the world file, not from params.yaml
    env = graph.graph_params(spec, None, 4)[f'{graph.NAMESPACE}/env']['ros__parameters']
    assert 'drag' not in env and env['world'] == world_with_physics


@pytest.mark.graph
def test_lockstep_graph_in_a_world_with_physics_equals_in_process(tmp_path, ros_domain,
                                                                 world_with_physics):
    graph_equals_batch(tmp_path, '--world', world_with_physics, 'collisions.csv')


def test_one_default_world_everywhere():
    """The default world is named once (aj_sim.world.DEFAULT_WORLD): the runners, the env node
    and the Gymnasium env all fly it, with its own physics."""
    import inspect
    from aj_bringup.presets import RunSpec, default_world
    from aj_sim.ros.env_node import NodeSettings
    from aj_sim.gym_env import UavNavEnv
    from aj_sim.world import DEFAULT_WORLD, load_world
    assert DEFAULT_WORLD == 'calibrated'
    assert load_world(default_world()).name == DEFAULT_WORLD
    assert NodeSettings().world == DEFAULT_WORLD
    assert inspect.signature(UavNavEnv).parameters['world'].default == DEFAULT_WORLD
    assert RunSpec(preset='flat').sim.drag == 0.198  # the calibrated world's own drag
