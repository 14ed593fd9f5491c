"""The anatomy of the collisions and the judge's map (issue 15), on hand-built runs whose
answer is worked out by hand: the rows RunMetrics writes, what the run folder reads back,
the tables of summary.md and REPORT.md, and old run folders."""

import csv
import itertools
import json
from types import SimpleNamespace as NS

import numpy as np
import pytest

from aj_analysis.anatomy import AXES, anatomy, judge_map, wall_frame
from aj_analysis.markdown import report_markdown, summary_markdown
from aj_analysis.measures import load_experiment
from aj_analysis.metrics import RunMetrics
from aj_analysis.report import write_experiment_report, write_run_report
from aj_analysis.run_folder import RunFormatError, load_run

UP, RIGHT, DOWN, LEFT, RECHARGE, NONE = 0, 1, 2, 3, 4, 255


def read(path):
    with open(path) as f:
        return list(csv.reader(f))


def step(episode, tick, v=(0.0, 0.0), impacts=(), done=False):
    """A step event; impacts: (speed, normal speed, wall) per bounce."""
    return NS(episode=episode, tick=tick, reward=-10.0 if impacts else -1.0,
              impact_speeds=[i[0] for i in impacts],
              impact_normal_speeds=[i[1] for i in impacts],
              impact_walls=[i[2] for i in impacts], velocity_x=v[0], velocity_y=v[1],
              battery_depleted=False, goal_reached=done, done=done,
              sim_time=float(100 * episode + tick))


def command(episode, tick, option):
    return NS(episode=episode, tick=tick, option=option)


def verdict(episode, tick, overruled, probability):
    return NS(episode=episode, tick=tick, overruled=overruled, probability=probability,
              state_key=f's{tick}', enabled=True)


#: One episode of four ticks: (step, pose, command, tactician verdict) per tick.
#: tick 1: a bounce on the wall above while 'up' ran, decided at rest, overruled;
#: tick 2: two bounces (left wall soft, upper wall hard) while 'right' ran at 0.6 m/s;
#: tick 3: a fast bounce below while 'recharge' ran at 2.0 m/s, overruled.
TICKS = [
    (step(0, 0), (0.5, 0.5), command(0, 0, UP), verdict(0, 0, True, 0.9)),
    (step(0, 1, v=(0.6, 0.0), impacts=[(1.0, 0.8, UP)]), (0.7, 0.5), command(0, 1, RIGHT),
     verdict(0, 1, False, 0.5)),
    (step(0, 2, v=(1.2, 1.6), impacts=[(0.5, 0.2, LEFT), (0.4, 0.35, UP)]), (1.2, 0.6),
     command(0, 2, RECHARGE), verdict(0, 2, True, 0.25)),
    (step(0, 3, impacts=[(2.6, 2.6, DOWN)], done=True), (1.4, 0.9), None, None),
]
COLLISIONS = [['episode', 'tick', 'speed', 'normal_speed', 'wall', 'strategy',
               'decision_speed', 'overruled'],
              ['1', '1', '1.0000', '0.8000', 'up', 'up', '0.0000', '1'],
              ['1', '2', '0.5000', '0.2000', 'left', 'right', '0.6000', '0'],
              ['1', '2', '0.4000', '0.3500', 'up', 'right', '0.6000', '0'],
              ['1', '3', '2.6000', '2.6000', 'down', 'recharge', '2.0000', '1']]
#: Cell (0, 0) holds the decisions of ticks 0 and 1, cell (1, 0) that of tick 2.
JUDGE_MAP = [['episode', 'level', 'x', 'y', 'decisions', 'interjections', 'probability'],
             ['1', 'tactician', '0.0', '0.0', '2', '1', '0.700000'],
             ['1', 'tactician', '1.0', '0.0', '1', '1', '0.250000']]


def feed(metrics, order, option=None):
    """Give the events of TICKS in `order` (a permutation of their indices); `option`: every
    command's instead of its own."""
    for kind, i in order:
        s, pose, cmd, v = TICKS[i]
        if cmd is not None and option is not None:
            cmd = command(cmd.episode, cmd.tick, option)
        if kind == 'pose':
            metrics.on_pose(round(s.sim_time * 1e9), *pose)
        elif kind == 'step':
            metrics.on_step(s)
        elif kind == 'cmd' and cmd is not None:
            metrics.on_command(cmd)
        elif kind == 'verdict' and v is not None:
            metrics.on_verdict('tactician', v)


IN_ORDER = [(kind, i) for i in range(len(TICKS)) for kind in ('pose', 'step', 'cmd', 'verdict')]


def hand_run(folder, order=IN_ORDER):
    metrics = RunMetrics()
    feed(metrics, order)
    metrics.write(str(folder), meta={'preset': 'shrl', 'seed': 1, 'world': 'hall'})
    return folder


