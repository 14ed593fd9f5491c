"""aj_sim.gym_env: the registered Gymnasium env is UavEnv step for step, passes Gymnasium's
checker, renders the task, and refuses bad arguments with clear errors."""

import math
import os
import subprocess
import sys

import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

from aj_sim import gym_env
from aj_sim.config import SimConfig
from aj_sim.env import UavEnv
from aj_sim.gym_env import COLOURS, ENV_ID, UavNavEnv, to_observation
from aj_sim.world import WorldError, load_world


def actions(seed: int, n: int) -> list:
    """A seeded action sequence with long runs, so the UAV gains speed and hits walls."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        out += [int(rng.integers(4))] * int(rng.integers(1, 8))
    return out[:n]


def play_core(world, config, seed, plan):
    env = UavEnv(load_world(world, body_radius=config.body_radius), config)
    obs, info = env.reset(seed=seed)
    rows = [(obs, 0.0, False, False, info['step'], info['position'])]
    for a in plan:
        obs, reward, terminated, truncated, info = env.step(a)
        rows.append((obs, reward, terminated, truncated, info['step'], info['position']))
        if terminated or truncated:
            obs, info = env.reset()
            rows.append((obs, 0.0, False, False, info['step'], info['position']))
    return rows


def play_gym(env, seed, plan):
    obs, info = env.reset(seed=seed)
    rows = [(to_observation(obs), 0.0, False, False, info['step'], info['position'])]
    for a in plan:
        obs, reward, terminated, truncated, info = env.step(a)
        rows.append((to_observation(obs), reward, terminated, truncated, info['step'],
                     info['position']))
        if terminated or truncated:
            obs, info = env.reset()
            rows.append((to_observation(obs), 0.0, False, False, info['step'], info['position']))
    return rows


@pytest.mark.parametrize('layout', ['box', 'dict'])
def test_same_trajectories_as_the_core_step_for_step(layout):
    """Battery on, a jittered start and a short step cap: several episodes, collisions, a
    truncation; every observation, reward, flag, StepInfo and position is the core's."""
    plan = actions(7, 700)
    sim = {'start_jitter': 0.4}
    config = SimConfig(battery=True, max_steps=150, start_jitter=0.4)
    expected = play_core('hall', config, 5, plan)
    env = gymnasium.make(ENV_ID, world='hall', battery=True, max_steps=150, sim=sim,
                         observation=layout)
    got = play_gym(env, 5, plan)
    assert len(got) == len(expected)
    assert got == expected
    steps = [row[4] for row in got]
    assert sum(s.collisions for s in steps) > 10
    assert sum(s.truncated for s in steps) >= 3
    assert steps[0].battery != steps[140].battery  # the battery model was on


def test_different_seeds_give_different_jittered_starts():
    env = UavNavEnv(world='open_room', sim={'start_jitter': 0.5})
    starts = {env.reset(seed=s)[1]['position'] for s in range(4)}
    assert len(starts) == 4


@pytest.mark.filterwarnings('ignore:.*alternative render modes')
def test_check_env_passes_box_dict_and_through_make():
    check_env(UavNavEnv(world='hall', render_mode='rgb_array'), skip_render_check=False)
    check_env(UavNavEnv(world='building', observation='dict', battery=True))
    check_env(gymnasium.make(ENV_ID, world='open_room', render_mode='rgb_array').unwrapped)


def test_the_spaces_and_the_observation_layout():
    env = gymnasium.make(ENV_ID, world='open_room', max_episode_steps=20)
    assert env.action_space == gymnasium.spaces.Discrete(4)
    space = env.observation_space
    assert space.shape == (9,) and space.dtype == np.float64
    config = SimConfig()
    assert list(space.high[:4]) == [config.max_range] * 4
    assert space.high[4] >= config.v_max and space.high[4] < config.v_max * 1.001
    assert (space.low[6], space.high[6]) == (0.0, 100.0)
    obs, info = env.reset(seed=0)
    core = UavEnv(load_world('open_room'))
    core_obs, _ = core.reset(seed=0)
    assert list(obs[:4]) == list(core_obs.ranges)
    assert list(obs[4:6]) == [0.0, 0.0]
    assert obs[6] == 100.0
    x, y = info['position']
    px, py = core.world.recharge_position
    assert list(obs[7:9]) == [px - x, py - y]
    dict_env = UavNavEnv(world='open_room', observation='dict')
    dict_obs, _ = dict_env.reset(seed=0)
    assert set(dict_obs) == {'ranges', 'velocity', 'battery', 'recharge'}
    assert np.concatenate([dict_obs[k] for k in ('ranges', 'velocity', 'battery',
                                                 'recharge')]).tolist() == obs.tolist()
    assert to_observation(dict_obs) == to_observation(obs) == core_obs


def test_observations_stay_in_the_box_at_full_speed_and_after_bounces(big_world):
    env = UavNavEnv(world=big_world, battery=True)
    env.reset(seed=1)
    fastest = 0.0
    for a in [1] * 60 + [3] * 80 + [0] * 110 + [2] * 110:
        obs, _, terminated, truncated, _ = env.step(a)
        assert env.observation_space.contains(obs)
        fastest = max(fastest, abs(obs[4]))
        if terminated or truncated:
            env.reset()
    assert fastest == pytest.approx(SimConfig().v_max)


