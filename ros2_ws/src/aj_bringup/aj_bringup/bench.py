"""`aj bench [env|agents|graph|sweep]`: throughput figures, printed, never asserted.

Every figure is measured `repeats` times and printed as min and median (these machines are
noisy). Where a baseline exists it is measured in the same run and the ratio is printed:

- env: command intervals per second of the env core (substep and exact integrators).
- agents: primitive steps per second per core of each preset in-process (one process = one core).
- graph: lockstep command ticks per second of the node graph with the recorder on, and the ratio
  to the in-process runner on the same run (same preset, seed, episodes).
- sweep: trials per minute of a small fixed sweep on the local pool and on a Dask LocalCluster
  with as many workers, the ratio, and the scheduler's overhead per trial.
"""

import io
import os
import statistics
import tempfile

from aj_bringup.presets import RunSpec

AGENT_PRESETS = ('random', 'flat', 'hrl', 'shrl', 'shrl-battery')


def _summary(values: list) -> str:
    return f'min {min(values):,.0f}  median {statistics.median(values):,.0f}'


def bench_agents(repeats: int, episodes: int = 5) -> dict:
    """Primitive steps per second of each preset, in-process, with the env core's C kernel
    and, as the baseline of the same run, with its pure-Python integrator and sensors (the
    same trajectories: the step counts must agree)."""
    from aj_bringup.batch import timed_batch
    from aj_sim import native
    if native.kernel() is None:
        print('agents  (the C kernel is unavailable: both columns are pure Python)')
    results = {}
    for preset in AGENT_PRESETS:
        rates, baseline = [], []
        for k in range(repeats):
            spec = RunSpec(preset=preset, episodes=episodes, seed=1 + k, max_steps=2000)
            _, steps, seconds = timed_batch(spec)
            with native.disabled():
                _, py_steps, py_seconds = timed_batch(spec)
            if py_steps != steps:
                raise RuntimeError(f'{preset} seed {1 + k}: {steps} steps with the C kernel, '
                                   f'{py_steps} without')
            rates.append(steps / seconds)
            baseline.append(py_steps / py_seconds)
        results[preset] = rates
        ratios = [a / b for a, b in zip(rates, baseline)]
        print(f'agents  {preset:<13} steps/s per core: {_summary(rates)}; pure Python '
              f'{_summary(baseline)}; ratio median {statistics.median(ratios):.2f}  '
              f'({repeats} runs of {episodes} episodes)', flush=True)
    return results


def bench_env(repeats: int) -> None:
    """The env core's intervals/s, then the env node's in lockstep (answered by the random
    node, no recorder: the env's own rate over DDS), steady state, min and median."""
    import json
    from aj_bringup.graph import run_graph
    from aj_sim.bench import bench_env as core_bench
    core_bench(repeats=repeats)
    rates = []
    for k in range(min(repeats, 3)):
        spec = RunSpec(preset='random', episodes=2, seed=1 + k, max_steps=1500)
        with tempfile.TemporaryDirectory(prefix='aj-bench-') as tmp:
            out = os.path.join(tmp, 'run')
            if run_graph(spec, out=out, record=False, report=False, stream=io.StringIO()):
                raise RuntimeError(f'env node run {k + 1} failed')
            with open(os.path.join(out, 'run.json')) as f:
                rates.append(json.load(f)['ticks_per_second'])
    print(f'env node lockstep (answered by the random node, no recorder): {_summary(rates)} '
          f'command intervals/s over {len(rates)} runs', flush=True)


