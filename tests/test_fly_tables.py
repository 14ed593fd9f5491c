"""Issue 18, "train in-process, fly in the graph": tables that `aj experiment --save-tables`
kept, loaded with `--load-tables DIR --greedy --freeze`, give the same episodes in the lockstep
graph as in-process; a table of another preset or shape is refused with one `error:` line
before any node starts; a node started alone with `tables:=FILE` loads it or refuses it.
"""

import filecmp
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from aj_agent.configs import FlatConfig

from graphkit import ROOT, aj, child_env

WORLD = str(ROOT / 'ros2_ws' / 'src' / 'aj_sim' / 'config' / 'worlds' / 'hall.yaml')
TRAIN = ['--episodes', '3', '--seed', '3', '--max-steps', '150', '--world', WORLD]
FLY = ['--episodes', '2', '--seed', '5', '--max-steps', '150', '--world', WORLD]
FILES = ('episodes.csv', 'collisions.csv', 'judge.csv', 'strategies.csv', 'track.csv')
INSTALL = ROOT / 'ros2_ws' / 'install'


def train(preset: str, out: Path) -> Path:
    """Trial 1 of `preset` trained in-process with its tables kept; its folder."""
    run = aj('experiment', preset, *TRAIN, '--trials', '1', '--workers', '1', '--save-tables',
             '--out', out, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    return out / 'trial_1'


@pytest.fixture(scope='module')
def trained(tmp_path_factory) -> dict:
    root = tmp_path_factory.mktemp('trained')
    return {preset: train(preset, root / preset) for preset in ('flat', 'shrl')}


def error_lines(result) -> list:
    return [line for line in (result.stdout + result.stderr).splitlines()
            if line.startswith('error:')]


def q_tables(folder: Path) -> dict:
    return {p.name: np.load(p)['q'] for p in sorted(folder.glob('q_*.npz'))}


@pytest.mark.graph
@pytest.mark.parametrize('preset', ['flat', 'shrl'])
def test_learnt_tables_fly_in_the_graph_as_in_process(preset, trained, tmp_path, ros_domain):
    tables = trained[preset]
    fly = [*FLY, '--load-tables', tables, '--greedy', '--freeze']
    batch = aj('experiment', preset, *fly, '--trials', '1', '--workers', '1', '--save-tables',
               '--out', tmp_path / 'batch', timeout=300)
    assert batch.returncode == 0, batch.stdout + batch.stderr
    graph = aj('run', preset, *fly, '--no-record', '--out', tmp_path / 'graph', timeout=600)
    assert graph.returncode == 0, graph.stdout + graph.stderr
    for name in FILES:
        a, b = tmp_path / 'graph' / name, tmp_path / 'batch' / 'trial_1' / name
        assert filecmp.cmp(a, b, shallow=False), f'{name} differs:\n{a.read_text()}\n' \
                                                 f'---\n{b.read_text()}'
    # every learner and judge node loaded its own file, greedy and frozen
    levels = ['flat'] if preset == 'flat' else ['tactician', 'strategist', 'root']
    for level in levels:
        log = (tmp_path / 'graph' / 'logs' / f'{level}.log').read_text()
        assert f'loaded tables {tables / f"q_{level}.npz"}, greedy True, freeze True' in log
    if preset == 'shrl':
        log = (tmp_path / 'graph' / 'logs' / 'judge_tactician.log').read_text()
        assert f'loaded tables {tables / "judge_tactician.json"}' in log
        assert 'freeze True' in log
    # frozen: the tables after the flight are the loaded ones, the judge's too
    before, after = q_tables(tables), q_tables(tmp_path / 'batch' / 'trial_1')
    assert before.keys() == after.keys() and before
    for name in before:
        np.testing.assert_array_equal(before[name], after[name], err_msg=name)
    if preset == 'shrl':
        a, b = (json.loads((folder / 'judge_tactician.json').read_text())['probabilities']
                for folder in (tables, tmp_path / 'batch' / 'trial_1'))
        assert a == b and a
    # the tables matter: the same greedy frozen flight from fresh tables flies otherwise
    fresh = aj('experiment', preset, *FLY, '--greedy', '--freeze', '--trials', '1',
               '--workers', '1', '--out', tmp_path / 'fresh', timeout=300)
    assert fresh.returncode == 0, fresh.stdout + fresh.stderr
    assert (tmp_path / 'fresh' / 'trial_1' / 'episodes.csv').read_text() != \
        (tmp_path / 'graph' / 'episodes.csv').read_text()
    meta = json.loads((tmp_path / 'graph' / 'run.json').read_text())
    assert (meta['load_tables'], meta['greedy'], meta['freeze']) == (str(tables), True, True)


def swapped(tables: Path, out: Path) -> Path:
    """A copy of shrl tables whose q_tactician.npz is the strategist's table."""
    out.mkdir()
    for name in ('q_strategist.npz', 'q_root.npz', 'judge_tactician.json', 'run.json'):
        (out / name).write_bytes((tables / name).read_bytes())
    (out / 'q_tactician.npz').write_bytes((tables / 'q_strategist.npz').read_bytes())
    return out


@pytest.mark.parametrize('command', ['run', 'experiment'])
def test_tables_of_another_preset_or_shape_are_refused(command, trained, tmp_path,
                                                       ros_domain):
    shrl = trained['shrl']
    other = tmp_path / 'ranges.yaml'
    other.write_text('tactician: {range_thresholds: [1.0, 2.5, 4.0]}\n')
    cases = [  # (preset, extra flags, the file named, what does not match)
        ('hrl', ['--load-tables', shrl], shrl / 'run.json', "preset 'shrl'"),
        ('flat', ['--load-tables', shrl], shrl / 'run.json', "this run is preset 'flat'"),
        ('shrl', ['--load-tables', shrl, '--agent-config', other], shrl / 'q_tactician.npz',
         "'range_thresholds': [1.0, 2.5, 4.0]"),
        ('shrl', ['--load-tables', swapped(shrl, tmp_path / 'swapped')],
         tmp_path / 'swapped' / 'q_tactician.npz', "tables of 'strategist', not 'tactician'"),
        ('shrl', ['--load-tables', trained['flat']], trained['flat'] / 'run.json',
         "preset 'flat'"),
    ]
    extra = ['--no-record'] if command == 'run' else ['--trials', '1', '--workers', '1']
    for k, (preset, flags, named, mismatch) in enumerate(cases):
        out = tmp_path / f'out{k}'
        result = aj(command, preset, *FLY, *flags, *extra, '--out', out, timeout=120)
        errors = error_lines(result)
        assert result.returncode == 2, (preset, result.stdout + result.stderr)
        assert len(errors) == 1, result.stdout + result.stderr
        assert errors[0].startswith(f'error: {named}: ') and mismatch in errors[0], errors[0]
        assert not out.exists(), 'refused before anything ran or was written'


def start_node(package: str, executable: str, *params: str):
    """`ros2 run PACKAGE EXECUTABLE --ros-args -r __ns:=/aj -p ...` (the installed executable
    that `ros2 run` resolves), output collected."""
    path = INSTALL / package / 'lib' / package / executable
    args = [str(path), '--ros-args', '-r', '__ns:=/aj']
    for param in params:
        args += ['-p', param]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=child_env(ROS_DOMAIN_ID=os.environ['ROS_DOMAIN_ID']))


