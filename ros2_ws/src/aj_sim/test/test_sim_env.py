"""UavEnv: rewards, episode end, the split interval API, info, determinism."""

import dataclasses
import math

import numpy as np
import pytest

from aj_sim.config import SimConfig
from aj_sim.env import UavEnv
from aj_sim.world import load_world
from aj_vocab.directions import DOWN, LEFT, RIGHT, UP
from aj_vocab.records import NO_COMMAND, Observation, StepInfo
from aj_vocab.seeding import component_rng


A = 0.25 / 0.42
INFO_KEYS = {'tick', 'position', 'velocity', 'impact_speeds', 'collisions', 'collision',
             'impact_speed', 'goal_reached', 'battery_depleted', 'battery', 'recharging', 'cost',
             'sim_time', 'step'}
STEP_EVENT_FIELDS = ['tick', 'episode', 'command', 'reward', 'collision', 'collisions',
                     'impact_speed', 'impact_speeds', 'goal_reached', 'battery_depleted',
                     'battery', 'recharging', 'done', 'truncated']


def test_reset_opens_tick_0():
    env = UavEnv(load_world('open_room'))
    obs, info = env.reset()
    assert isinstance(obs, Observation)
    assert INFO_KEYS <= set(info)
    step = info['step']
    assert isinstance(step, StepInfo)
    assert (step.tick, step.episode, step.command, step.reward) == (0, 0, NO_COMMAND, 0.0)
    assert not step.done and math.isnan(step.impact_speed)
    assert info['position'] == (2.0, 8.0)


def test_step_info_mirrors_step_event():
    names = [f.name for f in dataclasses.fields(StepInfo)]
    assert names[:len(STEP_EVENT_FIELDS)] == STEP_EVENT_FIELDS


def test_reward_minus_one():
    env = UavEnv(load_world('open_room'))
    env.reset()
    _, reward, terminated, truncated, info = env.step(RIGHT)
    assert (reward, terminated, truncated) == (-1.0, False, False)
    assert info['collisions'] == 0 and math.isnan(info['impact_speed']) and info['cost'] == 0
    assert info['step'].command == RIGHT and info['tick'] == 1


def test_reward_minus_ten_on_collision():
    env = UavEnv(load_world('open_room'))
    env.reset()
    rewards = [env.step(UP)[1] for _ in range(3)]  # 1.8 m to the top wall: contact in interval 3
    assert rewards == [-1.0, -1.0, -10.0]
    info = env.last_step
    assert info.collision and info.collisions == 1
    assert info.impact_speed == pytest.approx(math.sqrt(2 * A * 1.8), abs=1e-3)


def test_goal_reward_terminates_mid_interval(make_world):
    world = make_world(size=(10.0, 10.0), start=(2.0, 8.0), goal=(2.5, 7.5, 3.0, 8.5),
                       recharge=((5.0, 5.0), 0.5))
    env = UavEnv(world)
    env.reset()
    _, reward, terminated, _, _ = env.step(RIGHT)
    assert (reward, terminated) == (-1.0, False)
    _, reward, terminated, truncated, info = env.step(RIGHT)
    assert (reward, terminated, truncated) == (0.0, True, False)
    step = info['step']
    assert step.goal_reached and step.done and not step.truncated and step.tick == 2
    # x = 2 + a t^2 / 2 reaches 2.5 at t = sqrt(1 / a) = 1.296 s: the end of substep 130.
    assert info['sim_time'] == pytest.approx(1.30)
    assert world.in_goal(*info['position'])
    with pytest.raises(RuntimeError, match='reset'):
        env.step(RIGHT)


def test_goal_takes_precedence_over_collision(make_world):
    # Goal strip along the wall: the bounce and the goal happen in the same interval.
    world = make_world(size=(10.0, 10.0), start=(2.0, 8.0), goal=(9.7, 0.0, 10.0, 10.0),
                       recharge=((5.0, 5.0), 0.5))
    env = UavEnv(world)
    env.reset()
    for _ in range(20):
        _, reward, terminated, _, info = env.step(RIGHT)
        if terminated:
            break
    assert terminated and reward == 0.0


def test_truncated_at_max_steps():
    env = UavEnv(load_world('open_room'), SimConfig(max_steps=3))
    env.reset()
    out = [env.step(d)[2:4] for d in (LEFT, RIGHT, LEFT)]
    assert out == [(False, False), (False, False), (False, True)]
    assert env.last_step.done and env.last_step.truncated and not env.last_step.goal_reached


@pytest.mark.parametrize('bad', [4, -1, 255, 1.0, '1', None, True])
def test_invalid_direction(bad):
    env = UavEnv(load_world('open_room'))
    env.reset()
    with pytest.raises(ValueError, match=f'direction .*got {bad!r}'):
        env.step(bad)


def test_numpy_direction_accepted():
    env = UavEnv(load_world('open_room'))
    env.reset()
    env.step(np.int64(RIGHT))


def test_step_before_reset_refused():
    with pytest.raises(RuntimeError, match='reset'):
        UavEnv(load_world('open_room')).step(UP)


