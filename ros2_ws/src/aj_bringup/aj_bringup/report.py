"""Run folders -> the paper's measures, tables, findings and figures (Section V).

Input: the run folders of docs/ARCHITECTURE.md ("Run folders"). No rclpy; numpy + matplotlib.

* :func:`load_run` reads one run folder into a :class:`Run` (numpy arrays per column); a
  malformed CSV raises :class:`RunFormatError` (a ValueError) naming the file and line.
* :func:`summarise` computes the measures of the paper's Table 2/3 for one run;
  :func:`write_run_report` writes ``summary.md`` and figures (a)-(f).
* :func:`load_experiment` / :func:`write_experiment_report` aggregate trials per setting (mean
  and 95 % Student-t CI over trials), put them beside the paper's numbers (:mod:`paper`) in
  ``REPORT.md``, and draw Figures 11-15 style plots; :func:`findings` checks the paper's
  qualitative findings on our data.

Definitions (the paper leaves some open; these are the choices made here):

* **Average ratio** (Section V.E): per episode ``fast / collisions``; averaged over the episodes
  *with at least one collision* (0/0 is undefined, so an episode without collisions has no ratio
  and is left out rather than counted as 0; counting it as 0 would mix "how safe was each
  collision" with "how many episodes had none"); then averaged over the trials (a trial without
  any collision has no ratio and is left out of that average). This is *not* total fast / total
  collisions; that pooled share is reported separately as ``pooled_share`` (Section V.F's "60 %"
  and "20 %" are pooled shares).
* **Episode of convergence**: see :func:`convergence_episode` (actions per episode, trailing
  moving average of 10 episodes, within 20 % of the mean of the last 20 episodes from then on).
* Totals (collisions, fast collisions, interjections, battery depletions) are per trial and then
  averaged over trials; return and actions are per-episode means, then averaged over trials.
"""

from __future__ import annotations

import json
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from aj_bringup import paper
from aj_bringup.plots import (MapLayout, Panel, Series, TrackPanel, save_figure,
                              save_track_figure)
from aj_bringup.run_folder import (OUTCOMES, RUN_JSON, PathLike, Run, Table, is_run_folder,
                                   load_run, read_meta)
from aj_bringup.stats import MeanCI, curve_ci, mean_ci

CONVERGENCE_WINDOW = 10
CONVERGENCE_TAIL = 20
CONVERGENCE_TOLERANCE = 0.2
#: "Far more": flat RL must collide at least this many times as often as HRL (paper: 12.6x).
FAR_MORE_FACTOR = 2.0
#: Rounding of collisions.csv speeds (4 decimals) tolerated when recounting fast collisions.
SPEED_ROUNDING = 5e-5
DIFFERENCES_BEGIN = '<!-- BEGIN differences-of-setting (filled in by the experiment runner) -->'
DIFFERENCES_END = '<!-- END differences-of-setting -->'


# ----------------------------------------------------------------------------- measures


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


# ----------------------------------------------------------------------------- formatting


def published_values(name: str) -> Dict[str, float]:
    """The paper's numbers of a setting by measure key, with the per-action rates its
    numbers imply (paper.implied_rates) beside the published ones."""
    implied = paper.implied_rates(name)
    return {**paper.paper_values(name), **{k: implied[k] for k in PER_ACTION if k in implied}}


IMPLIED_NOTE = ('The paper\'s per-action rates are implied, not published: its totals over '
                f'{paper.EPISODES} episodes and its actions per episode from '
                'return = -actions - 9 x (intervals with a bounce), each collision taken as '
                'an interval of its own (paper.implied_rates).')


def _fmt(value: float, digits: int = 1, integer: bool = False) -> str:
    if value is None or not math.isfinite(value):
        return 'n/a'
    return f'{value:.0f}' if integer and float(value).is_integer() else f'{value:.{digits}f}'


def _fmt_paper(value: Optional[float], key: str = '') -> str:
    """A paper number as published; an implied per-action rate to its measure's digits."""
    if value is None:
        return '-'
    return _fmt(value, MEASURE[key].digits) if key in PER_ACTION else f'{value:g}'


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(row) + ' |' for row in rows]
    return '\n'.join(lines)


def _section(title: str, *blocks: str) -> str:
    return '\n\n'.join([f'## {title}', *[b for b in blocks if b]])


