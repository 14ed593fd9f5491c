"""`aj sweep SPEC.yaml`: many settings x many seeds, on the local pool or a Dask cluster.

A spec file names a base run (preset, world, episodes, step cap, battery, Table 3 row, agent and
sim settings files), `seeds` trials per point and `axes`: setting key -> a list of values (a
grid axis) or `{uniform: [low, high]}` / `{log_uniform: [low, high]}` (a continuous axis,
sampled `sampling.samples` times by `sampling.method` random or lhs, seeded by `sampling.seed`).
The points are the grid's product times the samples, in the spec's order; or, in place of
`axes`, `points`: a list of mappings axis key -> value, one point each (an ablation's rows),
with an optional `name` (a label; two points may share one); a key a point leaves out keeps
the base's value. Axis keys:
`judge.<level>.<field>` and `judge.<field>` (every judged level; the keys of a judge settings
file: JudgeConfig fields and the level's options),
`agent.<section>.<key>` (agent settings), `world`, `battery`, `judge_row`, `preset`. A bad spec
is one ValueError naming the file and the key, raised before anything starts.

Trial k of a point is `experiment.trial_spec(point, k)`, run by `experiment.run_task` into
`runs/<point>/trial_<k>/` (written whole or not at all), on a backend of aj_bringup.backends;
a rerun resumes (with more `seeds` it adds their trials), and a folder made from another spec
is refused naming the difference. A trial
that raises is recorded in failures.json; the others go on; the status is 1 at the end.
"""

import dataclasses
import itertools
import json
import math
import os
import sys
import time
import traceback

import numpy as np

from aj_bringup.presets import JUDGE_KEYS, LEVELS, PRESETS, RunSpec, read_yaml

SPEC_KEYS = ('name', 'preset', 'world', 'episodes', 'seed', 'seeds', 'max_steps', 'battery',
             'judge_row', 'agent_config', 'sim_config', 'axes', 'points', 'sampling', 'heatmaps')
#: The key of a listed point that names it (a column of the table, not a setting).
POINT_NAME = 'name'
SAMPLING_KEYS = ('method', 'samples', 'seed')
METHODS = ('random', 'lhs')
CONTINUOUS = ('uniform', 'log_uniform')
PLAIN_AXES = ('world', 'battery', 'judge_row', 'preset')
JUDGE_FIELDS = JUDGE_KEYS  # the judge settings' keys (presets.JUDGE_KEYS)
SWEEP_JSON = 'sweep.json'
FAILURES_JSON = 'failures.json'


@dataclasses.dataclass(frozen=True)
class Axis:
    """One axis: a grid of values, or a continuous range [low, high] (uniform or log)."""

    key: str
    values: tuple = ()
    kind: str = 'grid'
    low: float = math.nan
    high: float = math.nan


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A parsed spec file: the base run, the axes and the points (axis key -> value)."""

    path: str
    name: str
    base: RunSpec
    seeds: int
    axes: tuple
    points: tuple
    #: The spec as parsed, with the files it names read in (what a resume must match).
    record: dict
    heatmaps: tuple = ()


def _fail(path, key, message):
    raise ValueError(f'{path}: {key}: {message}')


def _positive_int(path, key, value, minimum=1):
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        _fail(path, key, f'must be an integer >= {minimum}, got {value!r}')
    return value


def _number(path, key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _fail(path, key, f'must be a finite number, got {value!r}')
    return float(value)


def _resolve(folder: str, text):
    """A file named in the spec, relative to the spec's folder."""
    if text is None:
        return None
    if not isinstance(text, str):
        raise TypeError(text)
    return text if os.path.isabs(text) else os.path.join(folder, text)


def _world(path, key, folder, value):
    """A world name or YAML file -> the file's path (ValueError naming the key if none)."""
    from aj_sim.world import world_path
    if not isinstance(value, str):
        _fail(path, key, f'must be a world name or YAML file, got {value!r}')
    candidate = world_path(_resolve(folder, value) if os.sep in value or value.endswith(
        ('.yaml', '.yml')) else value)
    if not candidate.is_file():
        _fail(path, key, f'no such file or shipped world: {value}')
    return str(candidate)


