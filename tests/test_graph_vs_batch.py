"""Issue 6: a lockstep graph run and an in-process run of the same spec write the same files.

The graph runs as real processes over DDS (loopback, a domain of this test's own); the
in-process run uses the same agent, judge and env classes without DDS. episodes.csv,
collisions.csv (with the anatomy of every collision), judge.csv, strategies.csv, track.csv and
judge_map.csv must be byte-identical, and so must `aj report` of the graph run's bag.
"""

import filecmp
import os
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: The run-folder files a graph run, its in-process twin and its bag's report share.
FILES = ('episodes.csv', 'collisions.csv', 'judge.csv', 'strategies.csv', 'track.csv',
         'judge_map.csv')


def aj(*args, timeout=600):
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.graph
@pytest.mark.parametrize('preset', ['flat', 'shrl', 'shrl-battery'])
def test_lockstep_graph_equals_in_process(preset, tmp_path, ros_domain):
    common = ['--episodes', '3', '--seed', '7', '--max-steps', '400']
    if preset == 'shrl-battery':  # long enough for the battery to run down and the root to act
        common = ['--episodes', '2', '--seed', '7', '--max-steps', '700']
    graph = aj('run', preset, *common, '--out', str(tmp_path / 'graph'))
    assert graph.returncode == 0, graph.stdout + graph.stderr
    batch = aj('experiment', preset, *common, '--trials', '1', '--workers', '1',
               '--out', str(tmp_path / 'batch'))
    assert batch.returncode == 0, batch.stdout + batch.stderr
    for name in FILES:
        a, b = tmp_path / 'graph' / name, tmp_path / 'batch' / 'trial_1' / name
        assert filecmp.cmp(a, b, shallow=False), f'{name} differs:\n{a.read_text()}\n' \
                                                 f'---\n{b.read_text()}'
    rows = (tmp_path / 'graph' / 'episodes.csv').read_text().splitlines()
    assert len(rows) == 1 + int(common[1])  # header + one row per episode
    judge = [line.split(',') for line in
             (tmp_path / 'graph' / 'judge.csv').read_text().splitlines()[1:]]
    levels = {'shrl': {'tactician'}, 'shrl-battery': {'tactician', 'root'}}.get(preset, set())
    assert {row[1] for row in judge} == levels
    for level in levels:  # the judges overruled proposals over DDS, as in-process
        assert sum(int(row[3]) for row in judge if row[1] == level) > 0, level
    # the bag of the graph run reports the same episodes
    report = aj('report', str(tmp_path / 'graph' / 'bag'), '--out', str(tmp_path / 'from_bag'))
    assert report.returncode == 0, report.stdout + report.stderr
    for name in FILES:  # the track from the bag's odom, the strategies from its statuses
        assert filecmp.cmp(tmp_path / 'graph' / name, tmp_path / 'from_bag' / name,
                           shallow=False), name
    if preset != 'flat':
        assert len((tmp_path / 'graph' / 'strategies.csv').read_text().splitlines()) > 3
    track = (tmp_path / 'graph' / 'track.csv').read_text().splitlines()
    assert len(track) > 1 + 2 * 3
    # the bag's report draws the same map as the run: its world markers are the world
    from aj_analysis.figures import run_map
    from aj_analysis.run_folder import load_run
    assert run_map(load_run(tmp_path / 'from_bag')) == run_map(load_run(tmp_path / 'graph'))
    assert (tmp_path / 'from_bag' / 'track.png').stat().st_size > 20000
    # the bag's report draws the same anatomy and judge's map as the in-process run: the same
    # classification of every collision, the same cells and probabilities, every value known
    from aj_analysis.anatomy import AXES, anatomy, judge_map
    from_bag, in_process = (load_run(tmp_path / 'from_bag'),
                            load_run(tmp_path / 'batch' / 'trial_1'))
    ours, theirs = anatomy([from_bag]), anatomy([in_process])
    assert ours.collisions == theirs.collisions > 0
    for axis in AXES:
        assert np.array_equal(ours.codes[axis], theirs.codes[axis]), axis
        assert ours.recorded(axis) == ours.collisions, axis
    if preset == 'flat':
        assert set(from_bag.collisions['strategy']) == {'none'}
    else:
        assert set(from_bag.collisions['strategy']) <= {'up', 'right', 'down', 'left',
                                                         'recharge'}
    assert np.any(from_bag.collisions['overruled'] == 1) == bool(levels)
    section = '## Anatomy of the collisions'
    assert section in (tmp_path / 'from_bag' / 'summary.md').read_text()
    assert (tmp_path / 'from_bag' / 'summary.md').read_text().split(section)[1].split('## ')[0] \
        == (tmp_path / 'graph' / 'summary.md').read_text().split(section)[1].split('## ')[0]
    maps = [[(f.level, f.episode, f.x.tolist(), f.y.tolist(), f.probability.tolist())
             for f in judge_map(run)] for run in (from_bag, in_process)]
    assert maps[0] == maps[1] and bool(maps[0]) == bool(levels)
    assert (tmp_path / 'from_bag' / 'anatomy.png').is_file()
    assert (tmp_path / 'from_bag' / 'judge_map.png').is_file() == bool(levels)
