"""A sweep folder -> its tidy table (CSV and Parquet), heatmaps, Pareto front and SWEEP.md.

Input: `sweep.json` (the points and their axis values, written by aj_bringup.sweep), the trial
folders `runs/<point>/trial_<k>/` and `failures.json`. One row per planned trial, sorted by
(point, trial): the point, every axis value, the trial, its seed, status (done, failed or
missing), the error of a failed one and every measure (measures.summarise of the run folder plus
the per-action rates). Only the run folders' files go in, so the table does not depend on the
backend or the number of workers. `aj report SWEEP_DIR` calls :func:`write_sweep_report`.
"""

import csv
import io
import json
import math
import os
from pathlib import Path

import numpy as np

from aj_analysis.stats import mean_ci
from aj_sim.world import DEFAULT_WORLD

TABLE_CSV = 'sweep_table.csv'
TABLE_PARQUET = 'sweep_table.parquet'
#: Measures of a row: measures.summarise's keys, then the rates per primitive action.
MEASURES = ('return', 'actions', 'collisions', 'fast_collisions', 'ratio', 'pooled_share',
            'interjections', 'battery_depletions', 'convergence', 'collisions_per_action',
            'fast_per_action', 'interjections_per_action')
LABELS = {'return': 'return per episode', 'actions': 'actions per episode',
          'collisions': 'collisions (total)', 'fast_collisions': 'fast collisions (total)',
          'ratio': 'average fast ratio', 'pooled_share': 'pooled fast share',
          'interjections': 'interjections (total)', 'battery_depletions': 'depletions (total)',
          'convergence': 'episode of convergence',
          'collisions_per_action': 'collisions per action',
          'fast_per_action': 'fast collisions per action',
          'interjections_per_action': 'interjections per action'}
#: Default heatmap measures: what safety costs (return) and buys (fast collisions).
HEATMAP_MEASURES = ('return', 'fast_collisions')
#: Added when a judge of the sweep overruled: how often it does (Table 3's measure).
JUDGE_HEATMAP_MEASURES = ('interjections_per_action',)
#: Measures whose heatmap colours are on a log scale (rates that span orders of magnitude).
LOG_SCALE = ('interjections', 'interjections_per_action')


def is_sweep(path: str) -> bool:
    return os.path.isfile(os.path.join(path, 'sweep.json'))


def _read_json(path: Path, default):
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        return default


def trial_measures(folder: Path) -> dict:
    """The measures of one finished trial folder."""
    from aj_analysis.measures import summarise
    from aj_analysis.run_folder import load_run
    run = load_run(folder)
    values = summarise(run)
    actions = float(run.episodes['steps'].sum())
    for key, total in (('collisions_per_action', values['collisions']),
                       ('fast_per_action', values['fast_collisions']),
                       ('interjections_per_action', values['interjections'])):
        values[key] = total / actions if actions else math.nan
    return {key: values[key] for key in MEASURES}


def sweep_rows(sweep_dir) -> tuple:
    """(axis keys, rows): one dict per planned trial, sorted by (point, trial)."""
    root = Path(sweep_dir)
    data = json.loads((root / 'sweep.json').read_text())
    axes = data['axis_keys']
    seeds, base_seed = data['spec']['seeds'], data['spec']['seed']
    failed = {(f['point'], f['trial']): f['error']
              for f in _read_json(root / 'failures.json', [])}
    rows = []
    for entry in data['points']:
        for k in range(1, seeds + 1):
            folder = root / 'runs' / entry['point'] / f'trial_{k}'
            row = {'point': entry['point'], **{a: entry['values'].get(a) for a in axes},
                   'trial': k, 'seed': base_seed + k - 1}
            if (folder / 'run.json').is_file():
                row.update(status='done', error='', **trial_measures(folder))
            else:
                error = failed.get((entry['point'], k))
                row.update(status='failed' if error else 'missing', error=error or '',
                           **{m: math.nan for m in MEASURES})
            rows.append(row)
    rows.sort(key=lambda r: (r['point'], r['trial']))
    return axes, rows


