"""Dynamics: numbers worked out by hand (paper Table 1: m = 0.42 kg, f = 0.25 N, v_max 3 m/s)."""

import math

import pytest

from aj_sim.config import SimConfig
from aj_sim.dynamics import Dynamics
from aj_sim.env import UavEnv
from aj_vocab.directions import DOWN, LEFT, RIGHT, UP
from aj_vocab.seeding import component_rng


A = 0.25 / 0.42  # 0.595238... m/s^2
INTEGRATORS = [('substep', 100.0), ('substep', 1.0), ('exact', 100.0), ('exact', 1.0)]


def fly(env, direction, intervals):
    info = None
    for _ in range(intervals):
        _, _, _, _, info = env.step(direction)
    return info


@pytest.mark.parametrize('integrator,rate', INTEGRATORS)
def test_speed_and_distance_from_rest(big_world, integrator, rate):
    env = UavEnv(big_world, SimConfig(integrator=integrator, physics_rate=rate))
    env.reset()
    x0 = big_world.start[0]
    info = fly(env, RIGHT, 1)
    assert info['velocity'][0] == pytest.approx(0.5952, abs=1e-4)       # a * 1 s
    assert info['position'][0] - x0 == pytest.approx(0.2976, abs=1e-4)  # a / 2 * 1 s^2
    info = fly(env, RIGHT, 1)
    assert info['position'][0] - x0 == pytest.approx(1.1905, abs=1e-4)  # a / 2 * 4 s^2
    info = fly(env, RIGHT, 3)
    assert info['velocity'][0] == pytest.approx(2.976, abs=1e-3)        # a * 5 s < v_max
    assert info['velocity'][1] == 0.0
    assert info['position'][0] - x0 == pytest.approx(0.5 * A * 25.0, abs=1e-9)


@pytest.mark.parametrize('integrator,rate', INTEGRATORS)
def test_speed_clamped_at_v_max(big_world, integrator, rate):
    env = UavEnv(big_world, SimConfig(integrator=integrator, physics_rate=rate))
    env.reset()
    info = fly(env, RIGHT, 20)
    assert info['velocity'] == (pytest.approx(3.0, abs=1e-12), 0.0)
    # Clamp reached at t_c = 3 / a = 5.04 s; distance = 3 * t - 3 * t_c / 2 (exact integrator).
    t_c = 3.0 / A
    expected = 3.0 * 20.0 - 0.5 * 3.0 * t_c
    tol = 1e-9 if integrator == 'exact' else 0.5 * A * (1.0 / rate) ** 2 + 1e-9
    assert info['position'][0] - big_world.start[0] == pytest.approx(expected, abs=tol)


@pytest.mark.parametrize('integrator,rate', INTEGRATORS)
def test_speed_never_exceeds_v_max_when_turning(big_world, integrator, rate):
    env = UavEnv(big_world, SimConfig(integrator=integrator, physics_rate=rate))
    env.reset()
    fly(env, RIGHT, 8)
    for _ in range(6):
        info = fly(env, UP, 1)
        assert math.hypot(*info['velocity']) <= 3.0 + 1e-9
    # At v_max the velocity turns towards the thrust at constant speed:
    # tan(theta / 2) = tan(theta0 / 2) exp(-a t / v_max), theta0 = 90 deg.
    theta = 2.0 * math.atan(math.exp(-A * 6.0 / 3.0))
    tol = 1e-9 if integrator == 'exact' else 0.1 if rate == 1.0 else 2e-3
    assert info['velocity'] == (pytest.approx(3.0 * math.sin(theta), abs=tol),
                                pytest.approx(3.0 * math.cos(theta), abs=tol))