DEFINITIONS = (
    '- **Average ratio**: per episode fast / total collisions, averaged over the episodes with '
    'at least one collision (an episode without collisions has no ratio and is left out), then '
    'averaged over the trials (paper Section V.E; not total fast / total collisions, which is '
    'the "pooled fast share" row).\n'
    f'- **Episode of convergence**: the first episode e from which the trailing moving average '
    f'({CONVERGENCE_WINDOW} episodes) of actions per episode stays within '
    f'{CONVERGENCE_TOLERANCE:.0%} of the mean of the last {CONVERGENCE_TAIL} episodes; earliest '
    f'possible value {CONVERGENCE_WINDOW}; n/a for runs shorter than '
    f'{CONVERGENCE_WINDOW + CONVERGENCE_TAIL} episodes.\n'
    '- **Fast**: impact speed >= v_safe = 2.5 m/s. Totals are per trial.\n'
    '- **Over trials**: mean ± half-width of the 95 % Student-t interval '
    '(t(0.975, n-1) s / sqrt(n)); n/a samples are left out and n is given when fewer than the '
    'trials.')


# ----------------------------------------------------------------------------- run report


def _episode_curve(x: np.ndarray, y: np.ndarray, label: str) -> Tuple[Series, ...]:
    """A raw per-episode curve (thin) under its moving average over CONVERGENCE_WINDOW."""
    raw = Series(x, y, label, width=0.8, alpha=0.45, color='tab:blue')
    smooth = moving_average(y, CONVERGENCE_WINDOW)
    if not smooth.size:
        return (raw,)
    return raw, Series(x[CONVERGENCE_WINDOW - 1:], smooth,
                       f'moving average ({CONVERGENCE_WINDOW})', color='tab:orange')


def _speed_panel(run: Run, title: str) -> Panel:
    c = run.collisions
    fast = c['speed'] >= run.v_safe
    return Panel(title, 'impact speed [m/s]', (
        Series(c['episode'][~fast], c['speed'][~fast], f'v < v_safe ({np.sum(~fast)})',
               kind='scatter', color='tab:blue'),
        Series(c['episode'][fast], c['speed'][fast], f'v >= v_safe ({np.sum(fast)})',
               kind='scatter', color='tab:red')),
        hlines=((run.v_safe, f'v_safe = {run.v_safe:g} m/s'),))


def _judge_panels(run: Run, x: np.ndarray) -> List[Panel]:
    levels = run.judge_levels
    per_level = [Series(x, _per_episode_level(run, lvl, 'interjections'), lvl) for lvl in levels]
    if len(levels) > 1:
        per_level.append(Series(x, run.episodes['interjections'], 'all levels', color='k'))
    prob = [Series(x, _per_episode_level(run, lvl, 'mean_probability'), lvl) for lvl in levels]
    return [Panel('(e) Judge interjections per episode', 'interjections', tuple(per_level)),
            Panel('(e) Mean judge probability per episode', 'mean overrule probability',
                  tuple(prob))]


def _per_episode_level(run: Run, level: str, column: str) -> np.ndarray:
    values = np.full(run.n_episodes, np.nan if column == 'mean_probability' else 0.0)
    rows = (run.judge['level'] == level) & (run.judge['episode'] <= run.n_episodes)
    values[run.judge['episode'][rows] - 1] = run.judge[column][rows]
    return values


def run_panels(run: Run) -> Dict[str, List[Panel]]:
    """Figure file name -> panels of the single-run figures (a)-(f)."""
    ep, x = run.episodes, run.episodes['episode']
    converged = convergence_episode(ep['steps'])
    vlines = () if converged is None else ((converged, f'convergence (episode {converged})'),)
    figures = {
        'return.png': [Panel('(a) Return per episode', 'return',
                             _episode_curve(x, ep['return'], 'return'), y_from_zero=False)],
        'actions.png': [Panel('(b) Actions per episode', 'primitive actions',
                              _episode_curve(x, ep['steps'], 'actions'), vlines=vlines)],
        'collisions.png': [Panel('(c) Collisions per episode', 'collisions',
                                 _episode_curve(x, ep['collisions'], 'collisions'))],
        'collision_speeds.png': [_speed_panel(run, '(d) Impact speed of every collision')],
    }
    if len(run.judge):
        figures['judge.png'] = _judge_panels(run, x)
    if run.battery_on:
        figures['battery.png'] = [Panel('(f) Battery depletions per episode', 'depletions',
                                        _episode_curve(x, ep['battery_depletions'],
                                                       'depletions'))]
    return figures