def _file_text(path, key, file):
    if file is None:
        return None
    try:
        with open(file) as f:
            return f.read()
    except (OSError, TypeError) as exc:
        _fail(path, key, f'cannot read {file!r}: {getattr(exc, "strerror", None) or exc}')


def _parse_axis(path, key, value) -> Axis:
    where = f'axes: {key}'
    if isinstance(value, list):
        if not value:
            _fail(path, where, 'empty axis (give at least one value)')
        if len({json.dumps(v, sort_keys=True) for v in value}) != len(value):
            _fail(path, where, f'repeated value in {value!r}')
        return Axis(key, tuple(value))
    if isinstance(value, dict) and len(value) == 1 and next(iter(value)) in CONTINUOUS:
        kind, bounds = next(iter(value.items()))
        if not isinstance(bounds, list) or len(bounds) != 2:
            _fail(path, where, f'{kind}: expected [low, high], got {bounds!r}')
        low, high = (_number(path, f'{where}: {kind}', b) for b in bounds)
        if not low < high:
            _fail(path, where, f'{kind}: empty range [{low}, {high}]')
        if kind == 'log_uniform' and not low > 0:
            _fail(path, where, f'log_uniform: low must be > 0, got {low}')
        return Axis(key, (), kind, low, high)
    _fail(path, where, f'expected a list of values or {{uniform|log_uniform: [low, high]}}, '
                       f'got {value!r}')


def sample_unit(method: str, samples: int, dims: int, seed: int) -> np.ndarray:
    """`samples` x `dims` points in [0, 1): independent uniform ('random') or a Latin
    hypercube ('lhs': one point in each of `samples` equal strata of every dimension)."""
    rng = np.random.Generator(np.random.PCG64(seed))
    if method == 'random':
        return rng.random((samples, dims))
    cells = np.stack([rng.permutation(samples) for _ in range(dims)], axis=1)
    return (cells + rng.random((samples, dims))) / samples


def _scale(axis: Axis, u: float) -> float:
    if axis.kind == 'log_uniform':
        return float(math.exp(math.log(axis.low) + u * (math.log(axis.high) - math.log(axis.low))))
    return float(axis.low + u * (axis.high - axis.low))


def apply_point(base: RunSpec, point: dict, folder: str = '.', path: str = '') -> RunSpec:
    """The RunSpec of a point: the base with the point's axis values (see the module doc)."""
    spec = base
    for key in PLAIN_AXES:
        if key in point:
            value = point[key]
            if key == 'world':
                value = _world(path, f'axes: {key}', folder, value)
            elif key == 'battery' and not isinstance(value, bool):
                _fail(path, f'axes: {key}', f'must be true or false, got {value!r}')
            spec = dataclasses.replace(spec, **{key: value})
    judge, agent = dict(), dict()
    for key, value in point.items():
        parts = key.split('.')
        if parts[0] == 'judge':
            levels = [parts[1]] if len(parts) == 3 else list(spec.judged_levels)
            if not levels:
                _fail(path, f'axes: {key}', f'the {spec.preset} preset has no judge')
            for level in levels:
                judge[(level, parts[-1])] = value
        elif parts[0] == 'agent':
            agent[(parts[1], parts[2])] = value
    judge_params = tuple(sorted((lvl, name, v) for (lvl, name), v in {
        **dict(((lvl, n), v) for lvl, n, v in base.judge_params), **judge}.items()))
    agent_params = tuple(sorted((s, k, v) for (s, k), v in {
        **dict(((s, k), v) for s, k, v in base.agent_params), **agent}.items()))
    return dataclasses.replace(spec, judge_params=judge_params, agent_params=agent_params)


def _check_axis_key(path, key, where=None):
    parts = key.split('.')
    where = where or f'axes: {key}'
    if key in PLAIN_AXES:
        return
    if parts[0] == 'judge' and len(parts) in (2, 3):
        if len(parts) == 3 and parts[1] not in LEVELS:
            _fail(path, where, f'unknown level {parts[1]!r}; one of {", ".join(LEVELS)}')
        if parts[-1] not in JUDGE_FIELDS:
            _fail(path, where, f'unknown judge field {parts[-1]!r}; one of '
                               f'{", ".join(JUDGE_FIELDS)}')
        return
    if parts[0] == 'agent' and len(parts) == 3:
        from aj_agent.agent_config import SECTIONS
        if parts[1] not in SECTIONS:
            _fail(path, where, f'unknown agent section {parts[1]!r}; one of '
                               f'{", ".join(SECTIONS)}')
        return
    _fail(path, where, f'unknown axis; one of {", ".join(PLAIN_AXES)}, judge.<level>.<field>, '
                       f'judge.<field>, agent.<section>.<key>')