def test_metrics_write_the_anatomy_and_judge_map_of_a_known_run(tmp_path):
    folder = hand_run(tmp_path / 'run')
    assert read(folder / 'collisions.csv') == COLLISIONS
    assert read(folder / 'judge_map.csv') == JUDGE_MAP


def test_any_order_of_arrival_writes_the_same_files(tmp_path):
    # the graph's topics are not ordered among each other: commands and verdicts late,
    # poses after their steps
    late = [(k, i) for k in ('step', 'pose') for i in range(len(TICKS))]
    late += [(k, i) for k in ('verdict', 'cmd') for i in reversed(range(len(TICKS)))]
    folder = hand_run(tmp_path / 'late', late)
    assert read(folder / 'collisions.csv') == COLLISIONS
    assert read(folder / 'judge_map.csv') == JUDGE_MAP


def test_wall_frame():
    assert wall_frame('up', 'up') == 'ahead'
    assert wall_frame('up', 'down') == 'behind'
    assert wall_frame('left', 'right') == 'behind'
    assert [wall_frame('right', w) for w in ('up', 'down')] == ['side', 'side']
    assert wall_frame('recharge', 'up') == wall_frame('none', 'left') == 'no frame'


def test_anatomy_of_the_known_run(tmp_path):
    found = anatomy([load_run(hand_run(tmp_path / 'run'))])
    assert found.collisions == 4
    counts = {axis: dict(zip(AXES[axis], found.counts(axis).tolist())) for axis in AXES}
    assert counts['strategy'] == {'up': 1, 'right': 2, 'down': 0, 'left': 0, 'recharge': 1,
                                  'none': 0}
    assert counts['wall'] == {'ahead': 1, 'side': 1, 'behind': 1, 'no frame': 1}
    assert counts['hardness'] == {'soft': 1, 'hard': 3}
    assert counts['overruled'] == {'not overruled': 2, 'overruled': 2}
    assert list(counts['speed'].values()) == [1, 2, 0, 1, 0]  # 0, 0.6, 0.6, 2.0 m/s
    # 'right' ran into the left wall (behind) softly and the upper one (side) hard
    right = found.codes['strategy'] == AXES['strategy'].index('right')
    assert found.counts('wall', right).tolist() == [0, 1, 1, 0]
    assert found.counts('hardness', right).tolist() == [1, 1]


def test_summary_tabulates_the_anatomy(tmp_path):
    run = load_run(hand_run(tmp_path / 'run'))
    text = summary_markdown(run)
    section = text.split('## Anatomy of the collisions')[1].split('## ')[0]
    rows = [line for line in section.splitlines() if line.startswith('| ')]
    assert rows[0].startswith('| Strategy | Collisions | ahead | side | behind | no frame | '
                              'soft | hard | overruled | v < 0.3 m/s |')
    assert rows[1:] == ['| up | 1 | 1 | 0 | 0 | 0 | 0 | 1 | 1 | 1 | 0 | 0 | 0 | 0 |',
                        '| right | 2 | 0 | 1 | 1 | 0 | 1 | 1 | 0 | 0 | 2 | 0 | 0 | 0 |',
                        '| recharge | 1 | 0 | 0 | 0 | 1 | 0 | 1 | 1 | 0 | 0 | 0 | 1 | 0 |',
                        '| all | 4 | 1 | 1 | 1 | 1 | 1 | 3 | 2 | 1 | 2 | 0 | 1 | 0 |']


def test_run_report_draws_the_anatomy_and_the_judge_map(tmp_path):
    folder = hand_run(tmp_path / 'run')
    names = {p.name for p in write_run_report(folder)}
    assert {'anatomy.png', 'judge_map.png'} <= names
    assert (folder / 'judge_map.png').stat().st_size > 10000
    frames = judge_map(load_run(folder))
    assert [(f.level, f.episode) for f in frames] == [('tactician', 1)]
    np.testing.assert_allclose(frames[0].probability, [0.7, 0.25], atol=1e-6)


def test_experiment_report_has_the_anatomy_per_setting(tmp_path):
    for k in (1, 2):
        hand_run(tmp_path / 'exp' / 'shrl' / f'trial_{k}')
    results = load_experiment(tmp_path / 'exp')
    text = report_markdown(results, 'table2', tmp_path / 'exp', [])
    section = text.split('## Anatomy of the collisions')[1].split('\n## ')[0]
    assert '| SHRL | 2 | 4.0 | 0.250 | 0.250 | 0.250 | 0.250 | 0.250 | 0.750 | 0.500 |' \
        in section
    names = {p.name for p in write_experiment_report(tmp_path / 'exp', 'table2')}
    assert {'fig_anatomy.png', 'fig_judge_map_shrl.png'} <= names


