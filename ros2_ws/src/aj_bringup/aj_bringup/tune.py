"""`aj tune flat|hrl|judge`: search a learner's open settings for its own best return, or the
judge's open choices for the paper's Table 3 interjection rates, on tuning seeds.

A space file (default: the shipped `config/tune/<learner>.yaml`) has `axes` as a sweep spec
does, restricted to `agent.<section>.<key>` of the learner's own sections (lists are choices,
`{uniform|log_uniform: [low, high]}` ranges of a float field); what the paper fixes is refused
(Table 1's epsilon; range bins other than Section IV's three levels). The first setting tried is always the base (the defaults, or
`agent_config`): the search is around it. The sampler then draws the rest of `budget`:
`grid` (every combination, which the budget must hold), `one-at-a-time` (each axis's other
choices alone, the rest at the base's values: a screening of one setting per choice, which the
budget must hold), `random` or `lhs` (seeded), or `tpe`
(Optuna's TPE sampler, seeded, told the scores in rounds of `batch` settings, so the settings
drawn depend on the seeds and the scores only, never on the backend or the number of workers).

Each setting is a sweep point run on every tuning seed. Its score is the learner's objective
only: the mean over seeds of the mean return of the last `last` episodes. Collisions are
tabulated, never scored.

`aj tune judge` searches what the paper leaves open about the judge of one judged `level` of
preset shrl (the tactician): its space may name only `judge.<level>.<option>` of JUDGE_OPEN
(its state, its backup, what counts as unsafe); Table 3's own parameters (j0, phi, rho, the
bounds) and agent settings are refused, and every combination of the choices must make a valid
judge. Each setting runs all eight Table 3 rows on every seed (sweep points setting x row), and
its score is how close its interjections per primitive action come to the paper's, row by row
(aj_analysis.tune_report.judge_score); collisions are tabulated, never scored.

The output is a sweep folder (aj_bringup.sweep: resumable, refused if made with another search)
plus `tune.csv` (one row a setting, ranked), `winner.yaml` (an `--agent-config` file of the best
setting, or a `--judge-config` file for the judge) and `TUNE.md`.
"""

import dataclasses
import json
import math
import os
import sys
from pathlib import Path

from aj_analysis.tune_report import score_setting, write_tune_report
from aj_bringup.presets import JUDGE_KEYS, JUDGE_OPTIONS, PRESETS, RunSpec, read_yaml
from aj_bringup.sweep import (CONTINUOUS, Axis, Sweep, _check_axis_key, _check_point,
                              _parse_axis, _scale, apply_point, check_folder, failure_summary,
                              open_backend, plan_sweep, point_id, run_tasks, sample_unit,
                              write_failures, write_sweep_json)
from aj_judge.presets import ROWS

#: The learners tuned, and the settings sections each one reads.
LEARNERS = {'flat': ('flat',), 'hrl': ('tactician', 'strategist', 'root')}
#: Settings the paper fixes (Table 1: epsilon 0.05); a space may not search them.
FIXED = ('epsilon',)
#: Range bins whose number the paper fixes (Section IV: sensor resolution 3, Critical, Close,
#: Far): a space may move their two edges, not add a level.
THREE_LEVELS = ('agent.flat.range_thresholds', 'agent.tactician.range_thresholds')
SAMPLERS = ('grid', 'one-at-a-time', 'random', 'lhs', 'tpe')
#: Samplers that try a fixed list of settings (lists of choices only; the budget must hold it).
LISTED = ('grid', 'one-at-a-time')
SPACE_KEYS = ('axes',)
#: What `aj tune` searches: a learner's settings, or the judge's open choices.
KINDS = tuple(LEARNERS) + ('judge',)
#: The preset whose judge `aj tune judge` tunes.
JUDGE_PRESET = 'shrl'
#: The judge's open choices a judge space may search: the level's options (its state, its
#: backup, what counts as unsafe) and what an unsafe outcome after the backup does.
JUDGE_OPEN = JUDGE_OPTIONS + ('unsafe_after_backup',)
#: Judge settings the paper fixes (Table 3's j0, phi, rho and the bounds); never searched.
JUDGE_FIXED = tuple(key for key in JUDGE_KEYS if key not in JUDGE_OPEN)
#: Most combinations of a judge space's choices checked before anything runs.
JUDGE_COMBINATIONS = 10000