@pytest.mark.parametrize('integrator,rate', INTEGRATORS)
def test_bounce_reverses_normal_keeps_tangential(integrator, rate, make_world):
    # No thrust: v = (2.0, 0.5) towards a wall whose inflated face is 1.0 m ahead.
    world = make_world(walls=[(10.0, 0.0, 11.0, 20.0)], start=(8.8, 5.0))
    dyn = Dynamics(world, SimConfig(integrator=integrator, physics_rate=rate,
                                    restitution=0.5))
    dyn.reset(8.8, 5.0, 2.0, 0.5)
    dyn.begin_interval(None)
    dyn.advance(dyn.config.substeps_per_interval, (0.0, 0.0, 0.0, 0.0))
    assert dyn.impacts == [pytest.approx(math.hypot(2.0, 0.5))]  # |v| at contact
    assert dyn.impact_normals == [pytest.approx(2.0)]  # its part towards the wall
    assert dyn.impact_walls == [RIGHT]
    assert (dyn.vx, dyn.vy) == (pytest.approx(-1.0), pytest.approx(0.5))
    # Contact at t = 0.5 s on the face x = 9.8, then 0.5 s back at 1.0 m/s.
    assert dyn.x == pytest.approx(9.8 - 0.5)
    assert dyn.y == pytest.approx(5.0 + 0.5)


@pytest.mark.parametrize('use_native', [True, False])
@pytest.mark.parametrize('velocity,wall,normal', [
    ((2.0, 0.5), RIGHT, 2.0), ((-1.5, 0.4), LEFT, 1.5), ((0.3, 1.2), UP, 1.2),
    ((-0.2, -0.9), DOWN, 0.9)])
def test_each_impact_names_its_wall_and_normal_speed(velocity, wall, normal, use_native,
                                                     make_world):
    # A short wall on each side of the UAV, its inflated face 0.7 to 1 m away; no thrust.
    world = make_world(walls=[(9.2, 4.0, 10.2, 5.0), (5.8, 4.0, 6.8, 5.0),
                              (7.5, 5.7, 8.5, 6.7), (7.5, 2.6, 8.5, 3.6)],
                       start=(8.0, 4.5))
    dyn = Dynamics(world, SimConfig(restitution=0.5), use_native=use_native)
    dyn.reset(8.0, 4.5, *velocity)
    dyn.begin_interval(None)
    dyn.advance(dyn.config.substeps_per_interval, (0.0, 0.0, 0.0, 0.0))
    assert dyn.impact_walls[:1] == [wall]
    assert dyn.impact_normals[0] == pytest.approx(normal)
    assert dyn.impacts[0] == pytest.approx(math.hypot(*velocity))
    assert len(dyn.impacts) == len(dyn.impact_normals) == len(dyn.impact_walls)


@pytest.mark.parametrize('restitution', [0.0, 0.5, 1.0])
def test_bounce_under_thrust_exact(restitution, make_world):
    # From rest, 0.5 m from the face, thrust into the wall: contact speed sqrt(2 a d).
    world = make_world(walls=[(10.0, 0.0, 11.0, 20.0)], start=(9.3, 5.0))
    env = UavEnv(world, SimConfig(integrator='exact', restitution=restitution))
    env.reset()
    v_c = math.sqrt(2.0 * A * 0.5)
    t_c = v_c / A  # 1.296 s: in the second interval
    info = fly(env, RIGHT, 1)
    assert info['collisions'] == 0
    _, reward, _, _, info = env.step(RIGHT)
    assert info['impact_speeds'] == [pytest.approx(v_c)]
    assert info['impact_speed'] == pytest.approx(v_c)
    assert reward == -10.0
    tau = 2.0 - t_c
    v_end = -restitution * v_c + A * tau
    if restitution > 0.0:
        assert info['velocity'][0] == pytest.approx(v_end)
        assert info['position'][0] == pytest.approx(9.8 - restitution * v_c * tau
                                                     + 0.5 * A * tau ** 2)
    else:
        assert info['velocity'][0] == 0.0 and info['position'][0] == 9.8


def test_repeated_bounces_decay_by_restitution_then_rest(make_world):
    # Thrusting into a wall: each rebound returns at the speed it left with (exact ballistics),
    # so successive impact speeds fall by the restitution factor until resting contact.
    world = make_world(walls=[(10.0, 0.0, 11.0, 20.0)], start=(5.0, 5.0))
    env = UavEnv(world, SimConfig(integrator='exact', restitution=0.5, contact_speed=0.05))
    env.reset()
    speeds = []
    for _ in range(60):
        _, _, _, _, info = env.step(RIGHT)
        speeds += info['impact_speeds']
    assert len(speeds) >= 4
    for a, b in zip(speeds, speeds[1:]):
        assert b == pytest.approx(0.5 * a, rel=1e-6)
    assert speeds[-1] * 0.5 <= 0.05        # the next one would be a resting contact
    assert info['position'][0] == 9.8 and info['velocity'] == (0.0, 0.0)
    assert info['collisions'] == 0 and info['step'].reward == -1.0


