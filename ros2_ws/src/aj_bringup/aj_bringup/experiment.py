"""`aj experiment`: the paper's studies in-process, over many trials, in parallel workers.

Studies (paper Section V):

=========== ==========================================================================
table2      random (one trial, as in the paper), flat, hrl, shrl     (Table 2, Fig. 10-13)
table3      shrl with each judge setting of Table 3, rows 1-8          (Table 3, Fig. 14)
battery     shrl-battery with the root-level judge off and on           (Fig. 15)
all         the three above
=========== ==========================================================================

A preset name instead of a study runs that preset alone (`trial_<k>/` folders). Trial k of base
seed S uses seed S + k - 1, so trial 1 is the run `aj run PRESET --seed S` makes. A trial writes
its folder atomically (a temporary folder renamed when complete), so an interrupted experiment
keeps its finished trials, and running the same command again resumes without redoing them.
Results do not depend on the number of workers: every trial is an independent, seeded run.

A study may hold the same run twice (`all`: table2's shrl trials are table3's row 1). Tasks with
equal RunSpecs run once; the others get a copy of that trial's files, and their run.json names
the folder it came from (`same_run_as`), so every study still lists all of its trials.
"""

import dataclasses
import glob
import json
import os
import shutil
import sys
import time
import uuid

from aj_analysis.paper import STUDIES
from aj_analysis.run_folder import RUN_JSON, write_meta, write_timing
from aj_bringup.presets import PRESETS, RunSpec
from aj_bringup.tables import judge_table_name


@dataclasses.dataclass(frozen=True)
class Task:
    """One trial of one setting."""

    study: str
    setting: str
    trial: int
    spec: RunSpec
    folder: str
    save_tables: bool = False  # keep the final Q tables (and judge tables) in the folder


def study_settings(study: str, base: RunSpec) -> list:
    """(setting name, spec, trials override or None) of a study."""
    if study == 'table2':
        return [('random', dataclasses.replace(base, preset='random'), 1),
                ('flat', dataclasses.replace(base, preset='flat'), None),
                ('hrl', dataclasses.replace(base, preset='hrl'), None),
                ('shrl', dataclasses.replace(base, preset='shrl'), None)]
    if study == 'table3':
        return [(f'row{row}', dataclasses.replace(base, preset='shrl', judge_row=row), None)
                for row in range(1, 9)]
    if study == 'battery':
        on = dataclasses.replace(base, preset='shrl-battery', judges=None)
        off = dataclasses.replace(on, judges=('tactician',))
        return [('battery-off', off, None), ('battery-on', on, None)]
    raise ValueError(f'unknown study {study!r}')


def trial_spec(spec: RunSpec, k: int) -> RunSpec:
    """The spec of trial k (1, 2, ...) of `spec`: seed spec.seed + k - 1."""
    return dataclasses.replace(spec, seed=spec.seed + k - 1)


def plan(target: str, base: RunSpec, trials: int, out: str) -> list:
    """Every task of an experiment, in a fixed order."""
    tasks = []
    if target in PRESETS:
        spec = dataclasses.replace(base, preset=target)
        for k in range(1, trials + 1):
            tasks.append(Task(target, target, k, trial_spec(spec, k),
                              os.path.join(out, f'trial_{k}')))
        return tasks
    studies = ('table2', 'table3', 'battery') if target == 'all' else (target,)
    for study in studies:
        root = os.path.join(out, study) if target == 'all' else out
        for setting, spec, fixed in study_settings(study, base):
            for k in range(1, (fixed or trials) + 1):
                tasks.append(Task(study, setting, k, trial_spec(spec, k),
                                  os.path.join(root, setting, f'trial_{k}')))
    return tasks


def is_done(task: Task) -> bool:
    """A trial is done when its folder holds run.json (written last, then renamed into place)."""
    return os.path.isfile(os.path.join(task.folder, RUN_JSON))