@dataclasses.dataclass(frozen=True)
class Search:
    """What a tune runs: learner (or 'judge'), base run, seeds, axes, sampler and its
    settings; for the judge the judged level and the Table 3 rows every setting runs."""

    learner: str
    space: str
    base: RunSpec
    seeds: int
    axes: tuple
    sampler: str
    sampler_seed: int
    budget: int
    batch: int
    last: int | None
    level: str | None = None
    rows: tuple = ()

    @property
    def points_per_setting(self) -> int:
        """Sweep points of one setting: one per Table 3 row for the judge, else one."""
        return len(self.rows) or 1


def space_dirs() -> list:
    """Folders searched for a learner's shipped space: the source tree, then ament prefixes."""
    from aj_vocab.config_dirs import config_dirs
    return config_dirs(Path(__file__).parent, 'aj_bringup', 'tune')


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
    """The value the base run gives the setting `agent.<section>.<key>` (lists for tuples) or
    `judge.<level>.<key>` (the level's judge as the base builds it)."""
    _, section, name = key.split('.')
    if key.startswith('judge.'):
        if name not in JUDGE_OPTIONS:
            return getattr(base.judge_config_of(section), name)
        return getattr(base.level_judge(section), name)
    settings = base.agent_settings
    config = settings.flat if section == 'flat' else getattr(settings.hierarchy, section)
    value = getattr(config, name) if hasattr(config, name) else getattr(config.sarsa, name)
    return list(value) if isinstance(value, tuple) else value


def _check_judge_key(path: str, key: str, level: str) -> None:
    """Refuse (ValueError naming file and key) a judge space key that is not an open choice
    of the judge at `level`."""
    where = f'axes: {key}'
    parts = key.split('.')
    if key == 'judge_row':
        raise ValueError(f'{path}: {where}: every setting runs all eight Table 3 rows; not '
                         f'searched')
    if parts[0] != 'judge':
        raise ValueError(f"{path}: {where}: a judge tune searches the judge's open choices "
                         f'only (judge.{level}.<option>, option one of {", ".join(JUDGE_OPEN)})')
    if parts[-1] in JUDGE_FIXED:
        raise ValueError(f'{path}: {where}: fixed by the paper (Table 3: j0, phi, rho and the '
                         f'bounds), not searched')
    if len(parts) != 3:
        raise ValueError(f'{path}: {where}: name the level: judge.{level}.{parts[-1]}')
    if parts[1] != level:
        raise ValueError(f'{path}: {where}: the tune judges the {level} level (--level), not '
                         f'{parts[1]!r}')


def _check_combinations(path: str, base: RunSpec, axes: tuple) -> None:
    """Every combination of a judge space's choices (a range by its two ends) must make a
    valid judge; ValueError naming file and the first combination that does not."""
    import itertools
    values = [a.values if a.kind == 'grid' else (a.low, a.high) for a in axes]
    count = math.prod(len(v) for v in values)
    if count > JUDGE_COMBINATIONS:
        raise ValueError(f'{path}: axes: {count} combinations of choices, more than '
                         f'{JUDGE_COMBINATIONS} (a judge has a few open choices)')
    for combo in itertools.product(*values):
        point = dict(zip((a.key for a in axes), combo))
        try:
            # only the judge settings differ from the (validated) base: build the judges alone
            apply_point(base, point)._check_judges()
        except ValueError as exc:
            raise ValueError(f'{path}: axes: combination {point}: {exc}') from None


def load_space(path: str, learner: str, base: RunSpec, level: str | None = None) -> tuple:
    """The axes of a space file, checked against the learner (or the judge at `level`) and the
    base (ValueError naming the file and the key)."""
    data = read_yaml(path)
    pattern = f'judge.{level}.<option>' if learner == 'judge' else 'agent.<section>.<key>'
    if not isinstance(data, dict) or not isinstance(data.get('axes'), dict) or not data['axes']:
        raise ValueError(f'{path}: axes: must be a non-empty mapping of {pattern} -> values')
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
        if learner == 'judge':
            _check_judge_key(path, key, level)
        elif parts[0] != 'agent':
            raise ValueError(f'{path}: {where}: a tune searches agent settings only '
                             f'(agent.<section>.<key>)')
        elif parts[1] not in LEARNERS[learner]:
            raise ValueError(f'{path}: {where}: {learner} reads the sections '
                             f'{", ".join(LEARNERS[learner])}, not {parts[1]!r}')
        elif parts[2] in FIXED:
            raise ValueError(f'{path}: {where}: fixed by the paper (Table 1), not searched')
        axis = _parse_axis(path, key, value)
        if key in THREE_LEVELS and any(not isinstance(v, list) or len(v) != 2
                                       for v in axis.values):
            raise ValueError(f'{path}: {where}: the paper fixes three range levels (Section IV):'
                             f' give two edges each')
        if axis.kind == 'grid':
            for choice in axis.values:
                _check_point(path, base, {key: choice}, folder, where)
        else:
            for bound in (axis.low, axis.high):
                _check_point(path, base, {key: bound}, folder, where)
        axes.append(axis)
    if learner == 'judge':
        _check_combinations(path, base, tuple(axes))
    return tuple(axes)


