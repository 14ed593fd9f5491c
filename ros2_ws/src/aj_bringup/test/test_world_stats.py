"""`aj world stats` (issue 15): a random agent's figures on a world, with 95 % intervals."""

import csv
import dataclasses
import json
import os
import subprocess
import sys

import pytest

from aj_analysis import paper
from aj_bringup.experiment import run_experiment
from aj_bringup.world_stats import world_stats

WORLD = '''name: {name}
size: [{width}, 6.0]
walls: {walls}
start: {start}
goal: {goal}
recharge: {{position: [2.0, 1.0], radius: 0.5}}
'''


def write_world(tmp_path, name, walls=(), start=(2.0, 3.0), goal=(8.0, 2.0, 9.5, 4.0),
                width=10.0):
    path = tmp_path / f'{name}.yaml'
    path.write_text(WORLD.format(name=name, width=width, walls=[list(w) for w in walls],
                                 start=list(start), goal=list(goal)))
    return str(path)


def door_world(tmp_path, name, width):
    """10 x 6 m, split at x = 5 by a wall with a door of `width` centred at y = 3."""
    low, high = 3.0 - width / 2, 3.0 + width / 2
    return write_world(tmp_path, name, walls=[(4.9, 0.0, 5.1, low), (4.9, high, 5.1, 6.0)])


def aj(*args):
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *args], capture_output=True,
                          text=True, timeout=300)


def test_start_inside_the_goal_ends_every_episode_after_one_action(tmp_path):
    world = write_world(tmp_path, 'at_goal', start=(8.5, 3.0))
    stats = world_stats(world, trials=3, episodes=5, workers=1)
    assert stats.world == 'at_goal' and stats.trials == 3 and stats.episodes == 5
    assert stats.actions_per_episode.mean == 1.0 and stats.actions_per_episode.half_width == 0
    assert stats.actions_per_episode.n == 3
    assert stats.collisions_per_action.mean == 0.0
    assert stats.fast_collisions_per_action.mean == 0.0
    assert stats.capped_share.mean == 0.0


def test_a_step_cap_shorter_than_the_way_caps_every_episode(tmp_path):
    # 3 intervals of full thrust from rest cover under 3 m; the goal is 6 m away
    stats = world_stats(write_world(tmp_path, 'far'), trials=2, episodes=4, max_steps=3,
                        workers=1)
    assert stats.max_steps == 3
    assert stats.actions_per_episode.mean == 3.0
    assert stats.capped_share.mean == 1.0 and stats.capped_share.half_width == 0


def test_a_narrow_door_costs_more_actions_than_a_wide_one(tmp_path):
    wide = world_stats(door_world(tmp_path, 'wide', 4.0), trials=4, episodes=40, workers=1)
    narrow = world_stats(door_world(tmp_path, 'narrow', 1.0), trials=4, episodes=40, workers=1)
    assert narrow.actions_per_episode.low > wide.actions_per_episode.high  # intervals apart
    assert narrow.actions_per_episode.mean > 2 * wide.actions_per_episode.mean


def test_figures_are_those_of_the_random_experiment(tmp_path):
    world = door_world(tmp_path, 'door', 2.0)
    stats = world_stats(world, trials=2, episodes=6, seed=3, workers=1)
    out = str(tmp_path / 'exp')
    assert run_experiment('random', episodes=6, trials=2, seed=3, world=world, workers=1,
                          out=out, report=False, quiet=True) == 0
    per_trial = {'actions': [], 'collisions': [], 'fast': []}
    for k in (1, 2):
        with open(os.path.join(out, f'trial_{k}', 'episodes.csv')) as f:
            rows = list(csv.DictReader(f))
        steps = sum(int(r['steps']) for r in rows)
        per_trial['actions'].append(steps / len(rows))
        per_trial['collisions'].append(sum(int(r['collisions']) for r in rows) / steps)
        per_trial['fast'].append(sum(int(r['fast_collisions']) for r in rows) / steps)
    assert stats.actions_per_episode.mean == pytest.approx(sum(per_trial['actions']) / 2)
    assert stats.collisions_per_action.mean == pytest.approx(sum(per_trial['collisions']) / 2)
    assert stats.fast_collisions_per_action.mean == pytest.approx(sum(per_trial['fast']) / 2)
    assert per_trial['actions'][0] != per_trial['actions'][1]  # trials have seeds of their own
    assert stats.actions_per_episode.half_width > 0


def test_the_paper_figures_are_its_section_v_a():
    assert paper.RANDOM_COLLISIONS_PER_ACTION == pytest.approx(71602 / (150 * 3278))
    assert round(paper.RANDOM_COLLISIONS_PER_ACTION, 3) == 0.146


