"""Agent settings files (--agent-config): the same learners in-process and in the node graph.

A lockstep graph run with a non-default settings file gives the same files as the in-process
run with it (the nodes read the file through params.yaml), and differs from a run with the
defaults (the settings really reach the learners). Bad files are one `error:` line, status 2.
"""

import os
import subprocess
import sys

import pytest

from aj_bringup import graph
from aj_bringup.batch import run_batch
from aj_bringup.presets import RunSpec
from graphkit import graph_equals_batch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, 'ros2_ws', 'src', 'aj_agent', 'config')
LITERAL = os.path.join(CONFIG, 'paper_literal.yaml')


def aj(*args, timeout=600):
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_params_file_carries_the_settings_to_each_node():
    spec = RunSpec(preset='shrl', agent_config=LITERAL)
    params = graph.graph_params(spec, None, 4)
    tactician = params[f'{graph.NAMESPACE}/tactician']['ros__parameters']
    assert (tactician['frame'], tactician['stationary_along'], tactician['q_init']) == \
        ('world', False, 0.0)
    strategist = params[f'{graph.NAMESPACE}/strategist']['ros__parameters']
    assert strategist['stationary_along'] is False  # the mask follows the tactician's test
    assert 'frame' not in params[f'{graph.NAMESPACE}/root']['ros__parameters']
    default = graph.graph_params(RunSpec(preset='shrl'), None, 4)
    assert 'frame' not in default[f'{graph.NAMESPACE}/tactician']['ros__parameters']
    assert RunSpec(preset='shrl', agent_config=LITERAL).meta()['agent_config']['flat'] == \
        {'q_init': 0.0, 'gamma': 0.95}


def test_in_process_runs_follow_the_settings():
    # long enough episodes: a pessimistic start and an optimistic one both try untried actions
    # first, so their first few hundred actions can be the same
    kw = dict(episodes=3, seed=5, max_steps=1000)
    for preset in ('flat', 'hrl'):
        default = run_batch(RunSpec(preset=preset, **kw)).finished()
        literal = run_batch(RunSpec(preset=preset, agent_config=LITERAL, **kw)).finished()
        assert [(r.steps, r.collisions, r.ret) for r in default] != \
            [(r.steps, r.collisions, r.ret) for r in literal], preset


@pytest.mark.graph
def test_lockstep_graph_with_a_settings_file_equals_in_process(tmp_path, ros_domain):
    graph_equals_batch(tmp_path, '--agent-config', LITERAL, 'episodes.csv')


@pytest.mark.parametrize('command', ['run', 'experiment'])
def test_bad_settings_file_is_one_error_line(tmp_path, command):
    bad = tmp_path / 'agents.yaml'
    bad.write_text('tactician: {frame: diagonal}\n')
    out = aj(command, 'shrl', '--agent-config', str(bad), '--episodes', '1')
    assert out.returncode == 2, out.stdout + out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: '), out.stderr
    assert str(bad) in lines[0] and 'frame: must be one of world, strategy' in lines[0]
    missing = aj(command, 'shrl', '--agent-config', str(tmp_path / 'none.yaml'))
    assert missing.returncode == 2 and 'no such file' in missing.stderr


def test_experiment_report_lists_the_settings_it_ran_with(tmp_path):
    from aj_bringup.experiment import run_experiment
    out = tmp_path / 'exp'
    assert run_experiment('flat', episodes=2, trials=1, seed=3, workers=1, max_steps=200,
                          agent_config=LITERAL, out=str(out), quiet=True) == 0
    report = (out / 'REPORT.md').read_text()
    assert 'Agent settings of this experiment' in report
    assert ('tactician: bounce_subgoal True, end_value none, frame world, gamma 0.98, q_init '
            '0.0, stationary_along False' in report)
    assert 'Step cap of this experiment:** 200' in report


@pytest.mark.graph
def test_the_judge_feedback_factor_is_a_key_in_process_and_in_the_graph(tmp_path, ros_domain):
    """`proposed_factor` (the paper's 0.5 for an overruled proposal) set to 0 for the judged
    tactician: the graph equals in-process, and the run differs from the default's."""
    settings = tmp_path / 'feedback.yaml'
    settings.write_text('tactician: {proposed_factor: 0.0}\n')
    graph_equals_batch(tmp_path, '--agent-config', str(settings), 'episodes.csv')


def test_a_feedback_factor_out_of_range_is_one_error_line(tmp_path):
    bad = tmp_path / 'agents.yaml'
    bad.write_text('tactician: {proposed_factor: 1.5}\n')
    out = aj('experiment', 'shrl', '--agent-config', str(bad), '--episodes', '1')
    assert out.returncode == 2, out.stdout + out.stderr
    assert 'proposed_factor: must satisfy 0 <= proposed_factor <= 1, got 1.5' in out.stderr
