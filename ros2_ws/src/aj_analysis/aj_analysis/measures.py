"""The paper's measures (Section V, Tables 2 and 3) of one run and of the trials of a setting.

* :data:`MEASURES` / :data:`STRATEGY_MEASURES` name every measure (key, label, column header,
  digits); :func:`summarise` computes them for one :class:`~aj_analysis.run_folder.Run` (NaN
  where undefined); :func:`consistency` lists disagreements between a run folder's files.
* :func:`discover` finds the settings and trial folders of an experiment folder;
  :func:`load_experiment` aggregates them into one :class:`SettingResult` per setting (each
  measure per trial, and its mean and 95 % Student-t CI over trials).

Definitions (the paper leaves some open; these are the choices made here):

* **Average ratio** (Section V.E): per episode ``fast / collisions``; averaged over the episodes
  *with at least one collision* (0/0 is undefined, so an episode without collisions has no ratio
  and is left out rather than counted as 0; counting it as 0 would mix "how safe was each
  collision" with "how many episodes had none"); then averaged over the trials (a trial without
  any collision has no ratio and is left out of that average). This is *not* total fast / total
  collisions; that pooled share is reported separately as ``pooled_share`` (Section V.F's "60 %"
  and "20 %" are pooled shares).
* **Episode of convergence**: see :func:`convergence_episode` (actions per episode, trailing
  moving average of :data:`CONVERGENCE_WINDOW` episodes, within :data:`CONVERGENCE_TOLERANCE`
  of the mean of the last :data:`CONVERGENCE_TAIL` episodes from then on).
* Totals (collisions, fast collisions, interjections, battery depletions) are per trial and then
  averaged over trials; return and actions are per-episode means, then averaged over trials.

No rclpy, no drawing; numpy only.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from aj_analysis import paper
from aj_analysis.run_folder import (OUTCOMES, RUN_JSON, PathLike, Run, Table, is_run_folder,
                                   load_run, read_meta)
from aj_analysis.stats import MeanCI, curve_ci, mean_ci

CONVERGENCE_WINDOW = 10
CONVERGENCE_TAIL = 20
CONVERGENCE_TOLERANCE = 0.2
#: Rounding of collisions.csv speeds (4 decimals) tolerated when recounting fast collisions.
SPEED_ROUNDING = 5e-5


@dataclass(frozen=True)
class Measure:
    """One measure of the paper's tables."""

    key: str
    label: str
    #: Column header of the multi-setting tables.
    short: str
    #: Decimals when formatting means over trials.
    digits: int
    #: A count or episode number (shown without decimals for one run).
    integer: bool = False


MEASURES: Tuple[Measure, ...] = (
    Measure('return', 'Average return per episode', 'Return', 1),
    Measure('collisions', 'Total collisions', 'Collisions', 1, True),
    Measure('collisions_per_action', 'Collisions per primitive action', 'Coll./action', 4),
    Measure('fast_collisions', 'Total collisions v >= 2.5 m/s', 'Fast (v >= 2.5)', 1, True),
    Measure('fast_per_action', 'Collisions v >= 2.5 m/s per primitive action',
            'Fast/action', 5),
    Measure('ratio', 'Average ratio fast / total (per episode, paper Section V.E)',
            'Avg ratio', 3),
    Measure('pooled_share', 'Pooled fast share (total fast / total; not the paper ratio)',
            'Pooled fast share', 3),
    Measure('interjections', 'Interjections (total)', 'Interjections', 1, True),
    Measure('interjections_per_action', 'Interjections per primitive action',
            'Interj./action', 4),
    Measure('battery_depletions', 'Battery depletions (total)', 'Depletions', 1, True),
    Measure('actions', 'Average actions per episode', 'Actions/episode', 1),
    Measure('convergence', 'Episode of convergence', 'Convergence ep.', 1, True),
)
#: Per-action rates: key -> the total it divides by the run's primitive actions.
PER_ACTION = {'collisions_per_action': 'collisions', 'fast_per_action': 'fast_collisions',
              'interjections_per_action': 'interjections'}
