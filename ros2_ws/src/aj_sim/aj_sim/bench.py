"""Benchmarks of the env core (no rclpy): command intervals per second, random-agent episodes.

    python -m aj_sim.bench env [--repeats 5] [--world building]
    python -m aj_sim.bench random [--episodes 20] [--seed 0] [--world building]

`random` measures the task's difficulty as in paper Section V.A: the mean number of primitive
actions a uniformly random agent needs to reach the goal (paper: about 3278).
"""

import argparse
import contextlib
import statistics
import sys
import time

from .config import SimConfig
from .env import UavEnv
from .seeding import component_rng
from .world import DEFAULT_WORLD, load_world


def _run_random(env, rng, intervals):
    """Step a random policy for `intervals` command intervals (resetting at episode ends)."""
    env.reset()
    for _ in range(intervals):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(4)))
        if terminated or truncated:
            env.reset()


def _intervals_per_second(world, config, repeats, intervals):
    env = UavEnv(world, config)
    rates = []
    for k in range(repeats):
        rng = component_rng(k, 'random')
        t0 = time.perf_counter()
        _run_random(env, rng, intervals)
        rates.append(intervals / (time.perf_counter() - t0))
    return rates


def bench_env(repeats: int = 5, intervals: int = 2000, world=DEFAULT_WORLD, physics_rate=100.0,
              out=print) -> dict:
    """Command intervals per second of `UavEnv.step` under a random policy, for the substep
    integrator (with the C kernel, and its pure-Python baseline in the same run) and the exact
    one: min and median of `repeats` runs of `intervals` intervals each. Prints one line per
    variant (through `out`) and returns {variant: (min, median)}."""
    from . import native
    w = load_world(world)
    variants = [('substep', False), ('exact', False)]
    if native.kernel() is not None:
        variants.insert(1, ('substep', True))
    else:
        out('the C kernel is unavailable: the substep figure is pure Python')
    results = {}
    for integrator, python in variants:
        config = SimConfig(integrator=integrator, physics_rate=physics_rate)
        with native.disabled() if python else contextlib.nullcontext():
            rates = _intervals_per_second(w, config, repeats, intervals)
        name = integrator + (' (pure Python)' if python else '')
        results[name] = (min(rates), statistics.median(rates))
        ratio = ''
        if python:
            ratio = f'; C kernel / Python {results["substep"][1] / results[name][1]:.2f} (median)'
        out(f'{name:22s} {physics_rate:g} Hz on {w.name}: {min(rates):8.0f} (min) '
            f'{statistics.median(rates):8.0f} (median) command intervals/s over {repeats} runs '
            f'of {intervals}{ratio}')
    return results


def random_agent_steps(world=DEFAULT_WORLD, episodes: int = 20, seed: int = 0,
                       config: SimConfig = None) -> list:
    """Primitive actions per episode of a uniformly random agent (component 'random'), each
    episode run to the goal (the step cap is lifted to 10^7 unless `config` is given)."""
    w = load_world(world)
    env = UavEnv(w, config or SimConfig(max_steps=10 ** 7))
    rng = component_rng(seed, 'random')
    steps = []
    env.reset(seed=seed)
    for _ in range(episodes):
        n = 0
        while True:
            _, _, terminated, truncated, _ = env.step(int(rng.integers(4)))
            n += 1
            if terminated or truncated:
                break
        steps.append(n)
        env.reset()
    return steps


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='python -m aj_sim.bench', description=__doc__.split(
        '\n')[0])
    sub = parser.add_subparsers(dest='what', required=True)
    p_env = sub.add_parser('env', help='command intervals per second of the core')
    p_env.add_argument('--repeats', type=int, default=5)
    p_env.add_argument('--intervals', type=int, default=2000)
    p_env.add_argument('--world', default=DEFAULT_WORLD)
    p_env.add_argument('--physics-rate', type=float, default=100.0)
    p_rnd = sub.add_parser('random', help='random-agent steps to the goal')
    p_rnd.add_argument('--episodes', type=int, default=20)
    p_rnd.add_argument('--seed', type=int, default=0)
    p_rnd.add_argument('--world', default=DEFAULT_WORLD)
    args = parser.parse_args(argv)
    try:
        if args.what == 'env':
            bench_env(args.repeats, args.intervals, args.world, args.physics_rate)
        else:
            t0 = time.perf_counter()
            steps = random_agent_steps(args.world, args.episodes, args.seed)
            print(f'random agent on {args.world}, seed {args.seed}, {args.episodes} episodes: '
                  f'mean {statistics.mean(steps):.0f}, median {statistics.median(steps):.0f}, '
                  f'min {min(steps)}, max {max(steps)} primitive actions to the goal '
                  f'({time.perf_counter() - t0:.1f} s)')
            print('steps per episode:', ' '.join(str(s) for s in steps))
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