def run_map(run: Run) -> Optional[MapLayout]:
    """The map of a run: run.json's 'world_map' (a bag's world markers), else its 'world'
    (a world file or a shipped world's name); None when neither can be read."""
    given = run.meta.get('world_map')
    if isinstance(given, dict) and given.get('size'):
        return MapLayout(tuple(given['size']), tuple(map(tuple, given.get('walls') or ())),
                         tuple(given['goal']) if given.get('goal') else None,
                         tuple(given['start']) if given.get('start') else None)
    name = run.meta.get('world')
    if not isinstance(name, str) or not name:
        return None
    from aj_sim.world import WorldError, load_world
    for candidate in (name, Path(name).stem):
        try:
            world = load_world(candidate)
        except (WorldError, OSError):
            continue
        return MapLayout(tuple(world.size), tuple(tuple(w) for w in world.walls),
                         tuple(world.goal), tuple(world.start))
    return None


def track_episodes(run: Run) -> List[Tuple[str, int]]:
    """(role, episode) of the track's episodes, in the order first, best, last; best: the
    highest return, the earlier on ties (as RunMetrics.track_episodes chose them)."""
    ep = run.episodes
    first, last = int(ep['episode'][0]), int(ep['episode'][-1])
    best = int(ep['episode'][int(np.argmax(ep['return']))])
    roles = [('first', first), ('best', best), ('last', last)]
    return [(role, e) for i, (role, e) in enumerate(roles) if e not in [x for _, x in roles[:i]]]


def track_panels(run: Run) -> List[TrackPanel]:
    """One panel per track episode that track.csv holds: its path and its collisions,
    each marked at the position of the tick whose interval had it."""
    tr, c, ep = run.track, run.collisions, run.episodes
    panels = []
    for role, episode in track_episodes(run):
        rows = tr['episode'] == episode
        if not np.any(rows):
            continue
        ticks, x, y = tr['tick'][rows], tr['x'][rows], tr['y'][rows]
        order = np.argsort(ticks, kind='stable')
        ticks, x, y = ticks[order], x[order], y[order]
        hits = c['episode'] == episode
        at = np.searchsorted(ticks, c['tick'][hits])
        known = (at < ticks.size) & (ticks[np.minimum(at, ticks.size - 1)] == c['tick'][hits])
        i = episode - 1
        title = (f'{role} episode ({episode}): {ep["steps"][i]} actions, return '
                 f'{ep["return"][i]:g}, {ep["collisions"][i]} collisions '
                 f'({ep["fast_collisions"][i]} fast)')
        panels.append(TrackPanel(title, x, y, x[at[known]], y[at[known]],
                                 c['speed'][hits][known]))
    return panels


def write_track_figure(run: Run, path: Path, title: str = '') -> Optional[Path]:
    """track.png of a run (None when track.csv has no rows of its track episodes)."""
    panels = track_panels(run)
    if not panels:
        return None
    layout = run_map(run)
    if layout is None:  # no map: the extent of the positions
        layout = MapLayout((float(max(run.track['x'].max(), 1.0)),
                            float(max(run.track['y'].max(), 1.0))))
    return save_track_figure(path, layout, panels, title=title, v_safe=run.v_safe)


def _strategy_section(run: Run) -> str:
    """summary.md's strategy outcomes: per outcome the strategies, share and mean length."""
    outcomes = strategy_outcomes(run)
    total = sum(c for c, _ in outcomes.values())
    if not total:
        return ''
    rows = [[o.replace('_', ' '), str(c), f'{c / total:.3f}',
             _fmt(t / c if c else math.nan, 1)] for o, (c, t) in outcomes.items()]
    ticks = sum(t for _, t in outcomes.values())
    rows.append(['all', str(total), '1.000', _fmt(ticks / total, 1)])
    return _section('Strategy outcomes (tactician)', _markdown_table(
        ['Ended at', 'Strategies', 'Share', 'Mean length [ticks]'], rows),
        f'Strategies per episode: {total / run.n_episodes:.1f}. {STRATEGY_NOTE}')


STRATEGY_NOTE = ('subgoal: stationary near the wall ahead; subgoal bounce: the same, in an '
                 'interval with a bounce; step cap: the strategy\'s tick cap; episode end: '
                 'the goal or the episode\'s step cap came first.')


def _meta_line(run: Run) -> str:
    keys = ('preset', 'seed', 'episodes', 'mode', 'world')
    parts = [f'{k}: {run.meta[k]}' for k in keys if k in run.meta]
    parts.append(f'battery: {"on" if run.battery_on else "off"}')
    judge = run.meta.get('judge')
    if judge:
        parts.append(f'judge: `{json.dumps(judge, sort_keys=True)}`')
    return ' · '.join(parts)


