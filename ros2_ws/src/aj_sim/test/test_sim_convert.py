"""The env's messages (aj_sim.ros.convert, and the shared records' aj_ros.record_msgs for what the
env core reports): built directly, no running ROS."""

import math

import pytest

import aj_msgs  # noqa: E402,F401  (missing aj_msgs fails the module, never skips it)

from aj_ros import record_msgs  # noqa: E402
from aj_sim.ros import convert  # noqa: E402
from aj_sim.config import SimConfig  # noqa: E402
from aj_sim.env import UavEnv  # noqa: E402
from aj_sim.world import load_world  # noqa: E402
from aj_vocab.seeding import component_rng  # noqa: E402


def test_step_info_round_trip_is_exact():
    env = UavEnv(load_world('building'), SimConfig(battery=True))
    env.reset()
    rng = component_rng(1, 'random')
    seen_collision = False
    for _ in range(300):
        _, _, _, _, info = env.step(int(rng.integers(4)))
        step = info['step']
        back = record_msgs.step_info(record_msgs.step_event(step, env.sim_time_ns))
        if step.collision:
            seen_collision = True
            assert back == step
        else:
            assert math.isnan(back.impact_speed)
            assert back.impact_speeds == step.impact_speeds == ()
        assert back.sim_time == pytest.approx(step.sim_time, abs=1e-9)
    assert seen_collision


def test_observation_round_trip_and_beam_order():
    env = UavEnv(load_world('building'))
    obs, _ = env.reset()
    for _ in range(5):
        obs, *_ = env.step(1)
    ns = env.sim_time_ns
    scan = record_msgs.scan_msg(obs.ranges, ns, 20.0, 0.1)
    up, right, down, left = obs.ranges
    assert list(scan.ranges) == [pytest.approx(v) for v in (right, up, left, down)]
    back = record_msgs.observation(scan, record_msgs.velocity_msg(obs.velocity, ns),
                               record_msgs.recharge_msg(obs.recharge, ns), obs.battery)
    assert back == obs
    assert record_msgs.stamp_ns(scan.header.stamp) == ns == 5_000_000_000


def test_time_and_battery_messages():
    assert record_msgs.stamp_ns(record_msgs.time_msg(12_345_678_901)) == 12_345_678_901
    msg = convert.battery_msg(42.5, True, True, 0)
    assert msg.percentage == pytest.approx(0.425)
    assert msg.power_supply_status == msg.POWER_SUPPLY_STATUS_CHARGING
    assert convert.battery_msg(100.0, False, False, 0).power_supply_status == \
        msg.POWER_SUPPLY_STATUS_FULL


def test_world_markers_cover_the_map():
    world = load_world('building')
    markers = convert.world_markers(world).markers
    walls = [m for m in markers if m.ns == 'walls']
    assert len(walls) == len(world.walls)
    w = world.walls[0]
    assert (walls[0].pose.position.x, walls[0].scale.x) == (pytest.approx((w[0] + w[2]) / 2),
                                                            pytest.approx(w[2] - w[0]))
    assert len({(m.ns, m.id) for m in markers}) == len(markers)