def _cell(value) -> str:
    if value is None:  # a listed point that keeps the base's value
        return ''
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return '' if math.isnan(value) else repr(value)
    return str(value)


def table_csv(rows: list) -> str:
    """The rows as CSV text (floats in their shortest exact form, NaN empty)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator='\n')
    writer.writerow(list(rows[0]))
    for row in rows:
        writer.writerow([_cell(v) for v in row.values()])
    return buffer.getvalue()


def write_parquet(rows: list, path: Path) -> None:
    """The rows as a Parquet file (one column per field, NaN for undefined measures)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    columns = {}
    for name in rows[0]:
        values = [row[name] for row in rows]
        kinds = {type(v) for v in values} - {type(None)}  # None: null (the base's value)
        if kinds <= {int, float} and kinds != {int}:
            values = [None if v is None else float(v) for v in values]
        elif len(kinds) > 1:
            values = [v if v is None or isinstance(v, str) else json.dumps(v) for v in values]
        columns[name] = pa.array(values)
    pq.write_table(pa.table(columns), path)


def point_stats(axes: list, rows: list, measure: str) -> list:
    """Per point: (point, axis values, MeanCI of `measure` over its done trials)."""
    by_point = {}
    for row in rows:
        if row['status'] == 'done':
            by_point.setdefault(row['point'], (row, []))[1].append(row[measure])
    return [(p, {a: first[a] for a in axes}, mean_ci(vals))
            for p, (first, vals) in sorted(by_point.items())]


def pareto_front(points: list) -> list:
    """Indices of the non-dominated (fast collisions, return) pairs: no other pair has fewer
    or equal fast collisions and a higher or equal return, one of them strictly."""
    front = []
    for i, (fast, ret) in enumerate(points):
        if not (math.isfinite(fast) and math.isfinite(ret)):
            continue
        dominated = any(f <= fast and r >= ret and (f < fast or r > ret)
                        for j, (f, r) in enumerate(points) if j != i
                        and math.isfinite(f) and math.isfinite(r))
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: points[i])


def _label(value) -> str:
    if value is None:
        return '·'
    if isinstance(value, float):
        return f'{value:.4g}'
    if isinstance(value, str) and value.endswith(('.yaml', '.yml')):
        return os.path.splitext(os.path.basename(value))[0]  # a world or settings file
    return str(value)


def _levels(values: list, bins: int = 6):
    """The categories of an axis on a heatmap: its distinct values, or for more than `bins`
    distinct numbers (a sampled axis) `bins` equal-width bins labelled by their centres."""
    if any(isinstance(v, (list, dict)) for v in values):  # e.g. bin edges: one category each
        keys = [json.dumps(v, sort_keys=True) for v in values]
        distinct = sorted(set(keys))
        return distinct, [distinct.index(k) for k in keys]
    distinct = sorted(set(values), key=lambda v: (str(type(v)), v))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in distinct)
    if len(distinct) <= bins or not numeric:
        return [_label(v) for v in distinct], [distinct.index(v) for v in values]
    edges = np.linspace(min(distinct), max(distinct), bins + 1)
    index = [min(int(np.searchsorted(edges, v, side='right')) - 1, bins - 1) for v in values]
    centres = (edges[:-1] + edges[1:]) / 2
    return [f'{c:.3g}' for c in centres], index


