"""Reports that show why (issue 15): per-action rates, the paper's implied rates, strategy
outcomes and the track, each checked against numbers worked out by hand."""

import csv
import json
import math
import os
from types import SimpleNamespace as NS

import numpy as np
import pytest

from aj_analysis import paper
from aj_analysis.metrics import RunMetrics
from aj_analysis.figures import track_episodes, track_panels
from aj_analysis.measures import strategy_measures, summarise
from aj_analysis.report import write_experiment_report, write_run_report
from aj_analysis.run_folder import load_run

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))))


def _hall():
    from aj_sim.world import world_path
    return str(world_path('hall'))


HALL = _hall()


def read(path):
    with open(path) as f:
        return list(csv.reader(f))


def step(episode, tick, speeds=(), done=False, stamp=None, reward=None):
    reward = (-10.0 if speeds else -1.0) if reward is None else reward
    return NS(episode=episode, tick=tick, reward=reward, impact_speeds=list(speeds),
              battery_depleted=False, goal_reached=False, done=done,
              sim_time=float(tick if stamp is None else stamp))


def status(episode, tick, option, reason, duration):
    return NS(episode=episode, tick=tick, option=option, reason=reason, duration=duration,
              terminated=True)


def fake_run(folder):
    """Two episodes: 50 actions with 5 collisions (1 fast) and 10 interjections, then 150
    actions with 3 collisions (1 fast) and none."""
    folder.mkdir(parents=True)
    (folder / 'episodes.csv').write_text(
        'episode,steps,return,collisions,fast_collisions,interjections,battery_depletions,'
        'reached_goal\n1,50,-95.0,5,1,10,0,1\n2,150,-177.0,3,1,0,0,1\n')
    speeds = [(1, 1.0), (1, 1.1), (1, 1.2), (1, 1.3), (1, 2.6), (2, 0.5), (2, 0.6), (2, 2.9)]
    (folder / 'collisions.csv').write_text('episode,tick,speed\n' + ''.join(
        f'{e},{i + 1},{v:.4f}\n' for i, (e, v) in enumerate(speeds)))
    (folder / 'run.json').write_text(json.dumps({'preset': 'shrl', 'seed': 1}))
    return folder


def test_per_action_rates_by_hand(tmp_path):
    run = load_run(fake_run(tmp_path / 'run'))
    values = summarise(run)
    # 200 actions: (5 + 3) / 200, (1 + 1) / 200, 10 / 200
    assert values['collisions_per_action'] == 0.04
    assert values['fast_per_action'] == 0.01
    assert values['interjections_per_action'] == 0.05
    summary = write_run_report(tmp_path / 'run', tmp_path / 'out')[0].read_text()
    # ours beside the paper's implied SHRL rates (1.66867 / 161.282 = 0.0103)
    assert '| Collisions per primitive action | 0.0400 | 0.0103 |' in summary
    assert '| Collisions v >= 2.5 m/s per primitive action | 0.01000 | 0.00276 |' in summary
    assert '| Interjections per primitive action | 0.0500 | 0.0018 |' in summary
    assert 'return = -actions - 9 x' in summary


def test_paper_implied_rates_from_its_tables():
    flat, hrl, shrl = (paper.implied_rates(n) for n in ('flat', 'hrl', 'shrl'))
    # flat: 4380 / 150 = 29.2 per episode; actions 379.2 - 9 x 29.2 = 116.4
    assert flat['collisions_per_episode'] == pytest.approx(29.2)
    assert flat['actions'] == pytest.approx(116.4)
    assert flat['collisions_per_action'] == pytest.approx(29.2 / 116.4)
    assert flat['fast_per_action'] == pytest.approx(845.3 / 150 / 116.4)
    # HRL: 348.3 / 150 = 2.322; 151.5 - 20.898 = 130.602. SHRL: 250.3 / 150; 176.3 - 15.018
    assert hrl['actions'] == pytest.approx(130.602)
    assert hrl['collisions_per_episode'] == pytest.approx(2.322)
    assert shrl['actions'] == pytest.approx(161.282)
    assert shrl['interjections_per_action'] == pytest.approx(43.67 / 150 / 161.282)
    assert 'interjections_per_action' not in hrl
    # Table 3's interjections: 0.1 % to 2 % of the actions, row 8 the most
    rates = {r: paper.implied_rates(f'row{r}')['interjections_per_action'] for r in paper.TABLE3}
    assert all(0.001 < v < 0.02 for v in rates.values()), rates
    assert max(rates, key=rates.get) == 8
    assert rates[8] == pytest.approx(606 / 150 / (224.88 - 9 * 76.33 / 150))
    # the random agent's actions are published: 71602 / (150 x 3278)
    assert paper.implied_rates('random')['collisions_per_action'] == pytest.approx(
        paper.RANDOM_COLLISIONS_PER_ACTION)
    assert paper.implied_rates('battery-on') == {}