def summary_markdown(run: Run, figures: Sequence[str] = ()) -> str:
    """summary.md of one run: the Table 2 measures (beside the paper's when the preset maps)."""
    values, name = summarise(run), setting_name(run.meta)
    published = published_values(name)
    header = ['Measure', 'This run']
    if published:
        header.append(f'Paper: {paper.label(name)} ({paper.paper_source(name)}, mean of trials)')
    rows = []
    for m in MEASURES:
        row = [m.label, _fmt(values[m.key], m.digits, m.integer)]
        rows.append(row + ([_fmt_paper(published.get(m.key), m.key)] if published else []))
    problems = consistency(run)
    blocks = [
        f'# Run report: {run.path.name}',
        _meta_line(run) + f' · episodes in episodes.csv: {run.n_episodes}, goal reached in '
        f'{int(run.episodes["reached_goal"].sum())}',
        _section('Measures (paper Table 2)', _markdown_table(header, rows),
                 IMPLIED_NOTE if published else ''),
        _strategy_section(run),
        _section('Definitions', DEFINITIONS),
        _section('Consistency of the run folder',
                 '\n'.join(f'- {p}' for p in problems) or 'All files agree.'),
        _section('Figures', '\n'.join(f'![{f}]({f})' for f in figures)),
    ]
    return '\n\n'.join(blocks) + '\n'


def write_run_report(run_dir: PathLike, out_dir: Optional[PathLike] = None) -> List[Path]:
    """Write summary.md and the figures (a)-(f) of one run; return the paths written."""
    run = load_run(run_dir)
    out = Path(out_dir) if out_dir is not None else run.path
    out.mkdir(parents=True, exist_ok=True)
    title = f'{run.path.name} ({run.meta.get("preset", "run")})'
    track = write_track_figure(run, out / 'track.png', title=f'{title}: the track')
    figures = [track] if track else []
    figures += [save_figure(out / name, panels, title=title, ncols=len(panels))
                for name, panels in run_panels(run).items()]
    summary = out / 'summary.md'
    summary.write_text(summary_markdown(run, [f.name for f in figures]))
    return [summary, *figures]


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


# ----------------------------------------------------------------------------- findings


#: What the verdicts of a finding mean (REPORT.md prints it under the findings table).
VERDICTS = ('PASS: the ordering holds for the means over trials and their 95 % CIs are apart; '
            'WEAK: it holds for the means, but the CIs overlap; FAIL: it does not hold.')


@dataclass(frozen=True)
class Finding:
    """One of the paper's qualitative findings, checked on our data."""

    name: str
    #: The paper's ordering holds for the means over trials.
    holds: bool
    detail: str
    #: The 95 % CIs of every pair compared are apart.
    separate: bool = True

    @property
    def verdict(self) -> str:
        """'PASS', 'WEAK' (holds for the means, CIs overlap) or 'FAIL' (see VERDICTS)."""
        if not self.holds:
            return 'FAIL'
        return 'PASS' if self.separate else 'WEAK'


Results = Mapping[str, SettingResult]


def _find(results: Results, *names: str) -> Optional[SettingResult]:
    lower = {k.lower(): v for k, v in results.items()}
    return next((lower[n] for n in names if n in lower), None)


def _compare(a: MeanCI, b: MeanCI) -> Tuple[str, bool]:
    """The detail's note on two intervals, and whether they are apart."""
    apart = not a.overlaps(b)
    return ('; 95 % CIs separate' if apart else '; 95 % CIs overlap'), apart


def _change(new: float, old: float) -> str:
    """Signed relative change, e.g. '-36%'."""
    return f'{new / old - 1:+.0%}' if old > 0 else 'n/a'


def _said(result: SettingResult, key: str) -> str:
    return f'{result.name} {result.stats[key].format(MEASURE[key].digits)}'


