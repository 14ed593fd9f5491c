"""`aj world stats`: what a world costs a uniformly random agent, before any learner runs on it.

The learner-free figures of paper Section V.A, for any world: the `random` preset (the actor
`aj experiment random` runs, through the same in-process runner and trial seeds) plays
`episodes` episodes per trial, and each figure is a mean over the trials with its 95 %
confidence interval (aj_analysis.stats). Per trial:

* actions per episode: primitive actions over all episodes / episodes;
* collisions (fast: impact speed >= v_safe) per action: bounces / primitive actions;
* capped share: episodes that ended at the step cap / episodes.

`world_stats(...)` returns them as a frozen `WorldStats`; `to_dict()` is its JSON form. A trial
is a seeded run of its own, so the figures do not depend on the number of workers.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys

from aj_analysis import paper
from aj_analysis.stats import MeanCI, mean_ci

#: Figure keys, in print order, with their labels.
FIGURES = (
    ('actions_per_episode', 'primitive actions per episode'),
    ('collisions_per_action', 'collisions per primitive action'),
    ('fast_collisions_per_action', 'fast collisions per primitive action'),
    ('capped_share', 'share of episodes ended at the step cap'),
)


@dataclasses.dataclass(frozen=True)
class WorldStats:
    """The random agent's figures on one world: means over trials with 95 % intervals."""

    #: World name (its YAML `name`) and the file it was read from.
    world: str
    path: str
    trials: int
    episodes: int
    seed: int
    #: Episode step cap the trials ran with [command intervals].
    max_steps: int
    #: Impact speed from which a collision is fast [m/s].
    v_safe: float
    actions_per_episode: MeanCI
    collisions_per_action: MeanCI
    fast_collisions_per_action: MeanCI
    capped_share: MeanCI
    #: SimConfig fields set by a sim settings file (`--sim-config`); None: the defaults.
    sim_config: dict | None = None
    #: SimConfig fields set by the world file's own `physics` (under sim_config); None: none.
    world_physics: dict | None = None

    def to_dict(self) -> dict:
        """JSON-ready mapping: the settings, and per figure mean, half_width, low, high, n and
        the paper's value (None where an interval or the paper's number does not exist)."""
        figures = {}
        for key, label in FIGURES:
            ci = getattr(self, key)
            figures[key] = {'label': label, 'mean': _finite(ci.mean),
                            'half_width': _finite(ci.half_width), 'low': _finite(ci.low),
                            'high': _finite(ci.high), 'n': ci.n, 'confidence': ci.confidence,
                            'paper': PAPER.get(key)}
        return {'world': self.world, 'path': self.path, 'agent': 'random',
                'trials': self.trials, 'episodes': self.episodes, 'seed': self.seed,
                'max_steps': self.max_steps, 'v_safe': self.v_safe,
                'sim_config': self.sim_config, 'world_physics': self.world_physics,
                'figures': figures}


#: The paper's figures for its own map (Section V.A: one trial of 150 episodes, each run to the
#: goal, so none at a step cap; the paper gives no count of fast collisions for this agent).
PAPER = {'actions_per_episode': paper.RANDOM.values['actions'],
         'collisions_per_action': paper.RANDOM_COLLISIONS_PER_ACTION,
         'capped_share': 0.0}


def _finite(value: float):
    return value if math.isfinite(value) else None


def trial_figures(metrics) -> tuple:
    """(actions per episode, collisions per action, fast per action, capped share) of one
    trial's RunMetrics, over its finished episodes."""
    rows = metrics.finished()
    steps = sum(row.steps for row in rows)
    collisions = sum(row.collisions for row in rows)
    fast = sum(row.fast_collisions for row in rows)
    capped = sum(1 for row in rows if not row.reached_goal)
    n = len(rows)
    return (steps / n, collisions / steps if steps else math.nan,
            fast / steps if steps else math.nan, capped / n)


def _run_trial(spec) -> tuple:
    from aj_bringup.batch import run_batch
    return spec.seed, trial_figures(run_batch(spec))


