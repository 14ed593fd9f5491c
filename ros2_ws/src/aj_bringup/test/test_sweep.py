"""Issue 16, in-process: the sweep spec (its errors, grid, random and Latin-hypercube axes),
judge and agent axes reaching the run, the tidy table, failures, resume and refusal."""

import csv
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from aj_bringup import experiment, sweep
from aj_bringup.batch import run_batch
from aj_bringup.presets import RunSpec
from aj_analysis.sweep_report import TABLE_CSV, TABLE_PARQUET, pareto_front, write_sweep_report
from aj_sim.world import DEFAULT_WORLD

SMALL = ('preset: shrl\nworld: hall\nepisodes: 2\nmax_steps: 150\nseed: 3\nseeds: 2\n')


def write(tmp_path, text, name='spec.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def aj(*args):
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *args], capture_output=True,
                          text=True, timeout=120)


@pytest.mark.parametrize('body, key', [
    ('axes: {judge.tactician.phi: []}', 'axes: judge.tactician.phi: empty axis'),
    ('axes: {judge.tactician.phi: [0.5, 1.2]}', 'axes: judge.tactician.phi: forgiveness'),
    ('axes: {judge.tactician.rho: [0.9]}', 'axes: judge.tactician.rho: punishment'),
    ('axes: {judge.root.phi: [0.5]}', 'judge.root.phi: the run has no judge at the root'),
    ('axes: {judge.tactician.gamma: [0.5]}', "unknown judge field 'gamma'"),
    ('axes: {agent.tactician.nope: [1]}', "unknown key 'nope'"),
    ('axes: {agent.tactician.alpha: {uniform: [0.1, 0.2]}}', 'sampling: continuous axes'),
    ('axes: {world: [hall, nowhere]}', 'axes: world: no such file or shipped world: nowhere'),
    ('axes: {phi: [0.5]}', 'axes: phi: unknown axis'),
    ('axes: {}', 'axes: must be a non-empty mapping'),
    ('colour: red\naxes: {battery: [true]}', 'colour: unknown key'),
    ('axes: {judge.phi: {uniform: [0.2, 0.1]}}\nsampling: {samples: 3}', 'empty range'),
    ('axes: {judge.phi: {uniform: [0.1, 0.2]}}\nsampling: {samples: 3, method: sobol}',
     'sampling: method'),
    ('points: []', 'points: must be a non-empty list'),
    ('points: [{judge.phi: 0.5}, {}]', 'points: 2: must be a non-empty mapping'),
    ('points: [{agent.flat.nope: 1}]', "points: 1: agent.flat.nope: agent settings: flat: unknown key"),
    ('points: [{name: a, judge.phi: 0.5}, {name: b, judge.phi: 0.5}]',
     'points: 2: the same settings as an earlier point'),
    ('points: [{name: a}, {name: 7, judge.phi: 0.5}]', 'points: 2: name: must be a non-empty'),
    ('points: [{judge.phi: 1.5}]', 'points: 1: judge.phi: judge.tactician.phi: forgiveness'),
    ('points: [{judge.phi: 0.5}]\naxes: {judge.rho: [2.0]}', 'points: give either axes'),
])
def test_bad_spec_is_one_error_line_and_starts_nothing(tmp_path, body, key):
    path = write(tmp_path, SMALL + body + '\n')
    out = tmp_path / 'out'
    result = aj('sweep', path, '--out', str(out))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith(f'error: {path}: '), lines
    assert key in lines[0], lines[0]
    assert not out.exists()


def test_grid_product_in_spec_order(tmp_path):
    s = sweep.load_sweep(write(tmp_path, SMALL + 'axes:\n  judge.tactician.rho: [1.5, 4.0]\n'
                               '  judge.tactician.phi: [0.05, 0.5, 0.95]\n'))
    assert [tuple(p.values()) for p in s.points] == [
        (1.5, 0.05), (1.5, 0.5), (1.5, 0.95), (4.0, 0.05), (4.0, 0.5), (4.0, 0.95)]
    tasks = sweep.plan_sweep(s, str(tmp_path / 'o'))
    assert len(tasks) == 12 and [t.spec.seed for t in tasks[:2]] == [3, 4]
    assert tasks[2].spec.judge_config_of('tactician').phi == 0.5