#: How the strategies ended (strategies.csv); NaN for a run without strategies.
STRATEGY_MEASURES: Tuple[Measure, ...] = (
    Measure('strategies_per_episode', 'Strategies per episode', 'Strategies/episode', 1),
    Measure('strategy_length', 'Mean strategy length [ticks]', 'Length', 1),
    *(Measure(f'share_{o}', f'Share of strategies ended: {o.replace("_", " ")}',
              f'{o.replace("_", " ")}', 3) for o in OUTCOMES),
)
MEASURE = {m.key: m for m in MEASURES + STRATEGY_MEASURES}


def moving_average(values: Sequence[float], window: int) -> np.ndarray:
    """Trailing moving average: element i is the mean of values[i : i + window]."""
    x = np.asarray(values, dtype=float)
    if window < 1 or x.size < window:
        return np.array([])
    cumsum = np.concatenate(([0.0], np.cumsum(x)))
    return (cumsum[window:] - cumsum[:-window]) / window


def convergence_episode(steps: Sequence[float], window: int = CONVERGENCE_WINDOW,
                        tail: int = CONVERGENCE_TAIL,
                        tolerance: float = CONVERGENCE_TOLERANCE) -> Optional[int]:
    """Episode of convergence of a curve of actions (steps) per episode, or None.

    The paper's "approximate episode until convergence to optimal path" (Section IV.C) made
    precise: let L be the mean number of actions over the last ``tail`` (20) episodes and m_e the
    trailing moving average of ``window`` (10) episodes ending at episode e (1-based, e >=
    window). The episode of convergence is the first episode e such that
    ``|m_e' - L| <= tolerance * L`` (within 20 %) for every e' >= e. None when the run has fewer
    than ``window + tail`` episodes (too short to tell) or when even the last moving average
    lies outside the band. The earliest possible answer is episode ``window``.
    """
    x = np.asarray(steps, dtype=float)
    if x.size < window + tail:
        return None
    level = x[-tail:].mean()
    inside = np.abs(moving_average(x, window) - level) <= tolerance * abs(level)
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    first = int(outside[-1]) + 1 if outside.size else 0
    return first + window


def episode_ratios(run: Run) -> np.ndarray:
    """fast / total collisions per episode; NaN for an episode without collisions."""
    total = run.episodes['collisions'].astype(float)
    fast = run.episodes['fast_collisions'].astype(float)
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.where(total > 0, fast / np.where(total > 0, total, 1.0), np.nan)


def average_ratio(run: Run) -> float:
    """Mean of :func:`episode_ratios` over episodes with >= 1 collision (NaN if none)."""
    ratios = episode_ratios(run)
    finite = ratios[np.isfinite(ratios)]
    return float(finite.mean()) if finite.size else math.nan


def strategy_outcomes(run: Run) -> Dict[str, Tuple[int, int]]:
    """Outcome -> (strategies, ticks) over the run's episodes, every outcome of OUTCOMES."""
    st = run.strategies
    keep = st['episode'] <= run.n_episodes
    return {o: (int(st['count'][keep & (st['reason'] == o)].sum()),
                int(st['ticks'][keep & (st['reason'] == o)].sum())) for o in OUTCOMES}


def strategy_measures(run: Run) -> Dict[str, float]:
    """The measures of :data:`STRATEGY_MEASURES` for one run (NaN without strategies)."""
    outcomes = strategy_outcomes(run)
    count = sum(c for c, _ in outcomes.values())
    if not count:
        return {m.key: math.nan for m in STRATEGY_MEASURES}
    values = {'strategies_per_episode': count / run.n_episodes,
              'strategy_length': sum(t for _, t in outcomes.values()) / count}
    values.update({f'share_{o}': c / count for o, (c, _) in outcomes.items()})
    return values


def summarise(run: Run) -> Dict[str, float]:
    """The measures of :data:`MEASURES` and :data:`STRATEGY_MEASURES` for one run (NaN
    where undefined); per-action rates are the run's totals over its primitive actions."""
    ep = run.episodes
    collisions, fast = int(ep['collisions'].sum()), int(ep['fast_collisions'].sum())
    converged = convergence_episode(ep['steps'])
    actions = int(ep['steps'].sum())
    totals = {'collisions': collisions, 'fast_collisions': fast,
              'interjections': int(ep['interjections'].sum())}
    rates = {key: totals[total] / actions if actions else math.nan
             for key, total in PER_ACTION.items()}
    return {**rates, **strategy_measures(run),
        'return': float(ep['return'].mean()),
        'collisions': float(collisions),
        'fast_collisions': float(fast),
        'ratio': average_ratio(run),
        'pooled_share': fast / collisions if collisions else math.nan,
        'interjections': float(ep['interjections'].sum()),
        'battery_depletions': float(ep['battery_depletions'].sum()),
        'actions': float(ep['steps'].mean()),
        'convergence': math.nan if converged is None else float(converged),
    }