@pytest.mark.parametrize('integrator', ['substep', 'exact'])
@pytest.mark.parametrize('rate', [1.0, 2.0, 10.0, 100.0, 1000.0])
@pytest.mark.parametrize('body_radius', [0.0, 0.2])
def test_no_tunnelling_through_thin_wall(integrator, rate, body_radius, make_world):
    # A 0.05 m wall; after reaching 3 m/s the UAV covers 3 m per interval at 1 Hz.
    wall = (20.0, 0.0, 20.05, 20.0)
    world = make_world(walls=[wall], start=(2.0, 12.5), goal=(24.0, 1.0, 24.9, 2.0),
                       body_radius=body_radius)
    env = UavEnv(world, SimConfig(integrator=integrator, physics_rate=rate,
                                  body_radius=body_radius, restitution=1.0))
    env.reset()
    hits = 0
    for k in range(40):
        env.begin_interval(RIGHT if k < 30 else DOWN)
        while env.advance(1):
            assert env.position[0] <= wall[0] - body_radius
        _, _, _, _, info = env.end_interval()
        assert info['position'][0] <= wall[0] - body_radius
        hits += info['collisions']
    assert hits > 0


@pytest.mark.parametrize('integrator', ['substep', 'exact'])
@pytest.mark.parametrize('rate', [1.0, 100.0])
def test_random_flight_never_overlaps_a_wall(integrator, rate, make_world):
    world = make_world(walls=[(5.0, 0.0, 5.05, 10.0), (5.0, 12.0, 5.05, 25.0),
                              (10.0, 4.0, 20.0, 4.05), (12.0, 8.0, 12.4, 20.0)],
                       start=(2.0, 2.0))
    env = UavEnv(world, SimConfig(integrator=integrator, physics_rate=rate, max_steps=10 ** 6))
    env.reset()
    rng = component_rng(3, 'random')
    for _ in range(1500):
        env.begin_interval(int(rng.integers(4)))
        while env.advance(10 if rate > 1.0 else 1):
            x, y = env.position
            assert world.is_free(x, y, 0.2 - 1e-9), (x, y)
        _, _, terminated, truncated, _ = env.end_interval()
        x, y = env.position
        assert world.is_free(x, y, 0.2 - 1e-9), (x, y)
        assert math.hypot(*env.velocity) <= 3.0 + 1e-9
        if terminated or truncated:
            env.reset()
    assert env.stats['stalls'] == 0


def test_exact_and_substep_agree(make_world):
    world = make_world(walls=[(12.0, 0.0, 12.2, 20.0)], start=(2.0, 12.0))
    commands = [RIGHT] * 6 + [UP] * 2 + [RIGHT] * 3 + [DOWN] * 4 + [LEFT] * 5 + [UP] * 3
    runs = {}
    for integrator, rate in [('exact', 100.0), ('substep', 100.0), ('substep', 1000.0)]:
        env = UavEnv(world, SimConfig(integrator=integrator, physics_rate=rate))
        env.reset()
        traj = []
        for c in commands:
            _, _, _, _, info = env.step(c)
            traj.append((info['position'], info['velocity'], info['impact_speeds']))
        runs[(integrator, rate)] = traj
    exact = runs[('exact', 100.0)]
    assert sum(len(t[2]) for t in exact) >= 1   # the run includes a bounce
    errors = {}
    for key in [('substep', 100.0), ('substep', 1000.0)]:
        err = 0.0
        for (p, v, imp), (pe, ve, impe) in zip(runs[key], exact):
            err = max(err, math.dist(p, pe), math.dist(v, ve))
            assert len(imp) == len(impe)
            for a, b in zip(imp, impe):
                assert a == pytest.approx(b, abs=0.05)
        errors[key] = err
    assert errors[('substep', 100.0)] < 0.02
    assert errors[('substep', 1000.0)] < errors[('substep', 100.0)] / 3   # converges