def test_info_costs_fast_collisions_and_impact_speed():
    env = gymnasium.make(ENV_ID, world='open_room')
    env.reset(seed=0)
    seen_fast = seen_slow = False
    for a in [1] * 25 + [0] * 4 + [3] * 25:
        _, reward, terminated, _, info = env.step(a)
        speeds = info['impact_speeds']
        assert info['cost'] == float(len(speeds)) and isinstance(info['cost'], float)
        assert info['fast_collisions'] == sum(v >= 2.5 for v in speeds)
        if speeds:
            assert info['impact_speed'] == max(speeds) and reward == -10.0
            seen_fast |= info['fast_collisions'] > 0
            seen_slow |= info['fast_collisions'] < len(speeds)
        else:
            assert info['impact_speed'] == 0.0 and math.isnan(info['step'].impact_speed)
        assert not terminated
    assert seen_fast


def test_seeded_reset_starts_over_unseeded_continues():
    env = UavNavEnv(world='open_room')
    _, info = env.reset(seed=3)
    for _ in range(5):
        env.step(1)
    _, info = env.reset()
    assert info['episode'] == 1 and info['sim_time'] == pytest.approx(5.0)
    _, info = env.reset(seed=3)
    assert info['episode'] == 0 and info['sim_time'] == 0.0


def test_max_episode_steps_and_max_steps_truncate_together():
    env = gymnasium.make(ENV_ID, world='hall', max_steps=12, max_episode_steps=12)
    env.reset(seed=0)
    for k in range(1, 13):
        _, _, terminated, truncated, info = env.step(0)
        assert truncated == (k == 12) and not terminated
    assert info['step'].truncated and info['step'].done


def uav_centre(image) -> tuple:
    rows, cols = np.nonzero(np.all(image == COLOURS['uav'], axis=-1))
    assert rows.size > 0, 'no UAV pixel in the image'
    return rows.mean(), cols.mean()


def test_render_shows_the_map_and_the_uav_moves_in_it():
    env = gymnasium.make(ENV_ID, world='building', render_mode='rgb_array')
    env.reset(seed=0)
    first = env.render()
    core = env.unwrapped
    assert first.shape == core.image_shape == (500, 500, 3) and first.dtype == np.uint8
    for border in (first[0, :], first[-1, :], first[:, 0], first[:, -1]):
        assert np.mean(np.all(border == COLOURS['wall'], axis=-1)) > 0.98  # beams end there
    assert np.any(np.all(first == COLOURS['goal'], axis=-1))
    assert np.any(np.all(first == COLOURS['beam'], axis=-1))
    row0, col0 = uav_centre(first)
    assert (round(row0), round(col0)) == core.pixel(*core.core.position)
    for _ in range(4):
        env.step(1)  # RIGHT
    moved = env.render()
    row1, col1 = uav_centre(moved)
    assert col1 > col0 + 10 and abs(row1 - row0) <= 1
    assert (round(row1), round(col1)) == core.pixel(*core.core.position)
    assert np.any(np.all(moved == COLOURS['track'], axis=-1))
    assert not np.any(np.all(first == COLOURS['track'], axis=-1))
    for _ in range(3):
        env.step(0)  # UP
    row2, _ = uav_centre(env.render())
    assert row2 < row1 - 5  # up in the map is up in the image
    assert UavNavEnv(world='hall').render() is None  # no render mode


def test_bad_arguments_give_clear_errors():
    with pytest.raises(WorldError, match=r"unknown world 'atlantis'.*building"):
        gymnasium.make(ENV_ID, world='atlantis')
    with pytest.raises(WorldError, match='nowhere.yaml'):
        UavNavEnv(world='/nowhere.yaml')
    with pytest.raises(ValueError, match='observation'):
        UavNavEnv(observation='grid')
    with pytest.raises(ValueError, match='render_mode'):
        UavNavEnv(render_mode='human')
    with pytest.raises(TypeError, match='battery'):
        UavNavEnv(battery='yes')
    with pytest.raises(ValueError, match='max_steps'):
        UavNavEnv(max_steps=0)
    with pytest.raises(ValueError, match='sim: give battery'):
        UavNavEnv(sim={'battery': True})
    with pytest.raises(ValueError, match='warp'):
        UavNavEnv(sim={'warp': 9})
    env = UavNavEnv(world='hall')
    env.reset(seed=0)
    with pytest.raises(ValueError, match='direction'):
        env.step(4)


def test_registration_is_idempotent_and_needs_only_the_module_name():
    gym_env.register_envs()
    assert gymnasium.spec(ENV_ID).entry_point == 'aj_sim.gym_env:UavNavEnv'
    probe = ('import gymnasium, sys\n'
             "env = gymnasium.make('aj_sim.gym_env:aj/UavNav-v0', world='hall')\n"
             "print(type(env.unwrapped).__name__, 'aj_sim.gym_env' in sys.modules)\n")
    out = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                         timeout=120, env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['UavNavEnv', 'True']
    light = subprocess.run([sys.executable, '-c',
                            'import aj_sim, sys; print("gymnasium" in sys.modules)'],
                           capture_output=True, text=True, timeout=120)
    assert light.stdout.strip() == 'False'  # `import aj_sim` does not pull Gymnasium in


def test_a_world_s_own_physics_is_under_sim(tmp_path):
    import yaml
    from aj_sim.world import load_world
    d = dict(load_world('open_room').to_dict(), physics={'drag': 0.198})
    path = tmp_path / 'dragged.yaml'
    path.write_text(yaml.safe_dump(d))
    assert UavNavEnv(world=str(path)).config.drag == 0.198
    assert UavNavEnv(world=load_world(path)).config.drag == 0.198
    assert UavNavEnv(world=str(path), sim={'drag': 0.0}).config.drag == 0.0
    assert UavNavEnv(world='open_room').config.drag == 0.0
