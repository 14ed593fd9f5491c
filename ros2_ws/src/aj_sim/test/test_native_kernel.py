"""The C kernel (dynamics_kernel.c) gives the Python reference's floats, bit for bit (issue 7).

Every double of the state after every command interval, every impact speed and every range is
compared between the C kernel and the Python integrator over thousands of intervals, in every
shipped world and in configurations that exercise drag (terminal speeds below and just above
v_max), resting contact, restitution 0, 0.3 and 1, contact speeds from 0.05 to 0.8 m/s and the
speed clamp. The kernel must be available here: a machine without it would run the
experiments several times slower, so its absence is a failure, not a skip.
"""

import math
import os
import random
import struct
import subprocess
import sys
import zlib

import pytest

from aj_sim import native
from aj_sim.config import SimConfig
from aj_sim.dynamics import Dynamics
from aj_sim.env import UavEnv
from aj_sim.sensors import RangeSensor
from aj_sim.world import load_world

WORLDS = ('building', 'open_room', 'hall')
CONFIGS = {
    'default': SimConfig(),
    'drag': SimConfig(drag=0.3),
    'no_bounce': SimConfig(restitution=0.0),
    'sticky': SimConfig(contact_speed=0.8, restitution=0.9),
    # air drag with terminal speed just above v_max, soft bounces, a wider resting band
    'air': SimConfig(drag=0.198, restitution=0.3, contact_speed=0.2),
    'elastic': SimConfig(drag=0.05, restitution=1.0, contact_speed=0.3),
    'fast': SimConfig(v_max=6.0, force=2.0, physics_rate=50.0),
    'jitter': SimConfig(start_jitter=0.5, max_steps=400),
}


def bits(value) -> str:
    return struct.pack('d', value).hex()


def state(dyn) -> tuple:
    return tuple(bits(v) for v in (dyn.x, dyn.y, dyn.vx, dyn.vy))


def env_pair(world, config):
    fast, ref = UavEnv(load_world(world), config), UavEnv(load_world(world), config)
    ref._dyn = Dynamics(ref.world, config, use_native=False)
    ref._sensor = RangeSensor(ref.world, config.body_radius, config.max_range,
                              use_native=False)
    assert fast._dyn.native and not ref._dyn.native
    return fast, ref


def test_kernel_is_built_here():
    assert native.kernel() is not None, 'the C kernel did not build (see the warning above)'
    assert os.path.exists(native.library_path())


@pytest.mark.parametrize('world', WORLDS)
@pytest.mark.parametrize('name', sorted(CONFIGS))
def test_trajectories_are_bit_identical(world, name):
    config = CONFIGS[name]
    fast, ref = env_pair(world, config)
    rng = random.Random(zlib.crc32(f"{world}/{name}".encode()))
    for env in (fast, ref):
        env.reset(seed=4)
    impacts = resting = 0
    for _ in range(2500):
        # Runs of one command, so the UAV reaches full speed and hits walls hard.
        command = rng.randrange(4) if rng.random() < 0.3 else fast.last_step.command % 4
        a, b = fast.step(command), ref.step(command)
        assert state(fast._dyn) == state(ref._dyn)
        assert [bits(v) for v in a[4]['impact_speeds']] == \
            [bits(v) for v in b[4]['impact_speeds']]
        assert a[0] == b[0] and a[1:4] == b[1:4] and fast.last_step == ref.last_step
        impacts += a[4]['collisions']
        if a[2] or a[3]:
            fast.reset()
            ref.reset()
    assert fast.stats == ref.stats
    resting = fast.stats['resting_contacts']
    assert impacts > 20 and resting > 20  # both kinds of contact were exercised


def test_partial_intervals_and_forced_box_recomputation():
    # The env node advances an interval in parts; the free box is recomputed when told to.
    config = SimConfig()
    fast, ref = env_pair('building', config)
    rng = random.Random(7)
    for env in (fast, ref):
        env.reset(seed=2)
    for k in range(600):
        command = rng.randrange(4)
        for env in (fast, ref):
            env.begin_interval(command)
        while True:
            part = rng.randrange(1, 30)
            if k % 3 == 0:
                fast._dyn._box_here = ref._dyn._box_here = False
            more = fast.advance(part)
            assert ref.advance(part) == more
            assert state(fast._dyn) == state(ref._dyn)
            if not more:
                break
        assert fast.end_interval() == ref.end_interval()
        if fast.last_step.done:
            fast.reset()
            ref.reset()


