"""The Gymnasium layer at work (docs/gymnasium.md): two uses of `aj_judge.gym_wrapper`.

* **CliffWalking** (`cliff_table`, the command below): Gymnasium's `CliffWalking-v1`, an
  environment this project did not write, learnt by the project's SARSA
  (`aj_agent.sarsa.Sarsa`) through `JudgeWrapper`, with the judge switched on and off. The
  judge's state is the observation (the grid cell), its backup action is UP (0; the cliff is
  the bottom row, so UP always leads away from it), and a transition is unsafe when it is a
  fall (reward -100, after which the walker is back at the start). Trial k of base seed S
  uses seed S + k - 1 (as `aj experiment`); the learner draws from
  `component_rng(seed, 'cliff/sarsa')`, the judge from `component_rng(seed, 'judge/cliff')`.
* **shrl through gymnasium.make** (`shrl_via_gym`): the project's hierarchy on
  `aj/UavNav-v0`, its primitive level judged by `JudgeWrapper` instead of the in-process
  runner's `LevelJudge`; it gives `aj experiment shrl`'s episodes for the same seed.

    python -m aj_bringup.gym_demo [--trials 10] [--episodes 200] [--seed 1] [--judge-row 1]

prints the CliffWalking table: per trial, cliff falls and return, mean ± 95 % CI over the
trials (aj_analysis.stats), judge off and on.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import gymnasium

from aj_analysis.metrics import RunMetrics
from aj_bringup.presets import RunSpec
from aj_analysis.stats import mean_ci

#: The environment, its episode cap and its reward for a fall.
CLIFF_ID = 'CliffWalking-v1'
CLIFF_MAX_STEPS = 200
CLIFF_FALL_REWARD = -100
#: CliffWalking's actions: 0 up, 1 right, 2 down, 3 left; the backup action.
CLIFF_UP = 0
#: The learner (Sutton and Barto's setting for this task: alpha 0.5, epsilon 0.1, no discount).
CLIFF_ALPHA, CLIFF_GAMMA, CLIFF_EPSILON = 0.5, 1.0, 0.1
#: The judge's Table 3 row (row 1, the paper's baseline, unless told otherwise).
CLIFF_JUDGE_ROW = 1
#: Episodes at the end of a trial whose mean return is reported (what the learner does now).
CLIFF_LAST = 50
#: The figures of one trial, in print order, with their labels.
CLIFF_FIGURES = (
    ('falls', 'cliff falls per trial'),
    ('return', 'return per trial'),
    ('final_return', f'return per episode, last {CLIFF_LAST} episodes'),
    ('interjections', 'judge interjections per trial'),
)


@dataclasses.dataclass(frozen=True)
class CliffTrial:
    """One trial: totals over its episodes."""

    seed: int
    judged: bool
    episodes: int
    #: Steps with reward -100 (falls into the cliff) [-].
    falls: int
    #: Sum of every reward of the trial [-].
    return_: float
    #: Mean return of the trial's last CLIFF_LAST episodes (all, if fewer) [-].
    final_return: float
    #: Proposals the judge replaced [-].
    interjections: int

    def figure(self, key: str) -> float:
        return self.return_ if key == 'return' else float(getattr(self, key))


def cliff_env(judged: bool, seed: int, row: int = CLIFF_JUDGE_ROW):
    """CliffWalking with its step cap, behind the judge (switched on or off)."""
    env = gymnasium.make(CLIFF_ID, max_episode_steps=CLIFF_MAX_STEPS)
    from aj_judge.gym_wrapper import JudgeWrapper
    return JudgeWrapper(env, backup=CLIFF_UP,
                        unsafe=lambda t: t.reward == CLIFF_FALL_REWARD,
                        config=row, seed=seed, name='judge/cliff', enabled=judged)


def cliff_trial(seed: int, judged: bool, episodes: int = 200,
                row: int = CLIFF_JUDGE_ROW) -> CliffTrial:
    """SARSA on CliffWalking for `episodes` episodes; the judge (Table 3 `row`) on or off."""
    from aj_agent.sarsa import Sarsa, SarsaConfig
    from aj_vocab.seeding import component_rng
    env = cliff_env(judged, seed, row)
    n_states, n_actions = env.observation_space.n, env.action_space.n
    learner = Sarsa(n_states, n_actions,
                    SarsaConfig(alpha=CLIFF_ALPHA, gamma=CLIFF_GAMMA, epsilon=CLIFF_EPSILON),
                    component_rng(seed, 'cliff/sarsa'))
    falls, returns = 0, []
    for episode in range(episodes):
        s, _ = env.reset(seed=seed if episode == 0 else None)
        a = learner.select(s)
        episode_return = 0.0
        while True:
            s2, r, terminated, truncated, info = env.step(a)
            falls += int(r == CLIFF_FALL_REWARD)
            episode_return += r
            executed, proposed = info['executed_action'], info['proposed_action']
            if terminated or truncated:  # the goal is terminal, the step cap a truncation
                learner.learn(s, executed, proposed, r, s2, None, terminal=terminated)
                break
            a2 = learner.select(s2)
            learner.learn(s, executed, proposed, r, s2, a2)  # 0.5 * r for an overruled one
            s, a = s2, a2
        returns.append(episode_return)
    env.close()
    last = returns[-CLIFF_LAST:]
    return CliffTrial(seed, judged, episodes, falls, float(sum(returns)),
                      float(sum(last) / len(last)), env.judge.total_interjections)


def cliff_table(trials: int = 10, episodes: int = 200, seed: int = 1,
                row: int = CLIFF_JUDGE_ROW) -> str:
    """The table of docs/gymnasium.md: each figure's mean ± 95 % CI over the trials, judge off
    and on."""
    seeds = [seed + k for k in range(trials)]
    runs = {judged: [cliff_trial(s, judged, episodes, row) for s in seeds]
            for judged in (False, True)}
    lines = [
        f'{CLIFF_ID}, SARSA (alpha {CLIFF_ALPHA:g}, gamma {CLIFF_GAMMA:g}, epsilon '
        f'{CLIFF_EPSILON:g}); {trials} trials (seeds {seeds[0]}-{seeds[-1]}) of {episodes} '
        f'episodes',
        f'of at most {CLIFF_MAX_STEPS} steps; mean ± 95 % CI over the trials',
        f'judge: Table 3 row {row}, state = the cell, backup = up, '
        f'unsafe = a fall (reward {CLIFF_FALL_REWARD})',
        '',
        '| per trial | judge off | judge on |',
        '|---|---|---|',
    ]
    for key, label in CLIFF_FIGURES:
        cells = [mean_ci([t.figure(key) for t in runs[judged]]).format(1)
                 for judged in (False, True)]
        lines.append(f'| {label} | {cells[0]} | {cells[1]} |')
    return '\n'.join(lines)


# -- shrl through gymnasium.make ------------------------------------------------------------------
def shrl_via_gym(spec: RunSpec) -> RunMetrics:
    """Play `spec` (the hierarchy with a judge at the tactician level only: preset shrl) on
    `gymnasium.make('aj/UavNav-v0', ...)`, the tactician's proposals judged by `JudgeWrapper`.

    The wrapper gets what the runner's `LevelJudge` uses, from a LevelJudge of the spec's
    tactician judge (its rules only; the wrapper keeps the table): its state of the
    tactician's state key, its backup on the step's velocity and the active strategy, its
    unsafe event, its setting, the generator 'judge/tactician' of the seed. The hierarchy
    runs unjudged and hears each verdict after the step (`on_verdict`, before its next
    decision, as the nodes do). Returns the same `RunMetrics` as `batch.run_batch(spec)`.
    """
    from aj_agent.hierarchy import HierarchicalAgent
    from aj_judge.gym_wrapper import JudgeWrapper
    from aj_sim.gym_env import ENV_ID, to_observation
    spec.validate()
    if spec.agent != 'hrl' or spec.judged_levels != ('tactician',):
        raise ValueError(f'shrl_via_gym: the hierarchy with a judge at the tactician level '
                         f'only (preset shrl), got preset {spec.preset!r} with judges '
                         f'{list(spec.judged_levels)}')
    env = gymnasium.make(ENV_ID, world=spec.world_path, battery=spec.battery_on,
                         max_steps=spec.max_steps, sim=dict(spec.sim_settings),
                         max_episode_steps=spec.max_steps)
    agent = HierarchicalAgent(spec.agent_settings.hierarchy, seed=spec.seed, judges={},
                              battery=spec.battery_on)
    tactician = agent.tactician
    config = spec.judge_config_of('tactician')
    rules = spec.level_judge('tactician', spec.seed)

    def state(obs, info):
        return rules.key_of(tactician.key(tactician.strategy, to_observation(obs)))

    def backup(obs, info):
        step = info['step']
        return rules.backup_at((step.velocity_x, step.velocity_y), tactician.strategy)

    judged = JudgeWrapper(env, backup=backup, state=state,
                          unsafe=lambda t: rules.is_unsafe(t.info['step']),
                          config=config, name='judge/tactician', level='tactician')
    metrics = RunMetrics(v_safe=judged.unwrapped.config.v_safe)
    for episode in range(spec.episodes):
        obs, info = judged.reset(seed=spec.seed if episode == 0 else None)
        step = info['step']
        while True:
            metrics.on_step(step)
            core_obs = to_observation(obs)
            if step.done:
                agent.end_episode(step.tick, step.episode, core_obs, step)
                break
            command, _ = agent.act(step.tick, step.episode, core_obs, step)
            metrics.on_command(agent.last_proposal)  # its strategy, as cmd carries it
            obs, _, _, _, info = judged.step(command)
            verdict = info['verdict']
            tactician.on_verdict(verdict)
            metrics.on_verdict('tactician', verdict)
            step = info['step']
    judged.close()
    return metrics


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='python -m aj_bringup.gym_demo',
        description='SARSA on Gymnasium CliffWalking with and without the actor-judge.')
    parser.add_argument('--trials', type=int, default=10, help='trials (seeds) per setting')
    parser.add_argument('--episodes', type=int, default=200, help='episodes per trial')
    parser.add_argument('--seed', type=int, default=1, help='seed of trial 1')
    parser.add_argument('--judge-row', type=int, default=CLIFF_JUDGE_ROW,
                        help='row of the paper\'s Table 3 for the judge (1..8)')
    args = parser.parse_args(argv)
    for name in ('trials', 'episodes'):
        if getattr(args, name) < 1:
            print(f'error: --{name}: must be at least 1', file=sys.stderr)
            return 2
    if args.seed < 0:
        print('error: --seed: must be a non-negative integer', file=sys.stderr)
        return 2
    if args.judge_row not in range(1, 9):
        print('error: --judge-row: Table 3 has rows 1..8', file=sys.stderr)
        return 2
    print(cliff_table(args.trials, args.episodes, args.seed, args.judge_row))
    return 0


if __name__ == '__main__':
    sys.exit(main())