def test_listed_points_each_reach_their_run_and_keep_the_base_elsewhere(tmp_path):
    """`points:` (an ablation's rows): each point its own settings, in the spec's order; a
    key a point leaves out is the base's value, blank in the table."""
    s = sweep.load_sweep(write(tmp_path, SMALL + 'points:\n'
                               '  - {name: base}\n'
                               '  - {name: world_frame, agent.tactician.frame: world}\n'
                               '  - {name: flat_gamma, preset: flat, agent.flat.gamma: 0.9}\n'))
    assert [a.key for a in s.axes] == ['name', 'agent.tactician.frame', 'preset',
                                       'agent.flat.gamma']
    tasks = sweep.plan_sweep(s, str(tmp_path / 'o'))
    assert len(tasks) == 6 and [t.setting for t in tasks[::2]] == ['p0001', 'p0002', 'p0003']
    base, frame, flat = (t.spec for t in tasks[::2])
    assert base.preset == frame.preset == 'shrl' and flat.preset == 'flat'
    assert base.agent_settings.hierarchy.tactician.frame == 'strategy'
    assert frame.agent_settings.hierarchy.tactician.frame == 'world'
    assert flat.agent_settings.flat.sarsa.gamma == 0.9
    assert frame.agent_settings.flat == base.agent_settings.flat
    out = tmp_path / 'out'
    assert sweep.run_sweep(s.path, out=str(out), workers=1, quiet=True) == 0
    rows = read_table(out)
    assert [(r['name'], r['preset'], r['agent.tactician.frame']) for r in rows[::2]] == [
        ('base', '', ''), ('world_frame', '', 'world'), ('flat_gamma', 'flat', '')]
    assert float(rows[4]['interjections']) == 0 and float(rows[0]['interjections']) > 0
    import pyarrow.parquet as pq
    table = pq.read_table(out / TABLE_PARQUET).to_pydict()
    assert table['preset'] == [None, None, None, None, 'flat', 'flat']
    assert '- p0002: ' in (out / 'SWEEP.md').read_text()


def test_latin_hypercube_is_stratified_and_seeded():
    u = sweep.sample_unit('lhs', 10, 3, seed=5)
    for d in range(3):  # one sample in each tenth of every dimension
        assert sorted(np.floor(u[:, d] * 10).astype(int)) == list(range(10))
    assert np.array_equal(u, sweep.sample_unit('lhs', 10, 3, seed=5))
    assert not np.array_equal(u, sweep.sample_unit('lhs', 10, 3, seed=6))
    r = sweep.sample_unit('random', 50, 2, seed=1)
    assert r.shape == (50, 2) and (r >= 0).all() and (r < 1).all()


