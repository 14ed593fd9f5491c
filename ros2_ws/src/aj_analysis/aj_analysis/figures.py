"""The reports' figures: panels made from runs and settings, drawn by :mod:`plots`.

* one run: :func:`run_panels` (figures (a)-(f) of summary.md), :func:`write_track_figure`
  (the track of the first, best and last episodes over the map, :func:`run_map`),
  :func:`anatomy_panels` (the anatomy of its collisions, :mod:`anatomy`) and
  :func:`write_judge_map_figure` (the judge's overrule probability over the map, per visited
  cell, at the episodes judge_map.csv holds); :func:`run_figures` writes them all;
* an experiment: :func:`setting_panels` (Figures 10-14 style: means over trials with 95 % CI
  bands), the comparisons of agents, Table 3 rows and battery settings, the anatomy of each
  setting's collisions (:func:`settings_anatomy_panels`) and the judge's map of each judged
  setting's trial with the fewest collisions; :func:`experiment_figures` writes every figure
  the present settings allow.

The drawing itself is :mod:`plots` (this module only says what to draw); the numbers come
from :mod:`measures`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from aj_analysis import paper
from aj_analysis.anatomy import AXES, AXIS_LABELS, AXIS_SHORT, Anatomy, anatomy, judge_map
from aj_analysis.measures import (CONVERGENCE_WINDOW, Results, SettingResult, convergence_episode,
                                 find_setting, moving_average, table3_results)
from aj_analysis.plots import (CellPanel, MapLayout, Panel, Series, TrackPanel, save_cell_figure,
                              save_figure, save_track_figure)
from aj_analysis.run_folder import Run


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


#: Colours of the categories of a stacked bar, bottom up.
_STACK_COLORS = ('tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple', 'tab:brown')


def _stacked_panel(title: str, ylabel: str, xlabels: Sequence[str], stacks: Sequence[str],
                   values: np.ndarray, xlabel: str) -> Panel:
    """One bar per x label, stacked by ``stacks`` (values[x, stack])."""
    values = np.nan_to_num(np.asarray(values, dtype=float))
    x, bottom, series = np.arange(len(xlabels)), np.zeros(len(xlabels)), []
    for i, name in enumerate(stacks):
        series.append(Series(x, values[:, i], name, kind='bar', bottom=bottom.copy(),
                             color=_STACK_COLORS[i % len(_STACK_COLORS)]))
        bottom += values[:, i]
    return Panel(title, ylabel, tuple(series), xlabel=xlabel, xticklabels=tuple(xlabels))


def anatomy_panels(found: Anatomy) -> List[Panel]:
    """The anatomy of one run's collisions: by strategy and wall hit, by the speed at the
    deciding tick and hardness, by strategy and overrule, by wall hit and hardness (categories
    without a collision left out)."""
    panels = []
    for tag, (rows, columns) in zip('abcd', (('strategy', 'wall'), ('speed', 'hardness'),
                                             ('strategy', 'overruled'), ('wall', 'hardness'))):
        table = found.crosstab(rows, columns)
        keep = table.sum(axis=1) > 0
        if not np.any(keep):
            keep[:] = True
        names = [n for n, k in zip(AXES[rows], keep) if k]
        panels.append(_stacked_panel(
            f'({tag}) By {AXIS_SHORT[rows]}, stacked by {AXIS_SHORT[columns]}',
            'collisions', names, AXES[columns], table[keep], AXIS_LABELS[rows]))
    return panels


def settings_anatomy_panels(results: Results) -> List[Panel]:
    """Per axis of the anatomy, each setting's collisions as shares of its categories."""
    found = {r.label: anatomy(r.runs) for r in results.values()}
    return [_stacked_panel(f'By {AXIS_LABELS[axis]}', "share of the trials' collisions",
                           list(found), AXES[axis],
                           np.array([a.shares(axis) for a in found.values()]), 'setting')
            for axis in AXES]