def test_episode_index_and_monotonic_sim_time():
    env = UavEnv(load_world('open_room'), SimConfig(max_steps=5))
    times = []
    for expected in range(3):
        _, info = env.reset()
        assert info['episode'] == expected and info['step'].episode == expected
        times.append(info['sim_time'])
        while not env.step(RIGHT)[3]:
            pass
        assert env.last_step.episode == expected
    assert times == [pytest.approx(0.0), pytest.approx(5.0), pytest.approx(10.0)]


def test_step_is_the_split_api():
    world = load_world('building')
    rng = component_rng(11, 'random')
    commands = [int(rng.integers(4)) for _ in range(300)]
    whole, split = UavEnv(world), UavEnv(world)
    whole.reset()
    split.reset()
    for c in commands:
        a = whole.step(c)
        split.begin_interval(c)
        while split.advance(10):
            split.sense()
        b = split.end_interval()
        assert a[0] == b[0] and a[1:4] == b[1:4]
        assert a[4]['step'] == b[4]['step'] or math.isnan(a[4]['step'].impact_speed)
        assert a[4]['position'] == b[4]['position']


def test_end_interval_needs_all_substeps():
    env = UavEnv(load_world('open_room'))
    env.reset()
    env.begin_interval(UP)
    assert env.advance(30) is True and env.substeps_left == 70
    with pytest.raises(RuntimeError, match='70 substeps'):
        env.end_interval()
    assert env.advance(1000) is False
    env.end_interval()


def test_set_command_mid_interval():
    env = UavEnv(load_world('open_room'))
    env.reset()
    env.begin_interval(RIGHT)
    env.advance(50)
    env.set_command(LEFT)
    env.advance(50)
    _, _, _, _, info = env.end_interval()
    assert info['velocity'][0] == pytest.approx(0.0, abs=1e-12)
    assert info['step'].command == LEFT


def test_deterministic():
    world = load_world('building')
    runs = []
    for _ in range(2):
        env = UavEnv(world)
        env.reset(seed=5)
        rng = component_rng(5, 'random')
        path = []
        for _ in range(200):
            _, _, terminated, truncated, info = env.step(int(rng.integers(4)))
            path.append(info['position'])
            if terminated or truncated:
                break
        runs.append(path)
    assert len(runs[0]) > 20 and runs[0] == runs[1]


def test_start_jitter_is_seeded():
    world = load_world('open_room')
    env = UavEnv(world, SimConfig(start_jitter=0.5))
    p1 = env.reset(seed=3)[1]['position']
    p2 = env.reset()[1]['position']
    p3 = env.reset(seed=3)[1]['position']
    assert p1 == p3 and p1 != p2 and p1 != world.start
    assert all(abs(a - b) <= 0.5 for a, b in zip(p1, world.start))
    # The draw comes from component_rng(seed, 'env').
    dx, dy = component_rng(3, 'env').uniform(-0.5, 0.5, size=2)
    assert p1 == (pytest.approx(2.0 + dx), pytest.approx(8.0 + dy))
    assert UavEnv(world).reset(seed=3)[1]['position'] == world.start   # off by default


def test_velocity_observation_and_recharge_vector():
    env = UavEnv(load_world('open_room'))
    env.reset()
    obs, *_ = env.step(DOWN)
    assert obs.velocity == (0.0, pytest.approx(-A))
    assert obs.recharge == (pytest.approx(3.0), pytest.approx(-3.0 + 0.5 * A))


def test_env_checks_world_against_its_body_radius(make_world):
    world = make_world(walls=[(5.0, 0.0, 5.2, 10.0), (5.0, 10.5, 5.2, 25.0)])   # 0.5 m door
    UavEnv(world, SimConfig(body_radius=0.2))
    with pytest.raises(ValueError, match='goal: .*unreachable'):
        UavEnv(world, SimConfig(body_radius=0.3))


def test_float32_fields_are_exact_in_float32():
    env = UavEnv(load_world('building'), SimConfig(battery=True))
    env.reset()
    rng = component_rng(2, 'random')
    for _ in range(200):
        obs, reward, _, _, info = env.step(int(rng.integers(4)))
        step = info['step']
        for v in obs.ranges + (obs.battery, step.battery, reward) + step.impact_speeds:
            assert float(np.float32(v)) == v


def test_episode_tally():
    from aj_sim.env import EpisodeTally
    env = UavEnv(load_world('open_room'), SimConfig(max_steps=12))
    _, info = env.reset()
    tally = EpisodeTally(v_safe=1.0)
    tally.add(info['step'])
    total = 0.0
    speeds = []
    while not tally.done:
        _, reward, _, _, info = env.step(UP)
        total += reward
        speeds += info['impact_speeds']
        tally.add(info['step'])
    assert tally.steps == 12 and tally.episode_return == total and not tally.reached_goal
    assert tally.collisions == len(speeds) > 0
    assert tally.fast_collisions == sum(1 for v in speeds if v >= 1.0)
    assert tally.sim_time == pytest.approx(12.0)
    assert env.sim_time_ns == 12_000_000_000


def test_idle_interval_has_no_thrust():
    env = UavEnv(load_world('open_room'))
    env.reset()
    env.begin_idle_interval()
    env.advance(100)
    _, reward, _, _, info = env.end_interval()
    assert info['velocity'] == (0.0, 0.0) and info['step'].command == NO_COMMAND
    assert reward == -1.0
