"""Issue 17: `aj tune` searches a learner's open settings by its own return on tuning seeds.

The search prefers the better of two settings whose order is known; a space outside what may be
searched is one error line and starts nothing; the TPE sampler draws the same settings whatever
the number of workers; a tune resumes, and refuses a folder made by another search; the winner
is an --agent-config file, and `aj report` redraws the table."""

import csv
import subprocess
import sys

import pytest

from aj_agent.agent_config import load
from aj_bringup import tune
from aj_analysis.tune_report import TUNE_CSV, WINNER_YAML

SMALL = ('--world', 'hall', '--episodes', '40', '--max-steps', '400', '--seeds', '1-2',
         '--last', '10')


def aj(*args, timeout=300):
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *args], capture_output=True,
                          text=True, timeout=timeout)


def space(tmp_path, body, name='space.yaml'):
    path = tmp_path / name
    path.write_text(body)
    return str(path)


def rows(folder):
    with open(folder / TUNE_CSV) as f:
        return list(csv.DictReader(f))


def test_the_search_prefers_the_setting_known_to_be_better(tmp_path):
    """gamma 0.3 (a horizon of about one action) against the default 0.99 on the hall: flat
    SARSA must look further ahead than the next step to find the goal."""
    path = space(tmp_path, 'axes:\n  agent.flat.gamma: [0.3, 0.99]\n')
    out = tmp_path / 'tune'
    result = aj('tune', 'flat', '--space', path, '--sampler', 'grid', '--budget', '2',
                *SMALL, '--out', str(out), '--workers', '2')
    assert result.returncode == 0, result.stderr
    table = rows(out)
    assert [r['agent.flat.gamma'] for r in table] == ['0.99', '0.3'], table
    assert float(table[0]['score']) > float(table[1]['score'])
    assert table[0]['point'] == 'p0001'  # the base (the defaults) is always tried first
    assert load(out / WINNER_YAML).flat.sarsa.gamma == 0.99
    again = aj('report', str(out), '--out', str(tmp_path / 'redrawn'))
    assert again.returncode == 0, again.stderr
    assert (tmp_path / 'redrawn' / TUNE_CSV).read_text() == (out / TUNE_CSV).read_text()


@pytest.mark.parametrize('body, flags, message', [
    ('axes: {agent.flat.epsilon: [0.05, 0.9]}', (), 'fixed by the paper'),
    ('axes: {agent.tactician.q_init: [0.0]}', (), 'flat reads the sections flat'),
    ('axes: {agent.flat.alpha: [0.2, 1.5]}', (), 'axes: agent.flat.alpha'),
    ('axes: {judge.tactician.phi: [0.5]}', (), 'agent settings only'),
    ('axes: {agent.flat.nope: [1]}', (), "unknown key 'nope'"),
    ('axes: {agent.flat.alpha: []}', (), 'empty axis'),
    ('axes: {}', (), 'axes: must be a non-empty mapping'),
    ('axes: {agent.flat.alpha: [0.1]}\ncolour: red', (), 'colour: unknown key'),
    ('axes: {agent.flat.alpha: [0.1, 0.3, 0.5]}', ('--sampler', 'grid', '--budget', '2'),
     'more than a budget of 2'),
    ('axes: {agent.flat.alpha: {uniform: [0.1, 0.3]}}', ('--sampler', 'grid'),
     'needs lists of values'),
    ('axes: {agent.flat.alpha: [0.1]}', ('--seeds', '5-1'), '--seeds'),
    ('axes: {agent.flat.alpha: [0.1]}', ('--last', '50', '--episodes', '40'), '--last'),
])
def test_a_bad_space_is_one_error_line_and_starts_nothing(tmp_path, body, flags, message):
    path = space(tmp_path, body + '\n')
    out = tmp_path / 'out'
    result = aj('tune', 'flat', '--space', path, *flags, '--out', str(out))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith('error: '), lines
    assert message in lines[0], lines[0]
    assert not out.exists()


def test_the_shipped_spaces_load():
    for learner in tune.LEARNERS:
        search = tune.make_search(learner)
        assert search.axes and all(a.key.split('.')[1] in tune.LEARNERS[learner]
                                   for a in search.axes)


def test_tpe_is_seeded_and_independent_of_the_workers_and_resumes(tmp_path):
    path = space(tmp_path, 'axes:\n  agent.flat.gamma: [0.9, 0.95, 0.99]\n'
                           '  agent.flat.alpha: {uniform: [0.05, 0.5]}\n')
    tables = []
    for workers in ('1', '2'):
        out = tmp_path / f'w{workers}'
        result = aj('tune', 'flat', '--space', path, '--sampler', 'tpe', '--budget', '5',
                    '--batch', '2', '--sampler-seed', '7', '--world', 'hall', '--episodes',
                    '6', '--max-steps', '200', '--seeds', '1-2', '--last', '3',
                    '--out', str(out), '--workers', workers)
        assert result.returncode == 0, result.stderr
        tables.append((out / TUNE_CSV).read_text())
    assert tables[0] == tables[1]
    assert len(rows(tmp_path / 'w1')) == 5
    again = aj('tune', 'flat', '--space', path, '--sampler', 'tpe', '--budget', '5', '--batch',
               '2', '--sampler-seed', '7', '--world', 'hall', '--episodes', '6',
               '--max-steps', '200', '--seeds', '1-2', '--last', '3',
               '--out', str(tmp_path / 'w1'), '--workers', '2')
    assert again.returncode == 0, again.stderr
    assert (tmp_path / 'w1' / TUNE_CSV).read_text() == tables[0]
    assert '(10 already done)' in again.stderr or '10/10 trials' in again.stderr, again.stderr
    other = aj('tune', 'flat', '--space', path, '--sampler', 'tpe', '--budget', '5', '--batch',
               '2', '--sampler-seed', '8', '--world', 'hall', '--episodes', '6',
               '--max-steps', '200', '--seeds', '1-2', '--last', '3',
               '--out', str(tmp_path / 'w1'))
    assert other.returncode == 2
    assert 'made with another spec: sampler_seed is 7 there, 8' in other.stderr, other.stderr