def _check_point(path, base, point, folder, where):
    """Build and validate the point's RunSpec; a ValueError names the file and `where`."""
    try:
        spec = apply_point(base, point, folder, path)
        spec.validate()
        spec.meta()
    except ValueError as exc:
        text = str(exc)
        text = text.removeprefix(f'{path}: ').removeprefix(where.removeprefix('axes: ') + ': ')
        raise ValueError(f'{path}: {where}: {text}') from None
    return spec


def load_sweep(path: str) -> Sweep:
    """Parse and check a spec file (module docstring); ValueError naming file and key."""
    folder = os.path.dirname(os.path.abspath(path))
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ValueError(f'{path}: must be a mapping of {", ".join(SPEC_KEYS)}')
    for key in data:
        if key not in SPEC_KEYS:
            _fail(path, key, f'unknown key; known: {", ".join(SPEC_KEYS)}')
    name = data.get('name', os.path.splitext(os.path.basename(path))[0])
    if not isinstance(name, str) or not name or any(c in name for c in '/\\ '):
        _fail(path, 'name', f'must be a word without spaces or slashes, got {name!r}')
    preset = data.get('preset', 'shrl')
    if preset not in PRESETS:
        _fail(path, 'preset', f'unknown {preset!r}; one of {", ".join(PRESETS)}')
    episodes = _positive_int(path, 'episodes', data.get('episodes', 150))
    seed = _positive_int(path, 'seed', data.get('seed', 1), minimum=0)
    seeds = _positive_int(path, 'seeds', data.get('seeds', 10))
    max_steps = data.get('max_steps')
    if max_steps is not None:
        _positive_int(path, 'max_steps', max_steps)
    battery = data.get('battery')
    if battery is not None and not isinstance(battery, bool):
        _fail(path, 'battery', f'must be true or false, got {battery!r}')
    judge_row = data.get('judge_row', 1)
    if judge_row not in range(1, 9) or isinstance(judge_row, bool):
        _fail(path, 'judge_row', f'Table 3 has rows 1 to 8, got {judge_row!r}')
    world = data.get('world')
    world_file = _world(path, 'world', folder, world) if world is not None else None
    files = {}
    for key in ('agent_config', 'sim_config'):
        value = data.get(key)
        if value is not None and not isinstance(value, str):
            _fail(path, key, f'must be a file name, got {value!r}')
        files[key] = os.path.abspath(_resolve(folder, value)) if value else None
        if files[key] and not os.path.isfile(files[key]):
            _fail(path, key, f'no such file: {value}')
    base = RunSpec(preset=preset, episodes=episodes, seed=seed, judge_row=judge_row,
                   battery=battery, world=world_file, max_steps=max_steps, **files)
    try:
        base.validate()
    except ValueError as exc:
        raise ValueError(f'{path}: {str(exc).removeprefix(f"{path}: ")}') from None
    if data.get('points') is not None:
        if data.get('axes') is not None or data.get('sampling') is not None:
            _fail(path, 'points', 'give either axes (and sampling) or points, not both')
        axes, points = _listed_points(path, data['points'], base, folder)
    else:
        axes, points = _axes_points(path, data, base, folder)
    heatmaps = _parse_heatmaps(path, data.get('heatmaps'), [a.key for a in axes])
    sampling = data.get('sampling')
    record = {
        'name': name, 'preset': preset, 'episodes': episodes, 'seed': seed, 'seeds': seeds,
        'max_steps': max_steps, 'battery': battery, 'judge_row': judge_row, 'world': world,
        'agent_config': base.meta()['agent_config'], 'sim_config': base.meta()['sim_config'],
        'axes': {a.key: (list(a.values) if a.kind == 'grid' else {a.kind: [a.low, a.high]})
                 for a in axes},
        'sampling': sampling if any(a.kind != 'grid' for a in axes) else None,
    }
    if data.get('points') is not None:
        record['points'] = list(points)
    return Sweep(path, name, base, seeds, tuple(axes), tuple(points), record, heatmaps)