def test_the_result_is_frozen_and_its_json_form_holds_every_figure(tmp_path):
    stats = world_stats('open_room', trials=1, episodes=2, workers=1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        stats.trials = 3
    data = json.loads(json.dumps(stats.to_dict()))
    figures = data['figures']
    assert set(figures) == {'actions_per_episode', 'collisions_per_action',
                            'fast_collisions_per_action', 'capped_share'}
    assert figures['actions_per_episode']['mean'] == stats.actions_per_episode.mean
    assert figures['actions_per_episode']['half_width'] is None  # one trial: no interval
    assert figures['actions_per_episode']['paper'] == 3278.0
    assert figures['fast_collisions_per_action']['paper'] is None
    assert data['world'] == 'open_room' and data['max_steps'] == 10000


def test_same_seed_same_output_with_one_and_two_workers(tmp_path):
    world = door_world(tmp_path, 'door', 2.0)
    args = ('world', 'stats', world, '--trials', '3', '--episodes', '4', '--seed', '5')
    one = aj(*args, '--workers', '1', '--out', str(tmp_path / 'one.json'))
    two = aj(*args, '--workers', '2', '--out', str(tmp_path / 'two.json'))
    assert one.returncode == 0 and two.returncode == 0, one.stderr + two.stderr
    assert one.stdout == two.stdout
    assert 'primitive actions per episode' in one.stdout and '3278' in one.stdout
    assert (tmp_path / 'one.json').read_text() == (tmp_path / 'two.json').read_text()
    printed = aj(*args, '--workers', '2', '--json')
    assert printed.returncode == 0
    assert json.loads(printed.stdout) == json.loads((tmp_path / 'one.json').read_text())
    other = aj('world', 'stats', world, '--trials', '3', '--episodes', '4', '--seed', '6')
    assert other.stdout != one.stdout


@pytest.mark.parametrize('args,needle', [
    (['no_such_world'], 'no such file or shipped world: no_such_world'),
    (['/no/such/world.yaml'], 'no such file: /no/such/world.yaml'),
    (['open_room', '--trials', '0'], 'expected a positive integer'),
    (['open_room', '--episodes', 'many'], "expected a positive integer, got 'many'"),
    (['open_room', '--seed', '-1'], 'expected a non-negative integer'),
    (['open_room', '--max-steps', '0'], 'expected a positive integer'),
    (['open_room', '--out', '/no/such/dir/stats.json'], 'no such directory: /no/such/dir'),
    ([], 'the following arguments are required: WORLD'),
])
def test_a_bad_argument_is_one_error_line_and_status_2(args, needle):
    out = aj('world', 'stats', *args)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and needle in lines[0], out.stderr
    assert out.stdout == ''


@pytest.mark.parametrize('text,needle', [
    ('name: bad\nsize: [10, 6]\nwalls: []\nstart: [2, 3]\ngoal: [8, 2, 9.5, 4]\n',
     'recharge: missing key'),
    (WORLD.format(name='shut', width=10.0, walls=[[4.9, 0.0, 5.1, 6.0]], start=[2.0, 3.0],
                  goal=[8.0, 2.0, 9.5, 4.0]), 'unreachable'),
    ('name: [unclosed\n', 'invalid YAML'),
])
def test_a_malformed_world_is_one_error_line_naming_the_file(tmp_path, text, needle):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text)
    out = aj('world', 'stats', str(bad))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: '), out.stderr
    assert str(bad) in lines[0] and needle in lines[0], out.stderr


def test_a_sim_settings_file_changes_the_figures_and_is_recorded(tmp_path):
    physics = tmp_path / 'drag.yaml'
    physics.write_text('{drag: 0.198, restitution: 0.3}\n')
    args = ('world', 'stats', 'building', '--trials', '2', '--episodes', '2', '--max-steps',
            '400', '--workers', '1', '--json')
    default, dragged = aj(*args), aj(*args, '--sim-config', str(physics))
    assert default.returncode == 0 and dragged.returncode == 0, default.stderr + dragged.stderr
    a, b = json.loads(default.stdout), json.loads(dragged.stdout)
    assert a['sim_config'] is None and b['sim_config'] == {'drag': 0.198, 'restitution': 0.3}
    assert a['figures'] != b['figures']
    # drag keeps the random walker slow: fewer of its bounces are fast
    assert b['figures']['fast_collisions_per_action']['mean'] < \
        a['figures']['fast_collisions_per_action']['mean']
    table = aj(*args[:-1], '--sim-config', str(physics))
    assert 'physics (--sim-config): drag 0.198, restitution 0.3' in table.stdout


@pytest.mark.parametrize('text,needle', [
    ('dragg: 0.1\n', 'dragg: unknown SimConfig field'),
    ('restitution: -1\n', 'SimConfig.restitution: must be in [0, 1], got -1.0'),
    ('max_steps: 10\n', 'max_steps: set by --max-steps'),
])
def test_a_bad_sim_settings_file_is_one_error_line(tmp_path, text, needle):
    bad = tmp_path / 'physics.yaml'
    bad.write_text(text)
    out = aj('world', 'stats', 'open_room', '--sim-config', str(bad))
    assert out.returncode == 2 and out.stdout == ''
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: '), out.stderr
    assert str(bad) in lines[0] and needle in lines[0], out.stderr


def test_the_calibrated_world_runs_with_its_own_drag(tmp_path):
    # the figures command on the calibrated world: it loads, its file's drag is applied and
    # shown, and a short run gives finite figures (its real figures: docs/worlds.md)
    out = aj('world', 'stats', 'calibrated', '--trials', '2', '--episodes', '2',
             '--max-steps', '400', '--workers', '1', '--out', str(tmp_path / 's.json'))
    assert out.returncode == 0, out.stderr
    assert 'physics (world file): drag 0.198' in out.stdout
    data = json.loads((tmp_path / 's.json').read_text())
    assert data['world'] == 'calibrated' and data['world_physics'] == {'drag': 0.198}
    figures = data['figures']
    assert 1 <= figures['actions_per_episode']['mean'] <= 400
    assert 0 < figures['collisions_per_action']['mean'] < 1
    assert figures['fast_collisions_per_action']['mean'] < 0.01  # drag: 2.5 m/s is rare
