"""Range sensors: exact distances from the body surface, capped at max_range."""

import pytest

from aj_sim.config import SimConfig
from aj_sim.env import UavEnv
from aj_sim.sensors import RangeSensor
from aj_sim.world import load_world
from aj_vocab.directions import RIGHT



def test_open_room_ranges_at_start():
    env = UavEnv(load_world('open_room'))
    obs, _ = env.reset()
    # 10 x 10 m room, centre (2, 8), half-width 0.2: up 10-8-0.2, right 10-2-0.2, ...
    assert obs.ranges == (pytest.approx(1.8), pytest.approx(7.8), pytest.approx(7.8),
                          pytest.approx(1.8))
    assert obs.velocity == (0.0, 0.0) and obs.battery == 100.0
    assert obs.recharge == (pytest.approx(3.0), pytest.approx(-3.0))


def test_open_room_ranges_after_one_second():
    env = UavEnv(load_world('open_room'))
    env.reset()
    obs, _, _, _, _ = env.step(RIGHT)   # x = 2 + 0.2976
    assert obs.ranges[1] == pytest.approx(7.8 - 0.25 / 0.42 / 2, abs=1e-6)   # float32
    assert obs.ranges[3] == pytest.approx(1.8 + 0.25 / 0.42 / 2, abs=1e-6)
    assert obs.ranges[0] == pytest.approx(1.8) and obs.ranges[2] == pytest.approx(7.8)


def test_building_ranges_at_start():
    env = UavEnv(load_world('building'))
    obs, _ = env.reset()
    # Start (2, 22.5) in room A: border above (25), wall A|B at x = 8.4, corridor wall top face
    # y = 15.1 below, border on the left.
    assert obs.ranges == (pytest.approx(2.3), pytest.approx(6.2), pytest.approx(7.2),
                          pytest.approx(1.8))


def test_walls_beside_the_beam_do_not_count_but_grazing_does(make_world):
    world = make_world(walls=[(3.0, 5.0, 4.0, 6.0), (1.0, 8.0, 2.0, 9.0)], start=(2.0, 2.0))
    s = RangeSensor(world, 0.0, 50.0)
    up, right, down, left = s.ranges(2.0, 2.0)
    assert up == pytest.approx(6.0)          # beam x = 2 grazes the edge x1 = 2 of the 2nd wall
    assert right == pytest.approx(23.0) and down == 2.0 and left == 2.0
    assert s.ranges(3.5, 2.0)[0] == pytest.approx(3.0)


def test_ranges_capped_at_max_range(big_world):
    env = UavEnv(big_world, SimConfig(max_range=20.0))
    obs, _ = env.reset()
    assert obs.ranges == (20.0, 20.0, 20.0, pytest.approx(4.8))


def test_range_zero_at_contact(make_world):
    world = make_world(walls=[(5.0, 0.0, 6.0, 20.0)], start=(4.8, 2.0))
    obs, _ = UavEnv(world).reset()
    assert obs.ranges[1] == pytest.approx(0.0, abs=1e-12)