def _check_flat_vs_hrl(results: Results) -> Optional[Finding]:
    flat, hrl = _find(results, 'flat'), _find(results, 'hrl')
    if not (flat and hrl):
        return None
    f, h = flat.stats['collisions'].mean, hrl.stats['collisions'].mean
    factor = f / h if h > 0 else math.inf
    p = paper.TABLE2
    note, apart = _compare(flat.stats['collisions'], hrl.stats['collisions'])
    return Finding(
        'Flat RL collides far more than HRL', factor >= FAR_MORE_FACTOR,
        f'{_said(flat, "collisions")} vs {_said(hrl, "collisions")} collisions per trial: '
        f'{factor:.1f}x, HRL {_change(h, f)} vs flat (needs >= '
        f'{FAR_MORE_FACTOR:g}x; paper {p["flat"].values["collisions"]:g} vs '
        f'{p["hrl"].values["collisions"]:g}, '
        f'{p["flat"].values["collisions"] / p["hrl"].values["collisions"]:.1f}x, '
        f'"over {paper.HRL_VS_FLAT_REDUCTION:.0%}" fewer)' + note, apart)


def _check_judge_vs_hrl(results: Results) -> Optional[Finding]:
    shrl, hrl = _find(results, 'shrl', 'row1'), _find(results, 'hrl')
    if not (shrl and hrl):
        return None
    parts, holds, separate = [], True, True
    for key in ('collisions', 'fast_collisions'):
        s, h = shrl.stats[key], hrl.stats[key]
        note, apart = _compare(s, h)
        holds &= s.mean < h.mean
        separate &= apart
        parts.append(f'{key}: {_said(shrl, key)} vs {_said(hrl, key)} '
                     f'(paper {paper.TABLE2["shrl"].values[key]:g} vs '
                     f'{paper.TABLE2["hrl"].values[key]:g}){note}')
    s, h = shrl.stats['collisions'].mean, hrl.stats['collisions'].mean
    parts.append(f'collisions {_change(s, h)} vs HRL (paper: "almost 30 %" fewer, '
                 f'-{paper.SHRL_VS_HRL_REDUCTION:.0%})')
    return Finding('The judge lowers total and fast collisions below HRL', bool(holds),
                   '; '.join(parts), bool(separate))


def _rows(results: Results) -> Dict[int, SettingResult]:
    rows = {paper.table3_row(name.rsplit('/', 1)[-1]): r for name, r in results.items()}
    return {k: rows[k] for k in sorted(k for k in rows if k is not None)}


def _check_row8(results: Results, key: str, safest: bool) -> Optional[Finding]:
    rows = _rows(results)
    if 8 not in rows or len(rows) < 2:
        return None
    means = {k: r.stats[key].mean for k, r in rows.items()}
    others = {k: v for k, v in means.items() if k != 8}
    pick = min if safest else max
    rival = pick(others, key=others.get)
    holds = means[8] <= others[rival] if safest else means[8] >= others[rival]
    published = {k: paper.TABLE3[k].values[key] for k in rows}
    paper_best = pick(published, key=published.get)
    name = ('Table 3 row 8 (high phi, high rho) is safest (fewest fast collisions)' if safest
            else 'Table 3 row 8 interjects most')
    note, apart = _compare(rows[8].stats[key], rows[rival].stats[key])
    return Finding(name, bool(holds),
                   f'{key} per trial: row 8 {rows[8].stats[key].format(1)}, '
                   f'{"lowest" if safest else "highest"} other: row {rival} '
                   f'{rows[rival].stats[key].format(1)} (rows compared: '
                   f'{", ".join(map(str, rows))}; paper: row {paper_best} with '
                   f'{published[paper_best]:g})' + note, apart)


def _check_battery(results: Results) -> Optional[Finding]:
    off, on = _find(results, 'battery-off'), _find(results, 'battery-on')
    if not (off and on):
        return None
    key = 'battery_depletions'
    note, apart = _compare(on.stats[key], off.stats[key])
    return Finding('The root-level judge lowers battery depletions',
                   bool(on.stats[key].mean < off.stats[key].mean),
                   f'depletions per trial: {_said(on, key)} vs {_said(off, key)} '
                   f'(paper: {paper.FIGURE15_CLAIM}){note}', apart)


CHECKS: Tuple[Callable[[Results], Optional[Finding]], ...] = (
    _check_flat_vs_hrl,
    _check_judge_vs_hrl,
    lambda results: _check_row8(results, 'fast_collisions', safest=True),
    lambda results: _check_row8(results, 'interjections', safest=False),
    _check_battery,
)


def findings(exp: Union[PathLike, Results], study: str = '') -> List[Finding]:
    """The paper's findings checked on an experiment folder (or loaded results).

    Only checks whose settings are present are returned: flat vs hrl (flat >= 2x hrl
    collisions); shrl (or row1) below hrl in total and fast collisions; Table 3 row 8 fewest
    fast collisions and most interjections among the rows present (needs row8 + another row);
    battery-on fewer depletions than battery-off. ``holds`` compares the means over trials;
    ``separate`` says whether the 95 % CIs are apart, and ``verdict`` combines both.
    """
    results = exp if isinstance(exp, Mapping) else load_experiment(exp, study)
    return [f for f in (check(results) for check in CHECKS) if f is not None]