#: The run.json fields that define a trial; a resumed experiment must ask for the same ones.
DEFINING = ('preset', 'episodes', 'seed', 'judged_levels', 'judge_row', 'battery', 'world',
            'max_steps', 'agent_config', 'sim_config', 'load_tables', 'greedy', 'freeze',
            'judge_config', 'judge_options', 'learners')
#: DEFINING keys that run.json holds only when set, with the value their absence means.
OPTIONAL = {'load_tables': None, 'greedy': False, 'freeze': False, 'judge_config': None,
            'judge_options': None, 'learners': None}
#: DEFINING keys an older version did not record, with what they name: such a trial may have
#: been made with other defaults.
RECORDED_SINCE = {'judge_options': "its judges' options", 'learners': "its learners' settings"}


def check_resumable(task: Task) -> None:
    """Raise ValueError if the finished trial in task.folder was run with other settings than
    the task asks for (resuming would mix two experiments in one folder)."""
    path = os.path.join(task.folder, RUN_JSON)
    try:
        with open(path) as f:
            recorded = json.load(f)
    except (OSError, ValueError) as exc:
        raise ValueError(f'{path}: cannot read the finished trial: {exc}') from None
    wanted = dict(OPTIONAL, **task.spec.meta())
    recorded = dict(OPTIONAL, **recorded)
    for key in DEFINING:
        if key in RECORDED_SINCE and recorded[key] is None and wanted[key]:
            raise ValueError(f'{task.folder}: holds a trial whose run.json does not name '
                             f'{RECORDED_SINCE[key]}: it was made by an older version, whose '
                             f'defaults may differ; give another --out')
        if key in recorded and recorded[key] != wanted[key]:
            raise ValueError(f'{task.folder}: holds a trial run with {key} {recorded[key]!r}, '
                             f'this experiment asks for {wanted[key]!r}; resume with the '
                             f'same flags or give another --out')


def check_finished(tasks) -> int:
    """check_resumable for each finished trial of `tasks` (ValueError at the first one run with
    other settings); how many are finished."""
    finished = [task for task in tasks if is_done(task)]
    for task in finished:
        check_resumable(task)
    return len(finished)


#: Rough relative CPU cost of a trial per episode and step cap, for the longest-first order:
#: (fraction of the step cap an episode runs, cost of a step relative to flat's). Random and
#: flat rarely reach the goal in the default building; the hierarchy does in about half the
#: steps; judges and the battery model make a step dearer. Only the order depends on it.
COST = {'random': (1.0, 0.85), 'flat': (1.0, 1.0), 'hrl': (0.45, 1.1), 'shrl': (0.45, 1.4),
        'shrl-battery': (0.6, 1.7)}


def cost(task: Task) -> float:
    """Estimated CPU cost of a trial (arbitrary units): episodes x step cap x COST."""
    fraction, per_step = COST.get(task.spec.preset, (1.0, 1.0))
    cap = task.spec.max_steps or 10000
    return task.spec.episodes * cap * fraction * per_step


def copy_trial(source: Task, task: Task) -> None:
    """Give `task` the files of the finished trial `source` of an equal RunSpec (the run is
    deterministic: running it again would write the same files). run.json is the source's
    with this task's spec (RunSpec.META_FIELDS), study, setting and trial, and `same_run_as` (the
    source folder, relative to this one's). Written like a run: a temporary folder renamed
    when complete."""
    with open(os.path.join(source.folder, RUN_JSON)) as f:
        meta = json.load(f)
    # the spec as this task asks for it (a run reused from another study may have been asked
    # for otherwise, e.g. by Table 3 row number), what was measured as the source recorded it
    meta = {key: value for key, value in meta.items() if key not in RunSpec.META_FIELDS}
    meta.update(task.spec.meta(), study=task.study, setting=task.setting, trial=task.trial,
                same_run_as=os.path.relpath(source.folder, task.folder))

    def write(tmp):
        os.makedirs(tmp)
        for name in sorted(os.listdir(source.folder)):
            if name != RUN_JSON:
                shutil.copy2(os.path.join(source.folder, name), os.path.join(tmp, name))
        write_meta(tmp, meta)
    write_whole(task.folder, write)


