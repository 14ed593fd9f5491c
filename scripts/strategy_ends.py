#!/usr/bin/env python3
"""Where the hierarchy's strategies end, early and late in a run: a diagnostic of its learning.

    python scripts/strategy_ends.py WORLD --seed 1 --strategy right --split-x 13 --split-y 23

Runs `hrl` in-process (150 episodes, step cap 3,000, the defaults or --agent-config) and, for
the episode windows given by --windows, counts the ends of one strategy by where the UAV was
(left/right of --split-x, below/above --split-y) and how the strategy ended (subgoal, step cap,
episode end). The position comes from the observation's recharge vector and the world's
recharge point. Needs the activated workspace (``. ros2_ws/activate.sh``).
"""

import argparse
import collections
from pathlib import Path

WORLDS = Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src' / 'aj_sim' / 'config' / 'worlds'
STRATEGIES = ('up', 'right', 'down', 'left')
REASONS = {1: 'subgoal', 2: 'step_cap', 3: 'episode_end'}


class Recorder:
    """The controller, with each strategy end of a tick logged with the UAV's position."""

    def __init__(self, controller, recharge_point):
        self._controller = controller
        self._point = recharge_point
        self.ends = []  # (episode, strategy, reason, x, y)

    def __getattr__(self, name):
        return getattr(self._controller, name)

    def _log(self, obs):
        end = self._controller.last_termination
        if end is not None and end.option in range(len(STRATEGIES)):
            x, y = self._point[0] - obs.recharge[0], self._point[1] - obs.recharge[1]
            self.ends.append((end.episode, end.option, end.reason, x, y))

    def act(self, tick, episode, obs, step):
        result = self._controller.act(tick, episode, obs, step)
        self._log(obs)
        return result

    def end_episode(self, tick, episode, obs, step):
        self._controller.end_episode(tick, episode, obs, step)
        self._log(obs)


def main(argv=None) -> int:
    from aj_bringup.batch import make_controller, make_env, run_batch
    from aj_bringup.presets import RunSpec
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('world')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--strategy', choices=STRATEGIES, default='right')
    parser.add_argument('--split-x', type=float, default=12.5)
    parser.add_argument('--split-y', type=float, default=12.5)
    parser.add_argument('--windows', default='0-15,60-75,135-150')
    parser.add_argument('--agent-config')
    args = parser.parse_args(argv)
    spec = RunSpec(preset='hrl', episodes=150, seed=args.seed, max_steps=3000,
                   world=str(WORLDS / f'{args.world}.yaml'), agent_config=args.agent_config)
    point = make_env(spec).world.recharge_position
    recorder = Recorder(make_controller(spec), point)
    rows = run_batch(spec, controller=recorder).finished()
    wanted = STRATEGIES.index(args.strategy)
    for window in args.windows.split(','):
        low, high = (int(v) for v in window.split('-'))
        counts = collections.Counter()
        for episode, option, reason, x, y in recorder.ends:
            if low <= episode < high and option == wanted:
                side = f'x{"<" if x < args.split_x else ">="}{args.split_x:g}'
                height = f'y{"<" if y < args.split_y else ">="}{args.split_y:g}'
                counts[(side, height, REASONS.get(reason, str(reason)))] += 1
        steps = sum(r.steps for r in rows[low:high]) / max(1, len(rows[low:high]))
        print(f'episodes {low}-{high}: {steps:.0f} actions per episode; {args.strategy} ends: '
              + ', '.join(f'{s} {h} {r}: {n}' for (s, h, r), n in sorted(counts.items())))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