def paper_rows(root: Path, data: dict) -> dict:
    """{point: Table 3 row number} for the points whose run is one of the paper's Table 3
    rows: an shrl run judged at the tactician alone, with that row's whole judge setting
    (j0, phi, rho, the bounds and the backup rule) and no other judge option (state, backup,
    what counts as unsafe), read from its first finished trial."""
    import dataclasses
    from aj_analysis.paper import TABLE3
    from aj_judge.level import LEVEL_DEFAULTS
    from aj_judge.presets import preset as judge_row
    # the tactician's options at their defaults (a run.json names them when an axis set them)
    default = dict(LEVEL_DEFAULTS['tactician'])
    rows = {n: dataclasses.asdict(judge_row(n)) for n in TABLE3}
    found = {}
    for entry in data['points']:
        for k in range(1, data['spec']['seeds'] + 1):
            meta = _read_json(root / 'runs' / entry['point'] / f'trial_{k}' / 'run.json', None)
            if meta is None:
                continue
            judges = meta.get('judges') or {}
            if meta.get('preset') == 'shrl' and list(judges) == ['tactician'] \
                    and not meta.get('judge_config'):
                judge = judges['tactician']
                options = {k: v for k, v in judge.items() if k not in default or v != default[k]}
                match = [n for n, row in rows.items() if options == row]
                if match:
                    found[entry['point']] = match[0]
            break
    return found