# ----------------------------------------------------------------------------- figures


def _mean_curve(result: SettingResult, column: str, label: str = '',
                color: Optional[str] = None) -> Series:
    x, mean, half = result.curve(column)
    return Series(x, mean, label, half=half, color=color)


def setting_panels(result: SettingResult) -> List[Panel]:
    """Figures 10-14 style: averaged curves with 95 % CI bands and the best run's speeds."""
    n = len(result.runs)
    avg = 'Average' if n > 1 else 'Trial'
    panels = [
        Panel(f'(a) {avg} return', 'return', (_mean_curve(result, 'return'),),
              y_from_zero=False),
        Panel(f'(b) {avg} number of actions', 'primitive actions',
              (_mean_curve(result, 'steps'),)),
        Panel(f'(c) {avg} number of collisions', 'collisions',
              (_mean_curve(result, 'collisions'),)),
        _speed_panel(result.best, f'(d) Run with the least collisions ({result.best.path.name}),'
                                  ' velocity of each collision'),
    ]
    if result.name.lower() == 'random':
        panels = panels[1:]
    if np.any(result.per_trial['interjections'] > 0):
        panels.append(Panel(f'(e) {avg} judge interjections', 'interjections',
                            (_mean_curve(result, 'interjections'),)))
    return panels


def _compare_panels(results: Sequence[SettingResult]) -> List[Panel]:
    return [Panel('Average return per episode', 'return',
                  tuple(_mean_curve(r, 'return', r.label) for r in results), y_from_zero=False),
            Panel('Average collisions per episode (symlog scale)', 'collisions',
                  tuple(_mean_curve(r, 'collisions', r.label) for r in results),
                  yscale='symlog')]


def _table3_panels(rows: Mapping[int, SettingResult]) -> List[Panel]:
    x = np.arange(len(rows))
    ticks = tuple(str(k) for k in rows)
    panels = []
    for key, title in (('collisions', 'Collisions'), ('fast_collisions', 'Collided v >= 2.5 m/s'),
                       ('return', 'Return'), ('interjections', 'Interjections')):
        ours = [r.stats[key] for r in rows.values()]
        panels.append(Panel(title, key.replace('_', ' '), (
            Series(x - 0.08, [s.mean for s in ours], 'ours (mean, 95 % CI)',
                   half=[s.half_width for s in ours], kind='points', color='tab:blue'),
            Series(x + 0.08, [paper.TABLE3[k].values[key] for k in rows], 'paper', kind='points',
                   color='tab:red', marker='s')),
            xlabel='Table 3 row', xticklabels=ticks, y_from_zero=key != 'return'))
    return panels


def _battery_panels(off: SettingResult, on: SettingResult) -> List[Panel]:
    return [Panel(f'({tag}) Battery depletions, {r.label.lower()} ({len(r.runs)} runs)',
                  'depletions', (_mean_curve(r, 'battery_depletions'),))
            for tag, r in (('a', off), ('b', on))]


def experiment_figures(results: Results, out: Path) -> List[Path]:
    """Write every experiment figure that the present settings allow; return the paths."""
    paths = [save_figure(out / f'fig_{name}.png', setting_panels(r), ncols=2,
                         title=f'{r.label}: performance over {len(r.runs)} run(s)')
             for name, r in results.items()]
    for name, r in results.items():  # the track of the trial with the fewest collisions
        track = write_track_figure(r.best, out / f'fig_track_{name.replace("/", "_")}.png',
                                   title=f'{r.label}: the track of {r.best.path.name} (fewest '
                                         f'collisions)')
        if track:
            paths.append(track)
    agents = [r for n in ('random', 'flat', 'hrl', 'shrl') if (r := _find(results, n))]
    if len(agents) > 1:
        paths.append(save_figure(out / 'fig_compare.png', _compare_panels(agents), ncols=2,
                                 title='Agents compared (mean over trials, 95 % CI)'))
    rows = _rows(results)
    if rows:
        paths.append(save_figure(out / 'fig_table3.png', _table3_panels(rows), ncols=2,
                                 title='Table 3: judge initial conditions, ours vs paper'))
    off, on = _find(results, 'battery-off'), _find(results, 'battery-on')
    if off and on:
        paths.append(save_figure(out / 'fig_battery.png', _battery_panels(off, on), ncols=2,
                                 sharey=True, title='Figure 15: battery depletions per episode'))
    return paths