def test_strategy_outcomes_of_a_known_sequence(tmp_path):
    m = RunMetrics()
    m.on_step(step(0, 0))
    m.on_status(status(0, 0, 255, 0, 0))            # "none active": not a strategy
    for tick in range(1, 11):
        m.on_step(step(0, tick, speeds=(1.0,) if tick in (3, 7) else (), done=tick == 10))
    m.on_status(status(0, 3, 1, 1, 3))              # subgoal, interval 3 bounced
    m.on_status(status(0, 3, 1, 1, 3))              # said again: counts once
    m.on_status(status(0, 5, 2, 1, 2))              # subgoal, quiet
    m.on_status(status(0, 7, 2, 2, 2))              # step cap
    m.on_status(status(0, 10, 0, 3, 3))             # episode end
    m.on_status(status(1, 2, 3, 1, 2))              # before its step event: waits for it
    m.on_step(step(1, 0, stamp=10))
    m.on_step(step(1, 1, stamp=11))
    m.on_step(step(1, 2, speeds=(0.4,), done=True, stamp=12))
    m.write(str(tmp_path))
    assert read(tmp_path / 'strategies.csv') == [
        ['episode', 'strategy', 'reason', 'count', 'ticks'],
        ['1', 'up', 'episode_end', '1', '3'], ['1', 'right', 'subgoal_bounce', '1', '3'],
        ['1', 'down', 'subgoal', '1', '2'], ['1', 'down', 'step_cap', '1', '2'],
        ['2', 'left', 'subgoal_bounce', '1', '2']]
    values = strategy_measures(load_run(tmp_path))
    assert values['strategies_per_episode'] == 2.5       # 5 strategies, 2 episodes
    assert values['strategy_length'] == 12 / 5
    assert (values['share_subgoal'], values['share_subgoal_bounce'],
            values['share_step_cap'], values['share_episode_end']) == (0.2, 0.4, 0.2, 0.2)


def test_track_pairs_poses_with_steps_in_any_order(tmp_path):
    """An episode's last tick and the next episode's tick 0 share a stamp; the first pose of
    the stamp is the end, the second the start. Poses before or after their step events give
    the same track; the track keeps the first, the best (highest return) and the last."""
    returns = [-30.0, -5.0, -40.0, -20.0]
    events = []
    stamp = 0
    for episode, ret in enumerate(returns):
        for tick in range(4):
            pose = (episode + tick / 10, 10.0 - tick)
            events.append(('pose', (stamp * 10**9, *pose)))
            events.append(('step', step(episode, tick, done=tick == 3, stamp=stamp,
                                        reward=ret / 3 if tick else 0.0)))
            if tick < 3:
                stamp += 1

    def feed(order, out):
        m = RunMetrics()
        for kind, event in order:
            m.on_pose(*event) if kind == 'pose' else m.on_step(event)
        m.write(str(out))
        return (out / 'track.csv').read_text()

    ahead = feed(events, tmp_path / 'a')
    late = feed([e for e in events if e[0] == 'step'] + [e for e in events if e[0] == 'pose'],
                tmp_path / 'b')
    assert ahead == late
    rows = read(tmp_path / 'a' / 'track.csv')
    assert rows[0] == ['episode', 'tick', 'x', 'y']
    assert sorted({r[0] for r in rows[1:]}) == ['1', '2', '4']   # first, best, last
    assert rows[1:5] == [['1', '0', '0.0000', '10.0000'], ['1', '1', '0.1000', '9.0000'],
                         ['1', '2', '0.2000', '8.0000'], ['1', '3', '0.3000', '7.0000']]
    assert ['2', '0', '1.0000', '10.0000'] in rows               # tick 0: the second pose


