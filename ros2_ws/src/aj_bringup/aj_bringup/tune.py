"""`aj tune flat|hrl`: search a learner's open settings for its own best return, on tuning seeds.

A space file (default: the shipped `config/tune/<learner>.yaml`) has `axes` as a sweep spec
does, restricted to `agent.<section>.<key>` of the learner's own sections (lists are choices,
`{uniform|log_uniform: [low, high]}` ranges of a float field); keys the paper fixes (Table 1's
epsilon) are refused. The first setting tried is always the base (the defaults, or
`agent_config`): the search is around it. The sampler then draws the rest of `budget`:
`grid` (every combination, which the budget must hold), `random` or `lhs` (seeded), or `tpe`
(Optuna's TPE sampler, seeded, told the scores in rounds of `batch` settings, so the settings
drawn depend on the seeds and the scores only, never on the backend or the number of workers).

Each setting is a sweep point run on every tuning seed. Its score is the learner's objective
only: the mean over seeds of the mean return of the last `last` episodes. Collisions are
tabulated, never scored. The output is a sweep folder (aj_bringup.sweep: resumable, refused if
made with another search) plus `tune.csv` (one row a setting, ranked), `winner.yaml` (an
`--agent-config` file of the best setting) and `TUNE.md`.
"""

import dataclasses
import json
import math
import os
import sys
from pathlib import Path

from aj_analysis.tune_report import score_point, write_tune_report
from aj_bringup.presets import RunSpec, read_yaml
from aj_bringup.sweep import (CONTINUOUS, Sweep, _check_axis_key, _check_point, _parse_axis,
                              _scale, check_folder, failure_summary, open_backend, plan_sweep,
                              point_id, run_tasks, sample_unit, write_failures,
                              write_sweep_json)

#: The learners tuned, and the settings sections each one reads.
LEARNERS = {'flat': ('flat',), 'hrl': ('tactician', 'strategist', 'root')}
#: Settings the paper fixes (Table 1: epsilon 0.05); a space may not search them.
FIXED = ('epsilon',)
SAMPLERS = ('grid', 'random', 'lhs', 'tpe')
SPACE_KEYS = ('axes',)


@dataclasses.dataclass(frozen=True)
class Search:
    """What a tune runs: learner, base run, seeds, axes, sampler and its settings."""

    learner: str
    space: str
    base: RunSpec
    seeds: int
    axes: tuple
    sampler: str
    sampler_seed: int
    budget: int
    batch: int
    last: int


def space_dirs() -> list:
    """Folders searched for a learner's shipped space: the source tree, then ament prefixes."""
    dirs = [Path(__file__).resolve().parent.parent / 'config' / 'tune']
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]:
        if prefix:
            dirs.append(Path(prefix) / 'share' / 'aj_bringup' / 'config' / 'tune')
    return dirs


def default_space(learner: str) -> str:
    for folder in space_dirs():
        if (folder / f'{learner}.yaml').is_file():
            return str(folder / f'{learner}.yaml')
    raise ValueError(f'no shipped search space for {learner!r} (config/tune/{learner}.yaml)')


def parse_seeds(text: str) -> tuple:
    """'1-5' or '3' -> (first seed, count); ValueError for anything else."""
    low, dash, high = str(text).partition('-')
    try:
        first, last = int(low), int(high) if dash else int(low)
    except ValueError:
        raise ValueError(f'--seeds: expected FIRST-LAST or one seed, got {text!r}') from None
    if first < 0 or last < first:
        raise ValueError(f'--seeds: expected 0 <= FIRST <= LAST, got {text!r}')
    return first, last - first + 1


def current_value(base: RunSpec, key: str):
    """The value the base run gives the setting `agent.<section>.<key>` (lists for tuples)."""
    _, section, name = key.split('.')
    settings = base.agent_settings
    config = settings.flat if section == 'flat' else getattr(settings.hierarchy, section)
    value = getattr(config, name) if hasattr(config, name) else getattr(config.sarsa, name)
    return list(value) if isinstance(value, tuple) else value


def load_space(path: str, learner: str, base: RunSpec) -> tuple:
    """The axes of a space file, checked against the learner and the base (ValueError naming
    the file and the key)."""
    data = read_yaml(path)
    if not isinstance(data, dict) or not isinstance(data.get('axes'), dict) or not data['axes']:
        raise ValueError(f'{path}: axes: must be a non-empty mapping of agent.<section>.<key> '
                         f'-> values')
    for key in data:
        if key not in SPACE_KEYS:
            raise ValueError(f'{path}: {key}: unknown key; known: {", ".join(SPACE_KEYS)}')
    folder = os.path.dirname(os.path.abspath(path))
    axes = []
    for key, value in data['axes'].items():
        where = f'axes: {key}'
        if not isinstance(key, str):
            raise ValueError(f'{path}: axes: keys must be strings, got {key!r}')
        _check_axis_key(path, key)
        parts = key.split('.')
        if parts[0] != 'agent':
            raise ValueError(f'{path}: {where}: a tune searches agent settings only '
                             f'(agent.<section>.<key>)')
        if parts[1] not in LEARNERS[learner]:
            raise ValueError(f'{path}: {where}: {learner} reads the sections '
                             f'{", ".join(LEARNERS[learner])}, not {parts[1]!r}')
        if parts[2] in FIXED:
            raise ValueError(f'{path}: {where}: fixed by the paper (Table 1), not searched')
        axis = _parse_axis(path, key, value)
        if axis.kind == 'grid':
            for choice in axis.values:
                _check_point(path, base, {key: choice}, folder, where)
        else:
            for bound in (axis.low, axis.high):
                _check_point(path, base, {key: bound}, folder, where)
        axes.append(axis)
    return tuple(axes)