def _listed_points(path, listed, base, folder) -> tuple:
    """(axes, points) of a spec's `points:` list; an axis per key, in order of appearance,
    holding the values the points give it."""
    if not isinstance(listed, list) or not listed:
        _fail(path, 'points', f'must be a non-empty list of mappings axis key -> value, got '
                              f'{listed!r}')
    keys, seen, points = {}, set(), []
    for i, point in enumerate(listed, 1):
        where = f'points: {i}'
        if not isinstance(point, dict) or not point:
            _fail(path, where, f'must be a non-empty mapping axis key -> value, got {point!r}')
        for key, value in point.items():
            if not isinstance(key, str):
                _fail(path, where, f'keys must be strings, got {key!r}')
            if key == POINT_NAME:
                if not isinstance(value, str) or not value:
                    _fail(path, f'{where}: {key}', f'must be a non-empty string, got {value!r}')
            else:
                _check_axis_key(path, key, f'{where}: {key}')
            keys.setdefault(key, [])
            if value not in keys[key]:
                keys[key].append(value)
        settings = json.dumps({k: v for k, v in point.items() if k != POINT_NAME},
                              sort_keys=True)
        if settings in seen:
            _fail(path, where, f'the same settings as an earlier point: {settings}')
        seen.add(settings)
        for key, value in point.items():  # each key on its own first, so the error names it
            if key != POINT_NAME:
                _check_point(path, base, {key: value}, folder, f'{where}: {key}')
        _check_point(path, base, point, folder, where)
        points.append(dict(point))
    return tuple(Axis(key, tuple(values)) for key, values in keys.items()), tuple(points)


def _axes_points(path, data, base, folder) -> tuple:
    """(axes, points) of a spec's `axes:` (and `sampling:`): the grid times the samples."""
    axes_data = data.get('axes')
    if not isinstance(axes_data, dict) or not axes_data:
        _fail(path, 'axes', f'must be a non-empty mapping of setting key -> values, got '
                            f'{axes_data!r}')
    axes = []
    for key, value in axes_data.items():
        if not isinstance(key, str):
            _fail(path, 'axes', f'keys must be strings, got {key!r}')
        _check_axis_key(path, key)
        axes.append(_parse_axis(path, key, value))
    grid = [a for a in axes if a.kind == 'grid']
    continuous = [a for a in axes if a.kind != 'grid']
    sampling = data.get('sampling')
    if continuous:
        if not isinstance(sampling, dict):
            _fail(path, 'sampling', f'continuous axes ({continuous[0].key}) need sampling: '
                                    f'{{method: random|lhs, samples: N, seed: S}}')
        for key in sampling:
            if key not in SAMPLING_KEYS:
                _fail(path, f'sampling: {key}', f'unknown key; known: {", ".join(SAMPLING_KEYS)}')
        method = sampling.get('method', 'lhs')
        if method not in METHODS:
            _fail(path, 'sampling: method', f'one of {", ".join(METHODS)}, got {method!r}')
        samples = _positive_int(path, 'sampling: samples', sampling.get('samples'))
        sample_seed = _positive_int(path, 'sampling: seed', sampling.get('seed', 0), minimum=0)
        unit = sample_unit(method, samples, len(continuous), sample_seed)
        drawn = [{a.key: _scale(a, u) for a, u in zip(continuous, row)} for row in unit]
    elif sampling is not None:
        _fail(path, 'sampling', 'only for continuous axes ({uniform|log_uniform: [low, high]})')
    else:
        drawn = [{}]
    # Each grid value on its own first, so that the error names the axis and the value.
    for axis in grid:
        for value in axis.values:
            _check_point(path, base, {axis.key: value}, folder, f'axes: {axis.key}')
    points = []
    for combo in itertools.product(*(a.values for a in grid)):
        for extra in drawn:
            point = dict(zip((a.key for a in grid), combo), **extra)
            # keep the spec's axis order
            points.append({a.key: point[a.key] for a in axes})
    for i, point in enumerate(points):
        _check_point(path, base, point, folder, f'axes: point {point_id(i)} {point}')
    return axes, points