def _check_level(learner: str, level: str | None) -> str | None:
    """The judged level of a tune: --level for the judge (default the tactician), which
    JUDGE_PRESET must judge; None for a learner, which takes no --level."""
    if learner != 'judge':
        if level is not None:
            raise ValueError('--level: only for aj tune judge')
        return None
    level = 'tactician' if level is None else level
    judged = PRESETS[JUDGE_PRESET].judges
    if level not in judged:
        raise ValueError(f'--level: the {JUDGE_PRESET} preset judges the '
                         f'{", ".join(judged)} level only, not {level!r}')
    return level


def make_search(learner: str, space: str | None = None, seeds: str = '1-5', budget: int = 16,
                sampler: str = 'lhs', sampler_seed: int = 0, batch: int = 4,
                world: str | None = None, episodes: int = 150, max_steps: int | None = None,
                last: int | None = None, agent_config: str | None = None,
                level: str | None = None) -> Search:
    """A checked :class:`Search` (ValueError naming what is wrong, before anything runs).
    `learner`: flat, hrl or judge; `last` (default 30) only for a learner, `level` (default
    the tactician) only for the judge, whose score takes every episode."""
    if learner not in KINDS:
        raise ValueError(f'learner: one of {", ".join(KINDS)}, got {learner!r}')
    if sampler not in SAMPLERS:
        raise ValueError(f'--sampler: one of {", ".join(SAMPLERS)}, got {sampler!r}')
    level = _check_level(learner, level)
    if learner == 'judge' and last is not None:
        raise ValueError('--last: not for aj tune judge (its rates are over every episode, as '
                         "the paper's Table 3)")
    last = 30 if last is None and learner != 'judge' else last
    for name, value, low in (('--budget', budget, 1), ('--batch', batch, 1),
                             ('--episodes', episodes, 1), ('--sampler-seed', sampler_seed, 0),
                             *((('--last', last, 1),) if learner != 'judge' else ())):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f'{name}: must be an integer >= {low}, got {value!r}')
    if last is not None and last > episodes:
        raise ValueError(f'--last: {last} is more than the {episodes} episodes')
    first, count = parse_seeds(seeds)
    preset = JUDGE_PRESET if learner == 'judge' else learner
    base = RunSpec(preset=preset, episodes=episodes, seed=first, world=world,
                   max_steps=max_steps, agent_config=agent_config).validate()
    space = os.path.abspath(space or default_space(learner))
    axes = load_space(space, learner, base, level)
    if sampler in LISTED:
        if any(axis.kind != 'grid' for axis in axes):
            raise ValueError(f'{space}: --sampler {sampler} needs lists of values, not ranges')
    return Search(learner, space, base, count, axes, sampler, sampler_seed, budget, batch, last,
                  level, ROWS if learner == 'judge' else ())


def _key(point: dict) -> str:
    return json.dumps(point, sort_keys=True)


def _spelled(axis, value):
    """`value` as the axis spells it when one of its choices equals it (0 for a base 0.0), so
    that the base and a drawn setting that are the same are one setting."""
    if axis.kind == 'grid':
        for choice in axis.values:
            if type(choice) is not bool and type(value) is not bool and choice == value:
                return choice
    return value


def _choice(axis, u: float):
    if axis.kind in CONTINUOUS:
        return _scale(axis, u)
    return axis.values[min(int(u * len(axis.values)), len(axis.values) - 1)]


