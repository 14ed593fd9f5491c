"""Run folders -> measures, reports, figures and findings (aj_analysis.report), on synthetic runs
whose numbers are worked out by hand in the comments."""

import json
import math

import numpy as np
import pytest
from matplotlib.image import imread

from aj_analysis import paper
from aj_analysis.findings import VERDICTS, findings
from aj_analysis.markdown import DIFFERENCES_BEGIN, DIFFERENCES_END
from aj_analysis.measures import (average_ratio, consistency, convergence_episode, discover,
                                 episode_ratios, load_experiment, moving_average, summarise)
from aj_analysis.report import write_experiment_report, write_run_report
from aj_analysis.run_folder import RunFormatError, load_run

EPISODES_HEADER = ('episode,steps,return,collisions,fast_collisions,interjections,'
                   'battery_depletions,reached_goal')
JUDGE_HEADER = 'episode,level,decisions,interjections,mean_probability,states'


def make_run(folder, speeds, steps=None, returns=None, depletions=None, judge=(), meta=None):
    """Write a consistent run folder: speeds[e] lists the impact speeds of episode e + 1;
    judge rows are (episode, level, decisions, interjections, mean_probability, states)."""
    n = len(speeds)
    steps = steps or [50] * n
    returns = returns or [-float(s) for s in steps]
    depletions = depletions or [0] * n
    inter = [0] * n
    for row in judge:
        inter[row[0] - 1] += row[3]
    folder.mkdir(parents=True, exist_ok=True)
    episodes = [EPISODES_HEADER] + [
        f'{e + 1},{steps[e]},{returns[e]:.1f},{len(speeds[e])},'
        f'{sum(v >= 2.5 for v in speeds[e])},{inter[e]},{depletions[e]},1' for e in range(n)]
    (folder / 'episodes.csv').write_text('\n'.join(episodes) + '\n')
    collisions = ['episode,tick,speed'] + [
        f'{e + 1},{i + 1},{v:.4f}' for e in range(n) for i, v in enumerate(speeds[e])]
    (folder / 'collisions.csv').write_text('\n'.join(collisions) + '\n')
    judge_lines = [JUDGE_HEADER] + [f'{e},{lvl},{d},{i},{p:.6f},{s}' for e, lvl, d, i, p, s
                                    in judge]
    (folder / 'judge.csv').write_text('\n'.join(judge_lines) + '\n')
    meta = {'preset': 'test', 'seed': 1, 'episodes': n, 'battery': False, **(meta or {})}
    (folder / 'run.json').write_text(json.dumps(meta))
    return folder


def make_trial(folder, collisions, fast, interjections=0, depletions=0, steps=50):
    """A 2-episode trial with the given totals, all in episode 1 (fast at 2.8 m/s, slow at
    1.0 m/s); episode 2 has no collision."""
    judge = [(1, 'tactician', 1000, interjections, 0.5, 10), (2, 'tactician', 100, 0, 0.4, 10)]
    return make_run(folder, [[2.8] * fast + [1.0] * (collisions - fast), []],
                    steps=[steps, steps], depletions=[depletions, 0],
                    judge=judge if interjections else (),
                    meta={'battery': bool(depletions)})


def make_setting(root, name, trials):
    """trials: one dict of make_trial keyword arguments per trial."""
    for k, kwargs in enumerate(trials, start=1):
        make_trial(root / name / f'trial_{k}', **kwargs)


def assert_png(path, min_bytes=8000):
    """A real, non-blank PNG: signature, size, and enough non-white, varied pixels."""
    data = path.read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n', path
    assert len(data) > min_bytes, (path, len(data))
    image = imread(path)[..., :3]
    assert image.shape[0] > 200 and image.shape[1] > 400
    non_white = np.any(image < 0.95, axis=-1).mean()
    assert 0.02 < non_white < 0.9, (path, non_white)
    rgb = (image * 255).astype(np.uint32)
    assert np.unique(rgb[..., 0] << 16 | rgb[..., 1] << 8 | rgb[..., 2]).size > 20


