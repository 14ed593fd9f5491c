#!/usr/bin/env python3
"""The layout search of the calibrated world (docs/worlds.md states the rule): generate every
layout of the family, measure each with the random agent only, and print the table.

    python scripts/calibrated_world_search.py [--out DIR] [--workers 2] [--trials 10]
    python scripts/calibrated_world_search.py --render DIR/search.csv

Each layout is written to DIR/<name>.yaml and measured by `aj_bringup.world_stats.world_stats`
(seed 1, 150 episodes a trial, step cap 100,000) with the physics of DIR/physics.yaml (drag
0.198 1/s); rows go to DIR/search.csv as they finish, and a row already there is not measured
again. Needs the activated workspace (`. ros2_ws/activate.sh`).
"""

import argparse
import csv
import itertools
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
WORLDS = ROOT / 'ros2_ws' / 'src' / 'aj_sim' / 'config' / 'worlds'
SIZE, T, DOOR = 25.0, 0.1, 2.0           # interior [m], half a wall's thickness, door width
CORRIDOR_LOW = 11.0                        # the corridor's lower wall [m]
PHYSICS = {'drag': 0.198}
PAPER_ACTIONS, ACTIONS_BAND = 3278.0, 0.20
COLLISIONS_BAND = 0.15
MAX_STEPS, EPISODES, SEED = 100000, 150, 1
FIELDS = ('name', 'n', 'w', 'g', 'walls', 'actions', 'actions_hw', 'collisions',
          'collisions_hw', 'fast', 'capped', 'd')


def _r(v):
    return round(v, 2)


def _span(y, x0, x1, doors):
    """Horizontal wall at height y from x0 to x1 with gaps `doors` [(a, b), ...]; a piece no
    longer than a wall's thickness (between two doors beside a cross wall) is left to that wall."""
    out, x = [], x0
    for a, b in sorted(doors):
        if a > x + 2 * T + 1e-9:
            out.append([_r(x), _r(y - T), _r(a), _r(y + T)])
        x = max(x, b)
    if x < x1:
        out.append([_r(x), _r(y - T), _r(x1), _r(y + T)])
    return out


def layout(n: int, w: float, g: bool) -> dict:
    """The family's layout with n rooms a row, a corridor w m wide, a goal room or not: the
    world mapping (docs/worlds.md, "The family of designs")."""
    top = CORRIDOR_LOW + w
    cuts = [SIZE * k / n for k in range(1, n)]      # the walls between rooms of a row
    up_doors = [(cuts[0] - T - DOOR, cuts[0] - T)]  # the start room: its right corner
    up_doors += [(c + T, c + T + DOOR) for c in cuts]  # the others: their left corners
    low_doors = [(0.0, DOOR)]                          # the first: its left corner
    low_doors += [(c - T - DOOR, c - T) for c in cuts[1:]]  # the middle ones: right corners
    low_doors.append((SIZE - DOOR, SIZE))              # the last: against the right wall
    walls = _span(top, 0.0, SIZE, up_doors) + _span(CORRIDOR_LOW, 0.0, SIZE, low_doors)
    walls += [[_r(c - T), _r(top - T), _r(c + T), SIZE] for c in cuts]
    walls += [[_r(c - T), 0.0, _r(c + T), _r(CORRIDOR_LOW - T)] for c in cuts]
    if g:  # the goal room: top wall y = 6, left wall x = 19.5 with a door at the floor
        walls += [[19.4, 5.9, SIZE, 6.1], [19.4, DOOR, 19.6, 5.9]]
    name = f'n{n}_w{w:g}_g{int(g)}'
    return {'name': name,
            'description': f'{n} rooms a row, a {w:g} m corridor, '
                           f'{"a" if g else "no"} goal room (calibration family)',
            'size': [SIZE, SIZE], 'walls': walls, 'start': [2.0, 22.5],
            'goal': [22.5, 0.5, 24.5, 2.5],
            'recharge': {'position': [12.5, _r(CORRIDOR_LOW + w / 2)], 'radius': 1.0}}