#: The run.json fields that make a run what it is, besides its judges (run_identity): the
#: spec's, and the runner that ran it; the others name the trial (study, setting, trial,
#: same_run_as) or were measured (steps).
IDENTITY = tuple(f for f in RunSpec.META_FIELDS if f not in RunSpec.JUDGE_META_FIELDS) + \
    ('runner',)


def run_identity(meta: dict) -> str:
    """A key that two run.json records (or a RunSpec's meta()) share exactly when they are
    the same run: the IDENTITY fields, and the judge of each judged level as it acts (its own
    setting and options when set, else the Table 3 row's), not how it was asked for (a row
    number, a sweep axis, a judge file). With no judged level the row's setting stays in."""
    key = {field: meta.get(field) for field in IDENTITY}
    key['runner'] = key['runner'] or 'in-process'
    levels = meta.get('judged_levels') or []
    own = meta.get('judges') or {}
    key['judges'] = {level: own.get(level, meta.get('judge')) for level in levels} \
        if levels else meta.get('judge')
    return json.dumps(key, sort_keys=True)


def reusable_trials(tasks, folders, out=sys.stderr) -> list:
    """[(source folder, task)] for each unfinished task that is the same run (run_identity)
    as a finished trial found anywhere under `folders` (experiment, sweep or trial folders).
    Reads only; ValueError for a folder that does not exist. The runs are deterministic, so a
    copy (copy_reused) is what running the task would write, provided the folders were made
    by this version of the code."""
    index = {}
    for root in folders:
        if not os.path.isdir(root):
            raise ValueError(f'--reuse {root}: not a folder')
        for path in sorted(glob.glob(os.path.join(glob.escape(root), '**', RUN_JSON),
                                     recursive=True)):
            folders_between = os.path.relpath(path, root).split(os.sep)[:-1]
            if any(name.endswith('.partial') for name in folders_between):
                continue  # a write_whole folder not yet in place
            try:
                with open(path) as f:
                    meta = json.load(f)
            except (OSError, ValueError) as exc:
                print(f'warning: --reuse: skipped {path}: cannot read it: {exc}', file=out)
                continue
            if isinstance(meta, dict) and 'preset' in meta and 'seed' in meta:
                index.setdefault(run_identity(meta), os.path.dirname(path))
    found = []
    for task in tasks:
        if is_done(task):
            continue
        source = index.get(run_identity(task.spec.meta()))
        if source and os.path.abspath(source) != os.path.abspath(task.folder):
            found.append((source, task))
    return found


def copy_reused(found: list) -> None:
    """Give each task of reusable_trials its source's files (copy_trial)."""
    for source, task in found:
        os.makedirs(os.path.dirname(task.folder), exist_ok=True)
        copy_trial(Task('reuse', '', 0, task.spec, source), task)


def write_whole(folder: str, write) -> None:
    """Write a folder whole or not at all: `write(tmp)` fills a temporary sibling folder of its
    own, renamed into place when complete. A trial is deterministic, so when two writers race
    (a trial resubmitted after a lost client), the first rename wins and the second is dropped;
    leftovers of killed writers (`<folder>.*partial`) go when the folder is in place."""
    tmp = f'{folder}.{uuid.uuid4().hex[:12]}.partial'
    write(tmp)
    shutil.rmtree(folder, ignore_errors=True)
    try:
        os.replace(tmp, folder)
    except OSError:
        if not os.path.isfile(os.path.join(folder, RUN_JSON)):
            raise
        shutil.rmtree(tmp, ignore_errors=True)
    for stale in glob.glob(glob.escape(folder) + '.*partial'):
        shutil.rmtree(stale, ignore_errors=True)


def save_tables(controller, folder: str) -> list:
    """Write what `controller` learnt into `folder`: each learner's Q tables
    (`q_<level>.npz`, aj_agent.persistence.save_path; none for random) and each judge's
    probability table (`judge_<level>.json`, aj_judge.level.LevelJudge.save). Return the file
    names written."""
    before = set(os.listdir(folder))
    if hasattr(controller, 'save'):
        controller.save(folder)
    for level, judge in sorted(getattr(controller, 'judges', {}).items()):
        judge.save(os.path.join(folder, judge_table_name(level)))
    return sorted(set(os.listdir(folder)) - before)


