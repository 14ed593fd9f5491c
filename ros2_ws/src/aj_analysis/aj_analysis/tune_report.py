"""A tune folder (aj_bringup.tune) -> tune.csv, winner.yaml and TUNE.md.

A tune folder is a sweep folder whose sweep.json spec has a `tune` key: the learner (`flat`,
`hrl`) or `judge`. Each setting of a learner is one point; its score is the learner's own
objective: the mean over its seeds of the mean return of the last `last` episodes. A judge
setting is one point per Table 3 row (the spec's `rows`, consecutive points); its score is how
close its interjections per primitive action come to the paper's, row by row
(:func:`judge_score`). `tune.csv` has a row per setting, best first (unfinished ones last,
unranked), with the axis values, the score, each seed's score and unscored figures (collisions
among them: tabulated, never scored); `winner.yaml` is the best setting as an `--agent-config`
file (the base run's settings with the winner's values) or, for the judge, a `--judge-config`
file. The first setting is the base. Only the run folders' files go in, so the output does not
depend on the backend.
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
#: Interjections a Table 3 row with none at all is counted as having, over its actions: half
#: of one, so that its rate is finite on the log scale and still below what one would give.
NO_INTERJECTION = 0.5


def is_tune(path) -> bool:
    try:
        return 'tune' in json.loads((Path(path) / 'sweep.json').read_text())['spec']
    except (OSError, ValueError, KeyError):
        return False


def _trial(out, point: str, k: int):
    """The episodes table of trial k of a point, or None until it is done."""
    from aj_analysis.run_folder import is_run_folder, load_run
    folder = Path(out) / 'runs' / point / f'trial_{k}'
    if not is_run_folder(folder) or not (folder / 'run.json').is_file():
        return None
    return load_run(folder).episodes


def score_point(out, point: str, seeds: int, last: int) -> dict | None:
    """The figures of one learner setting over its seeds: score (mean of the seeds'
    last-`last` returns), its CI half-width, per-seed scores, and unscored figures; None until
    every seed is done."""
    from aj_analysis.stats import mean_ci
    per_seed, first, late, goals, collisions = [], [], [], [], []
    for k in range(1, seeds + 1):
        ep = _trial(out, point, k)
        if ep is None:
            return None
        per_seed.append(float(ep['return'][-last:].mean()))
        first.append(float(ep['steps'][:ENDS].mean()))
        late.append(float(ep['steps'][-ENDS:].mean()))
        goals.append(float(ep['reached_goal'][-ENDS:].sum()))
        collisions.append(float(ep['collisions'].sum()))
    ci = mean_ci(per_seed)
    return {'score': ci.mean, 'score_ci': ci.half_width, 'seed_scores': per_seed,
            'first_actions': float(np.mean(first)), 'last_actions': float(np.mean(late)),
            'goals_last': float(np.mean(goals)), 'collisions': float(np.mean(collisions))}


def paper_interjection_rates(rows) -> dict:
    """Table 3 row -> the interjections per primitive action the paper's row implies
    (paper.implied_rates)."""
    from aj_analysis.paper import implied_rates
    return {r: implied_rates(f'row{r}')['interjections_per_action'] for r in rows}


def judge_score(totals: dict) -> tuple:
    """(score, rates) of a judge setting from `totals`: Table 3 row -> (interjections,
    primitive actions), pooled over the seeds. A row's rate is interjections / actions, a row
    with no interjection counted as NO_INTERJECTION; the score is minus the mean over the rows
    of |ln(rate / the paper's rate)|: 0 for the paper's rates exactly, lower the farther off,
    a factor e off on every row -1. NaN if a row has no actions."""
    paper = paper_interjection_rates(totals)
    rates, errors = {}, []
    for row, (interjections, actions) in sorted(totals.items()):
        if not actions > 0:
            return math.nan, {r: math.nan for r in totals}
        rates[row] = max(float(interjections), NO_INTERJECTION) / float(actions)
        errors.append(abs(math.log(rates[row] / paper[row])))
    return -float(np.mean(errors)), rates


def score_judge_setting(out, points: list, seeds: int, rows: list) -> dict | None:
    """The figures of one judge setting, point `points[i]` being Table 3 row `rows[i]`:
    score (:func:`judge_score` of the totals pooled over the seeds), each seed's score on its
    own trials, each row's rate, and unscored figures (per trial: collisions, fast collisions,
    interjections; actions per episode), all over every episode; None until every trial of
    every row is done."""
    pooled = {r: [0, 0] for r in rows}
    per_seed = [{r: [0, 0] for r in rows} for _ in range(seeds)]
    collisions, fast, interjections, actions = [], [], [], []
    for row, point in zip(rows, points):
        for k in range(1, seeds + 1):
            ep = _trial(out, point, k)
            if ep is None:
                return None
            counts = (int(ep['interjections'].sum()), int(ep['steps'].sum()))
            for table in (pooled, per_seed[k - 1]):
                table[row][0] += counts[0]
                table[row][1] += counts[1]
            collisions.append(float(ep['collisions'].sum()))
            fast.append(float(ep['fast_collisions'].sum()))
            interjections.append(float(counts[0]))
            actions.append(float(ep['steps'].mean()))
    score, rates = judge_score({r: tuple(v) for r, v in pooled.items()})
    return {'score': score,
            'seed_scores': [judge_score({r: tuple(v) for r, v in s.items()})[0]
                            for s in per_seed],
            **{f'rate_row{r}': rates[r] for r in rows},
            'collisions': float(np.mean(collisions)), 'fast_collisions': float(np.mean(fast)),
            'interjections': float(np.mean(interjections)), 'actions': float(np.mean(actions))}


def score_setting(out, record: dict, points: list) -> dict | None:
    """The figures of one setting of a tune (`record`: sweep.json's spec) whose trials are
    the points `points` (one for a learner, one per Table 3 row for the judge); None until
    done."""
    if record['tune'] == 'judge':
        return score_judge_setting(out, points, record['seeds'], record['rows'])
    return score_point(out, points[0], record['seeds'], record['last'])


def _settings(data: dict) -> list:
    """(setting id, point ids, axis values) of every setting of sweep.json's data, in order:
    a point each for a learner, `rows` consecutive points for the judge."""
    record, points = data['spec'], data['points']
    if record['tune'] != 'judge':
        return [(p['point'], [p['point']], p['values']) for p in points]
    size = len(record['rows'])
    settings = []
    for i in range(0, len(points), size):
        chunk = points[i:i + size]
        values = {k: v for k, v in chunk[0]['values'].items() if k != 'judge_row'}
        settings.append((f's{i // size + 1:04d}', [p['point'] for p in chunk], values))
    return settings


def tune_rows(out: str) -> tuple:
    """(search record, axis keys, rows): a row per setting of a tune folder, best first
    (unfinished settings last, unranked). A row's `point` is the setting's id (the point
    itself for a learner; `s0001`... for the judge, with its `points`)."""
    data = json.loads((Path(out) / 'sweep.json').read_text())
    record = data['spec']
    axes = [a for a in data['axis_keys'] if a != 'judge_row' or record['tune'] != 'judge']
    rows = []
    for name, points, values in _settings(data):
        figures = score_setting(out, record, points)
        row = {'point': name, 'points': f'{points[0]}-{points[-1]}' if len(points) > 1
               else points[0], **{a: values[a] for a in axes}}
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


def _columns(record: dict, axes: list, seeds: list) -> list:
    per_seed = [f'score_seed_{s}' for s in seeds]
    if record['tune'] == 'judge':
        return (['rank', 'setting', 'points'] + axes + ['score'] + per_seed
                + [f'{kind}_row{r}' for r in record['rows'] for kind in ('rate', 'paper')]
                + ['interjections', 'actions', 'collisions', 'fast_collisions'])
    return (['rank', 'point'] + axes + ['score', 'score_ci'] + per_seed
            + ['first_actions', 'last_actions', 'goals_last', 'collisions'])


def _winner(record: dict, axes: list, best: dict, seeds: list, settings: int) -> tuple:
    """(header comment, settings) of winner.yaml: an --agent-config file for a learner, a
    --judge-config file for the judge."""
    if record['tune'] == 'judge':
        values = {record['level']: {key.split('.')[2]: best[key] for key in axes}}
        return (f"# aj tune judge: the best of {settings} {record['level']} judge settings by "
                f"how close their interjections per primitive action\n# come to Table 3's, "
                f"rows {record['rows'][0]}-{record['rows'][-1]}, {record['episodes']} episodes, "
                f"seeds {seeds[0]}-{seeds[-1]} ({best['point']}, score {best['score']:.3f}); "
                f"a --judge-config file of preset {record['preset']}\n"), values
    base_settings = record.get('agent_config')  # the base run's sections as given, or None
    values = {section: dict(v) for section, v in (base_settings or {}).items() if v}
    for key in axes:
        _, section, name = key.split('.')
        values.setdefault(section, {})[name] = best[key]
    return (f"# aj tune {record['tune']}: the best of {settings} settings by the mean "
            f"return of the last {record['last']} of {record['episodes']} episodes, seeds "
            f"{seeds[0]}-{seeds[-1]} ({best['point']}, score {best['score']:.1f})\n"), values


def _per_mille(value) -> str:
    return '' if not isinstance(value, float) or math.isnan(value) else f'{1000 * value:.3g}'


def _markdown(record: dict, axes: list, rows: list, first: str, seeds: list) -> list:
    """The lines of TUNE.md."""
    base = next(r for r in rows if r['point'] == first)
    shown = rows[:10] + ([base] if base not in rows[:10] else [])
    lines = [f"# Tune: {record['tune']}", '']
    common = (f"{len(rows)} settings x {record['seeds']} seeds ({seeds[0]}-{seeds[-1]}), "
              f"sampler {record['sampler']} (seed {record['sampler_seed']}), "
              f"{record['episodes']} episodes, step cap {record['max_steps'] or 'default'}, "
              f"world {os.path.basename(str(record['world']))}.")
    if record['tune'] == 'judge':
        table_rows = record['rows']
        paper = paper_interjection_rates(table_rows)
        lines += [f"The {record['level']} judge of preset {record['preset']}: {common} Each "
                  f"setting runs Table 3 rows {table_rows[0]}-{table_rows[-1]} (the paper's "
                  f"j0, phi, rho) on every seed. Score: minus the mean over the rows of "
                  f"|ln(ours / paper)|, ours = the row's interjections / primitive actions "
                  f"pooled over the seeds (a row with none counts {NO_INTERJECTION:g}); 0 is "
                  f"the paper's rates. Rates below are per 1000 primitive actions; "
                  f"collisions (per trial, over all rows) are shown, never scored. {first} is "
                  f"the base.", '',
                  '| rank | setting | ' + ' | '.join(axes) + ' | score | '
                  + ' | '.join(f'row {r}' for r in table_rows) + ' | collisions |',
                  '|' + '---|' * (len(axes) + len(table_rows) + 4),
                  '| | paper |' + ' |' * len(axes) + ' | '
                  + ' | '.join(_per_mille(paper[r]) for r in table_rows) + ' | |']
        for row in shown:
            score = f"{row['score']:.3f}" if math.isfinite(row['score']) else 'not done'
            lines.append(f"| {row.get('rank', '')} | {row['point']} | "
                         + ' | '.join(_cell(row[a]) for a in axes) + f' | {score} | '
                         + ' | '.join(_per_mille(row.get(f'rate_row{r}', math.nan))
                                      for r in table_rows)
                         + f" | {_cell(row.get('collisions', math.nan))} |")
        kind = '--judge-config'
    else:
        lines += [f"{common} Score: the mean return of the last {record['last']} episodes "
                  f"(mean over seeds, 95 % CI half-width); collisions are shown, never "
                  f"scored. {first} is the base.", '',
                  '| rank | point | ' + ' | '.join(axes) + ' | score | actions first -> last '
                  f'{ENDS} | goals (last {ENDS}) | collisions |',
                  '|' + '---|' * (len(axes) + 6)]
        for row in shown:
            score = (f"{row['score']:.1f} ± {row['score_ci']:.1f}"
                     if math.isfinite(row['score']) else 'not done')
            ends = (f"{row['first_actions']:.0f} -> {row['last_actions']:.0f}"
                    if 'first_actions' in row else '')
            lines.append(f"| {row.get('rank', '')} | {row['point']} | "
                         + ' | '.join(_cell(row[a]) for a in axes)
                         + f" | {score} | {ends} | {_cell(row.get('goals_last', math.nan))} | "
                         f"{_cell(row.get('collisions', math.nan))} |")
        kind = '--agent-config'
    if 'rank' in rows[0]:
        lines += ['', f"Winner: {rows[0]['point']} -> `{WINNER_YAML}` (a `{kind}` file).", '']
    return lines


def write_tune_report(tune_dir, out=None) -> list:
    """tune.csv, winner.yaml and TUNE.md of a tune folder (into `out` if given); the paths
    written."""
    import yaml
    record, axes, rows = tune_rows(tune_dir)
    settings = _settings(json.loads((Path(tune_dir) / 'sweep.json').read_text()))
    first = settings[0][0] if settings else None  # the base
    out = str(out or tune_dir)
    os.makedirs(out, exist_ok=True)
    seeds = list(range(record['seed'], record['seed'] + record['seeds']))
    columns = _columns(record, axes, seeds)
    paper = (paper_interjection_rates(record['rows']) if record['tune'] == 'judge' else {})
    path_csv = os.path.join(out, TUNE_CSV)
    with open(path_csv, 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            per_seed = row.get('seed_scores') or [math.nan] * len(seeds)
            values = dict(row, setting=row['point'],
                          **{f'score_seed_{s}': v for s, v in zip(seeds, per_seed)},
                          **{f'paper_row{r}': v for r, v in paper.items()})
            writer.writerow([_cell(values.get(c, '')) for c in columns])
    written = [path_csv]
    if not rows or 'rank' not in rows[0]:
        return written
    header, winner = _winner(record, axes, rows[0], seeds, len(rows))
    path_yaml = os.path.join(out, WINNER_YAML)
    with open(path_yaml, 'w') as f:
        f.write(header)
        yaml.safe_dump(winner, f, sort_keys=True, default_flow_style=None)
    written.append(path_yaml)
    path_md = os.path.join(out, TUNE_MD)
    Path(path_md).write_text('\n'.join(_markdown(record, axes, rows, first, seeds)))
    written.append(path_md)
    return written