def drawn_points(search: Search, base_point: dict) -> list:
    """The settings a grid, one-at-a-time, random or lhs search tries after the base,
    distinct, in order."""
    import itertools
    seen, points = {_key(base_point)}, []
    if search.sampler == 'grid':
        candidates = (dict(zip((a.key for a in search.axes), combo))
                      for combo in itertools.product(*(a.values for a in search.axes)))
    elif search.sampler == 'one-at-a-time':
        candidates = (dict(base_point, **{a.key: value})
                      for a in search.axes for value in a.values)
    else:
        def candidates_from(seed):
            for row in sample_unit(search.sampler, search.budget, len(search.axes), seed):
                yield {a.key: _choice(a, u) for a, u in zip(search.axes, row)}
        candidates = itertools.chain.from_iterable(
            candidates_from(search.sampler_seed + k) for k in range(20))
    for point in candidates:
        if len(points) >= search.budget - 1 and search.sampler not in LISTED:
            break
        if _key(point) not in seen:
            seen.add(_key(point))
            points.append(point)
    if search.sampler in LISTED and len(points) > search.budget - 1:
        raise ValueError(f'--budget: the {search.sampler} search of {search.space} has '
                         f'{len(points)} settings besides the base, more than a budget of '
                         f'{search.budget} holds')
    if search.sampler not in LISTED and len(points) < search.budget - 1:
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
    """What a resumed tune must match (sweep.json's spec); the judge's adds its level and
    rows."""
    base = search.base.meta()
    record = {'tune': search.learner, 'space_file': search.space,
              'axes': {a.key: (list(a.values) if a.kind == 'grid'
                               else {a.kind: [a.low, a.high]}) for a in search.axes},
              'sampler': search.sampler, 'sampler_seed': search.sampler_seed,
              'budget': search.budget, 'batch': search.batch, 'last': search.last,
              'preset': search.base.preset, 'episodes': search.base.episodes,
              'seed': search.base.seed, 'seeds': search.seeds,
              'max_steps': search.base.max_steps, 'world': base['world'],
              'agent_config': base['agent_config'], 'sim_config': base['sim_config'],
              'name': f'tune_{search.learner}', 'judge_row': search.base.judge_row,
              'battery': None, 'sampling': None}
    if search.rows:
        record.update(level=search.level, rows=list(search.rows), judge_row=None)
    return record


def _as_sweep(search: Search, settings: list) -> Sweep:
    """The sweep of the settings tried so far: a point each, or for the judge a point per
    setting and Table 3 row (the rows of a setting consecutive, in order)."""
    record = search_record(search)
    axes, points = search.axes, list(settings)
    if search.rows:
        axes = axes + (Axis('judge_row', tuple(search.rows)),)
        points = [dict(setting, judge_row=row) for setting in settings for row in search.rows]
    return Sweep(search.space, record['name'], search.base, search.seeds, axes, tuple(points),
                 record)


def setting_points(search: Search, index: int) -> list:
    """The point ids of setting `index` (0 the base) of a tune."""
    size = search.points_per_setting
    return [point_id(index * size + j) for j in range(size)]


def run_tune(learner: str, space: str | None = None, seeds: str = '1-5', budget: int = 16,
             sampler: str = 'lhs', sampler_seed: int = 0, batch: int = 4,
             world: str | None = None, episodes: int = 150, max_steps: int | None = None,
             last: int | None = None, agent_config: str | None = None,
             out: str | None = None, workers: int | None = None, cluster: str | None = None,
             quiet: bool = False, level: str | None = None) -> int:
    """Run (or resume) a tune (of a learner, or of the judge at `level`); write tune.csv,
    winner.yaml, TUNE.md and the sweep report; the exit status (0, 1 if a trial failed, 130
    if interrupted)."""
    from aj_bringup.experiment import Progress, check_finished, interrupted, is_done
    search = make_search(learner, space, seeds, budget, sampler, sampler_seed, batch, world,
                         episodes, max_steps, last, agent_config, level)
    out = os.path.abspath(out or os.path.join('runs', f'tune_{learner}'))
    base_point = {a.key: _spelled(a, current_value(search.base, a.key)) for a in search.axes}
    planned = [base_point] + ([] if sampler == 'tpe' else drawn_points(search, base_point))
    check_folder(out, _as_sweep(search, planned))
    stream = open(os.devnull, 'w') if quiet else sys.stderr
    trials = search.budget * search.points_per_setting * search.seeds
    backend = open_backend(cluster, workers, trials)
    record = search_record(search)
    failures, points = [], []

    def run(new_points):
        points.extend(new_points)
        sweep = _as_sweep(search, points)
        tasks = plan_sweep(sweep, out)
        done = check_finished(tasks)
        write_sweep_json(out, sweep)
        progress = Progress(trials, done, backend.workers, stream=stream)
        failures.extend(run_tasks(tasks, backend, progress))
        progress.close()
        return [score_setting(out, record, setting_points(search, i))
                for i in range(len(points) - len(new_points), len(points))]

    rows = f' x {len(search.rows)} Table 3 rows' if search.rows else ''
    print(f'tune {learner}: {search.budget} settings{rows} x {search.seeds} seeds '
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
        return interrupted(sum(map(is_done, tasks)), trials, out)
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