def run_task(task: Task) -> tuple:
    """Run one trial into its folder; return (task, primitive steps, wall seconds). With
    `task.save_tables` the folder also gets the final tables (save_tables) and run.json lists
    them under `tables`."""
    from aj_bringup.batch import make_controller, timed_batch
    controller = make_controller(task.spec)
    metrics, steps, seconds = timed_batch(task.spec, controller=controller)
    meta = dict(task.spec.meta(), study=task.study, setting=task.setting, trial=task.trial,
                runner='in-process', steps=steps)

    def write(tmp):
        if task.save_tables:
            os.makedirs(tmp)
            meta['tables'] = save_tables(controller, tmp)
        metrics.write(tmp, meta=meta)
        write_timing(tmp, seconds, steps)
    write_whole(task.folder, write)
    return task, steps, seconds


class Progress:
    """A one-line progress bar on stderr: trials done (and failed, if any), steps/s, time
    left."""

    def __init__(self, total: int, done: int, workers: int, stream=None):
        self.total, self.done, self.workers = total, done, workers
        self.stream = sys.stderr if stream is None else stream
        self.start = time.monotonic()
        self.finished_now = 0
        self.steps = 0
        self.failed = 0

    def update(self, steps: int) -> None:
        """A trial ran (`steps` primitive steps)."""
        self.done += 1
        self.finished_now += 1
        self.steps += steps
        self._draw()

    def fail(self) -> None:
        """A trial raised (it counts as finished, not as done)."""
        self.failed += 1
        self.finished_now += 1
        self._draw()

    def copied(self) -> None:
        """A trial was written as a copy of an equal one (no time of its own)."""
        self.done += 1
        self._draw()

    def _draw(self) -> None:
        elapsed = time.monotonic() - self.start
        left = (self.total - self.done - self.failed) * elapsed / max(self.finished_now, 1)
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        bar = '#' * filled + '.' * (width - filled)
        rate = self.steps / elapsed if elapsed > 0 else 0.0
        failed = f'{self.failed} failed  ' if self.failed else ''
        self.stream.write(f'\r[{bar}] {self.done}/{self.total} trials  {failed}'
                          f'{rate:,.0f} steps/s  elapsed {_clock(elapsed)}  left ~{_clock(left)} ')
        self.stream.flush()

    def close(self) -> None:
        self.stream.write('\n')
        self.stream.flush()


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f'{seconds // 60}m{seconds % 60:02d}s'


def default_out(target: str) -> str:
    stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
    return os.path.join('runs', f'{stamp}_experiment_{target}')


def interrupted(kept: int, total: int, out: str) -> int:
    """Say how many trials an interrupted run keeps and how to resume; the exit status (130)."""
    print(f'interrupted: {kept}/{total} trials kept in {out}; run the same command again to '
          f'resume', file=sys.stderr)
    return 130


