#!/usr/bin/env python3
"""Summarise a two-axis judge grid (an `aj sweep` folder of Table 3 extended) by its first axis.

    python scripts/grid_summary.py runs/grid_phi_rho [--baseline runs/heldout-all/table2/hrl]

Reads the folder's `sweep_table.csv` (one row per trial). Prints, per value of the grid's first
axis, the means over the other axis and the seeds of: interjections per action, collisions per
action (each the mean of the trials' rates), fast collisions, actions per episode and return;
then, over the grid's points, the Spearman rank correlation of interjections per action with
collisions per action and with fast collisions, and how many points have fewer fast collisions
than the baseline (an unjudged `hrl` experiment folder, its trials of the grid's seeds). Reads
only; the baseline needs the activated workspace (``. ros2_ws/activate.sh``).
"""

import argparse
import csv
import os
import sys
from collections import defaultdict
from statistics import mean

MEASURES = ('interjections_per_action', 'collisions_per_action', 'fast_collisions', 'actions',
            'return')


def ranks(values):
    """Ranks 1..n, ties given their mean rank."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    out = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            out[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return out


def spearman(x, y):
    """Spearman's rank correlation of two equally long sequences."""
    rx, ry = ranks(x), ranks(y)
    mx, my = sum(rx) / len(rx), sum(ry) / len(ry)
    cov = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    var = (sum((a - mx) ** 2 for a in rx) * sum((b - my) ** 2 for b in ry)) ** 0.5
    return cov / var if var else float('nan')


def baseline_fast(folder, seeds):
    """Mean fast collisions per trial of the baseline folder's trials with these seeds (read
    as `aj report` reads an experiment folder)."""
    from aj_analysis.measures import discover, summarise
    from aj_analysis.run_folder import load_run
    try:
        runs = [load_run(path) for paths in discover(folder).values() for path in paths]
    except ValueError as exc:
        sys.exit(f'error: {exc}')
    fast = [summarise(run)['fast_collisions'] for run in runs if run.meta.get('seed') in seeds]
    if not fast:
        sys.exit(f'error: {folder}: no trial with the seeds {sorted(seeds)}')
    return mean(fast)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('sweep')
    parser.add_argument('--baseline', help='an unjudged experiment folder (trial_*/)')
    args = parser.parse_args()
    path = os.path.join(args.sweep, 'sweep_table.csv')
    if not os.path.isfile(path):
        sys.exit(f'error: {path}: no such file (is {args.sweep} a sweep folder?)')
    with open(path) as f:
        rows = [row for row in csv.DictReader(f) if row['status'] == 'done']
    if not rows:
        sys.exit(f'error: {path}: no finished trial')
    axes = [key for key in rows[0] if key.startswith(('judge.', 'agent.'))]
    if len(axes) != 2:
        sys.exit(f'error: {path}: expected a grid of two axes, found {axes}')
    first = axes[0]
    points = defaultdict(list)
    for row in rows:
        points[row['point']].append(row)
    by_value = defaultdict(list)
    for trials in points.values():
        by_value[float(trials[0][first])].append(trials)
    print(f'{args.sweep}: {len(points)} points, {len(rows)} trials; by {first}')
    print(f"{first:>24} | " + ' | '.join(MEASURES))
    for value in sorted(by_value):
        trials = [t for point in by_value[value] for t in point]
        print(f'{value:>24g} | ' + ' | '.join(
            f'{mean([float(t[m]) for t in trials]):.4g}' for m in MEASURES))
    per_point = {name: {m: mean([float(t[m]) for t in trials]) for m in MEASURES}
                 for name, trials in points.items()}
    rate = [p['interjections_per_action'] for p in per_point.values()]
    print('Spearman, interjections per action against collisions per action: '
          f"{spearman(rate, [p['collisions_per_action'] for p in per_point.values()]):.2f}")
    print('Spearman, interjections per action against fast collisions: '
          f"{spearman(rate, [p['fast_collisions'] for p in per_point.values()]):.2f}")
    if args.baseline:
        seeds = {int(row['seed']) for row in rows}
        fast = baseline_fast(args.baseline, seeds)
        below = sum(p['fast_collisions'] < fast for p in per_point.values())
        print(f'baseline {args.baseline}: {fast:.1f} fast collisions a trial (seeds '
              f'{min(seeds)}-{max(seeds)}); points below it on the means: {below} of '
              f'{len(per_point)}')


if __name__ == '__main__':
    main()