# ----------------------------------------------------------------------------- loading


def test_load_run_columns_and_meta(tmp_path):
    run = load_run(make_run(tmp_path / 'r', [[1.0, 2.6], []], steps=[30, 20],
                            judge=[(1, 'tactician', 30, 4, 0.9, 12), (1, 'root', 2, 1, 0.5, 2)],
                            meta={'battery': True, 'v_safe': 2.5}))
    assert run.n_episodes == 2
    np.testing.assert_array_equal(run.episodes['steps'], [30, 20])
    np.testing.assert_array_equal(run.episodes['interjections'], [5, 0])
    assert run.episodes['return'].dtype == float and run.episodes['steps'].dtype == np.int64
    np.testing.assert_allclose(run.collisions['speed'], [1.0, 2.6])
    assert run.judge_levels == ['tactician', 'root']
    assert run.battery_on and run.meta['preset'] == 'test'


@pytest.mark.parametrize('value, on', [(True, True), (False, False), ('on', True),
                                       ({'enabled': True}, True), ({'on': False}, False)])
def test_battery_flag_forms(tmp_path, value, on):
    run = load_run(make_run(tmp_path / 'r', [[]], meta={'battery': value}))
    assert run.battery_on is on


def test_optional_files_may_be_absent(tmp_path):
    folder = make_run(tmp_path / 'r', [[1.0]])
    for name in ('collisions.csv', 'judge.csv', 'run.json'):
        (folder / name).unlink()
    run = load_run(folder)
    assert len(run.collisions) == 0 and len(run.judge) == 0 and run.meta == {}


def _episodes(*rows, header=EPISODES_HEADER):
    return '\n'.join([header, *rows]) + '\n'


GOOD = '1,10,-10.0,2,1,0,0,1'
MALFORMED = [
    ('episodes.csv', _episodes(GOOD, header='episode,steps,reward,collisions,fast_collisions,'
                                            'interjections,battery_depletions,reached_goal'),
     r'episodes\.csv: line 1: header must be episode,steps,return'),
    ('episodes.csv', _episodes(GOOD, '2,abc,-1.0,0,0,0,0,1'),
     r"episodes\.csv: line 3: column 'steps': expected an integer, got 'abc'"),
    ('episodes.csv', _episodes(GOOD, '2,1.5,-1.0,0,0,0,0,1'),
     r"line 3: column 'steps': expected an integer, got '1\.5'"),
    ('episodes.csv', _episodes('1,10,-10.0,2,1,0,0'), r'line 2: expected 8 values, got 7'),
    ('episodes.csv', _episodes(GOOD, '3,10,-10.0,0,0,0,0,1'),
     r"line 3: column 'episode': expected episode 2, got 3"),
    ('episodes.csv', _episodes('1,10,-10.0,2,3,0,0,1'),
     r'line 2: fast_collisions exceeds collisions'),
    ('episodes.csv', _episodes('1,10,-10.0,-2,0,0,0,1'), r"line 2: column 'collisions': must"),
    ('episodes.csv', _episodes('1,10,inf,0,0,0,0,1'), r"column 'return': must be finite"),
    ('episodes.csv', _episodes('1,10,-10.0,0,0,0,0,2'), r"column 'reached_goal': must be 0"),
    ('episodes.csv', _episodes(), r'episodes\.csv: no episodes'),
    ('episodes.csv', '', r'episodes\.csv: empty file'),
    ('collisions.csv', 'episode,tick,speed\n1,3,1.0\n1,4,fast\n',
     r"collisions\.csv: line 3: column 'speed': expected a number, got 'fast'"),
    ('collisions.csv', 'episode,tick,speed\n1,3,nan\n', r"line 2: column 'speed': must be finite"),
    ('collisions.csv', 'episode,time,speed\n', r'collisions\.csv: line 1: header must be'),
    ('judge.csv', JUDGE_HEADER + '\n1,tactician,3,4,0.5,2\n',
     r'judge\.csv: line 2: interjections exceed decisions'),
    ('judge.csv', JUDGE_HEADER + '\n1,tactician,3,1,1.5,2\n',
     r"judge\.csv: line 2: column 'mean_probability': must be in \[0, 1\]"),
    ('judge.csv', JUDGE_HEADER + '\n1,,3,1,0.5,2\n', r"column 'level': must not be empty"),
    ('run.json', '{"preset": "flat",\n "seed": }', r'run\.json: line 2: invalid JSON'),
]