def _any_recorded(found: Anatomy) -> bool:
    return found.collisions > 0 and found.recorded('strategy') > 0


def write_judge_map_figure(run: Run, path: Path, title: str = '') -> Optional[Path]:
    """The judge's map of a run: per judged level (rows) and episode of judge_map.csv
    (columns), its mean overrule probability in each cell where it decided; None without
    judge_map.csv rows."""
    frames = judge_map(run)
    if not frames:
        return None
    episodes = sorted({f.episode for f in frames})
    by_key = {(f.level, f.episode): f for f in frames}
    panels = []
    for level in dict.fromkeys(f.level for f in frames):
        for episode in episodes:
            f = by_key.get((level, episode))
            if f is None:
                panels.append(CellPanel(f'{level} judge, episode {episode}', np.array([]),
                                        np.array([]), np.array([])))
                continue
            panels.append(CellPanel(
                f'{level} judge, episode {episode}: {int(f.decisions.sum())} decisions, '
                f'{int(f.interjections.sum())} overrules', f.x, f.y, f.probability, f.cell))
    layout = run_map(run) or MapLayout((float(max(run.judge_map['x'].max() + 1.0, 1.0)),
                                        float(max(run.judge_map['y'].max() + 1.0, 1.0))))
    from aj_judge.judge import JudgeConfig
    return save_cell_figure(path, layout, panels, ncols=len(episodes), title=title,
                            label='mean overrule probability of the decisions in the cell',
                            vmin=JudgeConfig().lower_bound)


def run_figures(run: Run, out: Path) -> List[Path]:
    """Write the figures of one run into ``out``: track.png (when track.csv has its episodes),
    one PNG per entry of :func:`run_panels`, anatomy.png (when it has collisions with their
    anatomy) and judge_map.png (when judge_map.csv has rows); return the paths."""
    title = f'{run.path.name} ({run.meta.get("preset", "run")})'
    track = write_track_figure(run, out / 'track.png', title=f'{title}: the track')
    figures = [track] if track else []
    figures += [save_figure(out / name, panels, title=title, ncols=len(panels))
                for name, panels in run_panels(run).items()]
    found = anatomy([run])
    if _any_recorded(found):
        figures.append(save_figure(out / 'anatomy.png', anatomy_panels(found), ncols=2,
                                   title=f'{title}: the anatomy of {found.collisions} '
                                         f'collisions'))
    judged = write_judge_map_figure(run, out / 'judge_map.png', title=f"{title}: the judge's "
                                    'overrule probability where it decided')
    return figures + ([judged] if judged else [])


# ----------------------------------------------------------------------------- experiments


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
    for name, r in results.items():  # the judge's map of the same trial
        judged = write_judge_map_figure(
            r.best, out / f'fig_judge_map_{name.replace("/", "_")}.png',
            title=f"{r.label}: the judge's map of {r.best.path.name} (fewest collisions)")
        if judged:
            paths.append(judged)
    if any(_any_recorded(anatomy(r.runs)) for r in results.values()):
        paths.append(save_figure(out / 'fig_anatomy.png', settings_anatomy_panels(results),
                                 ncols=2, title='The anatomy of the collisions per setting'))
    agents = [r for n in ('random', 'flat', 'hrl', 'shrl') if (r := find_setting(results, n))]
    if len(agents) > 1:
        paths.append(save_figure(out / 'fig_compare.png', _compare_panels(agents), ncols=2,
                                 title='Agents compared (mean over trials, 95 % CI)'))
    rows = table3_results(results)
    if rows:
        paths.append(save_figure(out / 'fig_table3.png', _table3_panels(rows), ncols=2,
                                 title='Table 3: judge initial conditions, ours vs paper'))
    off, on = find_setting(results, 'battery-off'), find_setting(results, 'battery-on')
    if off and on:
        paths.append(save_figure(out / 'fig_battery.png', _battery_panels(off, on), ncols=2,
                                 sharey=True, title='Figure 15: battery depletions per episode'))
    return paths