def heatmap(rows: list, x: str, y: str, measure: str, out: Path, marks=None) -> Path:
    """A heatmap of `measure` over axes x and y: mean over the done trials of each cell (all
    seeds, and all values of the other axes), its 95 % CI half-width printed under it; a cell
    whose points are all one Table 3 row (`marks`: point -> row) is labelled with the row."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    done = [r for r in rows if r['status'] == 'done']
    xs, xi = _levels([r[x] for r in done])
    ys, yi = _levels([r[y] for r in done])
    cells, labels = {}, {}
    for row, i, j in zip(done, xi, yi):
        cells.setdefault((j, i), []).append(row[measure])
        labels.setdefault((j, i), set()).add((marks or {}).get(row['point']))
    grid = np.full((len(ys), len(xs)), np.nan)
    half = np.full_like(grid, np.nan)
    for (j, i), values in cells.items():
        ci = mean_ci(values)
        grid[j, i], half[j, i] = ci.mean, ci.half_width
    fig = Figure(figsize=(1.0 + 1.1 * max(len(xs), 3), 1.0 + 0.8 * max(len(ys), 3)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    norm = None
    finite = grid[np.isfinite(grid)]
    if measure in LOG_SCALE and finite.size and finite.min() > 0:
        from matplotlib.colors import LogNorm
        norm = LogNorm(vmin=finite.min(), vmax=max(finite.max(), finite.min() * 1.01))
    image = ax.imshow(np.ma.masked_invalid(grid), origin='lower', aspect='auto', norm=norm,
                      cmap='viridis_r' if measure != 'return' else 'viridis')
    fig.colorbar(image, ax=ax, label=LABELS[measure])
    for j in range(len(ys)):
        for i in range(len(xs)):
            if math.isfinite(grid[j, i]):
                text = f'{grid[j, i]:.3g}'
                if math.isfinite(half[j, i]):
                    text += f'\n± {half[j, i]:.3g}'
                ax.text(i, j, text, ha='center', va='center', fontsize=7, color='white',
                        bbox={'facecolor': 'black', 'alpha': 0.35, 'lw': 0, 'pad': 1})
            mark = labels.get((j, i), set())
            if len(mark) == 1 and None not in mark:
                ax.text(i - 0.45, j + 0.45, f'paper row {next(iter(mark))}', ha='left',
                        va='top', fontsize=6, color='red', fontweight='bold')
    ax.set_xticks(range(len(xs)), xs, fontsize=8)
    ax.set_yticks(range(len(ys)), ys, fontsize=8)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f'{LABELS[measure]}: mean ± 95 % CI half-width', fontsize=9)
    fig.tight_layout()
    path = out / f'heatmap_{measure}_{_slug(x)}_{_slug(y)}.png'
    fig.savefig(path, dpi=110, metadata={'Software': None})
    return path


def _judged(rows: list) -> bool:
    """Whether a judge overruled in some done trial of the sweep."""
    return any(r['status'] == 'done' and r['interjections'] > 0 for r in rows)


def _slug(key: str) -> str:
    return key.replace('.', '-')


def pareto_figure(axes: list, rows: list, out: Path) -> tuple:
    """Mean fast collisions against mean return per point, the Pareto front drawn; (path,
    front point ids)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fast = point_stats(axes, rows, 'fast_collisions')
    ret = point_stats(axes, rows, 'return')
    pairs = [(f[2].mean, r[2].mean) for f, r in zip(fast, ret)]
    front = pareto_front(pairs)
    fig = Figure(figsize=(6.4, 4.4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.errorbar([p[0] for p in pairs], [p[1] for p in pairs],
                xerr=[np.nan_to_num(f[2].half_width) for f in fast],
                yerr=[np.nan_to_num(r[2].half_width) for r in ret],
                fmt='o', color='0.6', ms=4, lw=0.6, label='point (mean ± 95 % CI)')
    ax.plot([pairs[i][0] for i in front], [pairs[i][1] for i in front], 'o-', color='C3',
            label='Pareto front')
    for i in front:
        ax.annotate(fast[i][0], pairs[i], fontsize=7, xytext=(3, 3), textcoords='offset points')
    ax.set_xlabel('fast collisions per trial (mean)')
    ax.set_ylabel('return per episode (mean)')
    ax.set_title('safety against performance', fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = out / 'pareto.png'
    fig.savefig(path, dpi=110, metadata={'Software': None})
    return path, [fast[i][0] for i in front]


def _markdown(root: Path, data: dict, axes: list, rows: list, figures: list, front: list,
              marks: dict) -> str:
    spec = data['spec']
    counts = {s: sum(r['status'] == s for r in rows) for s in ('done', 'failed', 'missing')}
    lines = [f'# Sweep {spec["name"]}', '',
             f'{spec["preset"]} on {spec["world"] or DEFAULT_WORLD}, {spec["episodes"]} episodes, '
             f'step cap {spec["max_steps"] or "env default"}, {spec["seeds"]} seeds from '
             f'{spec["seed"]}; {len(data["points"])} points, {len(rows)} trials: '
             f'{counts["done"]} done, {counts["failed"]} failed, {counts["missing"]} missing.',
             '', '## Axes', '']
    if spec.get('points'):
        lines += ['Listed points (· in the table below: the base\'s value):', '']
        lines += [f'- {entry["point"]}: {entry["values"]}' for entry in data['points']]
    else:
        lines += [f'- `{key}`: {value}' for key, value in spec['axes'].items()]
    if spec.get('sampling'):
        lines.append(f'- sampling: {spec["sampling"]}')
    shown = ('return', 'fast_collisions', 'collisions', 'interjections', 'actions',
             'convergence')
    stats = {m: point_stats(axes, rows, m) for m in shown}
    lines += ['', '## Points (mean ± 95 % CI over seeds)', '',
              '| point | ' + ' | '.join(axes) + ' | n | ' +
              ' | '.join(LABELS[m] for m in shown) + ' |',
              '|' + '---|' * (len(axes) + 2 + len(shown))]
    for i, (point, values, ci) in enumerate(stats['return']):
        mark = ' *' if point in front else ''
        lines.append(f'| {point}{mark} | ' + ' | '.join(_label(values[a]) for a in axes) +
                     f' | {ci.n} | ' + ' | '.join(stats[m][i][2].format(2 if m in (
                         'fast_collisions',) else 1) for m in shown) + ' |')
    lines += ['', f'\\* on the Pareto front of fast collisions against return: '
                  f'{", ".join(front) or "none"}.', '', '## Figures', '']
    lines += [f'![{p.stem}]({p.name})' for p in figures]
    failed = [r for r in rows if r['status'] == 'failed']
    if failed:
        lines += ['', '## Failed trials', '']
        lines += [f'- {r["point"]} trial {r["trial"]} (seed {r["seed"]}): '
                  f'{r["error"].splitlines()[-1]}' for r in failed]
    lines += ['', f'Table: `{TABLE_CSV}`, `{TABLE_PARQUET}` (one row per trial).', '']
    if marks:
        lines += _paper_rows_markdown(marks, axes, rows)
    from aj_analysis.ablation import ablation_markdown, ablation_rows, is_ablation
    if is_ablation(data) and counts['done']:
        lines += [ablation_markdown(ablation_rows(root))]
    return '\n'.join(lines)


def _rank(stats: list, point: str, reverse: bool = False) -> str:
    """`point`'s place among the points by mean (1: lowest; `reverse`: highest), 'k of N'."""
    means = sorted((ci.mean for _, _, ci in stats if math.isfinite(ci.mean)), reverse=reverse)
    mine = next(ci.mean for p, _, ci in stats if p == point)
    if not math.isfinite(mine):
        return 'n/a'
    return f'{means.index(mine) + 1} of {len(means)}'


def _paper_rows_markdown(marks: dict, axes: list, rows: list) -> list:
    """The section on the paper's Table 3 rows among the points: ours beside the paper's, and
    where each row's point ranks among all points."""
    from aj_analysis.paper import TABLE3
    keys = ('collisions', 'fast_collisions', 'return', 'interjections')
    stats = {m: point_stats(axes, rows, m) for m in keys + ('interjections_per_action',)}
    lines = ['', "## The paper's Table 3 rows among these points", '',
             'Ours (mean ± 95 % CI over seeds) beside the paper\'s (three trials, its map); '
             'rank: the point\'s place among all points (1: fewest fast collisions; 1: most '
             'interjections).', '',
             '| paper row | j0, phi, rho | point | collisions | fast | return | interjections '
             '| per action | paper: collisions, fast, return, interjections | rank by fast '
             '| rank by interjections |', '|' + '---|' * 11]
    for point, number in sorted(marks.items(), key=lambda item: item[1]):
        row = TABLE3[number]
        ours = {m: next(ci for p, _, ci in stats[m] if p == point) for m in stats}
        paper = ', '.join(f'{row.values[m]:g}' for m in keys)
        lines.append(
            f'| {number} | {row.j0:g}, {row.phi:g}, {row.rho:g} | {point} | '
            + ' | '.join(ours[m].format(2 if m == 'fast_collisions' else 1) for m in keys)
            + f' | {ours["interjections_per_action"].format(4)} | {paper} | '
            f'{_rank(stats["fast_collisions"], point)} | '
            f'{_rank(stats["interjections"], point, reverse=True)} |')
    return lines


def write_sweep_report(sweep_dir, out=None) -> list:
    """Write the table, figures and SWEEP.md of a sweep folder (into `out` if given);
    the paths written. Heatmaps: the spec's, else every pair of axes (none for a tune, whose
    settings are compared in its TUNE.md)."""
    root = Path(sweep_dir)
    out = Path(out) if out else root
    out.mkdir(parents=True, exist_ok=True)
    data = json.loads((root / 'sweep.json').read_text())
    axes, rows = sweep_rows(root)
    written = [out / TABLE_CSV, out / TABLE_PARQUET]
    written[0].write_text(table_csv(rows))
    write_parquet(rows, written[1])
    figures, marks = [], paper_rows(root, data)
    if any(r['status'] == 'done' for r in rows):
        pairs = [tuple(h) for h in data.get('heatmaps') or []]
        if not pairs and 'tune' not in data['spec'] and 'points' not in data['spec']:
            # a tune's many axes, or listed points: their table instead
            measures = HEATMAP_MEASURES + (JUDGE_HEATMAP_MEASURES if _judged(rows) else ())
            pairs = [(x, y, m) for i, x in enumerate(axes) for y in axes[i + 1:]
                     for m in measures]
        figures = [heatmap(rows, x, y, m, out, marks) for x, y, m in pairs]
        path, front = pareto_figure(axes, rows, out)
        figures.append(path)
    else:
        front = []
    written += figures
    report = out / 'SWEEP.md'
    report.write_text(_markdown(root, data, axes, rows, figures, front, marks))
    written.append(report)
    return written