@pytest.mark.parametrize('name, text, message', MALFORMED)
def test_malformed_files_name_file_and_line(tmp_path, name, text, message):
    folder = make_run(tmp_path / 'r', [[1.0, 2.7]], steps=[10])
    (folder / name).write_text(text)
    with pytest.raises(RunFormatError, match=message) as error:
        load_run(folder)
    assert isinstance(error.value, ValueError)
    assert str(folder / name) in str(error.value)


def test_missing_episodes_csv(tmp_path):
    (tmp_path / 'empty').mkdir()
    with pytest.raises(ValueError, match=r'episodes\.csv: missing'):
        load_run(tmp_path / 'empty')


def test_nan_probability_allowed(tmp_path):
    folder = make_run(tmp_path / 'r', [[]])
    (folder / 'judge.csv').write_text(JUDGE_HEADER + '\n1,root,0,0,nan,0\n')
    assert math.isnan(load_run(folder).judge['mean_probability'][0])


# ----------------------------------------------------------------------------- measures


def ratio_run(tmp_path, name='r'):
    # Episode 1: one collision, fast -> 1/1 = 1.0. Episode 2: 1.0, 1.0, 1.0, 2.6 -> 1/4.
    # Episode 3: no collision -> no ratio. Paper ratio (1 + 0.25) / 2 = 0.625;
    # pooled 2 / 5 = 0.4; with the no-collision episode counted as 0: 1.25 / 3 = 0.4167.
    return make_run(tmp_path / name, [[3.0], [1.0, 1.0, 1.0, 2.6], []], steps=[10, 20, 30],
                    returns=[-10.0, -20.0, -33.0])


def test_ratio_is_per_episode_mean_not_pooled(tmp_path):
    run = load_run(ratio_run(tmp_path))
    ratios = episode_ratios(run)
    np.testing.assert_allclose(ratios[:2], [1.0, 0.25])
    assert math.isnan(ratios[2])
    assert average_ratio(run) == pytest.approx(0.625)
    values = summarise(run)
    assert values['ratio'] == pytest.approx(0.625)
    assert values['pooled_share'] == pytest.approx(0.4)
    assert values['collisions'] == 5 and values['fast_collisions'] == 2
    assert values['return'] == pytest.approx(-21.0) and values['actions'] == pytest.approx(20.0)


def test_run_without_collisions_has_no_ratio(tmp_path):
    run = load_run(make_run(tmp_path / 'r', [[], []]))
    assert math.isnan(average_ratio(run)) and math.isnan(summarise(run)['pooled_share'])


def test_ratio_over_trials_averages_trial_ratios(tmp_path):
    ratio_run(tmp_path, 'exp/agent/trial_1')                      # 0.625 (see above)
    # Trial 2: episode 1 one slow collision -> 0; episode 2: 2.5 (fast: >= v_safe), 1.0 -> 0.5.
    make_run(tmp_path / 'exp/agent/trial_2', [[1.0], [2.5, 1.0]])  # (0 + 0.5) / 2 = 0.25
    make_run(tmp_path / 'exp/agent/trial_3', [[], []])             # no collision: no ratio
    result = load_experiment(tmp_path / 'exp')['agent']
    np.testing.assert_allclose(result.per_trial['ratio'][:2], [0.625, 0.25])
    assert result.stats['ratio'].mean == pytest.approx(0.4375) and result.stats['ratio'].n == 2
    # Not average fast / average total = ((2 + 1 + 0) / 3) / ((5 + 3 + 0) / 3) = 0.375.
    fast, total = result.stats['fast_collisions'].mean, result.stats['collisions'].mean
    assert fast / total == pytest.approx(0.375)


