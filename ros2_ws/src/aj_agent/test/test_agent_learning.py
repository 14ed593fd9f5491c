"""Learning on the default world (aj_sim/config/worlds/building.yaml), fixed seeds, in-process.

The flat and the hierarchical agent (no judge, no battery) each fly EPISODES episodes capped at
MAX_STEPS primitive steps, with their default configurations. What is asserted is what these
agents really learn in that budget (about 20 s each here):

* flat SARSA learns to collide less: bounces per step in its last 10 episodes below 0.7 x
  those of its first 10;
* the tactician learns its strategies: the share of strategies that end at their subgoal
  (stationary near the wall ahead) rises from below 0.4 in the first 10 episodes to above 0.7 in
  the last 10, and the hierarchy's bounces per step fall below 0.6 x its first 10 episodes'.

Two stronger claims are kept as strict expected failures, with the measured reason: on this
world neither agent needs fewer primitive steps after 60 episodes (both grow more cautious and
the goal, five rooms away, is found by wandering), and the unjudged hierarchy does not collide
"far less" than flat SARSA (its strategies end at walls; most of its bounces come from the 5 %
epsilon exploration next to them -- greedily it hardly bounces). If a change makes one of them
pass, the strict marker fails the suite so that the marker is removed.
"""

from pathlib import Path

import numpy as np
import pytest

from aj_agent.agents import REASON_SUBGOAL
from aj_agent.hierarchy import FlatController, HierarchicalAgent
from aj_sim.config import SimConfig
from aj_sim.env import UavEnv
from aj_sim.world import load_world

WORLD = Path(__file__).resolve().parents[2] / 'aj_sim' / 'config' / 'worlds' / 'building.yaml'
EPISODES = 60
MAX_STEPS = 2000
SEED = 1


def fly(controller):
    """Per episode: (steps, bounces, share of strategies ending at their subgoal)."""
    env = UavEnv(load_world(str(WORLD)), SimConfig(max_steps=MAX_STEPS))
    rows = []
    for episode in range(EPISODES):
        obs, info = env.reset(seed=SEED if episode == 0 else None)
        step = info['step']
        bounces = ended = subgoals = 0
        while True:
            if step.done:
                controller.end_episode(step.tick, step.episode, obs, step)
                break
            command, _ = controller.act(step.tick, step.episode, obs, step)
            end = getattr(controller, 'last_termination', None)
            if end is not None and end.option in range(4):
                ended += 1
                subgoals += end.reason == REASON_SUBGOAL
            obs, _, _, _, info = env.step(command)
            step = info['step']
            bounces += step.collisions
        rows.append((step.tick, bounces, subgoals / max(ended, 1)))
    return np.array(rows, dtype=float)


@pytest.fixture(scope='module')
def runs():
    return {'flat': fly(FlatController(seed=SEED)), 'hrl': fly(HierarchicalAgent(seed=SEED))}


def per_step(rows, part):
    return rows[part, 1].sum() / rows[part, 0].sum()


FIRST, LAST = slice(0, 10), slice(-10, None)


def test_flat_sarsa_learns_to_collide_less(runs):
    flat = runs['flat']
    assert per_step(flat, LAST) < 0.7 * per_step(flat, FIRST), (per_step(flat, FIRST),
                                                                per_step(flat, LAST))


def test_tactician_learns_its_strategies_and_the_hierarchy_collides_less(runs):
    hrl = runs['hrl']
    first, last = hrl[FIRST, 2].mean(), hrl[LAST, 2].mean()
    assert first < 0.4 and last > 0.7, (first, last)
    assert per_step(hrl, LAST) < 0.6 * per_step(hrl, FIRST), (per_step(hrl, FIRST),
                                                              per_step(hrl, LAST))


@pytest.mark.xfail(strict=True, reason='measured: on building.yaml neither agent needs fewer '
                   'steps after 60 episodes (see the module docstring)')
def test_both_need_clearly_fewer_steps_at_the_end(runs):
    for name, rows in runs.items():
        assert rows[LAST, 0].mean() < 0.5 * rows[FIRST, 0].mean(), name


@pytest.mark.xfail(strict=True, reason='measured: without a judge the hierarchy bounces about '
                   'as often as flat SARSA (see the module docstring)')
def test_hierarchy_collides_far_less_than_flat(runs):
    assert runs['hrl'][:, 1].sum() < 0.5 * runs['flat'][:, 1].sum()
