"""Issue 17: `aj tune` searches a learner's open settings by its own return on tuning seeds;
`aj tune judge` searches the judge's open choices by Table 3's interjection rates.

The search prefers the better of two settings whose order is known; a space outside what may be
searched is one error line and starts nothing; the TPE sampler draws the same settings whatever
the number of workers; a tune resumes, and refuses a folder made by another search; the winner
is an --agent-config file (a --judge-config file for the judge), and `aj report` redraws the
table. The judge's score puts the rates closer to the paper's first, every setting runs the
eight Table 3 rows, and its table is the same with one worker or two."""

import csv
import json
import math
import re
import subprocess
import sys

import pytest

from aj_agent.agent_config import load
from aj_bringup import tune
from aj_bringup.presets import RunSpec
from aj_judge.level import LEVEL_DEFAULTS
from aj_analysis.tune_report import (NO_INTERJECTION, TUNE_CSV, WINNER_YAML, judge_score,
                                     paper_interjection_rates)
from aj_judge.presets import ROWS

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
    """gamma 0.3 (a horizon of about one action) against 0.99 (and the default's) on the hall:
    flat SARSA must look further ahead than the next step to find the goal."""
    path = space(tmp_path, 'axes:\n  agent.flat.gamma: [0.3, 0.99]\n')
    out = tmp_path / 'tune'
    result = aj('tune', 'flat', '--space', path, '--sampler', 'grid', '--budget', '3',
                *SMALL, '--out', str(out), '--workers', '2')
    assert result.returncode == 0, result.stderr
    table = rows(out)
    assert table[-1]['agent.flat.gamma'] == '0.3', table
    assert all(float(r['score']) > float(table[-1]['score']) for r in table[:-1])
    assert 'p0001' in [r['point'] for r in table]  # the base (the defaults) is always tried
    assert load(out / WINNER_YAML).flat.sarsa.gamma >= 0.99
    again = aj('report', str(out), '--out', str(tmp_path / 'redrawn'))
    assert again.returncode == 0, again.stderr
    assert (tmp_path / 'redrawn' / TUNE_CSV).read_text() == (out / TUNE_CSV).read_text()