def test_judge_map_shows_episodes_1_10_50_150_and_the_last(tmp_path):
    # episodes of one step, decided at (2.5, 3.5), ending at (20.5, 20.5); as in the env,
    # an episode's tick 0 shares its stamp with the previous episode's last tick
    metrics = RunMetrics()
    metrics.on_pose(0, 2.5, 3.5)
    for episode in range(12):
        metrics.on_step(NS(episode=episode, tick=0, reward=0.0, impact_speeds=[],
                           battery_depleted=False, goal_reached=False, done=False,
                           sim_time=float(episode)))
        metrics.on_verdict('strategist', verdict(episode, 0, False, 0.5))
        metrics.on_pose((episode + 1) * 10**9, 20.5, 20.5)
        metrics.on_step(NS(episode=episode, tick=1, reward=-1.0, impact_speeds=[],
                           battery_depleted=False, goal_reached=True, done=True,
                           sim_time=float(episode + 1)))
        metrics.on_pose((episode + 1) * 10**9, 2.5, 3.5)
    assert metrics.judge_map_episodes() == [0, 9, 11]
    assert [row[:4] for row in metrics.judge_map_rows()] == [
        (e, 'strategist', 2.0, 3.0) for e in (0, 9, 11)]
    # the positions of the episodes no one shows were dropped as the run went
    assert set(metrics._track) == {0, 9, 11}


def test_a_flat_actor_has_no_strategy(tmp_path):
    metrics = RunMetrics()
    feed(metrics, IN_ORDER, option=NONE)  # the flat actor's commands name no strategy
    metrics.write(str(tmp_path / 'flat'))
    found = anatomy([load_run(tmp_path / 'flat')])
    assert found.counts('strategy').tolist() == [0, 0, 0, 0, 0, 4]
    assert found.counts('wall').tolist() == [0, 0, 0, 4]


def one_episode_folder(folder, collisions, fast):
    """A run folder of one 3-step episode with that many (fast) collisions: episodes.csv only."""
    folder.mkdir()
    (folder / 'episodes.csv').write_text(
        'episode,steps,return,collisions,fast_collisions,interjections,battery_depletions,'
        f'reached_goal\n1,3,-21.0,{collisions},{fast},0,0,1\n')
    return folder


def test_an_old_run_folder_loads_and_says_the_anatomy_was_not_recorded(tmp_path):
    folder = one_episode_folder(tmp_path / 'old', collisions=2, fast=1)
    (folder / 'collisions.csv').write_text('episode,tick,speed\n1,1,0.5000\n1,2,2.6000\n')
    (folder / 'run.json').write_text(json.dumps({'preset': 'hrl'}))
    run = load_run(folder)
    assert run.collisions['strategy'].tolist() == ['?', '?']
    assert np.all(np.isnan(run.collisions['normal_speed']))
    assert run.collisions['overruled'].tolist() == [-1, -1]
    found = anatomy([run])
    assert found.collisions == 2 and all(found.recorded(axis) == 0 for axis in AXES)
    assert 'Not recorded' in summary_markdown(run)
    assert len(run.judge_map) == 0
    names = {p.name for p in write_run_report(folder)}
    assert 'anatomy.png' not in names and 'summary.md' in names


@pytest.mark.parametrize('header,line,problem', [
    ('episode,tick,speed,normal_speed,wall,strategy,decision_speed,overruled',
     '1,1,0.5,0.4,north,up,0.1,0', "column 'wall'"),
    ('episode,tick,speed,normal_speed,wall,strategy,decision_speed,overruled',
     '1,1,0.5,0.4,up,sideways,0.1,0', "column 'strategy'"),
    ('episode,tick,speed,normal_speed,wall,strategy,decision_speed,overruled',
     '1,1,0.5,0.4,up,up,0.1,2', "column 'overruled'"),
    ('episode,tick,speed,normal_speed,wall', '1,1,0.5,0.4', 'expected 5 values'),
])
def test_a_bad_anatomy_value_names_file_and_line(tmp_path, header, line, problem):
    folder = one_episode_folder(tmp_path / 'bad', collisions=1, fast=0)
    (folder / 'collisions.csv').write_text(f'{header}\n{line}\n')
    with pytest.raises(RunFormatError, match=r'collisions\.csv: line 2: ') as error:
        load_run(folder)
    assert problem in str(error.value)


def test_a_header_out_of_order_is_refused(tmp_path):
    folder = one_episode_folder(tmp_path / 'bad', collisions=1, fast=0)
    (folder / 'collisions.csv').write_text('episode,tick,speed,wall\n1,1,0.5,up\n')
    with pytest.raises(RunFormatError, match=r'collisions\.csv: line 1: header must be'):
        load_run(folder)


def test_no_two_permutations_differ(tmp_path):
    # every interleaving of one tick's four events gives the same files
    for n, perm in enumerate(itertools.permutations(('pose', 'step', 'cmd', 'verdict'))):
        order = [(kind, i) for i in range(len(TICKS)) for kind in perm]
        folder = hand_run(tmp_path / f'p{n}', order)
        assert read(folder / 'collisions.csv') == COLLISIONS, perm
        assert read(folder / 'judge_map.csv') == JUDGE_MAP, perm