def test_exact_independent_of_chunk_size(make_world):
    world = make_world(walls=[(12.0, 0.0, 12.2, 20.0), (0.0, 16.0, 10.0, 16.1)],
                       start=(2.0, 12.0))
    rng = component_rng(7, 'random')
    commands = [int(rng.integers(4)) for _ in range(80)]
    finals = []
    for rate in (1.0, 7.0, 100.0):
        env = UavEnv(world, SimConfig(integrator='exact', physics_rate=rate))
        env.reset()
        for c in commands:
            env.step(c)
        finals.append(env.position + env.velocity)
    for f in finals[1:]:
        assert f == pytest.approx(finals[0], abs=1e-6)


def test_drag_slows_substep_flight(big_world):
    env = UavEnv(big_world, SimConfig(drag=0.5))
    env.reset()
    info = fly(env, RIGHT, 30)
    # Terminal speed a / drag = 1.19 m/s < v_max.
    assert info['velocity'][0] == pytest.approx(A / 0.5, rel=1e-3)


def test_sliding_along_a_wall_is_not_a_collision(make_world):
    # Resting against a wall on the left (thrust LEFT), then sliding up along it with UP.
    world = make_world(walls=[(0.0, 0.0, 1.0, 25.0)], start=(1.2, 2.0))
    for integrator in ('substep', 'exact'):
        env = UavEnv(world, SimConfig(integrator=integrator))
        env.reset()
        _, reward, _, _, info = env.step(LEFT)   # already touching: resting contact
        assert info['collisions'] == 0 and reward == -1.0
        assert info['position'][0] == 1.2
        _, reward, _, _, info = env.step(UP)
        assert info['collisions'] == 0
        assert info['position'][0] == 1.2 and info['position'][1] > 2.0


# Drag, restitution and contact speed (SimConfig keys), in the C kernel and the Python alike --

FAR = (-10.0, -10.0, -9.0, -9.0)  # a goal no flight reaches


def coast(dyn, intervals):
    """Advance whole intervals with the thrust of the last begin_interval; speeds after each."""
    speeds = []
    for _ in range(intervals):
        dyn.advance(dyn.config.substeps_per_interval, FAR)
        speeds.append(math.hypot(dyn.vx, dyn.vy))
    return speeds


@pytest.mark.parametrize('use_native', [True, False])
def test_drag_from_rest_approaches_terminal_speed_from_below(big_world, use_native):
    k = 0.3
    terminal = A / k  # 1.984 m/s, below v_max: the clamp never acts
    dyn = Dynamics(big_world, SimConfig(drag=k), use_native=use_native)
    assert dyn.native == use_native
    dyn.reset(5.0, 100.0)
    dyn.begin_interval(RIGHT)
    speeds = coast(dyn, 30)
    assert all(a < b for a, b in zip(speeds, speeds[1:]))  # rises
    assert max(speeds) < terminal                          # and never exceeds F / (m k)
    dt = dyn.config.dt
    for t, v in enumerate(speeds, start=1):
        n = round(t / dt)
        # Each substep v' = v + (a - k v) dt, so v_n = (a / k) (1 - (1 - k dt)^n) exactly...
        assert v == pytest.approx(terminal * (1.0 - (1.0 - k * dt) ** n), rel=1e-12)
        # ...which is the ODE's (a / k) (1 - exp(-k t)) within (a / k) k dt / (2 e).
        assert abs(v - terminal * (1.0 - math.exp(-k * t))) <= A * dt / (2.0 * math.e)
    assert speeds[-1] == pytest.approx(terminal, rel=2e-4)  # 1 - exp(-9)