def _parse_heatmaps(path, value, keys):
    """`heatmaps: [[x_axis, y_axis, measure], ...]`; default: every pair of axes."""
    from aj_analysis.sweep_report import MEASURES
    if value is None:
        return ()
    if not isinstance(value, list):
        _fail(path, 'heatmaps', f'must be a list of [x axis, y axis, measure], got {value!r}')
    out = []
    for item in value:
        if (not isinstance(item, list) or len(item) != 3 or item[0] not in keys
                or item[1] not in keys or item[0] == item[1] or item[2] not in MEASURES):
            _fail(path, 'heatmaps', f'expected [x axis, y axis, measure] with two different '
                                    f'axes of the spec and a measure of '
                                    f'{", ".join(MEASURES)}, got {item!r}')
        out.append(tuple(item))
    return tuple(out)


def point_id(index: int) -> str:
    return f'p{index + 1:04d}'


def plan_sweep(sweep: Sweep, out: str) -> list:
    """Every trial of a sweep, in (point, trial) order, as experiment.Task s."""
    from aj_bringup.experiment import Task, trial_spec
    folder = os.path.dirname(os.path.abspath(sweep.path))
    tasks = []
    for i, point in enumerate(sweep.points):
        spec = apply_point(sweep.base, point, folder, sweep.path)
        for k in range(1, sweep.seeds + 1):
            tasks.append(Task('sweep', point_id(i), k, trial_spec(spec, k),
                              os.path.join(out, 'runs', point_id(i), f'trial_{k}')))
    return tasks


def _first_difference(old, new, where=''):
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new), key=str):
            found = _first_difference(old.get(key), new.get(key), f'{where}{key}.')
            if found:
                return found
        return None
    return None if old == new else (where.rstrip('.') or 'spec', old, new)


def check_folder(out: str, sweep: Sweep, more_seeds: bool = False) -> int | None:
    """Refuse (ValueError) an output folder that holds a sweep made with another spec. With
    `more_seeds`, a spec that differs only in more `seeds` is taken (trial k of a point is
    the same run whatever the number of seeds); the folder's earlier number of seeds then, else
    None."""
    path = os.path.join(out, SWEEP_JSON)
    if not os.path.isfile(path):
        if os.path.isdir(out) and os.listdir(out):
            raise ValueError(f'{out}: not empty and not a sweep folder; give another --out')
        return None
    try:
        with open(path) as f:
            recorded = json.load(f)['spec']
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f'{path}: cannot read: {exc}') from None
    new = json.loads(json.dumps(sweep.record))
    old_seeds = recorded.get('seeds')
    if more_seeds and isinstance(old_seeds, int) and old_seeds < new['seeds'] and \
            _first_difference(dict(recorded, seeds=new['seeds']), new) is None:
        return old_seeds
    found = _first_difference(recorded, new)
    if found:
        key, old, new = found
        raise ValueError(f'{out}: made with another spec: {key} is {old!r} there, {new!r} in '
                         f'{sweep.path}; give another --out')


def write_sweep_json(out: str, sweep: Sweep) -> None:
    data = {'spec': sweep.record, 'axis_keys': [a.key for a in sweep.axes],
            'points': [{'point': point_id(i), 'values': p} for i, p in enumerate(sweep.points)],
            'heatmaps': [list(h) for h in sweep.heatmaps]}
    os.makedirs(out, exist_ok=True)
    tmp = os.path.join(out, SWEEP_JSON + '.tmp')
    with open(tmp, 'w') as f:
        json.dump(data, f, indent=2, sort_keys=True)
        f.write('\n')
    os.replace(tmp, os.path.join(out, SWEEP_JSON))


def attempt(task) -> tuple:
    """Run one trial (experiment.run_task); (task, steps, None) or (task, 0, error text) if
    it raised, so that one failing trial does not stop the others."""
    from aj_bringup import experiment
    try:
        _, steps, _ = experiment.run_task(task)
        return task, steps, None
    except Exception as exc:  # noqa: BLE001 - recorded with the trial, the sweep goes on
        return task, 0, ''.join(traceback.format_exception_only(type(exc), exc)).strip()


