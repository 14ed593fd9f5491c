"""Benchmark of the env core (no rclpy): command intervals per second under random actions.

    python -m aj_sim.bench env [--repeats 5] [--world building]

A world's difficulty for a random agent (paper Section V.A) is measured by `aj world stats`
(aj_bringup.world_stats), with the project's random actor and runner.
"""

import argparse
import contextlib
import statistics
import sys
import time

from .config import SimConfig
from .env import UavEnv
from aj_vocab.seeding import component_rng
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='python -m aj_sim.bench', description=__doc__.split(
        '\n')[0])
    sub = parser.add_subparsers(dest='what', required=True)
    p_env = sub.add_parser('env', help='command intervals per second of the core')
    p_env.add_argument('--repeats', type=int, default=5)
    p_env.add_argument('--intervals', type=int, default=2000)
    p_env.add_argument('--world', default=DEFAULT_WORLD)
    p_env.add_argument('--physics-rate', type=float, default=100.0)
    args = parser.parse_args(argv)
    try:
        bench_env(args.repeats, args.intervals, args.world, args.physics_rate)
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