def make_search(learner: str, space: str | None = None, seeds: str = '1-5', budget: int = 16,
                sampler: str = 'lhs', sampler_seed: int = 0, batch: int = 4,
                world: str | None = None, episodes: int = 150, max_steps: int | None = None,
                last: int = 30, agent_config: str | None = None) -> Search:
    """A checked :class:`Search` (ValueError naming what is wrong, before anything runs)."""
    if learner not in LEARNERS:
        raise ValueError(f'learner: one of {", ".join(LEARNERS)}, got {learner!r}')
    if sampler not in SAMPLERS:
        raise ValueError(f'--sampler: one of {", ".join(SAMPLERS)}, got {sampler!r}')
    for name, value, low in (('--budget', budget, 1), ('--batch', batch, 1),
                             ('--episodes', episodes, 1), ('--last', last, 1),
                             ('--sampler-seed', sampler_seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f'{name}: must be an integer >= {low}, got {value!r}')
    if last > episodes:
        raise ValueError(f'--last: {last} is more than the {episodes} episodes')
    first, count = parse_seeds(seeds)
    base = RunSpec(preset=learner, episodes=episodes, seed=first, world=world,
                   max_steps=max_steps, agent_config=agent_config).validate()
    space = os.path.abspath(space or default_space(learner))
    axes = load_space(space, learner, base)
    if sampler == 'grid':
        if any(axis.kind != 'grid' for axis in axes):
            raise ValueError(f'{space}: --sampler grid needs lists of values, not ranges')
    return Search(learner, space, base, count, axes, sampler, sampler_seed, budget, batch, last)


def _key(point: dict) -> str:
    return json.dumps(point, sort_keys=True)


def _choice(axis, u: float):
    if axis.kind in CONTINUOUS:
        return _scale(axis, u)
    return axis.values[min(int(u * len(axis.values)), len(axis.values) - 1)]


def drawn_points(search: Search, base_point: dict) -> list:
    """The settings a grid, random or lhs search tries after the base, distinct, in order."""
    import itertools
    seen, points = {_key(base_point)}, []
    if search.sampler == 'grid':
        candidates = (dict(zip((a.key for a in search.axes), combo))
                      for combo in itertools.product(*(a.values for a in search.axes)))
    else:
        def candidates_from(seed):
            for row in sample_unit(search.sampler, search.budget, len(search.axes), seed):
                yield {a.key: _choice(a, u) for a, u in zip(search.axes, row)}
        candidates = itertools.chain.from_iterable(
            candidates_from(search.sampler_seed + k) for k in range(20))
    for point in candidates:
        if len(points) >= search.budget - 1 and search.sampler != 'grid':
            break
        if _key(point) not in seen:
            seen.add(_key(point))
            points.append(point)
    if search.sampler == 'grid' and len(points) > search.budget - 1:
        raise ValueError(f'--budget: the grid of {search.space} has {len(points)} settings '
                         f'besides the base, more than a budget of {search.budget} holds')
    if search.sampler != 'grid' and len(points) < search.budget - 1:
        raise ValueError(f'{search.space}: only {len(points) + 1} distinct settings drawn for '
                         f'a budget of {search.budget}; use --sampler grid or a smaller budget')
    return points


class _Tpe:
    """Optuna's TPE sampler over the axes (choices as categorical indices), told in rounds."""

    def __init__(self, search: Search, base_point: dict):
        import optuna
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.optuna = optuna
        self.axes = search.axes
        self.dists = {}
        for axis in self.axes:
            if axis.kind in CONTINUOUS:
                self.dists[axis.key] = optuna.distributions.FloatDistribution(
                    axis.low, axis.high, log=axis.kind == 'log_uniform')
            else:
                self.dists[axis.key] = optuna.distributions.CategoricalDistribution(
                    list(range(len(axis.values))))
        self.study = optuna.create_study(direction='maximize', sampler=optuna.samplers.TPESampler(
            seed=search.sampler_seed))
        self.base_params = self._params(base_point)

    def _params(self, point: dict):
        params = {}
        for axis in self.axes:
            value = point[axis.key]
            if axis.kind in CONTINUOUS:
                if not axis.low <= value <= axis.high:
                    return None
                params[axis.key] = value
            else:
                matches = [i for i, v in enumerate(axis.values) if _key(v) == _key(value)]
                if not matches:
                    return None
                params[axis.key] = matches[0]
        return params

    def tell_base(self, score: float) -> None:
        """The base setting's score, if the space can express the base."""
        if self.base_params is not None and math.isfinite(score):
            self.study.add_trial(self.optuna.trial.create_trial(
                params=self.base_params, distributions=self.dists, value=score))

    def ask(self, n: int) -> list:
        trials = [self.study.ask(self.dists) for _ in range(n)]
        points = []
        for trial in trials:
            point = {}
            for axis in self.axes:
                value = trial.params[axis.key]
                point[axis.key] = float(value) if axis.kind in CONTINUOUS else axis.values[value]
            points.append((trial, point))
        return points

    def tell(self, trial, score: float) -> None:
        if math.isfinite(score):
            self.study.tell(trial, score)
        else:
            self.study.tell(trial, state=self.optuna.trial.TrialState.FAIL)


def search_record(search: Search) -> dict:
    """What a resumed tune must match (sweep.json's spec)."""
    base = search.base.meta()
    return {'tune': search.learner, 'space_file': search.space,
            'axes': {a.key: (list(a.values) if a.kind == 'grid' else {a.kind: [a.low, a.high]})
                     for a in search.axes},
            'sampler': search.sampler, 'sampler_seed': search.sampler_seed,
            'budget': search.budget, 'batch': search.batch, 'last': search.last,
            'preset': search.learner, 'episodes': search.base.episodes,
            'seed': search.base.seed, 'seeds': search.seeds,
            'max_steps': search.base.max_steps, 'world': base['world'],
            'agent_config': base['agent_config'], 'sim_config': base['sim_config'],
            'name': f'tune_{search.learner}', 'judge_row': search.base.judge_row,
            'battery': None, 'sampling': None}


def _as_sweep(search: Search, points: list) -> Sweep:
    record = search_record(search)
    return Sweep(search.space, record['name'], search.base, search.seeds, search.axes,
                 tuple(points), record)


def run_tune(learner: str, space: str | None = None, seeds: str = '1-5', budget: int = 16,
             sampler: str = 'lhs', sampler_seed: int = 0, batch: int = 4,
             world: str | None = None, episodes: int = 150, max_steps: int | None = None,
             last: int = 30, agent_config: str | None = None, out: str | None = None,
             workers: int | None = None, cluster: str | None = None,
             quiet: bool = False) -> int:
    """Run (or resume) a tune; write tune.csv, winner.yaml, TUNE.md and the sweep report;
    the exit status (0, 1 if a trial failed, 130 if interrupted)."""
    from aj_bringup.experiment import Progress, check_resumable, interrupted, is_done
    search = make_search(learner, space, seeds, budget, sampler, sampler_seed, batch, world,
                         episodes, max_steps, last, agent_config)
    out = os.path.abspath(out or os.path.join('runs', f'tune_{learner}'))
    base_point = {a.key: current_value(search.base, a.key) for a in search.axes}
    planned = [base_point] + ([] if sampler == 'tpe' else drawn_points(search, base_point))
    check_folder(out, _as_sweep(search, planned))
    stream = open(os.devnull, 'w') if quiet else sys.stderr
    total = search.budget * search.seeds
    backend = open_backend(cluster, workers, total)
    failures, points = [], []

    def run(new_points):
        points.extend(new_points)
        sweep = _as_sweep(search, points)
        tasks = plan_sweep(sweep, out)
        for task in tasks:
            if is_done(task):
                check_resumable(task)
        write_sweep_json(out, sweep)
        done = sum(map(is_done, tasks))
        progress = Progress(total, done, backend.workers, stream=stream)
        failures.extend(run_tasks(tasks, backend, progress))
        progress.close()
        return [score_point(out, point_id(len(points) - len(new_points) + i),
                            search.seeds, search.last)
                for i in range(len(new_points))]

    print(f'tune {learner}: {search.budget} settings x {search.seeds} seeds '
          f'(seeds {search.base.seed}-{search.base.seed + search.seeds - 1}), sampler '
          f'{sampler}, {backend.name}, output {out}', file=stream)
    try:
        if sampler == 'tpe':
            tpe = _Tpe(search, base_point)
            (base_score,) = run([base_point])
            tpe.tell_base(base_score['score'] if base_score else math.nan)
            while len(points) < search.budget:
                asked = tpe.ask(min(search.batch, search.budget - len(points)))
                scores = run([point for _, point in asked])
                for (trial, _), score in zip(asked, scores):
                    tpe.tell(trial, score['score'] if score else math.nan)
        else:
            run(planned)
    except KeyboardInterrupt:
        print(file=sys.stderr)
        tasks = plan_sweep(_as_sweep(search, points), out)
        return interrupted(sum(map(is_done, tasks)), total, out)
    finally:
        backend.close()
    write_failures(out, failures)
    from aj_analysis.sweep_report import write_sweep_report
    for written in write_sweep_report(out) + write_tune_report(out):
        print(f'wrote {written}', file=stream)
    tasks = plan_sweep(_as_sweep(search, points), out)
    status, summary = failure_summary(f'tune {learner}', sum(map(is_done, tasks)), len(tasks),
                                      failures)
    print(summary, file=sys.stderr if status else stream)
    return status