def default_out(name: str) -> str:
    stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
    return os.path.join('runs', f'{stamp}_sweep_{name}')


def run_tasks(tasks: list, backend, progress) -> list:
    """Run the trials not yet done on `backend`, ticking `progress`; the failures, each
    {point, trial, seed, error}. KeyboardInterrupt passes through (the finished trials stay)."""
    from aj_bringup.experiment import cost, is_done
    todo = sorted((task for task in tasks if not is_done(task)), key=lambda t: -cost(t))
    failures = []
    for task, steps, error in backend.map_unordered(attempt, todo):
        if error is None:
            progress.update(steps)
        else:
            failures.append({'point': task.setting, 'trial': task.trial,
                             'seed': task.spec.seed, 'error': error})
            progress.fail()
    return failures


def write_failures(out: str, failures: list) -> None:
    failures = sorted(failures, key=lambda f: (f['point'], f['trial']))
    with open(os.path.join(out, FAILURES_JSON), 'w') as f:
        json.dump(failures, f, indent=2, sort_keys=True)
        f.write('\n')


def open_backend(cluster, workers, todo: int):
    """The backend of a sweep with `todo` trials left (aj_bringup.backends.make_backend)."""
    from aj_bringup.backends import make_backend
    return make_backend(cluster, max(1, min(workers or os.cpu_count() or 1, todo or 1)))


def failure_summary(what: str, done: int, total: int, failures: list) -> tuple:
    """(exit status, summary line) at the end of a sweep or tune."""
    summary = f'{what}: {done}/{total} trials done, {len(failures)} failed'
    if not failures:
        return 0, summary
    first = min(failures, key=lambda f: (f['point'], f['trial']))
    return 1, (f'{summary}; first: {first["point"]} trial {first["trial"]}: '
               f'{first["error"].splitlines()[-1]} (all in {FAILURES_JSON})')


def run_sweep(path: str, out: str | None = None, workers: int | None = None,
              cluster: str | None = None, quiet: bool = False, report: bool = True,
              reuse: tuple = ()) -> int:
    """Run (or resume) a sweep, then write its table, figures and SWEEP.md; the exit status
    (0, 1 if a trial failed, 130 if interrupted). `reuse`: folders whose finished trials of
    the same runs are copied instead of run (experiment.reusable_trials)."""
    from aj_bringup.experiment import (Progress, check_finished, copy_reused, interrupted,
                                       is_done, reusable_trials)
    sweep = load_sweep(path)
    out = os.path.abspath(out or default_out(sweep.name))
    grown = check_folder(out, sweep, more_seeds=True)
    tasks = plan_sweep(sweep, out)
    done_before = check_finished(tasks)
    stream = open(os.devnull, 'w') if quiet else sys.stderr
    found = reusable_trials(tasks, reuse, out=stream)
    reused = len(found)
    backend = open_backend(cluster, workers, len(tasks) - done_before - reused)
    try:
        write_sweep_json(out, sweep)
        copy_reused(found)
        print(f'sweep {sweep.name}: {len(sweep.points)} points x {sweep.seeds} seeds = '
              f'{len(tasks)} trials ({done_before} already done'
              + (f', {reused} copied from --reuse' if reuse else '') + f'), {backend.name}, '
              f'output {out}' + (f'; seeds {grown} -> {sweep.seeds}' if grown else ''),
              file=stream)
        progress = Progress(len(tasks), done_before + reused, backend.workers, stream=stream)
        failures = run_tasks(tasks, backend, progress)
    except KeyboardInterrupt:
        print(file=sys.stderr)
        return interrupted(sum(map(is_done, tasks)), len(tasks), out)
    finally:
        backend.close()
    progress.close()
    write_failures(out, failures)
    if report:
        from aj_analysis.sweep_report import write_sweep_report
        for written in write_sweep_report(out):
            print(f'wrote {written}', file=stream)
    status, summary = failure_summary(f'sweep {sweep.name}', sum(map(is_done, tasks)),
                                      len(tasks), failures)
    print(summary, file=sys.stderr if status else stream)
    return status