def test_goal_is_detected_at_the_same_substep():
    world = load_world('open_room')
    config = SimConfig()
    gx0, gy0, gx1, gy1 = world.goal
    for use_native in (True, False):
        dyn = Dynamics(world, config, use_native=use_native)
        dyn.reset(gx0 - 1.0, (gy0 + gy1) / 2, vx=2.0)
        dyn.begin_interval(1)  # RIGHT, into the goal
        done, reached = dyn.advance(config.substeps_per_interval, world.goal)
        if use_native:
            expected = (done, reached, state(dyn))
        else:
            assert (done, reached, state(dyn)) == expected
    assert expected[1] and expected[0] < config.substeps_per_interval


@pytest.mark.parametrize('world', WORLDS)
def test_ranges_are_bit_identical(world):
    w = load_world(world)
    fast = RangeSensor(w, 0.25, 12.0)
    ref = RangeSensor(w, 0.25, 12.0, use_native=False)
    rng = random.Random(3)
    width, height = w.size
    points = [(rng.uniform(0, width), rng.uniform(0, height)) for _ in range(5000)]
    # Beams that graze wall edges and faces, and points on the border.
    for x0, y0, x1, y1 in w.walls:
        for x in (x0, x1, (x0 + x1) / 2):
            for y in (y0, y1, rng.uniform(0, height)):
                points.append((x, y))
    points += [(0.0, 0.0), (width, height), (0.0, height / 2)]
    for x, y in points:
        a, b = fast.ranges32(x, y), ref.ranges32(x, y)
        assert [bits(v) for v in a] == [bits(v) for v in b], (x, y)
        assert all(0.0 <= v <= 12.0 and not math.isnan(v) for v in a)


def _python(code, **env):
    full = dict(os.environ, **env)
    return subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          env=full, timeout=120)


def test_build_into_a_fresh_cache_from_parallel_processes(tmp_path):
    # Workers start together on a clean machine: every one gets a whole library.
    code = ('from aj_sim import native; from aj_sim.dynamics import Dynamics; '
            'from aj_sim.world import load_world; from aj_sim.config import SimConfig; '
            'assert Dynamics(load_world("hall"), SimConfig()).native; '
            'print(native.library_path())')
    procs = [subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True,
                              env=dict(os.environ, AJ_NATIVE_CACHE=str(tmp_path),
                                       AJ_NATIVE='1'))
             for _ in range(4)]
    paths = set()
    for proc in procs:
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        paths.add(out.strip())
    assert len(paths) == 1 and os.path.dirname(paths.pop()) == str(tmp_path)
    assert [p for p in os.listdir(tmp_path) if p.startswith('.build-')] == []


def test_no_compiler_falls_back_with_one_warning(tmp_path):
    code = ('from aj_sim.dynamics import Dynamics; from aj_sim.sensors import RangeSensor; '
            'from aj_sim.world import load_world; from aj_sim.config import SimConfig; '
            'w = load_world("hall"); assert not Dynamics(w, SimConfig()).native; '
            'assert RangeSensor(w, 0.25, 12.0)._c_ranges is None; print("python")')
    proc = _python(code, AJ_NATIVE_CACHE=str(tmp_path), CC='/nonexistent/cc', PATH='/nowhere')
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == 'python'
    lines = [line for line in proc.stderr.splitlines() if 'warning' in line]
    assert len(lines) == 1 and 'no C compiler found' in lines[0], proc.stderr


def test_required_kernel_without_compiler_is_an_error(tmp_path):
    proc = _python('from aj_sim import native; native.kernel()', AJ_NATIVE='1',
                   AJ_NATIVE_CACHE=str(tmp_path), CC='/nonexistent/cc', PATH='/nowhere')
    assert proc.returncode != 0
    assert 'AJ_NATIVE=1 and the C kernel is unavailable: no C compiler found' in proc.stderr


def test_kernel_off_runs_python():
    proc = _python('from aj_sim.dynamics import Dynamics; from aj_sim.world import load_world; '
                   'from aj_sim.config import SimConfig; '
                   'print(Dynamics(load_world("hall"), SimConfig()).native)', AJ_NATIVE='0')
    assert proc.returncode == 0 and proc.stdout.strip() == 'False', proc.stderr