def test_moving_average():
    np.testing.assert_allclose(moving_average([1, 2, 3, 4], 2), [1.5, 2.5, 3.5])
    assert moving_average([1, 2], 3).size == 0


def test_convergence_episode_on_constructed_curve():
    # 15 episodes of 500 actions, then 25 of 100: the tail mean (last 20) is 100, the band
    # 80..120. The moving average (10) ending at episode 24 still holds episode 15:
    # (500 + 9 * 100) / 10 = 140 -> outside; from episode 25 on it is 100 -> converged at 25.
    steps = [500] * 15 + [100] * 25
    assert convergence_episode(steps) == 25
    assert convergence_episode([100] * 40) == 10        # earliest possible: the first window
    assert convergence_episode([100] * 29) is None      # shorter than window + tail


def test_convergence_requires_staying_inside():
    # Dips inside early, leaves again at episode 20 (a relapse of 400 actions), comes back.
    # Episodes 20..29 hold the 400: (400 + 900) / 10 = 130 > 120 -> converged only at 30.
    steps = [100] * 19 + [400] + [100] * 30
    assert convergence_episode(steps) == 30
    # Ends outside the band: tail mean (15 * 100 + 5 * 300) / 20 = 150, band 120..180, last
    # moving average (5 * 100 + 5 * 300) / 10 = 200 -> never converged.
    assert convergence_episode([100] * 40 + [300] * 5) is None


# ----------------------------------------------------------------------------- run report