def test_track_of_an_in_process_run_is_its_positions(tmp_path, monkeypatch):
    from aj_bringup.batch import run_batch
    from aj_bringup.presets import RunSpec
    from aj_sim import env as env_module
    positions = {}
    reset, step_ = env_module.UavEnv.reset, env_module.UavEnv.step

    def record(env, result):
        info = result[-1]
        positions[info['episode'] + 1, info['tick']] = info['position']
        return result

    monkeypatch.setattr(env_module.UavEnv, 'reset', lambda e, seed=None: record(e, reset(e, seed)))
    monkeypatch.setattr(env_module.UavEnv, 'step', lambda e, d: record(e, step_(e, d)))
    spec = RunSpec(preset='shrl', episodes=4, seed=3, world=HALL, max_steps=60)
    metrics = run_batch(spec)
    metrics.write(str(tmp_path / 'run'), meta=spec.meta())
    run = load_run(tmp_path / 'run')
    chosen = [e for _, e in track_episodes(run)]
    best = 1 + int(np.argmax(run.episodes['return']))
    assert chosen == sorted({1, best, 4}) or set(chosen) == {1, best, 4}
    rows = [(int(e), int(t), float(x), float(y)) for e, t, x, y in zip(
        run.track['episode'], run.track['tick'], run.track['x'], run.track['y'])]
    expected = [(e, t, round(x, 4), round(y, 4)) for (e, t), (x, y) in
                sorted(positions.items()) if e in chosen]
    assert [(e, t, round(x, 4), round(y, 4)) for e, t, x, y in rows] == expected
    # the figure draws those positions, each collision at its tick's position
    panels = track_panels(run)
    assert len(panels) == len(chosen)
    for panel, episode in zip(panels, [e for _, e in track_episodes(run)]):
        ticks = sorted(t for (e, t) in positions if e == episode)
        assert np.array_equal(panel.x, [round(positions[episode, t][0], 4) for t in ticks])
        hits = run.collisions['tick'][run.collisions['episode'] == episode]
        assert list(panel.hit_x) == [round(positions[episode, int(t)][0], 4) for t in hits]
        assert len(panel.hit_speed) == run.episodes['collisions'][episode - 1]
    paths = write_run_report(tmp_path / 'run')
    assert paths[1].name == 'track.png' and paths[1].stat().st_size > 20000
    # strategies of the hierarchy: their ticks add up to the episode's actions
    st = run.strategies
    for e, steps in zip(run.episodes['episode'], run.episodes['steps']):
        assert st['ticks'][st['episode'] == e].sum() == steps


def test_experiment_report_shows_rates_strategies_and_tracks(tmp_path):
    from aj_bringup.batch import run_batch
    from aj_bringup.presets import RunSpec
    for k in (1, 2):
        spec = RunSpec(preset='shrl', episodes=2, seed=k, world=HALL, max_steps=40)
        run_batch(spec).write(str(tmp_path / 'shrl' / f'trial_{k}'), meta=spec.meta())
    paths = write_experiment_report(tmp_path, 'table2')
    report = paths[0].read_text()
    assert '## Strategy outcomes (tactician; no paper numbers)' in report
    assert 'Coll./action (ours) | (paper) | Fast/action (ours) | (paper) |' in report
    assert 'SHRL 1.67 collisions per episode over 161.3 actions' in report
    assert 'fig_track_shrl.png' in {p.name for p in paths}


def test_readme_describes_the_new_measures_and_figures():
    with open(os.path.join(ROOT, 'docs', 'experiments.md')) as f:
        text = f.read()
    section = text.split('### What the measures and figures mean', 1)[1].split('\n## ', 1)[0]
    for phrase in ('per primitive action', 'implied', 'strategies.csv', 'subgoal_bounce',
                   'step_cap', 'episode_end', 'track.csv', 'track.png', 'impact speed'):
        assert phrase in section, phrase
    assert math.isfinite(paper.implied_rates('flat')['actions'])