def run_experiment(target: str, episodes: int = 150, trials: int = 10, seed: int = 1,
                   workers: int | None = None, judge_row: int = 1, battery: bool = False,
                   world: str | None = None, max_steps: int | None = None,
                   agent_config: str | None = None, out: str | None = None,
                   report: bool = True, quiet: bool = False,
                   sim_config: str | None = None, cluster: str | None = None,
                   save_tables: bool = False, tables: str | None = None,
                   greedy: bool = False, freeze: bool = False,
                   judge_config: str | None = None) -> int:
    """Run (or resume) an experiment and write its report; return the exit status. `cluster`:
    where the trials run (aj_bringup.backends; None: `workers` local processes).
    `save_tables`: each trial run now keeps its final tables in its folder (run_task); trials
    finished before are left as they are. `tables`, `greedy`, `freeze`: every trial starts
    from that trial folder's tables (aj_bringup.tables), greedy and frozen on request; a
    preset only. `judge_config`: the judge settings file (RunSpec.judge_file); a preset
    only."""
    if target not in STUDIES and target not in PRESETS:
        raise ValueError(f'experiment: unknown study or preset {target!r}; studies: '
                         f'{", ".join(STUDIES)}; presets: {", ".join(PRESETS)}')
    if judge_config is not None and target not in PRESETS:
        raise ValueError(f'--judge-config: judge settings belong to one preset\'s judges, not '
                         f'to the study {target!r}')
    if tables is not None and target not in PRESETS:
        raise ValueError(f'--load-tables: tables belong to one preset, not to the study '
                         f'{target!r}')
    base = RunSpec(preset='shrl', episodes=episodes, seed=seed, judge_row=judge_row,
                   battery=True if battery else None, world=world, max_steps=max_steps,
                   agent_config=os.path.abspath(agent_config) if agent_config else None,
                   sim_config=os.path.abspath(sim_config) if sim_config else None,
                   tables=os.path.abspath(tables) if tables else None, greedy=greedy,
                   freeze=freeze,
                   judge_file=os.path.abspath(judge_config) if judge_config else None)
    if target in PRESETS:
        from aj_bringup.batch import check_tables
        check_tables(dataclasses.replace(base, preset=target).validate())
    else:
        base.validate()
    out = out or default_out(target)
    tasks = plan(target, base, trials, os.path.abspath(out) if cluster else out)
    if save_tables:
        tasks = [dataclasses.replace(task, save_tables=True) for task in tasks]
    check_finished(tasks)
    todo = [task for task in tasks if not is_done(task)]
    # Equal specs run once: the first task of each spec (a finished one if there is one) is
    # the source, the others are copies of it.
    source, copies = {}, {}
    for task in tasks:
        if task.spec not in source or (is_done(task) and not is_done(source[task.spec])):
            source[task.spec] = task
    for task in todo:
        if task is not source[task.spec]:
            copies.setdefault(task.spec, []).append(task)
    run = [task for task in todo if task is source[task.spec]]
    from aj_agent.agent_config import full_sections
    from aj_bringup.backends import make_backend
    backend = make_backend(cluster, max(1, min(workers or os.cpu_count() or 1, len(run) or 1)))
    workers = backend.workers
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, 'experiment.json'), 'w') as f:
        json.dump({'target': target, 'episodes': episodes, 'trials': trials, 'seed': seed,
                   'judge_row': judge_row, 'battery': battery, 'world': world,
                   'max_steps': max_steps, 'agent_config': base.meta()['agent_config'],
                   'sim_config': base.meta()['sim_config'],
                   'learner_settings': full_sections(base.agent_settings)},
                  f, indent=2, sort_keys=True)
        f.write('\n')
    if not quiet:
        print(f'experiment {target}: {len(tasks)} trials ({len(tasks) - len(todo)} already done), '
              f'{workers} workers, output {out}', file=sys.stderr)
    progress = Progress(len(tasks), len(tasks) - len(todo), workers,
                        stream=sys.stderr if not quiet else open(os.devnull, 'w'))

    def finished(task, steps) -> None:
        progress.update(steps)
        for copy in copies.pop(task.spec, []):
            copy_trial(task, copy)
            progress.copied()

    for spec in list(copies):  # sources finished by an earlier, interrupted invocation
        if is_done(source[spec]):
            for copy in copies.pop(spec):
                copy_trial(source[spec], copy)
                progress.copied()
    # Longest first (a stable sort: equal costs keep the plan's order) packs the workers
    # better: the last trials to start are the short ones.
    run.sort(key=lambda t: -cost(t))
    try:
        for task, steps, _ in backend.map_unordered(run_task, run):
            finished(task, steps)
    except KeyboardInterrupt:
        progress.close()
        return interrupted(progress.done, len(tasks), out)
    finally:
        backend.close()
    progress.close()
    if report:
        from aj_analysis.reporting import report_experiment
        report_experiment(out, target)
    return 0