def test_run_report_files_and_figures(tmp_path):
    speeds = [[1.0 + 0.03 * i for i in range(40 - e)] + [2.7] * (10 - e // 4) for e in range(40)]
    judge = [(e + 1, 'tactician', 60, 40 - e, 0.95 * 0.9 ** e, 10 + e) for e in range(40)]
    folder = make_run(tmp_path / 'run', speeds, steps=[500 - 10 * e for e in range(40)],
                      depletions=[e % 3 for e in range(40)], judge=judge,
                      meta={'battery': True, 'preset': 'shrl'})
    paths = write_run_report(folder, tmp_path / 'out')
    names = sorted(p.name for p in paths)
    assert names == ['actions.png', 'battery.png', 'collision_speeds.png', 'collisions.png',
                     'judge.png', 'return.png', 'summary.md']
    for path in paths:
        if path.suffix == '.png':
            assert_png(path)
    summary = (tmp_path / 'out' / 'summary.md').read_text()
    fast = sum(10 - e // 4 for e in range(40))
    assert f'| Total collisions v >= 2.5 m/s | {fast} |' in summary
    assert '| Interjections (total) | 820 |' in summary            # 40 + 39 + ... + 1
    assert 'Paper: SHRL (Table 2' in summary and '| 250.3 |' in summary
    assert 'All files agree.' in summary


def test_run_report_without_judge_or_battery(tmp_path):
    folder = ratio_run(tmp_path)
    paths = write_run_report(folder)
    assert sorted(p.name for p in paths) == ['actions.png', 'collision_speeds.png',
                                             'collisions.png', 'return.png', 'summary.md']
    summary = (folder / 'summary.md').read_text()
    assert '| Average ratio fast / total (per episode, paper Section V.E) | 0.625 |' in summary
    assert '| Episode of convergence | n/a |' in summary


def test_summary_reports_inconsistent_files(tmp_path):
    folder = ratio_run(tmp_path)
    (folder / 'collisions.csv').write_text('episode,tick,speed\n1,1,3.0\n')
    summary = (write_run_report(folder)[0]).read_text()
    assert 'collisions.csv rows differ from episodes.csv collisions in 1 episodes' in summary


def test_consistency_checks_fast_counts_and_judge(tmp_path):
    folder = make_run(tmp_path / 'r', [[2.49996, 1.0], [2.6]],
                      judge=[(1, 'tactician', 9, 2, 0.5, 3), (2, 'tactician', 9, 1, 0.5, 3)])
    # 2.49996 is written as 2.5000: fast in episodes.csv (0) and in the file (1) both fit.
    assert consistency(load_run(folder)) == []
    (folder / 'collisions.csv').write_text('episode,tick,speed\n1,1,2.9000\n1,2,1.0\n'
                                           '2,1,1.0\n3,1,1.0\n')
    (folder / 'judge.csv').write_text(JUDGE_HEADER + '\n1,tactician,9,2,0.5,3\n')
    problems = consistency(load_run(folder))
    assert problems == [
        'collisions.csv: 1 rows for episodes after 2',
        'speeds >= 2.5 m/s in collisions.csv differ from fast_collisions in 2 episodes '
        '(first: episode 1)',
        'judge.csv interjections differ from episodes.csv in 1 episodes (first: episode 2)']


# ----------------------------------------------------------------------------- experiments


PASSING = {
    # Flat RL: totals 100, 110, 120 -> mean 110, half 4.303 * 10 / sqrt(3) = 24.8.
    'flat': [dict(collisions=c, fast=c // 5) for c in (100, 110, 120)],
    'hrl': [dict(collisions=c, fast=4) for c in (20, 22, 24)],
    'shrl': [dict(collisions=c, fast=2, interjections=30) for c in (10, 12, 14)],
    **{f'row{r}': [dict(collisions=20, fast=6 + r % 3, interjections=30 + r)] * 3
       for r in range(1, 8)},
    'row8': [dict(collisions=9, fast=1, interjections=90)] * 3,
    'battery-off': [dict(collisions=10, fast=1, depletions=d) for d in (8, 9, 10)],
    'battery-on': [dict(collisions=10, fast=1, depletions=d) for d in (2, 3, 4)],
}


def build(root, settings):
    for name, trials in settings.items():
        make_setting(root, name, trials)
    return root


@pytest.fixture(scope='module')
def passing(tmp_path_factory):
    root = build(tmp_path_factory.mktemp('exp') / 'study', PASSING)
    paths = write_experiment_report(root, 'all', differences='Map: our 25 x 25 m map.')
    return root, paths


def test_experiment_aggregates_with_ci(passing):
    root, _ = passing
    results = load_experiment(root)
    assert list(results)[:4] == ['flat', 'hrl', 'shrl', 'row1']      # paper order
    flat = results['flat'].stats['collisions']
    assert flat.mean == 110.0 and flat.half_width == pytest.approx(24.84, abs=0.01)
    assert results['flat'].best.path.name == 'trial_1'               # fewest collisions
    assert results['row8'].stats['interjections'].mean == 90.0


def test_report_puts_paper_numbers_beside_ours(passing):
    root, paths = passing
    report = (root / 'REPORT.md').read_text()
    assert paths[0] == root / 'REPORT.md'
    rows = {}
    for line in report.splitlines():                                 # first table a name is in
        if line.startswith('| '):
            rows.setdefault(line.split('|')[1].strip(), line)
    assert '110.0 ± 24.8 | 4380 |' in rows['Flat RL']
    assert '-379.2' in rows['Flat RL'] and '0.22' in rows['Flat RL']
    assert '22.0 ± 5.0 | 348.3 |' in rows['HRL']                      # s = 2: 4.303 * 2 / 1.732
    assert '12.0 ± 5.0 | 250.3 |' in rows['SHRL'] and '| 66.7 |' in rows['SHRL']
    assert '9.0 ± 0.0 | 76.33 | 1.0 ± 0.0 | 10.7 |' in rows['Table 3 row 8']
    assert '90.0 ± 0.0 | 606 |' in rows['Table 3 row 8']
    assert 'j0 = 0.95, phi = 0.99, rho = 8' in rows['Table 3 row 8']
    assert 'Best Flat RL trial (trial_1): 100 collisions, 20 fast (paper: 3956 and 724)' in report
    assert paper.FIGURE15_CLAIM in report


def test_report_findings_pass(passing):
    root, _ = passing
    report = (root / 'REPORT.md').read_text()
    found = findings(root)
    assert [f.holds for f in found] == [True] * 5
    assert len([line for line in report.splitlines() if '| PASS |' in line]) == 5
    assert '5.0x, HRL -80% vs flat (needs >= 2x' in found[0].detail  # 110 / 22


def test_differences_hook(passing):
    root, _ = passing
    report = (root / 'REPORT.md').read_text()
    begin, end = report.index(DIFFERENCES_BEGIN), report.index(DIFFERENCES_END)
    assert 'Map: our 25 x 25 m map.' in report[begin:end]


def test_experiment_figures_are_valid_pngs(passing):
    root, paths = passing
    names = {p.name for p in paths}
    assert {'fig_flat.png', 'fig_hrl.png', 'fig_shrl.png', 'fig_row8.png', 'fig_compare.png',
            'fig_table3.png', 'fig_battery.png'} <= names
    for name in ('fig_flat.png', 'fig_table3.png', 'fig_battery.png', 'fig_compare.png'):
        assert_png(root / name)
    assert '![fig_table3](fig_table3.png)' in (root / 'REPORT.md').read_text()


FAILING = {
    'flat': [dict(collisions=c, fast=5) for c in (24, 26, 28)],      # only 1.2x hrl
    'hrl': [dict(collisions=c, fast=4) for c in (20, 22, 24)],
    'shrl': [dict(collisions=c, fast=6, interjections=30) for c in (22, 24, 26)],
    'row5': [dict(collisions=20, fast=0, interjections=200)] * 3,   # safer, interjects more
    'row8': [dict(collisions=20, fast=2, interjections=100)] * 3,
    'battery-off': [dict(collisions=10, fast=1, depletions=d) for d in (2, 3, 4)],
    'battery-on': [dict(collisions=10, fast=1, depletions=d) for d in (8, 9, 10)],
}


def test_findings_fail_on_contrary_data(tmp_path):
    found = findings(build(tmp_path / 'study', FAILING))
    assert [f.holds for f in found] == [False] * 5
    by_name = {f.name: f for f in found}
    assert '1.2x, HRL -15% vs flat' in by_name['Flat RL collides far more than HRL'].detail
    row8 = by_name['Table 3 row 8 (high phi, high rho) is safest (fewest fast collisions)']
    assert 'lowest other: row 5 0.0' in row8.detail and 'rows compared: 5, 8' in row8.detail
    assert 'battery-on 9.0 ± 2.5 vs battery-off 3.0 ± 2.5' in found[-1].detail


def test_findings_fail_shows_in_report(tmp_path):
    root = build(tmp_path / 'study', {k: FAILING[k] for k in ('flat', 'hrl')})
    write_experiment_report(root, 'table2')
    report = (root / 'REPORT.md').read_text()
    assert '| Flat RL collides far more than HRL | FAIL |' in report
    assert len(findings(root)) == 1                                  # only flat vs hrl checkable


def test_passing_findings_with_separate_intervals_are_pass(passing):
    root, _ = passing
    assert [f.verdict for f in findings(root)] == ['PASS'] * 5
    assert VERDICTS in (root / 'REPORT.md').read_text()


def test_a_finding_whose_intervals_overlap_is_weak(tmp_path):
    # battery-on lower on average (mean 5 vs 6) but t-intervals of +-7.5 and +-5 overlap
    settings = {'battery-off': [dict(collisions=10, fast=1, depletions=d) for d in (4, 6, 8)],
                'battery-on': [dict(collisions=10, fast=1, depletions=d) for d in (2, 5, 8)]}
    root = build(tmp_path / 's', settings)
    (finding,) = findings(root)
    assert finding.holds and not finding.separate and finding.verdict == 'WEAK'
    assert finding.detail.endswith('95 % CIs overlap')
    write_experiment_report(root, 'battery')
    assert '| The root-level judge lowers battery depletions | WEAK |' in \
        (root / 'REPORT.md').read_text()
    # a finding that does not hold is FAIL whatever the intervals
    failing = findings(build(tmp_path / 'f', FAILING))
    assert {f.verdict for f in failing} == {'FAIL'}


def test_judge_only_partly_better_fails(tmp_path):
    settings = {'hrl': [dict(collisions=20, fast=4)] * 2,
                'shrl': [dict(collisions=10, fast=5, interjections=3)] * 2}  # fewer, more fast
    (finding,) = findings(build(tmp_path / 's', settings))
    assert not finding.holds and 'fast_collisions: shrl 5.0' in finding.detail


def test_nested_all_layout_and_partial_trials(tmp_path):
    root = tmp_path / 'all'
    build(root / 'table2', {k: PASSING[k] for k in ('flat', 'hrl', 'shrl')})
    build(root / 'table3', {k: PASSING[k] for k in ('row1', 'row8')})
    build(root / 'battery', {k: PASSING[k] for k in ('battery-off', 'battery-on')})
    make_trial(root / 'table2' / 'flat' / 'trial_4.partial', collisions=1, fast=0)
    found = discover(root)
    assert list(found) == ['flat', 'hrl', 'shrl', 'row1', 'row8', 'battery-off', 'battery-on']
    assert [p.name for p in found['flat']] == ['trial_1', 'trial_2', 'trial_3']
    assert [f.holds for f in findings(root)] == [True] * 5


def test_preset_layout_named_by_study_or_run_json(tmp_path):
    for k in (1, 2, 10):
        make_run(tmp_path / 'p' / f'trial_{k}', [[1.0]],
                 meta={'preset': 'shrl', 'judge_row': 8})
    found = discover(tmp_path / 'p')
    assert list(found) == ['row8']                                   # shrl with row 8 is row8
    assert [p.name for p in found['row8']] == ['trial_1', 'trial_2', 'trial_10']
    assert list(discover(tmp_path / 'p', 'hrl')) == ['hrl']


def test_no_runs_and_text_as_out_are_errors(tmp_path):
    (tmp_path / 'nothing' / 'empty').mkdir(parents=True)
    with pytest.raises(ValueError, match='no trial_<k>/'):
        discover(tmp_path / 'nothing')
    root = build(tmp_path / 's', {'hrl': PASSING['hrl']})
    with pytest.raises(ValueError, match='differences='):
        write_experiment_report(root, 'table2', '## Differences\nmap')


def test_aj_report_writes_an_experiment_report_into_out(tmp_path):
    import io
    import json
    from aj_analysis.reporting import report_path
    root = tmp_path / 'all'
    build(root / 'table2', {k: PASSING[k] for k in ('flat', 'hrl', 'shrl')})
    build(root / 'table3', {k: PASSING[k] for k in ('row1', 'row8')})
    build(root / 'battery', {k: PASSING[k] for k in ('battery-off', 'battery-on')})
    (root / 'experiment.json').write_text(json.dumps({'target': 'all', 'episodes': 2}))
    out, stream = tmp_path / 'elsewhere', io.StringIO()
    assert report_path(str(root), out=str(out), stream=stream) == 0
    for folder in (out, out / 'table2', out / 'table3', out / 'battery'):
        assert (folder / 'REPORT.md').is_file(), folder
    assert_png(out / 'fig_compare.png')
    assert not list(root.glob('**/REPORT.md'))          # the experiment folder is left as it was
    assert stream.getvalue().count('PASS  ') == 5
