"""Learning with the default settings, fixed seeds, in-process (the batch runner of aj_bringup).

Two worlds of aj_sim/config/worlds:

* ``hall.yaml`` (open 25 x 25 m, the building's start and goal): a memoryless policy on the
  range bins can reach the goal, and both learners do. Asserted, over seeds 1-3 x 150
  episodes: flat SARSA and the hierarchy each need fewer than half the primitive steps in
  their last 15 episodes than in their first 15 (measured: flat ~180 -> ~30, hierarchy ~170
  -> ~45), and both collide far less per episode at the end (flat ~14 -> ~0.5, hierarchy ~18
  -> ~4; the hierarchy's bounces per step fall little, 0.10 -> 0.08: they come from its
  exploration next to the walls where its strategies end).
* ``building.yaml`` (the default: six rooms and a corridor): the tactician masters its
  strategies at once and the bounces per step fall for both learners; but neither needs fewer
  steps after 60 episodes. Flat SARSA's greedy policy over (ranges, velocity) cannot tell the
  rooms apart and settles into safe loops (few bounces, step cap); the strategist's state
  (coarse ranges + previous strategy) is too aliased to learn the seven-strategy route in 60
  episodes. Kept as a strict expected failure (README, design notes, "Learning"). Given the
  recharge point's bearing as its state (``landmark.yaml``), the strategist does learn the
  route: the hierarchy then needs about half the steps after 150 episodes (asserted).

The paper's "HRL collides far less than flat RL" is a strict expected failure on both worlds:
with the same pessimistic start as the hierarchy's tables, flat SARSA learns to keep off the
walls within ~15 episodes in the hall and its loops in the building are slow and safe.
If a change makes an expected failure pass, the strict marker fails the suite so that the
marker is removed.
"""

from pathlib import Path

import numpy as np
import pytest

from aj_bringup.batch import run_batch
from aj_bringup.presets import RunSpec

WORLDS = Path(__file__).resolve().parents[2] / 'aj_sim' / 'config' / 'worlds'
HALL, BUILDING = str(WORLDS / 'hall.yaml'), str(WORLDS / 'building.yaml')
HALL_SEEDS = (1, 2, 3)


def fly(preset, world, seed, episodes, max_steps):
    """(steps, collisions) per episode of one in-process run."""
    spec = RunSpec(preset=preset, episodes=episodes, seed=seed, world=world,
                   max_steps=max_steps)
    rows = run_batch(spec).finished()
    return np.array([(row.steps, row.collisions) for row in rows], dtype=float)


@pytest.fixture(scope='module')
def hall():
    return {preset: [fly(preset, HALL, seed, 150, 2000) for seed in HALL_SEEDS]
            for preset in ('flat', 'hrl')}


@pytest.fixture(scope='module')
def building():
    return {preset: fly(preset, BUILDING, 1, 60, 2000) for preset in ('flat', 'hrl')}


FIRST, LAST = slice(0, 15), slice(-15, None)


def mean_steps(runs, part):
    return float(np.mean([rows[part, 0].mean() for rows in runs]))


def per_step(rows, part):
    return rows[part, 1].sum() / rows[part, 0].sum()


@pytest.mark.parametrize('preset', ['flat', 'hrl'])
def test_both_need_clearly_fewer_steps_at_the_end_in_the_hall(hall, preset):
    first, last = mean_steps(hall[preset], FIRST), mean_steps(hall[preset], LAST)
    assert last < 0.5 * first, (preset, first, last)


@pytest.mark.parametrize('preset', ['flat', 'hrl'])
def test_both_collide_far_less_per_episode_at_the_end_in_the_hall(hall, preset):
    first = np.mean([rows[FIRST, 1].mean() for rows in hall[preset]])
    last = np.mean([rows[LAST, 1].mean() for rows in hall[preset]])
    assert last < 0.5 * first, (preset, first, last)


@pytest.mark.parametrize('preset', ['flat', 'hrl'])
def test_both_collide_less_per_step_at_the_end_in_the_building(building, preset):
    rows = building[preset]
    assert per_step(rows, LAST) < 0.7 * per_step(rows, FIRST), (preset, per_step(rows, FIRST),
                                                                per_step(rows, LAST))


def test_hierarchy_with_the_landmark_needs_clearly_fewer_steps_in_the_building(tmp_path):
    """The default building, landmark.yaml (the strategist sees the recharge point's bearing):
    3 trials x 150 episodes, step cap 3000 (measured: about 1,980 -> 990 steps, first 15 vs
    last 15 episodes, mean over trials)."""
    from aj_bringup.experiment import run_experiment
    landmark = Path(__file__).resolve().parents[1] / 'config' / 'landmark.yaml'
    out = tmp_path / 'hrl'
    assert run_experiment('hrl', episodes=150, trials=3, seed=1, workers=2, max_steps=3000,
                          agent_config=str(landmark), out=str(out), report=False,
                          quiet=True) == 0
    first, last = [], []
    for k in (1, 2, 3):
        lines = (out / f'trial_{k}' / 'episodes.csv').read_text().splitlines()
        column = lines[0].split(',').index('steps')
        steps = [int(line.split(',')[column]) for line in lines[1:]]
        first.append(np.mean(steps[:15]))
        last.append(np.mean(steps[-15:]))
    assert np.mean(last) < 0.6 * np.mean(first), (first, last)


@pytest.mark.xfail(strict=True, reason='measured: in the building neither learner needs fewer '
                   'steps after 60 episodes (see the module docstring)')
def test_both_need_clearly_fewer_steps_at_the_end_in_the_building(building):
    for name, rows in building.items():
        assert rows[LAST, 0].mean() < 0.5 * rows[FIRST, 0].mean(), name


@pytest.mark.xfail(strict=True, reason='measured: flat SARSA with a pessimistic start keeps off '
                   'the walls as well as the hierarchy or better (see the module docstring)')
def test_hierarchy_collides_far_less_than_flat(hall, building):
    hall_flat = sum(rows[:, 1].sum() for rows in hall['flat'])
    hall_hrl = sum(rows[:, 1].sum() for rows in hall['hrl'])
    assert hall_hrl < 0.5 * hall_flat and \
        building['hrl'][:, 1].sum() < 0.5 * building['flat'][:, 1].sum()
