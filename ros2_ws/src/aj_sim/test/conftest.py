"""Shared helpers of the aj_sim core tests (plain pytest, no rclpy)."""

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from aj_sim.world import World  # noqa: E402


def build_world(walls=(), size=(25.0, 25.0), start=(2.0, 2.0), goal=(23.0, 23.0, 24.5, 24.5),
               recharge=((12.5, 12.5), 1.0), body_radius=0.2) -> World:
    """A world from keyword arguments (validated like a YAML file)."""
    return World.from_dict({'name': 'test', 'size': list(size), 'walls': [list(w) for w in walls],
                            'start': list(start), 'goal': list(goal),
                            'recharge': {'position': list(recharge[0]), 'radius': recharge[1]}},
                           source='<test>', body_radius=body_radius)


@pytest.fixture
def make_world():
    """build_world(walls=..., size=..., start=..., goal=..., recharge=..., body_radius=...)."""
    return build_world


@pytest.fixture
def big_world():
    """An empty 200 x 200 m map: room for long free flights."""
    return build_world(size=(200.0, 200.0), start=(5.0, 100.0), goal=(190.0, 1.0, 199.0, 9.0),
                      recharge=((100.0, 100.0), 1.0))
