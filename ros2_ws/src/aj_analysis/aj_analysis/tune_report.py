"""A tune folder (aj_bringup.tune) -> tune.csv, winner.yaml and TUNE.md.

A tune folder is a sweep folder whose sweep.json spec has a `tune` key. Each point is a setting;
its score is the learner's own objective: the mean over its seeds of the mean return of the last
`last` episodes. `tune.csv` has a row per setting, best first (unfinished ones last, unranked),
with the axis values, the score and its 95 % CI half-width, each seed's score and unscored
figures (actions at both ends, goals, collisions); `winner.yaml` is the best setting as an
`--agent-config` file (the base run's settings with the winner's values). The first point is the
base. Only the run folders' files go in, so the output does not depend on the backend.
"""

import csv
import json
import math
import os
from pathlib import Path

import numpy as np

TUNE_CSV = 'tune.csv'
WINNER_YAML = 'winner.yaml'
TUNE_MD = 'TUNE.md'
#: Episodes at each end of a run whose mean actions the table shows (not scored).
ENDS = 15


def is_tune(path) -> bool:
    try:
        return 'tune' in json.loads((Path(path) / 'sweep.json').read_text())['spec']
    except (OSError, ValueError, KeyError):
        return False


def score_point(out, point: str, seeds: int, last: int) -> dict | None:
    """The figures of one setting over its seeds: score (mean of the seeds' last-`last`
    returns), its CI half-width, per-seed scores, and unscored figures; None until every seed
    is done."""
    from aj_analysis.run_folder import is_run_folder, load_run
    from aj_analysis.stats import mean_ci
    per_seed, first, late, goals, collisions = [], [], [], [], []
    for k in range(1, seeds + 1):
        folder = Path(out) / 'runs' / point / f'trial_{k}'
        if not is_run_folder(folder) or not (folder / 'run.json').is_file():
            return None
        ep = load_run(folder).episodes
        per_seed.append(float(ep['return'][-last:].mean()))
        first.append(float(ep['steps'][:ENDS].mean()))
        late.append(float(ep['steps'][-ENDS:].mean()))
        goals.append(float(ep['reached_goal'][-ENDS:].sum()))
        collisions.append(float(ep['collisions'].sum()))
    ci = mean_ci(per_seed)
    return {'score': ci.mean, 'score_ci': ci.half_width, 'seed_scores': per_seed,
            'first_actions': float(np.mean(first)), 'last_actions': float(np.mean(late)),
            'goals_last': float(np.mean(goals)), 'collisions': float(np.mean(collisions))}


def tune_rows(out: str) -> tuple:
    """(search record, axis keys, rows): a row per setting of a tune folder, best first
    (unfinished settings last, unranked)."""
    data = json.loads((Path(out) / 'sweep.json').read_text())
    record, axes = data['spec'], data['axis_keys']
    rows = []
    for entry in data['points']:
        figures = score_point(out, entry['point'], record['seeds'], record['last'])
        row = {'point': entry['point'], **{a: entry['values'][a] for a in axes}}
        row.update(figures or {'score': math.nan})
        rows.append(row)
    ranked = sorted((r for r in rows if math.isfinite(r['score'])), key=lambda r: -r['score'])
    for rank, row in enumerate(ranked, 1):
        row['rank'] = rank
    rest = [r for r in rows if not math.isfinite(r['score'])]
    return record, axes, ranked + rest


def _cell(value) -> str:
    if isinstance(value, float):
        return '' if math.isnan(value) else f'{value:.6g}'
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return str(value)


def write_tune_report(tune_dir, out=None) -> list:
    """tune.csv, winner.yaml and TUNE.md of a tune folder (into `out` if given); the paths
    written."""
    import yaml
    record, axes, rows = tune_rows(tune_dir)
    first = json.loads((Path(tune_dir) / 'sweep.json').read_text())['points'][0]['point']
    out = str(out or tune_dir)
    os.makedirs(out, exist_ok=True)
    seeds = list(range(record['seed'], record['seed'] + record['seeds']))
    columns = (['rank', 'point'] + axes + ['score', 'score_ci']
               + [f'score_seed_{s}' for s in seeds]
               + ['first_actions', 'last_actions', 'goals_last', 'collisions'])
    path_csv = os.path.join(out, TUNE_CSV)
    with open(path_csv, 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            per_seed = row.get('seed_scores') or [math.nan] * len(seeds)
            values = dict(row, **{f'score_seed_{s}': v for s, v in zip(seeds, per_seed)})
            writer.writerow([_cell(values.get(c, '')) for c in columns])
    written = [path_csv]
    if not rows or 'rank' not in rows[0]:
        return written
    best = rows[0]
    base_settings = record.get('agent_config')  # the base run's sections as given, or None
    settings = {section: dict(values) for section, values in (base_settings or {}).items()
                if values}
    for key in axes:
        _, section, name = key.split('.')
        settings.setdefault(section, {})[name] = best[key]
    path_yaml = os.path.join(out, WINNER_YAML)
    with open(path_yaml, 'w') as f:
        f.write(f"# aj tune {record['tune']}: the best of {len(rows)} settings by the mean "
                f"return of the last {record['last']} of {record['episodes']} episodes, seeds "
                f"{seeds[0]}-{seeds[-1]} ({best['point']}, score {best['score']:.1f})\n")
        yaml.safe_dump(settings, f, sort_keys=True, default_flow_style=None)
    written.append(path_yaml)
    base = next(r for r in rows if r['point'] == first)
    lines = [f"# Tune: {record['tune']}", '',
             f"{len(rows)} settings x {record['seeds']} seeds ({seeds[0]}-{seeds[-1]}), "
             f"sampler {record['sampler']} (seed {record['sampler_seed']}), "
             f"{record['episodes']} episodes, step cap {record['max_steps'] or 'default'}, "
             f"world {os.path.basename(str(record['world']))}. Score: the mean return of the "
             f"last {record['last']} episodes (mean over seeds, 95 % CI half-width); "
             f"collisions are shown, never scored. {first} is the base.", '',
             '| rank | point | ' + ' | '.join(axes) + ' | score | actions first -> last '
             f'{ENDS} | goals (last {ENDS}) | collisions |',
             '|' + '---|' * (len(axes) + 6)]
    shown = rows[:10] + ([base] if base not in rows[:10] else [])
    for row in shown:
        score = (f"{row['score']:.1f} ± {row['score_ci']:.1f}"
                 if math.isfinite(row['score']) else 'not done')
        ends = (f"{row['first_actions']:.0f} -> {row['last_actions']:.0f}"
                if 'first_actions' in row else '')
        lines.append(f"| {row.get('rank', '')} | {row['point']} | "
                     + ' | '.join(_cell(row[a]) for a in axes)
                     + f" | {score} | {ends} | {_cell(row.get('goals_last', math.nan))} | "
                     f"{_cell(row.get('collisions', math.nan))} |")
    lines += ['', f"Winner: {best['point']} -> `{WINNER_YAML}` (an `--agent-config` file).", '']
    path_md = os.path.join(out, TUNE_MD)
    Path(path_md).write_text('\n'.join(lines))
    written.append(path_md)
    return written