def world_stats(world: str, trials: int = 10, episodes: int = 150, seed: int = 1,
                max_steps: int | None = None, workers: int | None = None,
                sim_config: str | None = None) -> WorldStats:
    """Run the random agent on `world` (a shipped world name or a YAML path) for `trials`
    trials of `episodes` episodes (trial k: seed seed + k - 1) and return its figures.
    `sim_config`: a sim settings file (RunSpec.sim_config). ValueError on a bad world or
    setting; `workers` None: one per core."""
    from aj_bringup.batch import make_env
    from aj_bringup.backends import run_unordered
    from aj_bringup.experiment import trial_spec
    from aj_bringup.presets import RunSpec
    from aj_sim.world import world_path
    if not isinstance(trials, int) or trials < 1:
        raise ValueError(f'trials: must be a positive integer, got {trials!r}')
    path = str(world_path(world))
    if not os.path.isfile(path):
        raise ValueError(f'world: no such file or shipped world: {world}')
    base = RunSpec(preset='random', episodes=episodes, seed=seed, world=path,
                   max_steps=max_steps,
                   sim_config=os.path.abspath(sim_config) if sim_config else None).validate()
    specs = [trial_spec(base, k) for k in range(1, trials + 1)]
    workers = max(1, min(workers or os.cpu_count() or 1, trials))
    by_seed = dict(run_unordered(_run_trial, specs, workers))
    columns = list(zip(*(by_seed[spec.seed] for spec in specs)))
    env = make_env(base)
    return WorldStats(env.world.name, path, trials, episodes, seed, env.config.max_steps,
                      env.config.v_safe, *(mean_ci(column) for column in columns),
                      sim_config=base.meta()['sim_config'],
                      world_physics=dict(base.world_physics) or None)


def _scaled(ci: MeanCI, factor: float) -> MeanCI:
    return dataclasses.replace(ci, mean=ci.mean * factor, half_width=ci.half_width * factor)


#: How each figure is printed: (scale, decimals, unit).
_FORMAT = {'actions_per_episode': (1.0, 0, ''), 'collisions_per_action': (1.0, 4, ''),
           'fast_collisions_per_action': (1.0, 5, ''), 'capped_share': (100.0, 1, ' %')}


def format_stats(stats: WorldStats) -> str:
    """The figures as a small table, ours (mean ± 95 % CI over trials) beside the paper's."""
    lines = [f'world {stats.world} ({stats.path})',
             f'random agent, {stats.trials} trials x {stats.episodes} episodes, seed '
             f'{stats.seed}, step cap {stats.max_steps}; fast: impact speed >= '
             f'{stats.v_safe:g} m/s',
             *(['physics (world file): ' + ', '.join(
                 f'{key} {value}' for key, value in sorted(stats.world_physics.items()))]
               if stats.world_physics else []),
             *(['physics (--sim-config): ' + ', '.join(
                 f'{key} {value}' for key, value in sorted(stats.sim_config.items()))]
               if stats.sim_config else []),
             f'{"figure":40s}  {"ours (mean ± 95 % CI)":24s}  paper (its map, '
             f'{paper.RANDOM_TRIALS} trial x {paper.EPISODES} episodes)']
    for key, label in FIGURES:
        scale, digits, unit = _FORMAT[key]
        ours = _scaled(getattr(stats, key), scale).format(digits) + unit
        theirs = PAPER.get(key)
        theirs = 'n/a' if theirs is None else f'{theirs * scale:.{digits}f}{unit}'
        if key == 'capped_share' and theirs != 'n/a':
            theirs += ' (no cap)'
        lines.append(f'{label:40s}  {ours:24s}  {theirs}')
    return '\n'.join(lines)


def run_world_stats(world: str, trials: int = 10, episodes: int = 150, seed: int = 1,
                    max_steps: int | None = None, workers: int | None = None,
                    as_json: bool = False, out: str | None = None, stream=None,
                    sim_config: str | None = None) -> int:
    """The command: print the table (or the JSON with `as_json`), write the JSON to `out` if
    given; return the exit status."""
    stream = sys.stdout if stream is None else stream
    if out is not None:
        folder = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(folder):
            raise ValueError(f'--out: no such directory: {folder}')
    stats = world_stats(world, trials=trials, episodes=episodes, seed=seed,
                        max_steps=max_steps, workers=workers, sim_config=sim_config)
    text = json.dumps(stats.to_dict(), indent=2, sort_keys=True) + '\n'
    if out is not None:
        with open(out, 'w') as f:
            f.write(text)
    stream.write(text if as_json else format_stats(stats) + '\n')
    return 0
