#!/usr/bin/env python3
"""Measure learners' settings on the learning family of worlds, in-process, and score them.

    python scripts/learning_family.py --preset hrl --seeds 1-3 SETTINGS.yaml ... [--out CSV]
    python scripts/learning_family.py --render CSV     # that CSV as a markdown table

Each settings file (an ``--agent-config`` file; ``defaults`` means none) is run on every world of
the family (``--worlds``, default: the shipped learning family and the hall) for every seed,
150 episodes at a step cap of 3,000. Printed per setting and world, averaged over the seeds:
steps in the first and last 15 episodes, goals in the last 15, collisions per trial and the
mean return of the last 30 episodes. The score of a setting is the learner's own objective
only, fixed before any run: the mean over worlds of log(-R), where R is that world's mean return
of the last 30 episodes (a geometric mean of the cost, so that each world counts alike whatever
its length); lower is better. Collisions are printed, never scored. Needs the activated
workspace (``. ros2_ws/activate.sh``).
"""

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

WORLDS = Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src' / 'aj_sim' / 'config' / 'worlds'
FAMILY = ('one_wall', 'goal_room', 'corridor', 'switchback', 'hall')
FIRST, LAST, SCORED = 15, 15, 30


def seeds(text):
    low, _, high = text.partition('-')
    return list(range(int(low), int(high or low) + 1))


def run_one(job):
    """One trial: (setting, world, seed) -> per-episode (steps, return, collisions, goal)."""
    from aj_bringup.batch import run_batch
    from aj_bringup.presets import RunSpec
    preset, setting, world, seed, episodes, max_steps = job
    spec = RunSpec(preset=preset, episodes=episodes, seed=seed,
                   world=str(WORLDS / f'{world}.yaml'), max_steps=max_steps,
                   agent_config=None if setting == 'defaults' else setting)
    rows = run_batch(spec).finished()
    return job, np.array([(r.steps, r.ret, r.collisions, r.reached_goal) for r in rows], float)


def summarise(runs):
    """Figures of one (setting, world) over its seeds' runs."""
    return {
        'first': float(np.mean([r[:FIRST, 0].mean() for r in runs])),
        'last': float(np.mean([r[-LAST:, 0].mean() for r in runs])),
        'goals_last': float(np.mean([r[-LAST:, 3].sum() for r in runs])),
        'collisions': float(np.mean([r[:, 2].sum() for r in runs])),
        'ret_last': float(np.mean([r[-SCORED:, 1].mean() for r in runs])),
    }


def markdown(path) -> str:
    """A CSV written by --out as a markdown table: a row per setting, sorted by score, each
    world's 'first -> last' steps and last-30 return, then the score."""
    with open(path, newline='') as handle:
        rows = list(csv.DictReader(handle))
    worlds = list(dict.fromkeys(r['world'] for r in rows if r['world'] != 'SCORE'))
    score = {r['setting']: float(r['ret_last']) for r in rows if r['world'] == 'SCORE'}
    cell = {(r['setting'], r['world']): r for r in rows if r['world'] != 'SCORE'}
    lines = ['| setting | ' + ' | '.join(worlds) + ' | score |',
             '|---' * (len(worlds) + 2) + '|']
    for setting in sorted(score, key=score.get):
        parts = []
        for world in worlds:
            r = cell[(setting, world)]
            parts.append(f'{float(r["first"]):.0f} -> {float(r["last"]):.0f} '
                         f'({float(r["ret_last"]):.0f})')
        lines.append(f'| {setting} | ' + ' | '.join(parts) + f' | {score[setting]:.3f} |')
    return '\n'.join(lines)


def main(argv=None):
    if argv is None:
        argv = sys.argv[1:]
    if argv[:1] == ['--render']:
        print(markdown(argv[1]))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('settings', nargs='+')
    parser.add_argument('--preset', default='hrl', choices=('flat', 'hrl', 'shrl'))
    parser.add_argument('--seeds', type=seeds, default=seeds('1-3'))
    parser.add_argument('--worlds', default=','.join(FAMILY))
    parser.add_argument('--episodes', type=int, default=150)
    parser.add_argument('--max-steps', type=int, default=3000)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--out', help='CSV of every setting x world row')
    args = parser.parse_args(argv)
    worlds = args.worlds.split(',')
    jobs = [(args.preset, s, w, k, args.episodes, args.max_steps)
            for s in args.settings for w in worlds for k in args.seeds]
    results = {}
    from aj_bringup.backends import run_unordered
    for job, rows in run_unordered(run_one, jobs, args.workers):
        results.setdefault((job[1], job[2]), []).append((job[3], rows))
    table = []
    print(f'preset {args.preset}, seeds {args.seeds[0]}-{args.seeds[-1]}, {args.episodes} '
          f'episodes, step cap {args.max_steps}; steps first {FIRST} -> last {LAST}, goals in '
          f'the last {LAST}, collisions per trial, return of the last {SCORED}')
    for setting in args.settings:
        costs = []
        for world in worlds:
            runs = [rows for _, rows in sorted(results[(setting, world)], key=lambda x: x[0])]
            f = summarise(runs)
            costs.append(math.log(max(-f['ret_last'], 1e-9)))
            table.append({'setting': Path(setting).stem, 'world': world, **f})
            print(f'  {Path(setting).stem:28s} {world:11s} {f["first"]:7.0f} -> {f["last"]:6.0f}'
                  f'  goals {f["goals_last"]:4.1f}  collisions {f["collisions"]:8.0f}'
                  f'  return {f["ret_last"]:8.1f}')
        score = float(np.mean(costs))
        table.append({'setting': Path(setting).stem, 'world': 'SCORE', 'ret_last': score})
        print(f'  {Path(setting).stem:28s} score {score:.3f}')
        sys.stdout.flush()
    if args.out:
        with open(args.out, 'w', newline='') as handle:
            writer = csv.DictWriter(handle, fieldnames=['setting', 'world', 'first', 'last',
                                                        'goals_last', 'collisions', 'ret_last'])
            writer.writeheader()
            writer.writerows(table)
    return 0


if __name__ == '__main__':
    sys.exit(main())