# ----------------------------------------------------------------------------- REPORT.md


def _ours(result: SettingResult, key: str) -> str:
    stats, m = result.stats[key], MEASURE[key]
    if stats.n == 1 and len(result.runs) == 1:
        return _fmt(stats.mean, m.digits, m.integer)
    text = stats.format(m.digits)
    return text if stats.n in (0, len(result.runs)) else f'{text} (n={stats.n})'


def _settings_table(results: Sequence[SettingResult], keys: Sequence[str],
                    with_paper: bool = True,
                    first: Optional[Callable[[SettingResult], List[str]]] = None) -> str:
    """Rows = settings; per measure an 'ours' column and (with_paper) the paper's beside it."""
    header = ['Setting', 'Trials'] + (['Initial conditions'] if first else [])
    for key in keys:
        header += [f'{MEASURE[key].short} (ours)' if with_paper else MEASURE[key].short]
        header += ['(paper)'] if with_paper else []
    rows = []
    for r in results:
        published = published_values(r.name)
        row = [r.label, str(len(r.runs))] + (first(r) if first else [])
        for key in keys:
            row += [_ours(r, key)] + ([_fmt_paper(published.get(key), key)] if with_paper
                                      else [])
        rows.append(row)
    return _markdown_table(header, rows)


def _table2_section(results: Results) -> str:
    agents = [r for n in ('random', 'flat', 'hrl', 'shrl') if (r := _find(results, n))]
    if not agents:
        return ''
    keys = ('return', 'collisions', 'fast_collisions', 'ratio', 'actions', 'convergence',
            'collisions_per_action', 'fast_per_action')
    lines = [_implied_line(agents)]
    for name, published in (('flat', paper.TABLE2['flat'].best), ('row8', paper.ROW8_BEST)):
        r = _find(results, name)
        if r:
            i = int(np.argmin(r.per_trial['collisions']))
            lines.append(f'- Best {r.label} trial ({r.best.path.name}): '
                         f'{r.per_trial["collisions"][i]:.0f} collisions, '
                         f'{r.per_trial["fast_collisions"][i]:.0f} fast (paper: '
                         f'{published["collisions"]:g} and {published["fast_collisions"]:g}).')
    return _section('Table 2: agents (paper Section V.A-V.E)',
                    'Our mean ± 95 % CI over trials beside the paper\'s average. The random '
                    'agent\'s paper numbers are its single trial (Section V.A).',
                    _settings_table(agents, keys), '\n'.join(lines))


def _table3_section(results: Results) -> str:
    rows = _rows(results)
    if not rows:
        return ''
    keys = ('collisions', 'fast_collisions', 'return', 'interjections',
            'collisions_per_action', 'fast_per_action', 'interjections_per_action')
    conditions = {id(r): [paper.TABLE3[k].conditions] for k, r in rows.items()}
    table = _settings_table(list(rows.values()), keys, first=lambda r: conditions[id(r)])
    extra = _settings_table(list(rows.values()), ('ratio', 'pooled_share', 'actions',
                                                  'convergence'), with_paper=False)
    return _section('Table 3: judge initial conditions (paper Section V.F)', table,
                    _implied_line(list(rows.values())), 'Further measures (no paper numbers):',
                    extra)


def _implied_line(results: Sequence[SettingResult]) -> str:
    """The note on the paper's implied rates, with the figures behind them per setting."""
    parts = []
    for r in results:
        implied = paper.implied_rates(r.name)
        if implied:
            parts.append(f'{r.label} {implied["collisions_per_episode"]:.2f} collisions per '
                         f'episode over {implied["actions"]:.1f} actions')
    return f'{IMPLIED_NOTE} Paper: {"; ".join(parts)}.' if parts else ''


def _strategies_section(results: Results) -> str:
    present = [r for r in results.values()
               if np.any(np.isfinite(r.per_trial['strategies_per_episode']))]
    if not present:
        return ''
    return _section('Strategy outcomes (tactician; no paper numbers)',
                    'How the strategies ended, as shares of all strategies of a trial, and '
                    'their mean length in ticks (mean ± 95 % CI over trials). ' + STRATEGY_NOTE,
                    _settings_table(present, [m.key for m in STRATEGY_MEASURES],
                                    with_paper=False))