def bench_graph(repeats: int, preset: str = 'shrl', episodes: int = 3) -> None:
    """Lockstep ticks/s of the graph (recorder on) against the in-process runner.

    The graph's rate is its steady state, as the runner measures it (step events from the
    first to the last, start-up and shut-down excluded); the in-process rate is of the same
    run (same preset, seed, episodes, step cap).
    """
    import json
    from aj_bringup.batch import timed_batch
    from aj_bringup.graph import run_graph
    graph_rates, batch_rates, ratios, cpus = [], [], [], []
    for k in range(repeats):
        spec = RunSpec(preset=preset, episodes=episodes, seed=1 + k, max_steps=1500)
        _, steps, batch_seconds = timed_batch(spec)
        with tempfile.TemporaryDirectory(prefix='aj-bench-') as tmp:
            out = os.path.join(tmp, 'run')
            status = run_graph(spec, out=out, record=True, report=False, stream=io.StringIO())
            with open(os.path.join(out, 'run.json')) as f:
                meta = json.load(f)
            graph_rate = meta['ticks_per_second']
            cpus.append(meta.get('cpu_ms_per_tick') or {})
        if status != 0:
            raise RuntimeError(f'graph run {k + 1} failed with status {status}')
        graph_rates.append(graph_rate)
        batch_rates.append(steps / batch_seconds)
        ratios.append(graph_rates[-1] / batch_rates[-1])
    print(f'graph   {preset} lockstep ticks/s, recorder on (steady state): '
          f'{_summary(graph_rates)}  ({repeats} runs of {episodes} episodes)', flush=True)
    print(f'batch   {preset} in-process ticks/s, same runs: {_summary(batch_rates)}', flush=True)
    print(f'ratio   graph / in-process: min {min(ratios):.4f}  median '
          f'{statistics.median(ratios):.4f}  (target: graph >= 200 ticks/s)', flush=True)
    _print_cpu(cpus, graph_rates)


def _print_cpu(cpus: list, rates: list) -> None:
    """Where the graph's time goes: CPU time per tick of each process (median over the runs),
    their sum, the rate the machine's cores would allow if that CPU time were the only limit,
    and the wall time per tick."""
    names = [name for name in cpus[0] if all(name in c for c in cpus)] if cpus else []
    if not names:
        return
    per_node = {name: statistics.median(c[name] for c in cpus) for name in names}
    total = statistics.median(sum(c[name] for name in names) for c in cpus)
    cores = os.cpu_count() or 1
    print('cpu     ms per tick (median): ' + ', '.join(
        f'{name} {ms:.2f}' for name, ms in sorted(per_node.items(), key=lambda kv: -kv[1]))
        + f'; total {total:.2f} ms = at most {cores * 1e3 / total:,.0f} ticks/s on {cores} '
        f'cores; wall {1e3 / statistics.median(rates):.2f} ms per tick', flush=True)


#: The fixed sweep of `aj bench sweep`: tiny trials (one point; `seeds` is the trial count).
SWEEP_SPEC = """name: bench
preset: shrl
world: hall
episodes: 3
max_steps: 200
seed: 1
seeds: {trials}
axes:
  judge.tactician.phi: [0.95]
"""
SWEEP_WORKERS = 2


def _empty(item):
    """The empty task of `bench_sweep`: a round trip through a backend and nothing else."""
    return item


def _time_backend(cluster, tasks: list) -> dict:
    """One sweep's trials through a backend made as `aj sweep` makes it (make_backend, then
    map_unordered of sweep.attempt, then close), and a map of as many empty tasks through the
    same backend object before it is closed. Seconds of each phase and the steps per trial;
    RuntimeError if a trial failed."""
    import time
    from aj_bringup.backends import make_backend
    from aj_bringup.sweep import attempt
    t0 = time.perf_counter()
    backend = make_backend(cluster, SWEEP_WORKERS)
    try:
        t1 = time.perf_counter()
        steps = {}
        for task, n, error in backend.map_unordered(attempt, tasks):
            if error is not None:
                raise RuntimeError(f'{backend.name}: trial {task.trial} failed: {error}')
            steps[task.trial] = n
        t2 = time.perf_counter()
        if sorted(backend.map_unordered(_empty, list(range(len(tasks))))) != list(
                range(len(tasks))):
            raise RuntimeError(f'{backend.name}: the empty tasks did not all come back')
        t3 = time.perf_counter()
    finally:
        backend.close()
    t4 = time.perf_counter()
    return {'start': t1 - t0, 'trials': t2 - t1, 'empty': t3 - t2, 'close': t4 - t3,
            'sweep': (t1 - t0) + (t2 - t1) + (t4 - t3), 'steps': steps}


