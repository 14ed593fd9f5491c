"""The paper's findings per choice of an ablation sweep: which open choices carry which finding.

An ablation is a sweep of listed points (aj_bringup.sweep, `points:`) that each carry a `name`
and a `preset`; the first point's name is the baseline (today's defaults), run under every
preset the findings compare (flat, hrl, shrl). For each name, flat RL against HRL and the judge
against HRL (aj_analysis.findings) are checked on that name's trials where it has them and the
baseline's for the presets it leaves out: a hierarchy choice set back is compared with the
default flat learner, a flat choice with the default hierarchy. The judge's finding needs hrl
and shrl of the same name (a name with only one of them has none). Only finished trials count.
"""

import json
from pathlib import Path

from aj_analysis.findings import findings
from aj_analysis.measures import setting_result
from aj_analysis.run_folder import load_run

PRESETS = ('flat', 'hrl', 'shrl')
NAMES = {'Flat RL collides far more than HRL': 'flat_vs_hrl',
         'The judge lowers total and fast collisions below HRL': 'judge_vs_hrl'}


def is_ablation(data: dict) -> bool:
    """Whether a sweep.json describes an ablation (module docstring)."""
    points = [entry['values'] for entry in data['points']]
    if not data['spec'].get('points') or not all('name' in p and 'preset' in p for p in points):
        return False
    base = points[0]['name']
    return {'flat', 'hrl'} <= {p['preset'] for p in points if p['name'] == base}


def _trials(root: Path, point: str, seeds: int) -> list:
    folders = [root / 'runs' / point / f'trial_{k}' for k in range(1, seeds + 1)]
    return [load_run(f) for f in folders if (f / 'run.json').is_file()]


def ablation_rows(sweep_dir) -> list:
    """One dict per name, in the spec's order: its presets, the two findings' verdicts and
    details, the collision factor flat / HRL, and the judge's change in collisions."""
    root = Path(sweep_dir)
    data = json.loads((root / 'sweep.json').read_text())
    seeds = data['spec']['seeds']
    runs = {}
    for entry in data['points']:
        values = entry['values']
        runs.setdefault(values['name'], {})[values['preset']] = _trials(
            root, entry['point'], seeds)
    base = data['points'][0]['values']['name']
    rows = []
    for name, own in runs.items():
        chosen = {p: own.get(p) or runs[base].get(p) for p in PRESETS}
        if ('hrl' in own) != ('shrl' in own):  # the judge is judged on one hierarchy only
            chosen['shrl'] = None
        results = {p: setting_result(p, trials) for p, trials in chosen.items() if trials}
        row = {'name': name, 'presets': [p for p in PRESETS if p in own]}
        for finding in findings(results):
            key = NAMES.get(finding.name)
            if key:
                row[key] = finding.verdict
                row[key + '_detail'] = finding.detail
        hrl = results['hrl'].stats['collisions'].mean if 'hrl' in results else None
        if 'flat' in results and hrl is not None:
            row['factor'] = results['flat'].stats['collisions'].mean / hrl if hrl else None
        if 'shrl' in results and hrl is not None:
            row['judge_change'] = results['shrl'].stats['collisions'].mean / hrl - 1 \
                if hrl else None
            actions = sum(float(r.episodes['steps'].sum()) for r in chosen['shrl'])
            row['interjections_per_action'] = float(
                results['shrl'].per_trial['interjections'].sum() / actions) if actions else None
        rows.append(row)
    return rows


def _number(value, fmt):
    return '–' if value is None else format(value, fmt)


def ablation_markdown(rows: list) -> str:
    """The findings-per-choice section of SWEEP.md."""
    lines = ['## Findings per choice', '',
             'Each choice against the first (the baseline): its own trials for the presets it '
             'ran, the baseline\'s for the others. Flat vs HRL: flat collisions / HRL '
             'collisions (the paper: 12.6x; needs >= 2x). Judge: SHRL collisions against HRL '
             '(the paper: -28 %).', '',
             '| choice | presets run | flat / HRL collisions | flat vs HRL | SHRL vs HRL '
             'collisions | judge vs HRL | SHRL interjections per action |',
             '|---|---|---|---|---|---|---|']
    for row in rows:
        lines.append(
            f'| {row["name"]} | {", ".join(row["presets"])} | '
            f'{_number(row.get("factor"), ".2f")}x | {row.get("flat_vs_hrl", "–")} | '
            f'{_number(row.get("judge_change"), "+.0%")} | {row.get("judge_vs_hrl", "–")} | '
            f'{_number(row.get("interjections_per_action"), ".4f")} |')
    lines += ['', 'Details:', '']
    for row in rows:
        for key in ('flat_vs_hrl', 'judge_vs_hrl'):
            if key + '_detail' in row:
                lines.append(f'- {row["name"]}, {key.replace("_", " ")}: {row[key + "_detail"]}')
    return '\n'.join(lines) + '\n'
