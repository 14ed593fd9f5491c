"""The text of the reports: summary.md of one run, REPORT.md of an experiment.

:func:`summary_markdown` puts a run's measures beside the paper's, with the anatomy of its
collisions (:mod:`anatomy`); :func:`report_markdown` puts every setting's means and 95 % CIs
over trials beside the paper's Tables 2 and 3, with the anatomy of each setting's collisions,
the findings (:mod:`findings`), the definitions, the paper's inconsistencies, the consistency of
the run folders and links to the figures. The experiment runner fills the "differences of
setting" section between :data:`DIFFERENCES_BEGIN` and :data:`DIFFERENCES_END`.
Text only: nothing here reads files or draws.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Callable, List, Optional, Sequence

import numpy as np

from aj_analysis import paper
from aj_analysis.anatomy import AXES, HARD_NORMAL_SPEED, Anatomy, anatomy
from aj_analysis.findings import VERDICTS, Finding, findings
from aj_analysis.measures import (CONVERGENCE_TAIL, CONVERGENCE_TOLERANCE, CONVERGENCE_WINDOW,
                                 MEASURE, MEASURES, PER_ACTION, STRATEGY_MEASURES, Results,
                                 SettingResult, consistency, find_setting, published_values,
                                 setting_name, strategy_outcomes, summarise, table3_results)
from aj_analysis.run_folder import Run

DIFFERENCES_BEGIN = '<!-- BEGIN differences-of-setting (filled in by the experiment runner) -->'
DIFFERENCES_END = '<!-- END differences-of-setting -->'
IMPLIED_NOTE = ('The paper\'s per-action rates are implied, not published: its totals over '
                f'{paper.EPISODES} episodes and its actions per episode from '
                'return = -actions - 9 x (intervals with a bounce), each collision taken as '
                'an interval of its own (paper.implied_rates).')
STRATEGY_NOTE = ('subgoal: stationary near the wall ahead; subgoal bounce: the same, in an '
                 'interval with a bounce; step cap: the strategy\'s tick cap; episode end: '
                 'the goal or the episode\'s step cap came first.')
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


# ----------------------------------------------------------------------------- summary.md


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


ANATOMY_NOTE = (
    'Each collision by the strategy running in its interval (none: an actor without '
    "strategies), the wall it hit in the strategy's frame (ahead: the wall in the strategy's "
    'direction; behind: the opposite one; side: either other; no frame: a strategy without a '
    'direction), the speed |v| at the tick that decided the interval, soft or hard (normal '
    f'impact speed below or from {HARD_NORMAL_SPEED:g} m/s) and whether a judge overruled a '
    'proposal of that tick.')


def _unrecorded_note(found: Anatomy) -> str:
    missing = max(found.collisions - found.recorded(axis) for axis in AXES)
    return (f' {missing} of the {found.collisions} collisions lack a value on some axis '
            '(a source that did not carry it); they are left out there.') if missing else ''


def _run_anatomy_section(run: Run) -> str:
    """summary.md's anatomy: per strategy (and all), the collisions on every axis."""
    found = anatomy([run])
    if not found.collisions:
        return ''
    if not found.recorded('strategy'):
        return _section('Anatomy of the collisions', 'Not recorded: this run folder\'s '
                        'collisions.csv was written before its anatomy columns.')
    wall, hardness, speed = AXES['wall'], AXES['hardness'], AXES['speed']
    header = ['Strategy', 'Collisions', *wall, *hardness, 'overruled',
              *[f'v {b} m/s' for b in speed]]

    def row(name: str, where) -> List[str]:
        count = int(np.sum(where)) if where is not None else found.collisions
        cells = [found.counts(axis, where) for axis in ('wall', 'hardness', 'overruled',
                                                         'speed')]
        return [name, str(count), *map(str, cells[0]), *map(str, cells[1]), str(cells[2][1]),
                *map(str, cells[3])]

    codes = found.codes['strategy']
    rows = [row(name, codes == i) for i, name in enumerate(AXES['strategy'])
            if np.any(codes == i)]
    rows.append(row('all', None))
    return _section('Anatomy of the collisions', _markdown_table(header, rows),
                    ANATOMY_NOTE + _unrecorded_note(found))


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
        _run_anatomy_section(run),
        _section('Definitions', DEFINITIONS),
        _section('Consistency of the run folder',
                 '\n'.join(f'- {p}' for p in problems) or 'All files agree.'),
        _section('Figures', '\n'.join(f'![{f}]({f})' for f in figures)),
    ]
    return '\n\n'.join(blocks) + '\n'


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
    agents = [r for n in ('random', 'flat', 'hrl', 'shrl') if (r := find_setting(results, n))]
    if not agents:
        return ''
    keys = ('return', 'collisions', 'fast_collisions', 'ratio', 'actions', 'convergence',
            'collisions_per_action', 'fast_per_action')
    lines = [_implied_line(agents)]
    for name, published in (('flat', paper.TABLE2['flat'].best), ('row8', paper.ROW8_BEST)):
        r = find_setting(results, name)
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
    rows = table3_results(results)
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


def _anatomy_section(results: Results) -> str:
    """REPORT.md's anatomy: per setting, the shares of its trials' collisions on each axis."""
    found = {r.label: (len(r.runs), anatomy(r.runs)) for r in results.values()}
    found = {k: v for k, v in found.items() if v[1].collisions and v[1].recorded('strategy')}
    if not found:
        return ''

    def shares(a: Anatomy, axis: str) -> List[str]:
        return [_fmt(v, 3) for v in a.shares(axis)]

    first = [[label, str(n), _fmt(a.collisions / n, 1), *shares(a, 'wall'),
              *shares(a, 'hardness'), shares(a, 'overruled')[1]]
             for label, (n, a) in found.items()]
    second = [[label, *shares(a, 'speed'), *shares(a, 'strategy')]
              for label, (_, a) in found.items()]
    return _section(
        'Anatomy of the collisions (no paper numbers)',
        ANATOMY_NOTE + ' Shares of all the collisions of a setting\'s trials.',
        _markdown_table(['Setting', 'Trials', 'Collisions/trial', *AXES['wall'],
                         *AXES['hardness'], 'overruled'], first),
        _markdown_table(['Setting', *[f'v {b} m/s' for b in AXES['speed']],
                         *AXES['strategy']], second),
        ' '.join(f'{label}:{_unrecorded_note(a)}' for label, (_, a) in found.items()
                 if _unrecorded_note(a)))


def _battery_section(results: Results) -> str:
    present = [r for n in ('battery-off', 'battery-on') if (r := find_setting(results, n))]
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
        _anatomy_section(results),
        _section('All measures per setting (mean ± 95 % CI over trials)',
                 _settings_table(list(results.values()), [m.key for m in MEASURES],
                                 with_paper=False)),
        _section('Figures', links),
        _notes_section(results),
    ]
    return '\n\n'.join(b for b in blocks if b) + '\n'