def bench_sweep(repeats: int, trials: int = 16) -> dict:
    """Trials per minute of SWEEP_SPEC on the local pool of SWEEP_WORKERS processes and on a
    Dask LocalCluster of as many workers (`local:N`: 127.0.0.1, no dashboard), both in each
    repeat (their order alternates), through the backends `aj sweep` uses.

    A sweep's wall time runs from making the backend to closing it (the pool spawns its
    processes in every map; the cluster starts once per sweep). The scheduler's overhead per
    trial is printed two ways: the difference of the per-trial wall times (Dask's minus the
    pool's, start and close included) and the time per task of a map of as many empty tasks
    through the same backend object (the pool's includes spawning its processes). The two
    backends must give every trial the same step count (RuntimeError if not)."""
    from aj_bringup.sweep import load_sweep, plan_sweep
    cluster = f'local:{SWEEP_WORKERS}'
    runs = {None: [], cluster: []}
    with tempfile.TemporaryDirectory(prefix='aj-bench-sweep-') as tmp:
        path = os.path.join(tmp, 'bench.yaml')
        with open(path, 'w') as f:
            f.write(SWEEP_SPEC.format(trials=trials))
        spec = load_sweep(path)
        for k in range(repeats):
            for which in ((None, cluster) if k % 2 == 0 else (cluster, None)):
                out = os.path.join(tmp, f'run_{k + 1}_{"dask" if which else "pool"}')
                runs[which].append(_time_backend(which, plan_sweep(spec, out)))
            if runs[None][-1]['steps'] != runs[cluster][-1]['steps']:
                raise RuntimeError(f'repeat {k + 1}: the pool and Dask gave other step counts')
    pool, dask = runs[None], runs[cluster]
    rate = {name: [trials * 60 / r['sweep'] for r in rs] for name, rs in
            (('pool', pool), ('dask', dask))}
    what = f'{trials} trials of shrl on hall, 3 episodes, step cap 200'
    print(f'sweep   pool {SWEEP_WORKERS} local workers, trials/min: {_summary(rate["pool"])}  '
          f'({repeats} sweeps of {what})', flush=True)
    print(f'sweep   dask {cluster}, trials/min: {_summary(rate["dask"])}', flush=True)
    ratios = [d / p for d, p in zip(rate['dask'], rate['pool'])]
    print(f'ratio   dask / pool trials/min: min {min(ratios):.2f}  median '
          f'{statistics.median(ratios):.2f}', flush=True)
    for name, rs in (('pool', pool), ('dask', dask)):
        print(f'phases  {name} seconds (median): ' + ', '.join(
            f'{phase} {statistics.median(r[phase] for r in rs):.2f}'
            for phase in ('start', 'trials', 'close')), flush=True)
    diff = [(d['sweep'] - p['sweep']) * 1e3 / trials for d, p in zip(dask, pool)]
    print(f'overhead dask - pool wall per trial (start and close included): {_ms(diff)}',
          flush=True)
    print(f'empty   {trials} empty tasks through the same backend, per task: pool '
          f'{_ms([r["empty"] * 1e3 / trials for r in pool])} (its spawn included); dask '
          f'{_ms([r["empty"] * 1e3 / trials for r in dask])}', flush=True)
    return rate


def _ms(values: list) -> str:
    return f'min {min(values):.1f}  median {statistics.median(values):.1f} ms'


def run_bench(what: str = 'all', repeats: int = 5, trials: int = 16) -> int:
    if what in ('all', 'env'):
        bench_env(repeats)
    if what in ('all', 'agents'):
        bench_agents(repeats)
    if what in ('all', 'graph'):
        bench_graph(min(repeats, 3))
    if what in ('all', 'sweep'):
        bench_sweep(repeats, trials)
    return 0