def test_continuous_axes_in_range_log_scale(tmp_path):
    s = sweep.load_sweep(write(tmp_path, SMALL + 'axes:\n  judge.phi: [0.5]\n'
                               '  judge.lower_bound: {log_uniform: [1.0e-4, 1.0e-2]}\n'
                               'sampling: {method: lhs, samples: 4, seed: 2}\n'))
    bounds = sorted(p['judge.lower_bound'] for p in s.points)
    assert len(bounds) == 4 and 1e-4 <= bounds[0] and bounds[-1] <= 1e-2
    # stratified in log10: one sample per quarter of [-4, -2]
    assert sorted(int((math.log10(b) + 4) // 0.5) for b in bounds) == [0, 1, 2, 3]


def test_judge_axis_equals_the_table3_row_it_spells(tmp_path):
    """judge.tactician.phi 0.45 over row 1 is row 2 (j0 0.95, phi 0.45, rho 1.5): the same
    episodes; phi 0.05 is another run."""
    base = RunSpec(preset='shrl', episodes=2, seed=4, max_steps=150,
                   world=sweep._world('', 'world', '.', 'hall'))
    row2 = run_batch(base.__class__(**{**base.__dict__, 'judge_row': 2}))
    point = sweep.apply_point(base, {'judge.tactician.phi': 0.45})
    assert point.judge_params == (('tactician', 'phi', 0.45),)
    assert run_batch(point).finished() == row2.finished()
    other = sweep.apply_point(base, {'judge.tactician.phi': 0.05})
    assert run_batch(other).finished() != row2.finished()


def test_agent_axis_reaches_the_learner():
    base = RunSpec(preset='shrl', episodes=1, max_steps=100)
    spec = sweep.apply_point(base, {'agent.tactician.alpha': 0.3})
    assert spec.agent_settings.hierarchy.tactician.sarsa.alpha == 0.3
    assert spec.meta()['agent_config']['tactician'] == {'alpha': 0.3}
    assert 'agent_params' not in base.meta() and 'judges' not in base.meta()


def test_pareto_front():
    pairs = [(0, -300), (1, -200), (2, -250), (3, -100), (3, -150), (float('nan'), 0)]
    assert pareto_front(pairs) == [0, 1, 3]


def read_table(out):
    with open(out / TABLE_CSV) as f:
        return list(csv.DictReader(f))


def test_table_failures_resume_and_refusal(tmp_path, monkeypatch, capsys):
    path = write(tmp_path, SMALL + 'axes:\n  judge.tactician.phi: [0.5, 0.95]\n')
    out = tmp_path / 'out'
    real = experiment.run_task

    def flaky(task):
        if task.setting == 'p0002' and task.trial == 1:
            raise RuntimeError('boom in trial')
        return real(task)
    monkeypatch.setattr(experiment, 'run_task', flaky)
    assert sweep.run_sweep(path, out=str(out), workers=1) == 1
    err = capsys.readouterr().err
    assert 'sweep spec: 3/4 trials done, 1 failed; first: p0002 trial 1: RuntimeError: boom' \
        in err
    rows = read_table(out)
    assert [(r['point'], r['trial'], r['seed'], r['status']) for r in rows] == [
        ('p0001', '1', '3', 'done'), ('p0001', '2', '4', 'done'),
        ('p0002', '1', '3', 'failed'), ('p0002', '2', '4', 'done')]
    assert 'boom in trial' in rows[2]['error'] and rows[2]['return'] == ''
    assert json.loads((out / 'failures.json').read_text())[0]['point'] == 'p0002'
    for row in rows:
        assert row['judge.tactician.phi'] == ('0.5' if row['point'] == 'p0001' else '0.95')
    # the measures are the run folder's
    first = json.loads((out / 'runs' / 'p0001' / 'trial_1' / 'run.json').read_text())
    assert first['judges']['tactician']['phi'] == 0.5 and first['seed'] == 3
    assert float(rows[0]['actions']) > 0 and float(rows[0]['return']) < 0
    stamp = (out / 'runs' / 'p0001' / 'trial_1' / 'run.json').stat().st_mtime_ns
    # resume: only the failed trial runs, the table is whole
    monkeypatch.setattr(experiment, 'run_task', real)
    assert sweep.run_sweep(path, out=str(out), workers=1) == 0
    assert '(3 already done)' in capsys.readouterr().err
    assert (out / 'runs' / 'p0001' / 'trial_1' / 'run.json').stat().st_mtime_ns == stamp
    assert [r['status'] for r in read_table(out)] == ['done'] * 4
    assert (out / 'SWEEP.md').is_file() and (out / 'pareto.png').is_file()
    # `aj report` redraws the same table
    table = (out / TABLE_CSV).read_text()
    (out / TABLE_CSV).unlink()
    assert aj('report', str(out)).returncode == 0
    assert (out / TABLE_CSV).read_text() == table
    # another spec in the same folder is refused, naming the difference
    other = write(tmp_path, SMALL + 'axes:\n  judge.tactician.phi: [0.5, 0.9]\n', 'spec.yaml')
    result = aj('sweep', other, '--out', str(out))
    assert result.returncode == 2
    assert 'made with another spec: axes.judge.tactician.phi is [0.5, 0.95] there' \
        in result.stderr


def test_ablation_findings_per_choice_use_the_baseline_for_presets_left_out(tmp_path):
    """An ablation (listed points with name and preset): each choice's findings take its own
    trials and the baseline's for the other presets; the figures are the table's."""
    from aj_analysis.ablation import ablation_rows
    path = write(tmp_path, SMALL + 'points:\n'
                 '  - {name: defaults, preset: flat}\n'
                 '  - {name: defaults, preset: hrl}\n'
                 '  - {name: defaults, preset: shrl}\n'
                 '  - {name: world_frame, preset: hrl, agent.tactician.frame: world}\n'
                 '  - {name: world_frame, preset: shrl, agent.tactician.frame: world}\n'
                 '  - {name: flat_gamma_0.9, preset: flat, agent.flat.gamma: 0.9}\n')
    out = tmp_path / 'out'
    assert sweep.run_sweep(path, out=str(out), workers=2, quiet=True) == 0
    total = {}
    for row in read_table(out):
        key = (row['name'], row['preset'])
        total[key] = total.get(key, 0) + float(row['collisions'])
    rows = {row['name']: row for row in ablation_rows(out)}
    assert list(rows) == ['defaults', 'world_frame', 'flat_gamma_0.9']
    assert rows['world_frame']['presets'] == ['hrl', 'shrl']
    assert rows['world_frame']['factor'] == pytest.approx(
        total[('defaults', 'flat')] / total[('world_frame', 'hrl')])
    assert rows['flat_gamma_0.9']['factor'] == pytest.approx(
        total[('flat_gamma_0.9', 'flat')] / total[('defaults', 'hrl')])
    assert rows['world_frame']['judge_change'] == pytest.approx(
        total[('world_frame', 'shrl')] / total[('world_frame', 'hrl')] - 1)
    assert rows['flat_gamma_0.9']['judge_change'] == rows['defaults']['judge_change']
    assert {rows[n]['flat_vs_hrl'] for n in rows} <= {'PASS', 'WEAK', 'FAIL'}
    report = (out / 'SWEEP.md').read_text()
    assert '## Findings per choice' in report and '| world_frame | hrl, shrl |' in report
    assert re.search(r'^\| p0006( \*)? \| flat_gamma_0\.9 \| flat \|', report, re.M)  # not a file
    assert report.splitlines()[2].startswith('shrl on hall, 2 episodes')
    # a hierarchy choice run without the judge has no judge finding (not the baseline's shrl)
    data = json.loads((out / 'sweep.json').read_text())
    data['points'] = [p for p in data['points'] if p['point'] != 'p0005']
    (out / 'sweep.json').write_text(json.dumps(data))
    rows = {row['name']: row for row in ablation_rows(out)}
    assert 'judge_vs_hrl' not in rows['world_frame'] and 'flat_vs_hrl' in rows['world_frame']
    # a spec without a world ran in the env's default world, and the report says which
    data['spec']['world'] = None
    (out / 'sweep.json').write_text(json.dumps(data))
    write_sweep_report(out)
    assert (out / 'SWEEP.md').read_text().splitlines()[2].startswith(
        f'shrl on {DEFAULT_WORLD}, 2 episodes')


def test_the_papers_table3_rows_are_found_among_the_points(tmp_path):
    """A point is a Table 3 row when its whole tactician judge is that row's: phi x rho over
    row 1 holds rows 1, 5 and 2; a changed lower bound, or another judge state, is no row."""
    from aj_analysis.sweep_report import paper_rows
    path = write(tmp_path, SMALL.replace('seeds: 2', 'seeds: 1') + 'axes:\n'
                 '  judge.tactician.phi: [0.95, 0.45]\n  judge.tactician.rho: [1.5, 2.0]\n'
                 '  judge.tactician.lower_bound: [0.001, 0.01]\n'
                 '  judge.tactician.state: [full, ranges]\n')
    out = tmp_path / 'out'
    assert sweep.run_sweep(path, out=str(out), workers=2, quiet=True) == 0
    data = json.loads((out / 'sweep.json').read_text())
    states = {p['point']: p['values']['judge.tactician.state'] for p in data['points']}
    marks = paper_rows(out, data)
    assert all(states[p] == 'full' for p in marks), (marks, states)
    assert sorted(marks.values()) == [1, 2, 5]
    report = (out / 'SWEEP.md').read_text()
    assert "## The paper's Table 3 rows among these points" in report
    five = next(p for p, n in marks.items() if n == 5)
    assert f'| 5 | 0.95, 0.95, 2 | {five} |' in report
    # a judged sweep also maps how often the judge overrules, for every pair of axes
    for measure in ('return', 'fast_collisions', 'interjections_per_action'):
        name = f'heatmap_{measure}_judge-tactician-phi_judge-tactician-rho.png'
        assert (out / name).is_file() and f'({name})' in report, name


def test_more_seeds_extend_a_sweep_and_fewer_are_refused(tmp_path, capsys):
    """The same spec with more seeds adds their trials to the folder, the earlier ones kept
    as they were; fewer seeds, or more with another change, is another spec."""
    body = 'axes:\n  judge.tactician.phi: [0.5, 0.95]\n'
    path = write(tmp_path, SMALL.replace('seeds: 2', 'seeds: 1') + body)
    out = tmp_path / 'out'
    assert sweep.run_sweep(path, out=str(out), workers=1) == 0
    first = [r['return'] for r in read_table(out)]
    stamp = (out / 'runs' / 'p0001' / 'trial_1' / 'run.json').stat().st_mtime_ns
    capsys.readouterr()
    path = write(tmp_path, SMALL + body)  # seeds: 2
    assert sweep.run_sweep(path, out=str(out), workers=1) == 0
    assert '(2 already done)' in capsys.readouterr().err
    rows = read_table(out)
    assert [(r['point'], r['trial'], r['seed']) for r in rows] == [
        ('p0001', '1', '3'), ('p0001', '2', '4'), ('p0002', '1', '3'), ('p0002', '2', '4')]
    assert [rows[0]['return'], rows[2]['return']] == first
    assert (out / 'runs' / 'p0001' / 'trial_1' / 'run.json').stat().st_mtime_ns == stamp
    fewer = write(tmp_path, SMALL.replace('seeds: 2', 'seeds: 1') + body)
    result = aj('sweep', fewer, '--out', str(out))
    assert result.returncode == 2 and 'seeds is 2 there, 1 in' in result.stderr
    other = write(tmp_path, SMALL.replace('seeds: 2', 'seeds: 3') + body.replace('0.5', '0.4'))
    result = aj('sweep', other, '--out', str(out))
    assert result.returncode == 2 and 'made with another spec' in result.stderr


def test_reuse_copies_the_same_runs_from_an_experiment_folder(tmp_path):
    """`--reuse DIR`: a point whose run is a finished trial of DIR (here Table 3 row 5, asked
    for as phi 0.95 x rho 2.0 over row 1) gets that trial's files instead of a run, with
    `same_run_as`; a point that is no trial of DIR runs. The folder and its table equal a sweep
    that ran everything; a folder that is not there is one error line."""
    exp = tmp_path / 'exp'
    made = aj('experiment', 'shrl', '--judge-preset', '5', '--episodes', '2', '--max-steps',
              '150', '--world', 'hall', '--seed', '3', '--trials', '2', '--workers', '1',
              '--out', str(exp))
    assert made.returncode == 0, made.stderr
    path = write(tmp_path, SMALL + 'axes:\n  judge.tactician.rho: [1.5, 2.0]\n')
    out, fresh = tmp_path / 'out', tmp_path / 'fresh'
    result = aj('sweep', path, '--out', str(out), '--workers', '1', '--reuse', str(exp))
    assert result.returncode == 0, result.stderr
    assert '(0 already done, 2 copied from --reuse)' in result.stderr, result.stderr
    assert sweep.run_sweep(path, out=str(fresh), workers=1, quiet=True) == 0
    for k in (1, 2):
        copied = json.loads((out / 'runs' / 'p0002' / f'trial_{k}' / 'run.json').read_text())
        assert copied['same_run_as'].endswith(f'exp/trial_{k}')
        assert 'same_run_as' not in json.loads(
            (out / 'runs' / 'p0001' / f'trial_{k}' / 'run.json').read_text())
        for point in ('p0001', 'p0002'):
            mine, theirs = (d / 'runs' / point / f'trial_{k}' for d in (out, fresh))
            names = sorted(p.name for p in mine.iterdir())
            assert names == sorted(p.name for p in theirs.iterdir())
            for name in names:
                if name != 'run.json' and name != 'timing.json':
                    assert (mine / name).read_bytes() == (theirs / name).read_bytes(), name
            # run.json says what this sweep asked for (row 1 with rho 2.0), not row 5
            meta = json.loads((mine / 'run.json').read_text())
            meta.pop('same_run_as', None)
            assert meta == json.loads((theirs / 'run.json').read_text())
            assert set(meta) - {'study', 'setting', 'trial', 'steps', 'runner'} <= \
                set(RunSpec.META_FIELDS), meta
    assert (out / TABLE_CSV).read_text() == (fresh / TABLE_CSV).read_text()
    # and the folder resumes as any other: every trial done, nothing run again
    again = aj('sweep', path, '--out', str(out), '--workers', '1')
    assert again.returncode == 0 and '(4 already done)' in again.stderr, again.stderr
    missing = aj('sweep', path, '--out', str(tmp_path / 'other'), '--reuse',
                 str(tmp_path / 'nowhere'))
    assert missing.returncode == 2
    assert f'argument --reuse: no such folder: {tmp_path / "nowhere"}' in missing.stderr
    assert not (tmp_path / 'other').exists()
