"""RunMetrics: per-episode measures from step events and verdicts, written as run folders."""

import csv
import itertools
import math
from types import SimpleNamespace as NS

import pytest

from aj_analysis.metrics import RunMetrics
from aj_analysis.run_folder import EPISODE_COLUMNS


def step(episode, tick, reward=-1.0, speeds=(), depleted=False, goal=False, done=False):
    return NS(episode=episode, tick=tick, reward=reward, impact_speeds=list(speeds),
              battery_depleted=depleted, goal_reached=goal, done=done)


def verdict(episode, overruled, probability, key='s', tick=None):
    tick = next(_ticks) if tick is None else tick
    return NS(episode=episode, overruled=overruled, probability=probability, state_key=key,
              tick=tick)


_ticks = itertools.count()


def read(path):
    with open(path) as f:
        return list(csv.reader(f))


def test_episode_rows_count_steps_rewards_collisions(tmp_path):
    m = RunMetrics()
    m.on_step(step(0, 0, reward=0.0))          # opens the episode, adds no step
    m.on_step(step(0, 1, reward=-10.0, speeds=(2.6, 0.7)))
    m.on_verdict('tactician', verdict(0, True, 0.95, 'a', tick=0))
    m.on_verdict('tactician', verdict(0, False, 0.5, 'b', tick=1))
    m.on_step(step(0, 2, reward=-10.0, depleted=True))
    m.on_step(step(0, 3, reward=0.0, goal=True, done=True))
    m.on_step(step(1, 0, reward=0.0))          # an unfinished episode is not written
    m.on_step(step(1, 1, speeds=(3.0,)))
    m.write(str(tmp_path), meta={'seed': 3})
    rows = read(tmp_path / 'episodes.csv')
    assert tuple(rows[0]) == EPISODE_COLUMNS
    assert rows[1:] == [['1', '3', '-20.0', '2', '1', '1', '1', '1']]
    # these step events carry no velocity, walls or normal speeds, and no command was heard:
    # those columns say so (NaN, '?'); the interval decided at tick 0 was overruled
    assert read(tmp_path / 'collisions.csv')[1:] == [
        ['1', '1', '2.6000', 'nan', '?', '?', 'nan', '1'],
        ['1', '1', '0.7000', 'nan', '?', '?', 'nan', '1']]
    judge = read(tmp_path / 'judge.csv')
    assert judge[1] == ['1', 'tactician', '2', '1', '0.725000', '2']
    assert (tmp_path / 'run.json').read_text().strip().startswith('{')


def test_fast_threshold_is_inclusive_and_float32_rounded():
    m = RunMetrics(v_safe=2.5)
    m.on_step(step(0, 1, speeds=(2.5, 2.4999, 2.50001)))
    row = m.episodes[0]
    assert (row.collisions, row.fast_collisions) == (3, 2)
    # 0.1 is not a float32; the speed is stored as the float32 the message would carry
    m.on_step(step(0, 2, speeds=(0.1,)))
    assert m.collisions[-1][2] != 0.1 and math.isclose(m.collisions[-1][2], 0.1, rel_tol=1e-7)


def test_verdict_level_by_constant_and_unknown_level():
    from aj_analysis.metrics import level_name
    from aj_msgs.msg import JudgeVerdict, OptionChoice
    m = RunMetrics()
    m.on_verdict(JudgeVerdict.TACTICIAN, verdict(0, True, 1.0))
    assert m.episodes[0].interjections == 1
    assert [level_name(getattr(JudgeVerdict, n)) for n in ('ROOT', 'STRATEGIST', 'TACTICIAN')] \
        == ['root', 'strategist', 'tactician']
    for name in ('ROOT', 'STRATEGIST', 'TACTICIAN'):  # one numbering for every message
        assert getattr(JudgeVerdict, name) == getattr(OptionChoice, name)
    for bad in ('pilot', 3):
        with pytest.raises(ValueError, match='unknown judge level'):
            m.on_verdict(bad, verdict(0, True, 1.0))


def test_repeated_step_event_is_counted_once():
    """The env may publish a tick again while it waits for a command; it counts once."""
    m = RunMetrics()
    for _ in range(2):
        m.on_step(step(0, 1, reward=-10.0, speeds=(1.0,)))
    m.on_step(step(0, 2, reward=-1.0))
    assert (m.episodes[0].steps, m.episodes[0].ret, m.episodes[0].collisions) == (2, -11.0, 1)


def test_arrival_order_does_not_change_the_files(tmp_path):
    """DDS does not order messages across topics: steps out of order, a verdict after the
    episode's done step, history again on a late match. The files are those of the run."""
    events = [('s', step(0, 0, reward=0.0)), ('s', step(0, 1, speeds=(1.5,))),
              ('v', verdict(0, True, 0.95, 'a')), ('s', step(0, 2, speeds=(2.7, 0.4))),
              ('v', verdict(0, False, 0.9, 'b')), ('s', step(0, 3, goal=True, done=True)),
              ('s', step(1, 0, reward=0.0)), ('v', verdict(1, True, 0.8, 'c')),
              ('s', step(1, 1, done=True))]

    def feed(order, out):
        m = RunMetrics()
        for kind, event in order:
            m.on_step(event) if kind == 's' else m.on_verdict('tactician', event)
        m.write(str(out))
        return [(out / n).read_text() for n in ('episodes.csv', 'collisions.csv', 'judge.csv')]

    shuffled = [events[i] for i in (0, 3, 1, 5, 2, 4, 8, 6, 7)] + events[:4]
    assert feed(events, tmp_path / 'a') == feed(shuffled, tmp_path / 'b')
    judge = (tmp_path / 'b' / 'judge.csv').read_text().splitlines()
    assert judge[1:] == ['1,tactician,2,1,0.925000,2', '2,tactician,1,1,0.800000,3']


def test_judged_every_step_waits_for_the_verdict_of_every_step():
    """The graph runner is done only once a tactician judge's verdicts of every step of the
    finished episodes have come (their subscription may match after the env started)."""
    m = RunMetrics()
    for tick in range(3):
        m.on_step(step(0, tick, done=tick == 2))
    assert not m.judged_every_step('tactician')     # two steps, no verdict yet
    m.on_verdict('tactician', verdict(0, False, 0.5, tick=0))
    assert not m.judged_every_step('tactician')
    m.on_verdict('tactician', verdict(0, True, 0.9, tick=1))
    assert m.judged_every_step('tactician')
    m.on_verdict('tactician', verdict(0, True, 0.9, tick=1))  # history again: counts once
    assert m.judged_every_step('tactician')
    m.on_step(step(1, 0))                            # an unfinished episode does not count
    assert m.judged_every_step('tactician')
    m.on_step(step(1, 1, done=True))                 # episode 1 ended, its verdict not come
    assert not m.judged_every_step('tactician')
    assert m.judged_every_step('tactician', [m.episodes[0]])
    assert not m.judged_every_step('tactician', [m.episodes[1]])