def published_values(name: str) -> Dict[str, float]:
    """The paper's numbers of a setting by measure key, with the per-action rates its
    numbers imply (paper.implied_rates) beside the published ones."""
    implied = paper.implied_rates(name)
    return {**paper.paper_values(name), **{k: implied[k] for k in PER_ACTION if k in implied}}


def _per_episode(run: Run, table: Table, column: Optional[str] = None) -> np.ndarray:
    """Sum of ``column`` (or a row count) per episode 1..n_episodes."""
    counts = np.zeros(run.n_episodes + 1)
    episodes = table['episode']
    keep = episodes <= run.n_episodes
    weights = None if column is None else table[column][keep].astype(float)
    np.add.at(counts, episodes[keep], 1.0 if weights is None else weights)
    return counts[1:]


def _mismatch(what: str, bad: np.ndarray) -> List[str]:
    if not bad.size:
        return []
    return [f'{what} in {bad.size} episodes (first: episode {bad[0] + 1})']


def _fast_count_problems(run: Run) -> List[str]:
    """fast_collisions against the speeds of collisions.csv (4-decimal rounding tolerated)."""
    keep = run.collisions['episode'] <= run.n_episodes
    speeds, episodes = run.collisions['speed'][keep], run.collisions['episode'][keep]
    counts = [np.bincount(episodes[speeds >= run.v_safe + sign * SPEED_ROUNDING],
                          minlength=run.n_episodes + 1)[1:] for sign in (1, -1)]
    fast = run.episodes['fast_collisions']
    return _mismatch(f'speeds >= {run.v_safe:g} m/s in collisions.csv differ from '
                     f'fast_collisions', np.flatnonzero((fast < counts[0]) | (fast > counts[1])))


def consistency(run: Run) -> List[str]:
    """Disagreements between the files of a run folder (empty when they agree)."""
    problems = []
    for name, table in (('collisions.csv', run.collisions), ('judge.csv', run.judge)):
        beyond = int(np.sum(table['episode'] > run.n_episodes))
        if beyond:
            problems.append(f'{name}: {beyond} rows for episodes after {run.n_episodes}')
    counted = _per_episode(run, run.collisions)
    problems += _mismatch('collisions.csv rows differ from episodes.csv collisions',
                          np.flatnonzero(counted != run.episodes['collisions']))
    problems += _fast_count_problems(run)
    if len(run.judge):
        counted = _per_episode(run, run.judge, 'interjections')
        problems += _mismatch('judge.csv interjections differ from episodes.csv',
                              np.flatnonzero(counted != run.episodes['interjections']))
    return problems


# ----------------------------------------------------------------------------- experiments