def candidates():
    """(name, n, w, g, world mapping or None for the shipped building) in search order."""
    for n, w, g in itertools.product((2, 3), (3.0, 4.0, 5.0), (False, True)):
        d = layout(n, w, g)
        yield d['name'], n, w, g, d
    yield 'building', 3, 4.0, True, None


def distance(actions: float, collisions: float) -> float:
    """The rule's d: the larger relative error, each over its band."""
    from aj_analysis import paper
    return max(abs(actions / PAPER_ACTIONS - 1) / ACTIONS_BAND,
               abs(collisions / paper.RANDOM_COLLISIONS_PER_ACTION - 1) / COLLISIONS_BAND)


def measure(path: str, physics: str, trials: int, workers: int) -> dict:
    from aj_bringup.world_stats import world_stats
    s = world_stats(path, trials=trials, episodes=EPISODES, seed=SEED, max_steps=MAX_STEPS,
                    workers=workers, sim_config=physics)
    return {'actions': s.actions_per_episode.mean, 'actions_hw': s.actions_per_episode.half_width,
            'collisions': s.collisions_per_action.mean,
            'collisions_hw': s.collisions_per_action.half_width,
            'fast': s.fast_collisions_per_action.mean, 'capped': s.capped_share.mean}


def render(path) -> str:
    rows = list(csv.DictReader(open(path)))
    best = min(rows, key=lambda r: (round(float(r['d']), 2), int(r['walls']), int(r['n']),
                                    float(r['w'])))
    lines = ['| layout | rooms a row | corridor [m] | goal room | walls | actions per episode '
             '| collisions per action | episodes at the cap | d |',
             '|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        mark = ' (chosen)' if r is best else ''
        lines.append(f'| `{r["name"]}`{mark} | {r["n"]} | {float(r["w"]):g} | '
                     f'{"yes" if r["g"] in ("True", "1") else "no"} | {r["walls"]} | '
                     f'{float(r["actions"]):.0f} ± {float(r["actions_hw"]):.0f} | '
                     f'{float(r["collisions"]):.4f} ± {float(r["collisions_hw"]):.4f} | '
                     f'{100 * float(r["capped"]):.1f} % | {float(r["d"]):.2f} |')
    return '\n'.join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='runs/calibrated_search')
    parser.add_argument('--trials', type=int, default=10)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--only', default=None, help='comma-separated layout names')
    parser.add_argument('--render', default=None, metavar='CSV')
    args = parser.parse_args(argv)
    if args.render:
        print(render(args.render))
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    physics = out / 'physics.yaml'
    physics.write_text(yaml.safe_dump(PHYSICS))
    table = out / 'search.csv'
    done = {r['name'] for r in csv.DictReader(open(table))} if table.exists() else set()
    only = set(args.only.split(',')) if args.only else None
    for name, n, w, g, world in candidates():
        if name in done or (only and name not in only):
            continue
        if world is None:
            path = WORLDS / f'{name}.yaml'
            walls = len(yaml.safe_load(path.read_text())['walls'])
        else:
            path = out / f'{name}.yaml'
            path.write_text(yaml.safe_dump(world, sort_keys=False, default_flow_style=None))
            walls = len(world['walls'])
        row = {'name': name, 'n': n, 'w': w, 'g': g, 'walls': walls,
               **measure(str(path), str(physics), args.trials, args.workers)}
        row['d'] = distance(row['actions'], row['collisions'])
        new = not table.exists()
        with open(table, 'a', newline='') as f:
            writer = csv.DictWriter(f, FIELDS)
            if new:
                writer.writeheader()
            writer.writerow(row)
        print(f'{name}: {row["actions"]:.0f} ± {row["actions_hw"]:.0f} actions, '
              f'{row["collisions"]:.4f} collisions per action, capped '
              f'{100 * row["capped"]:.1f} %, d {row["d"]:.2f}', flush=True)
    print(render(table))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
