"""Battery: drain, hold at the lower bound, depletion events, recharge."""

import pytest

from aj_sim.battery import Battery
from aj_sim.config import SimConfig
from aj_sim.env import UavEnv
from aj_sim.world import load_world
from aj_vocab.directions import LEFT, RIGHT



def test_off_by_default_reads_100():
    env = UavEnv(load_world('open_room'))
    obs, _ = env.reset()
    for _ in range(50):
        obs, _, _, _, info = env.step(RIGHT if _ % 2 else LEFT)
    assert obs.battery == 100.0 and info['battery_depleted'] is False
    assert info['step'].recharging is False


def test_drain_numbers():
    env = UavEnv(load_world('open_room'), SimConfig(battery=True, drain_rate=0.5))
    env.reset()
    for k in range(1, 11):
        obs, reward, _, _, info = env.step(RIGHT if k % 2 else LEFT)
        assert obs.battery == pytest.approx(100.0 - 0.5 * k)
        assert reward == -1.0 and not info['battery_depleted']


def test_depletion_event_hold_and_rewards():
    cfg = SimConfig(battery=True, battery_initial=12.0, drain_rate=0.5)
    env = UavEnv(load_world('open_room'), cfg)
    env.reset()
    events, rewards = [], []
    for k in range(8):
        obs, reward, _, _, info = env.step(RIGHT if k % 2 else LEFT)
        events.append(info['battery_depleted'])
        rewards.append(reward)
    # 12 % - 0.5 %/s: reaches 10 % at t = 4 s, i.e. at the end of interval 4.
    assert events == [False, False, False, True, False, False, False, False]
    assert rewards == [-1.0, -1.0, -1.0, -10.0, -10.0, -10.0, -10.0, -10.0]
    assert obs.battery == 10.0
    assert info['cost'] == 0   # the event counts once; later intervals are still -10


def test_recharge_numbers_and_cap(make_world):
    world = make_world(start=(12.5, 12.5), recharge=((12.5, 12.5), 5.0))
    env = UavEnv(world, SimConfig(battery=True, battery_initial=50.0, recharge_rate=5.0))
    env.reset()
    # Thrust right, left, left, right, then alternately: stays within 5 m of the point.
    obs, _, _, _, info = env.step(RIGHT)
    assert obs.battery == pytest.approx(55.0) and info['recharging'] is True
    env.step(LEFT)
    env.step(LEFT)
    obs, _, _, _, info = env.step(RIGHT)
    assert obs.battery == pytest.approx(70.0)
    for k in range(10):
        obs, _, _, _, _ = env.step(RIGHT if k % 2 else LEFT)
    assert obs.battery == 100.0


def test_event_rearms_only_after_recharging_above_the_bound():
    cfg = SimConfig(battery=True, battery_initial=11.0, drain_rate=1.0, recharge_rate=2.0)
    b = Battery(cfg, (0.0, 0.0), 1.0)
    assert [b.update(0.5, False) for _ in range(2)] == [False, True]
    assert b.level == 10.0 and b.at_lower_bound
    assert [b.update(0.5, False) for _ in range(3)] == [False] * 3   # held, no new event
    assert b.update(0.5, True) is False and b.level == pytest.approx(11.0)
    assert [b.update(0.5, False) for _ in range(2)] == [False, True]  # counts again
    b.reset()
    assert b.level == 11.0


def test_in_zone():
    b = Battery(SimConfig(battery=True), (5.0, 5.0), 1.0)
    assert b.in_zone(5.0, 6.0) and b.in_zone(5.6, 5.6) and not b.in_zone(5.8, 5.8)