def _battery_section(results: Results) -> str:
    present = [r for n in ('battery-off', 'battery-on') if (r := _find(results, n))]
    if not present:
        return ''
    return _section('Figure 15: root-level judge and battery depletions (paper Section V.G)',
                    f'Paper (qualitative, no numbers): {paper.FIGURE15_CLAIM}.',
                    _settings_table(present, ('battery_depletions', 'interjections',
                                              'collisions', 'return'), with_paper=False))


def _findings_section(found: Sequence[Finding]) -> str:
    if not found:
        return _section('Findings', 'No finding could be checked: the settings they compare '
                                    '(flat/hrl/shrl, row1..row8, battery-off/on) are absent.')
    rows = [[f.name, f.verdict, f.detail] for f in found]
    return _section('Findings', _markdown_table(['Finding (paper)', 'Result', 'Numbers'], rows),
                    VERDICTS)


def differences_section(text: Optional[str]) -> str:
    """The section hook the experiment runner fills with its differences of setting."""
    body = text.strip() if text and text.strip() else (
        '_No differences of setting were given to the report._')
    return _section('Differences of setting from the paper',
                    f'{DIFFERENCES_BEGIN}\n{body}\n{DIFFERENCES_END}')


def _notes_section(results: Results) -> str:
    problems = [f'- {r.name}/{run.path.name}: {p}' for r in results.values()
                for run in r.runs for p in consistency(run)]
    return '\n\n'.join([
        _section('Definitions', DEFINITIONS),
        _section('Paper inconsistencies', '\n'.join(f'- {n}' for n in paper.NOTES)),
        _section('Consistency of the run folders', '\n'.join(problems) or 'All files agree.'),
    ])


def report_markdown(results: Results, study: str, exp_dir: Path, figures: Sequence[Path],
                    differences: Optional[str] = None, out: Optional[Path] = None) -> str:
    """The text of REPORT.md."""
    out = out or exp_dir
    settings = ', '.join(f'{r.name} ({len(r.runs)})' for r in results.values())
    links = '\n'.join(f'![{p.stem}]({p.relative_to(out) if p.is_relative_to(out) else p})'
                      for p in figures)
    blocks = [
        f'# Experiment report: {study or exp_dir.name}',
        f'Folder `{exp_dir}`; settings (trials): {settings}. Paper: actor-judge method, '
        f'Section V ({paper.TRIALS} trials of {paper.EPISODES} episodes per setting).',
        differences_section(differences),
        _findings_section(findings(results)),
        _table2_section(results),
        _table3_section(results),
        _battery_section(results),
        _strategies_section(results),
        _section('All measures per setting (mean ± 95 % CI over trials)',
                 _settings_table(list(results.values()), [m.key for m in MEASURES],
                                 with_paper=False)),
        _section('Figures', links),
        _notes_section(results),
    ]
    return '\n\n'.join(b for b in blocks if b) + '\n'


def write_experiment_report(exp_dir: PathLike, study: str = '', out: Optional[PathLike] = None,
                            differences: Optional[str] = None) -> List[Path]:
    """Aggregate an experiment folder; write REPORT.md and figures; return the paths.

    ``study`` names the study or preset (title; the setting name of a ``trial_<k>/`` layout).
    ``differences`` is the experiment runner's "differences of setting" text, placed between
    :data:`DIFFERENCES_BEGIN` and :data:`DIFFERENCES_END`.
    """
    if out is not None and '\n' in str(out):
        raise ValueError('write_experiment_report: out is a folder; pass the differences of '
                         'setting text as differences=...')
    exp_dir = Path(exp_dir)
    out_dir = Path(out) if out is not None else exp_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    results = load_experiment(exp_dir, study)
    figures = experiment_figures(results, out_dir)
    report = out_dir / 'REPORT.md'
    report.write_text(report_markdown(results, study, exp_dir, figures, differences, out_dir))
    return [report, *figures]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m aj_bringup.report run <run_dir> | experiment <exp_dir> [study]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2 or args[0] not in ('run', 'experiment'):
        print(main.__doc__, file=sys.stderr)
        return 2
    if args[0] == 'run':
        paths = write_run_report(args[1])
    else:
        paths = write_experiment_report(args[1], args[2] if len(args) > 2 else '')
        for f in findings(args[1], args[2] if len(args) > 2 else ''):
            print(f'{f.verdict}  {f.name}: {f.detail}')
    print('\n'.join(map(str, paths)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