def wait_for_line(proc, text: str, timeout: float = 60.0) -> str:
    """Read the node's output until a line holds `text`; its output so far (fails on a
    timeout)."""
    import threading
    lines, found = [], threading.Event()

    def read():
        for line in proc.stdout:
            lines.append(line)
            if text in line:
                found.set()
    threading.Thread(target=read, daemon=True).start()
    found.wait(timeout)
    assert found.is_set(), ''.join(lines)
    return ''.join(lines)


@pytest.mark.graph
def test_a_node_alone_loads_its_table_or_refuses_it(trained, ros_domain):
    flat, shrl = trained['flat'], trained['shrl']
    proc = start_node('aj_agent', 'flat', f'tables:={flat / "q_flat.npz"}', 'greedy:=true',
                      'freeze:=true')
    try:
        out = wait_for_line(proc, 'loaded tables')
        assert f'flat: loaded tables {flat / "q_flat.npz"}, greedy True, freeze True' in out
        gamma = FlatConfig().sarsa.gamma  # the default: the node was given no other
        assert f'alpha 0.0 gamma {gamma:g} epsilon 0.0' in out  # greedy and freeze: overrides
    finally:
        proc.terminate()
        proc.wait(30)
    proc = start_node('aj_judge', 'judge', f'tables:={shrl / "judge_tactician.json"}',
                      'freeze:=true')
    try:
        out = wait_for_line(proc, 'loaded tables')
        states = len(json.loads((shrl / 'judge_tactician.json').read_text())['probabilities'])
        assert f'({states} states), freeze True' in out
    finally:
        proc.terminate()
        proc.wait(30)
    bad = [  # a node given another node's file: one line, exit 2
        ('aj_agent', 'flat', shrl / 'q_tactician.npz',
         "holds the tables of 'tactician', not 'flat'"),
        ('aj_agent', 'root', shrl / 'q_strategist.npz',
         "holds the tables of 'strategist', not 'root'"),
        ('aj_judge', 'judge', shrl / 'q_root.npz', 'not a judge table'),
    ]
    for package, executable, path, mismatch in bad:
        proc = start_node(package, executable, f'tables:={path}')
        out, _ = proc.communicate(timeout=60)
        errors = [line for line in out.splitlines() if line.startswith('error:')]
        assert proc.returncode == 2, out
        assert len(errors) == 1 and errors[0].startswith(
            f"error: {executable}: parameter 'tables': {path}: {mismatch}"), out