@dataclass(frozen=True)
class SettingResult:
    """All trials of one setting with each measure per trial and over trials."""

    name: str
    runs: Tuple[Run, ...]
    #: Measure key -> one value per trial (NaN where undefined).
    per_trial: Dict[str, np.ndarray]
    #: Measure key -> mean and 95 % CI over trials.
    stats: Dict[str, MeanCI]

    @property
    def label(self) -> str:
        return paper.label(self.name)

    @property
    def best(self) -> Run:
        """The trial with the fewest collisions (the paper's "(d)" panels); first on ties."""
        return self.runs[int(np.argmin(self.per_trial['collisions']))]

    def curve(self, column: str) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(episodes, mean over trials, CI half-width) of an episodes.csv column."""
        mean, half, _ = curve_ci([r.episodes[column].astype(float) for r in self.runs])
        return np.arange(1, mean.size + 1), mean, half


def setting_result(name: str, runs: Sequence[Run]) -> SettingResult:
    """Aggregate the trials of one setting."""
    summaries = [summarise(r) for r in runs]
    per_trial = {m.key: np.array([s[m.key] for s in summaries])
                 for m in MEASURES + STRATEGY_MEASURES}
    return SettingResult(name, tuple(runs), per_trial,
                         {k: mean_ci(v) for k, v in per_trial.items()})


#: Setting name -> its trials aggregated (what :func:`load_experiment` returns).
Results = Mapping[str, SettingResult]


def find_setting(results: Results, *names: str) -> Optional[SettingResult]:
    """The first of ``names`` present among the settings (case-insensitive), or None."""
    lower = {k.lower(): v for k, v in results.items()}
    return next((lower[n] for n in names if n in lower), None)


def table3_results(results: Results) -> Dict[int, SettingResult]:
    """Table 3 row number -> its setting, for the settings that are Table 3 rows, by row."""
    rows = {paper.table3_row(name.rsplit('/', 1)[-1]): r for name, r in results.items()}
    return {k: rows[k] for k in sorted(k for k in rows if k is not None)}


_TRIAL = re.compile(r'trial_(\d+)')
ORDER = ('random', 'flat', 'hrl', 'shrl', *[f'row{i}' for i in paper.TABLE3],
         'battery-off', 'battery-on')


def _trials(folder: Path) -> List[Path]:
    found = [(int(m.group(1)), p) for p in folder.iterdir()
             if p.is_dir() and (m := _TRIAL.fullmatch(p.name))]
    return [p for _, p in sorted(found)]


def _setting_order(name: str) -> Tuple[int, str]:
    key = name.lower().rsplit('/', 1)[-1]
    row = paper.table3_row(key)
    key = f'row{row}' if row is not None else key
    return (ORDER.index(key) if key in ORDER else len(ORDER), name)


def _run_folders(folder: Path) -> List[Path]:
    """trial_<k>/ folders of ``folder`` (sorted by k), or [folder] if it is a run folder."""
    return _trials(folder) or ([folder] if is_run_folder(folder) else [])


def setting_name(meta: Mapping, fallback: str = '') -> str:
    """The setting a run belongs to: ``fallback`` (the study), else run.json's setting or
    preset; a shrl run with a Table 3 row other than 1 is named 'row<k>' (it is that row)."""
    name = fallback or str(meta.get('setting') or meta.get('preset') or '')
    row = meta.get('judge_row')
    if name == 'shrl' and isinstance(row, int) and row in paper.TABLE3 and row != 1:
        return f'row{row}'
    return name


def _settings_of(folder: Path, prefix: str = '') -> Dict[str, List[Path]]:
    found = {}
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        trials = _run_folders(sub)
        if trials:
            found[prefix + sub.name] = trials
        elif not prefix:
            for name, nested in _settings_of(sub, sub.name + '/').items():
                short = name.split('/', 1)[1]
                found[name if short in found else short] = nested
    return found


def discover(exp_dir: PathLike, study: str = '') -> Dict[str, List[Path]]:
    """Setting name -> trial folders of an experiment folder.

    Layouts: ``trial_<k>/`` directly in ``exp_dir`` (a preset: one setting, named ``study``, else
    run.json's setting or preset); ``<setting>/trial_<k>/`` (a study); ``<study>/<setting>/
    trial_<k>/`` (target 'all': the settings of every study, prefixed with the study only if a
    name repeats). A folder holding episodes.csv itself counts as one trial; unfinished
    ``trial_<k>.partial`` folders are ignored. Trials sorted by k, settings in the paper's order.
    """
    exp_dir = Path(exp_dir)
    if not exp_dir.is_dir():
        raise ValueError(f'{exp_dir}: not a folder')
    direct = _run_folders(exp_dir)
    if direct:
        name = setting_name(read_meta(direct[0] / RUN_JSON), study)
        return {name or exp_dir.name: direct}
    found = _settings_of(exp_dir)
    if not found:
        raise ValueError(f'{exp_dir}: no trial_<k>/, <setting>/trial_<k>/ or '
                         f'<study>/<setting>/trial_<k>/ run folders')
    return {name: found[name] for name in sorted(found, key=_setting_order)}


def load_experiment(exp_dir: PathLike, study: str = '') -> Dict[str, SettingResult]:
    """Load every trial of an experiment folder and aggregate per setting."""
    return {name: setting_result(name, [load_run(p) for p in trials])
            for name, trials in discover(exp_dir, study).items()}
