"""Learning with the default settings, in-process (the batch runner of aj_bringup).

The defaults were chosen on the learning family of worlds (aj_sim/config/worlds: one_wall,
goal_room, corridor, switchback, hall) and the calibrated world, on tuning seeds 1-5, by each
learner's own return (docs/learning.md; the hierarchy's tactician values where its strategy
ends since round 7). These tests check them on seeds that the choice never saw, 101-103, 150
episodes at a step cap of 3,000:

* the hierarchy needs fewer than a third of its first 15 episodes' actions in its last 15, and
  flat SARSA fewer than half, in ``one_wall`` and in ``goal_room`` (both worlds fixed before
  any held-out run).
* in the building neither learner needs clearly fewer steps at the end (a strict expected
  failure, issue 4's, restated on the held-out seeds); the hierarchy with ``landmark.yaml``
  (the strategist sees the recharge point's bearing) needs under 0.6 of its first steps.

In the default world (calibrated, at its own step cap, the first trials of the held-out
Table 2), issue 4's criteria with the tuned defaults: flat SARSA halves its actions, the
hierarchy does not reach a third (a strict expected failure).

The paper's "HRL collides far less than flat RL" stays a strict expected failure: with their
tuned starts flat SARSA keeps off the walls about as well as the hierarchy in these worlds, and
better in the default one. A strict marker fails the suite the moment its test passes, so that
the marker is removed."""

from pathlib import Path

import numpy as np
import pytest

from aj_bringup.batch import run_batch
from aj_bringup.backends import run_unordered
from aj_bringup.presets import RunSpec

WORLDS = Path(__file__).resolve().parents[2] / 'aj_sim' / 'config' / 'worlds'
HELD_OUT = (101, 102, 103)
EPISODES, MAX_STEPS = 150, 3000
FIRST, LAST = slice(0, 15), slice(-15, None)
#: Largest allowed ratio of the last 15 episodes' mean actions to the first 15's.
RATIO = {'hrl': 1 / 3, 'flat': 1 / 2}


def fly(job):
    """(job, (steps, collisions) per episode) of one in-process run of (preset, world, seed,
    step cap, agent settings file or None)."""
    preset, world, seed, cap, settings = job
    spec = RunSpec(preset=preset, episodes=EPISODES, seed=seed,
                   world=str(WORLDS / f'{world}.yaml'), max_steps=cap, agent_config=settings)
    rows = run_batch(spec).finished()
    return job, np.array([(row.steps, row.collisions) for row in rows], dtype=float)


def fly_all(worlds, cap=MAX_STEPS, presets=('flat', 'hrl'), settings=None):
    """{(preset, world): [runs of the held-out seeds]} for flat and hrl, on two workers."""
    jobs = [(p, w, k, cap, settings) for p in presets for w in worlds for k in HELD_OUT]
    done = dict(run_unordered(fly, jobs, workers=2))
    out = {}
    for job in jobs:  # in seed order, whatever order they finished in
        out.setdefault(job[:2], []).append(done[job])
    return out


@pytest.fixture(scope='module')
def family():
    return fly_all(('one_wall', 'goal_room'))


@pytest.fixture(scope='module')
def building():
    return fly_all(('building',))


@pytest.fixture(scope='module')
def calibrated():
    """The default world at its own step cap (10,000): the first three trials of `aj
    experiment table2 --seed 101`."""
    return fly_all(('calibrated',), cap=None)


def mean_steps(runs, part):
    return float(np.mean([rows[part, 0].mean() for rows in runs]))


@pytest.mark.parametrize('preset', ['flat', 'hrl'])
@pytest.mark.parametrize('world', ['one_wall', 'goal_room'])
def test_clearly_fewer_actions_at_the_end_on_held_out_seeds(family, preset, world):
    runs = family[(preset, world)]
    first, last = mean_steps(runs, FIRST), mean_steps(runs, LAST)
    assert last < RATIO[preset] * first, (preset, world, first, last)


@pytest.mark.xfail(strict=True, reason='measured on seeds 101-103, step cap 3000: flat 1,181 -> '
                   '1,143 actions (first vs last 15 episodes), hierarchy 1,522 -> 1,380 '
                   '(docs/learning.md)')
def test_both_need_clearly_fewer_steps_at_the_end_in_the_building(building):
    for preset in ('flat', 'hrl'):
        runs = building[(preset, 'building')]
        first, last = mean_steps(runs, FIRST), mean_steps(runs, LAST)
        assert last < RATIO[preset] * first, (preset, first, last)


def test_hierarchy_with_the_landmark_needs_clearly_fewer_steps_in_the_building(tmp_path):
    """The building, landmark.yaml (the strategist sees the recharge point's bearing), 3
    trials x 150 episodes, step cap 3000, through `aj experiment`'s own code."""
    from aj_bringup.experiment import run_experiment
    landmark = Path(__file__).resolve().parents[1] / 'config' / 'landmark.yaml'
    out = tmp_path / 'hrl'
    assert run_experiment('hrl', episodes=150, trials=3, seed=1, workers=2, max_steps=3000,
                          agent_config=str(landmark), world=str(WORLDS / 'building.yaml'),
                          out=str(out), report=False, quiet=True) == 0
    first, last = [], []
    for k in (1, 2, 3):
        lines = (out / f'trial_{k}' / 'episodes.csv').read_text().splitlines()
        column = lines[0].split(',').index('steps')
        steps = [int(line.split(',')[column]) for line in lines[1:]]
        first.append(np.mean(steps[:15]))
        last.append(np.mean(steps[-15:]))
    assert np.mean(last) < 0.6 * np.mean(first), (first, last)


@pytest.mark.xfail(strict=True, reason='measured on seeds 101-103: collisions per trial flat '
                   '1,793 vs hierarchy 1,554 (one_wall), 3,041 vs 1,628 (goal_room)')
def test_hierarchy_collides_far_less_than_flat(family):
    for world in ('one_wall', 'goal_room'):
        flat = sum(rows[:, 1].sum() for rows in family[('flat', world)])
        hrl = sum(rows[:, 1].sum() for rows in family[('hrl', world)])
        assert hrl < 0.5 * flat, (world, flat, hrl)


@pytest.mark.parametrize('preset', ['flat', pytest.param('hrl', marks=pytest.mark.xfail(
    strict=True, reason='measured on seeds 101-103: 6,412 -> 3,174 actions (first vs last 15 '
    'episodes); on seeds 101-110 5,040 -> 2,797 (docs/results.md)'))])
def test_clearly_fewer_actions_at_the_end_in_the_default_world(calibrated, preset):
    """Issue 4's first criterion in the calibrated world with today's (tuned) defaults."""
    runs = calibrated[(preset, 'calibrated')]
    first, last = mean_steps(runs, FIRST), mean_steps(runs, LAST)
    assert last < RATIO[preset] * first, (preset, first, last)


@pytest.mark.xfail(strict=True, reason='measured on seeds 101-103: collisions per trial flat '
                   '8,289 vs hierarchy 12,571; on seeds 101-110 7,998 vs 12,930')
def test_hierarchy_collides_far_less_than_flat_in_the_default_world(calibrated):
    flat = sum(rows[:, 1].sum() for rows in calibrated[('flat', 'calibrated')])
    hrl = sum(rows[:, 1].sum() for rows in calibrated[('hrl', 'calibrated')])
    assert hrl < 0.5 * flat, (flat, hrl)