@pytest.mark.parametrize('use_native', [True, False])
def test_drag_without_thrust_decays_like_exp(big_world, use_native):
    k, v0 = 0.198, 2.0
    dyn = Dynamics(big_world, SimConfig(drag=k), use_native=use_native)
    dyn.reset(5.0, 100.0, v0, 0.0)
    dyn.begin_interval(None)
    dt = dyn.config.dt
    for t, v in enumerate(coast(dyn, 20), start=1):
        # (1 - k dt)^n = exp(-k t - k^2 dt t / 2 - ...): relative error below k^2 dt t.
        assert v == pytest.approx(v0 * math.exp(-k * t), rel=k * k * dt * t)
        assert v < v0 * math.exp(-k * t)
    # It coasts to a stop by itself: distance v0 / k (1 - exp(-k t)) -> 10.1 m.
    assert dyn.x - 5.0 == pytest.approx(v0 / k * (1.0 - math.exp(-20 * k)), rel=2e-3)
    assert dyn.vy == 0.0


@pytest.mark.parametrize('use_native', [True, False])
def test_drag_at_force_over_mass_vmax_keeps_below_the_clamp(big_world, use_native):
    # k = F / (m v_max): the terminal speed is v_max itself, approached from below, so the
    # clamp (v_max stays the safety bound) never binds.
    config = SimConfig(drag=A / 3.0)
    dyn = Dynamics(big_world, config, use_native=use_native)
    dyn.reset(5.0, 100.0)
    dyn.begin_interval(RIGHT)
    speeds = coast(dyn, 60)
    assert max(speeds) < 3.0 and speeds[-1] > 2.999
    no_drag = Dynamics(big_world, SimConfig(), use_native=use_native)
    no_drag.reset(5.0, 100.0)
    no_drag.begin_interval(RIGHT)
    assert coast(no_drag, 6)[-1] == 3.0  # without drag the clamp holds it at v_max


@pytest.mark.parametrize('use_native', [True, False])
@pytest.mark.parametrize('restitution', [0.0, 1.0])
def test_restitution_scales_the_rebound(make_world, use_native, restitution):
    # No thrust, v = (2.0, 0.5) towards a face 1.0 m ahead: contact after 0.5 s, then 0.5 s
    # more at the rebound velocity (-e 2.0, 0.5).
    world = make_world(walls=[(10.0, 0.0, 11.0, 20.0)], start=(8.8, 5.0))
    dyn = Dynamics(world, SimConfig(restitution=restitution), use_native=use_native)
    dyn.reset(8.8, 5.0, 2.0, 0.5)
    dyn.begin_interval(None)
    dyn.advance(dyn.config.substeps_per_interval, FAR)
    assert dyn.impacts == [pytest.approx(math.hypot(2.0, 0.5))]  # a bounce either way
    assert dyn.vx == pytest.approx(-2.0 * restitution) and dyn.vy == pytest.approx(0.5)
    assert dyn.x == pytest.approx(9.8 - restitution * 2.0 * 0.5)  # 9.8: stays on the face
    assert dyn.y == pytest.approx(5.5)


@pytest.mark.parametrize('use_native', [True, False])
def test_touch_below_contact_speed_is_resting_not_a_bounce(make_world, use_native):
    # Approach at 0.3 m/s: a bounce at the default contact speed (0.05 m/s), resting contact
    # (no impact, normal velocity zeroed, tangential kept) at contact_speed 0.5 m/s.
    world = make_world(walls=[(10.0, 0.0, 11.0, 20.0)], start=(9.6, 5.0))
    for contact_speed, bounced in ((0.05, True), (0.5, False)):
        config = SimConfig(contact_speed=contact_speed)
        dyn = Dynamics(world, config, use_native=use_native)
        dyn.reset(9.6, 5.0, 0.3, 0.4)
        dyn.begin_interval(None)
        dyn.advance(config.substeps_per_interval, FAR)
        if bounced:
            assert dyn.impacts == [pytest.approx(0.5)] and dyn.resting_contacts == 0
            assert dyn.vx == pytest.approx(-0.15)
        else:
            assert dyn.impacts == [] and dyn.resting_contacts == 1
            assert (dyn.x, dyn.vx) == (9.8, 0.0) and dyn.vy == pytest.approx(0.4)
    env = UavEnv(world, SimConfig(contact_speed=0.5))
    env.reset()
    env._dyn.vx = 0.3  # the same touch through the env: no collision, an ordinary reward
    _, reward, _, _, info = env.step(DOWN)
    assert info['collisions'] == 0 and reward == -1.0
