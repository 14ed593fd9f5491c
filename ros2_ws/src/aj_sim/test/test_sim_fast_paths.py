"""The env core's fast paths give the same floats as the plain ones they replace (issue 7).

Speed must not change a result: every shortcut of the hot loop is checked here against the
straightforward computation, bit for bit.
"""

import math
import random
import struct

import numpy as np

from aj_sim.battery import Battery
from aj_sim.config import SimConfig
from aj_sim.env import UavEnv
from aj_sim.world import load_world
from aj_vocab.float32 import f32


def bits(value) -> bytes:
    return struct.pack('d', value)


def test_f32_is_numpy_float32_rounding():
    rng = np.random.default_rng(0)
    values = list(rng.normal(size=20000) * 10) + list(rng.uniform(0.0, 25.0, 20000)) + [
        0.0, -0.0, 1e-46, -1e-40, 5e-324, 3.4028235e38, 3.4028236e38, -3.5e38, 1e300,
        math.inf, -math.inf, 0.1, 2.5, 100.0 - 1e-9]
    for v in values:
        with np.errstate(over='ignore'):
            expected = float(np.float32(v))
        assert bits(f32(float(v))) == bits(expected), v
    assert math.isnan(f32(math.nan))


def test_battery_update_substeps_equals_repeated_update():
    config = SimConfig(battery=True, drain_rate=30.0, recharge_rate=60.0)
    rng = random.Random(3)
    one, many = (Battery(config, (5.0, 5.0), 1.0) for _ in range(2))
    events = fulls = 0
    for k in range(4000):
        p_inside = 0.6 if (k // 500) % 2 else 0.15  # phases of recharging and of depletion
        inside, count = rng.random() < p_inside, rng.randrange(0, 40)
        event = low = False
        for _ in range(count):
            event = one.update(0.01, inside) or event
            low = low or one.at_lower_bound
        assert many.update_substeps(0.01, inside, count) == (event, low)
        assert bits(many.level) == bits(one.level) and many._armed == one._armed
        events += event
        fulls += one.level == 100.0
    assert events > 10 and fulls > 10  # both bounds were reached


def _steps(env, commands, substeps_at_a_time):
    env.reset(seed=1)
    out = []
    for command in commands:
        if substeps_at_a_time is None:
            *_, info = env.step(command)
        else:
            env.begin_interval(command)
            while env.advance(substeps_at_a_time):
                pass
            *_, info = env.end_interval()
        step = info['step']
        out.append((step, bits(info['position'][0]), bits(info['position'][1]),
                    info['battery_low']))
        if step.done:
            env.reset()
    return out


def test_battery_chunks_equal_one_substep_at_a_time():
    # A small room with a large, often crossed recharge zone and a fast battery: the chunked
    # interval (env.step) against advance(1) per substep, where every chunk is one substep.
    rng = random.Random(5)
    commands = []
    while len(commands) < 1500:
        commands += [rng.randrange(4)] * rng.choice((1, 2, 4))
    for world in ('open_room', 'building'):
        config = SimConfig(battery=True, drain_rate=15.0, recharge_rate=40.0, max_steps=300)
        a = _steps(UavEnv(load_world(world), config), commands, None)
        b = _steps(UavEnv(load_world(world), config), commands, 1)
        assert a == b
        assert any(s[0].recharging for s in a) and any(s[0].battery_depleted for s in a)


def test_free_box_shortcut_changes_nothing():
    # The loop skips recomputing the free box where it was computed at the current position;
    # forcing the recomputation before every substep must give the same trajectory.
    rng = random.Random(11)
    world = load_world('building')
    fast, slow = UavEnv(world), UavEnv(world)
    for env in (fast, slow):
        env.reset(seed=2)
    bounces = 0
    for _ in range(800):
        command = rng.randrange(4)
        fast.step(command)
        slow.begin_interval(command)
        while True:
            slow._dyn._box_here = False
            if not slow.advance(1):
                break
        slow.end_interval()
        assert fast.last_step == slow.last_step
        assert (bits(fast.position[0]), bits(fast.position[1])) == \
            (bits(slow.position[0]), bits(slow.position[1]))
        bounces += fast.last_step.collisions
    assert bounces > 0 and fast.stats == slow.stats