@pytest.mark.parametrize('body, flags, message', [
    ('axes: {agent.flat.epsilon: [0.05, 0.9]}', (), 'fixed by the paper'),
    ('axes: {agent.tactician.q_init: [0.0]}', (), 'flat reads the sections flat'),
    ('axes: {agent.flat.range_thresholds: [[1.0, 2.5], [0.75, 1.5, 3.0]]}', (),
     'the paper fixes three range levels'),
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
    ('axes: {agent.flat.alpha: {uniform: [0.1, 0.3]}}', ('--sampler', 'one-at-a-time'),
     '--sampler one-at-a-time needs lists of values'),
    ('axes: {agent.flat.alpha: [0.1, 0.3, 0.5], agent.flat.gamma: [0.9, 0.99]}',
     ('--sampler', 'one-at-a-time', '--budget', '4'),
     'one-at-a-time search of .* has 4 settings besides the base, more than a budget of 4'),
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
    assert re.search(message, lines[0]), lines[0]
    assert not out.exists()


def test_one_at_a_time_sets_each_choice_alone_around_the_base():
    """The judge's shipped space, one choice changed at a time from the defaults: one setting
    per choice that differs from the base's, in the space's order, none twice."""
    search = tune.make_search('judge', sampler='one-at-a-time', budget=48)
    base = {a.key: tune._spelled(a, tune.current_value(search.base, a.key)) for a in search.axes}
    points = tune.drawn_points(search, base)
    expected = [dict(base, **{a.key: v}) for a in search.axes for v in a.values
                if v != base[a.key]]
    assert points == expected
    assert all(sum(p[k] != base[k] for k in base) == 1 for p in points)
    assert len(points) == sum(len(a.values) - 1 for a in search.axes)


def test_the_shipped_spaces_load():
    for learner in tune.LEARNERS:
        search = tune.make_search(learner)
        assert search.axes and all(a.key.split('.')[1] in tune.LEARNERS[learner]
                                   for a in search.axes)
    search = tune.make_search('judge')
    assert search.base.preset == 'shrl' and search.rows == ROWS == tuple(range(1, 9))
    keys = [a.key for a in search.axes]
    assert {'judge.tactician.state', 'judge.tactician.backup'} <= set(keys)
    assert all(k.startswith('judge.tactician.') and k.split('.')[2] in tune.JUDGE_OPEN
               for k in keys)
    base = {a.key: tune._spelled(a, tune.current_value(search.base, a.key))
            for a in search.axes}
    for axis in search.axes:  # the base (the defaults) is one of the space's settings
        assert base[axis.key] in axis.values


def test_the_judge_score_puts_the_rates_closer_to_the_papers_first():
    """Synthetic (interjections, actions) per Table 3 row: the paper's own rates score 0, a
    factor 2 off on every row (either way) -ln 2, 1.5 off ranks above 3 off."""
    paper = paper_interjection_rates(ROWS)
    actions = 100000

    def off_by(factors):
        return {r: (paper[r] * factors[r] * actions, actions) for r in ROWS}

    exact, rates = judge_score(off_by({r: 1.0 for r in ROWS}))
    assert exact == pytest.approx(0.0, abs=1e-12)
    assert rates == pytest.approx(paper)
    twice = judge_score(off_by({r: 2.0 for r in ROWS}))[0]
    mixed = judge_score(off_by({r: 2.0 if r % 2 else 0.5 for r in ROWS}))[0]
    assert twice == pytest.approx(-math.log(2)) and mixed == pytest.approx(-math.log(2))
    closer = judge_score(off_by({r: 1.5 for r in ROWS}))[0]
    farther = judge_score(off_by({r: 1 / 3 for r in ROWS}))[0]
    assert exact > closer > farther
    none = {r: (0, actions) for r in ROWS}  # no interjection: half of one over the actions
    score, rates = judge_score(none)
    assert rates == {r: NO_INTERJECTION / actions for r in ROWS}
    assert math.isfinite(score) and score < farther
    assert math.isnan(judge_score({**none, 1: (0, 0)})[0])


JUDGE_SMALL = ('--world', 'hall', '--episodes', '3', '--max-steps', '100', '--seeds', '1-2')


def test_tune_judge_runs_the_eight_rows_and_is_the_same_on_one_worker_or_two(tmp_path):
    """state ranges against full: keyed on the range bins alone, the judge meets few states and
    forgives them soon, while keyed on the full state it meets many new ones, each at j0; in
    these short runs both interject far more often than the paper's rows do, so ranges comes
    closer."""
    path = space(tmp_path, 'axes:\n  judge.tactician.state: [full, ranges]\n')
    tables = []
    for workers in ('1', '2'):
        out = tmp_path / f'w{workers}'
        result = aj('tune', 'judge', '--space', path, '--sampler', 'grid', '--budget', '2',
                    *JUDGE_SMALL, '--out', str(out), '--workers', workers)
        assert result.returncode == 0, result.stderr
        assert '32/32 trials done' in result.stderr, result.stderr
        tables.append((out / TUNE_CSV).read_text())
    assert tables[0] == tables[1]
    out = tmp_path / 'w1'
    table = rows(out)
    assert [(r['setting'], r['judge.tactician.state']) for r in table] == [
        ('s0002', 'ranges'), ('s0001', 'full')], table
    assert [r['points'] for r in table] == ['p0009-p0016', 'p0001-p0008']
    assert float(table[0]['score']) > float(table[1]['score'])
    paper = paper_interjection_rates(ROWS)
    for row in table:
        ours = {r: float(row[f'rate_row{r}']) for r in ROWS}
        assert all(float(row[f'paper_row{r}']) == pytest.approx(paper[r], rel=1e-5)
                   for r in ROWS)
        assert all(0 < ours[r] <= 1 for r in ROWS)
        expected = -sum(abs(math.log(ours[r] / paper[r])) for r in ROWS) / len(ROWS)
        assert float(row['score']) == pytest.approx(expected, rel=1e-4)
        assert float(row['collisions']) >= 0 and float(row['actions']) > 0  # shown, unscored
    points = json.loads((out / 'sweep.json').read_text())['points']
    assert [p['values']['judge_row'] for p in points] == list(ROWS) * 2
    spec = RunSpec(preset='shrl', judge_file=str(out / WINNER_YAML)).validate()
    assert spec.judge_options_of('tactician') == {'state': 'ranges'}
    again = aj('report', str(out), '--out', str(tmp_path / 'redrawn'))
    assert again.returncode == 0, again.stderr
    assert (tmp_path / 'redrawn' / TUNE_CSV).read_text() == tables[0]
    assert '| | paper |' in (out / 'TUNE.md').read_text()


#: Each choice of a judge space is checked alone around the base, then every combination:
#: with the defaults' every-bounce judge, battery_depleted is valid alone and only the
#: combination with unsafe_speed > 0 is not; with a speed threshold by default it is refused
#: alone already.
COMBINATION = ('axes: combination' if LEVEL_DEFAULTS['tactician']['unsafe_speed'] == 0
               else 'unsafe_speed: only with unsafe collision')


@pytest.mark.parametrize('learner, body, flags, message', [
    ('judge', 'axes: {judge.tactician.phi: [0.5]}', (), 'fixed by the paper (Table 3'),
    ('judge', 'axes: {judge.tactician.j0: [0.25, 0.95]}', (), 'fixed by the paper (Table 3'),
    ('judge', 'axes: {judge.tactician.lower_bound: [0.01]}', (), 'fixed by the paper'),
    ('judge', 'axes: {judge.rho: [2.0]}', (), 'axes: judge.rho: fixed by the paper'),
    ('judge', 'axes: {judge_row: [1, 2]}', (), 'every setting runs all eight Table 3 rows'),
    ('judge', 'axes: {agent.tactician.alpha: [0.2]}', (), "the judge's open choices only"),
    ('judge', 'axes: {world: [hall]}', (), "the judge's open choices only"),
    ('judge', 'axes: {judge.root.state: [full]}', (), 'judges the tactician level'),
    ('judge', 'axes: {judge.state: [ranges]}', (), 'name the level: judge.tactician.state'),
    ('judge', 'axes: {judge.tactician.state: [full, nope]}', (), 'axes: judge.tactician.state'),
    ('judge', 'axes: {judge.tactician.backup: [brake, constant]}', (),
     'backup_action: required with backup constant'),
    ('judge', 'axes: {judge.tactician.unsafe: [collision, battery_depleted], '
              'judge.tactician.unsafe_speed: [0.0, 1.0]}', (), COMBINATION),
    ('judge', 'axes: {judge.tactician.state: [full]}', ('--level', 'root'),
     '--level: the shrl preset judges the tactician level only'),
    ('judge', 'axes: {judge.tactician.state: [full]}', ('--last', '5'),
     '--last: not for aj tune judge'),
    ('flat', 'axes: {agent.flat.alpha: [0.1]}', ('--level', 'tactician'),
     '--level: only for aj tune judge'),
])
def test_a_bad_judge_space_is_one_error_line_and_starts_nothing(tmp_path, learner, body, flags,
                                                                message):
    path = space(tmp_path, body + '\n')
    out = tmp_path / 'out'
    result = aj('tune', learner, '--space', path, *flags, '--out', str(out))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith('error: '), lines
    assert message in lines[0], lines[0]
    assert path in lines[0] or message.startswith('--')
    assert not out.exists()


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
