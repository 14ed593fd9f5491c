"""The `aj` command line: run the graph, run experiments, sweeps and tunes in-process, report,
replay, bench.

    aj run [PRESET] [--episodes N] [--seed S] [--judge LEVEL=on|off]... [--judge-preset ROW]
           [--mode lockstep|realtime] [--rtf X] [--world WORLD] [--battery]
           [--agent-config FILE] [--sim-config FILE] [--judge-config FILE] [--out DIR]
           [--load-tables DIR] [--greedy] [--freeze]
    aj experiment STUDY|PRESET [--episodes N] [--trials T] [--seed S] [--workers W]
           [--judge-preset ROW] [--battery] [--agent-config FILE] [--sim-config FILE]
           [--judge-config FILE] [--out DIR] [--cluster local:N|tcp://HOST:PORT] [--save-tables]
           [--load-tables DIR] [--greedy] [--freeze]
    aj sweep SPEC.yaml [--out DIR] [--workers W] [--cluster local:N|tcp://HOST:PORT]
           [--reuse DIR]
    aj tune flat|hrl|judge [--space FILE] [--seeds 1-5] [--budget N]
           [--sampler grid|one-at-a-time|random|lhs|tpe] [--sampler-seed S] [--batch B]
           [--world WORLD] [--episodes E] [--max-steps M] [--last L (flat, hrl)]
           [--level LEVEL (judge)] [--agent-config FILE] [--out DIR] [--workers W] [--cluster ...]
    aj report PATH [--out DIR]
    aj replay BAG [--rate R]
    aj bag reindex BAG
    aj bench [env|agents|graph|sweep] [--repeats N] [--trials T]
    aj world stats WORLD [--trials N] [--episodes E] [--seed S] [--max-steps M] [--workers W]
           [--sim-config FILE] [--json] [--out FILE]

A user's mistake (bad flag, value out of range, missing file) prints one line starting
`error:` and exits with status 2; no traceback.
"""

import argparse
import os
import sys

EXIT_USAGE = 2
SIM_CONFIG_HELP = 'physics settings (YAML mapping of SimConfig fields, e.g. {drag: 0.198})'
JUDGE_CONFIG_HELP = ('judge settings (YAML: per judged level, JudgeConfig fields and unsafe, '
                     'unsafe_speed, backup, backup_action, state, e.g. tactician: {backup: brake})')


class UsageError(Exception):
    """A user's mistake: printed as one `error:` line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump (docs/running.md, "Command line")
        raise UsageError(f'{self.prog}: {message}')


def _int_at_least(minimum: int, what: str):
    """An argparse type: an integer >= minimum, else a one-line error naming `what`."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f'expected {what}, got {text!r}')
        return value
    return parse


_positive_int = _int_at_least(1, 'a positive integer')
_seed = _int_at_least(0, 'a non-negative integer')


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a positive number, got {text!r}') from None
    if not value > 0 or value != value or value == float('inf'):
        raise argparse.ArgumentTypeError(f'expected a positive number, got {text!r}')
    return value


def _row(text):
    value = _positive_int(text)
    if value > 8:
        raise argparse.ArgumentTypeError(f'Table 3 has rows 1 to 8, got {text!r}')
    return value


def _judge_switch(text):
    from aj_bringup.presets import LEVELS
    level, sep, state = text.partition('=')
    if not sep or level not in LEVELS or state not in ('on', 'off'):
        raise argparse.ArgumentTypeError(
            f'expected LEVEL=on|off with LEVEL one of {", ".join(LEVELS)}, got {text!r}')
    return level, state == 'on'


def _existing_file(text):
    if not os.path.isfile(text):
        raise argparse.ArgumentTypeError(f'no such file: {text}')
    return text


def _world(text):
    """A world: a YAML path, or a shipped world name such as 'building' (looked up like the
    env does, aj_sim.world.world_path); the file's path, else a one-line error."""
    from pathlib import Path
    from aj_sim.world import world_dirs, world_path
    path = world_path(text)
    if path.is_file():
        return str(path)
    if Path(text).suffix or len(Path(text).parts) > 1:
        raise argparse.ArgumentTypeError(f'no such file: {text}')
    shipped = sorted({f.stem for d in world_dirs() if d.is_dir() for f in d.glob('*.yaml')})
    raise argparse.ArgumentTypeError(f'no such file or shipped world: {text} (shipped: '
                                     f'{", ".join(shipped)})')


def _cluster(text):
    from aj_bringup.backends import check_cluster
    try:
        return check_cluster(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix('--cluster: ')) from None


CLUSTER_HELP = ('where trials run: local:N (a Dask LocalCluster of N workers on 127.0.0.1) or '
                'tcp://HOST:PORT (a running Dask scheduler); default: local worker processes')


def _existing_path(text):
    if not os.path.exists(text):
        raise argparse.ArgumentTypeError(f'no such file or directory: {text}')
    return text


def _existing_dir(text):
    if not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f'no such folder: {text}')
    return text


def _table_flags(parser) -> None:
    """--load-tables DIR, --greedy, --freeze (aj run and aj experiment alike)."""
    parser.add_argument('--load-tables', type=_existing_dir, default=None, metavar='DIR',
                        help='start from the tables of a trial folder of '
                             '`aj experiment --save-tables` (same preset and settings)')
    parser.add_argument('--greedy', action='store_true',
                        help='epsilon 0 at every level: always the greedy action')
    parser.add_argument('--freeze', action='store_true',
                        help='alpha 0 and frozen judges: no learning updates')


def _settings_flags(parser) -> None:
    """--agent-config, --sim-config, --judge-config FILE (aj run and aj experiment alike)."""
    parser.add_argument('--agent-config', type=_existing_file, default=None, metavar='FILE',
                        help='agent settings (YAML: flat/tactician/strategist/root sections)')
    parser.add_argument('--sim-config', type=_existing_file, default=None, metavar='FILE',
                        help=SIM_CONFIG_HELP)
    parser.add_argument('--judge-config', type=_existing_file, default=None, metavar='FILE',
                        help=JUDGE_CONFIG_HELP)


def build_parser() -> argparse.ArgumentParser:
    from aj_bringup.presets import PRESETS
    parser = _Parser(prog='aj', description='Actor-judge: safe exploration for hierarchical RL.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', parser_class=_Parser)
    sub.required = True

    run = sub.add_parser('run', help='start the node graph of a preset, record it, report it')
    run.add_argument('preset', nargs='?', default='shrl', choices=list(PRESETS), metavar='PRESET',
                     help=f'one of {", ".join(PRESETS)} (default shrl)')
    run.add_argument('--episodes', type=_positive_int, default=20)
    run.add_argument('--seed', type=_seed, default=1)
    run.add_argument('--judge', type=_judge_switch, action='append', default=[],
                     metavar='LEVEL=on|off', help='switch the judge of a level on or off')
    run.add_argument('--judge-preset', type=_row, default=1, metavar='ROW',
                     help='Table 3 row of every judge (1-8, default 1)')
    run.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep')
    run.add_argument('--rtf', type=_positive_float, default=1.0,
                     help='real-time factor of realtime mode')
    run.add_argument('--world', type=_world, default=None, metavar='WORLD',
                     help='world name (building, hall, open_room) or YAML file')
    run.add_argument('--battery', action='store_true', help='battery model on')
    run.add_argument('--max-steps', type=_positive_int, default=None,
                     help='episode step cap [command intervals]')
    _settings_flags(run)
    run.add_argument('--out', default=None, help='run folder (bag in OUT/bag/)')
    run.add_argument('--no-record', action='store_true', help='do not record a bag')
    run.add_argument('--respawn', action='store_true',
                     help='restart a node that dies instead of ending the run')
    _table_flags(run)

    exp = sub.add_parser('experiment', help='run a study or a preset in-process over trials')
    exp.add_argument('target', metavar='STUDY|PRESET')
    exp.add_argument('--episodes', type=_positive_int, default=150)
    exp.add_argument('--trials', type=_positive_int, default=10)
    exp.add_argument('--seed', type=_seed, default=1)
    exp.add_argument('--workers', type=_positive_int, default=None)
    exp.add_argument('--judge-preset', type=_row, default=1, metavar='ROW')
    exp.add_argument('--battery', action='store_true')
    exp.add_argument('--world', type=_world, default=None, metavar='WORLD')
    exp.add_argument('--max-steps', type=_positive_int, default=None)
    _settings_flags(exp)
    exp.add_argument('--out', default=None)
    exp.add_argument('--cluster', type=_cluster, default=None, help=CLUSTER_HELP)
    exp.add_argument('--save-tables', action='store_true',
                     help='keep the final Q tables (q_<level>.npz) and judge tables of each '
                          'trial (judge_<level>.json) in its folder')
    _table_flags(exp)

    swp = sub.add_parser('sweep', help='run the trials of a sweep spec file, tabulate, plot')
    swp.add_argument('spec', type=_existing_file, metavar='SPEC.yaml')
    swp.add_argument('--out', default=None, help='sweep folder (default: runs/<time>_sweep_NAME)')
    swp.add_argument('--workers', type=_positive_int, default=None)
    swp.add_argument('--cluster', type=_cluster, default=None, help=CLUSTER_HELP)
    swp.add_argument('--reuse', type=_existing_dir, action='append', default=[], metavar='DIR',
                     help='copy, instead of running, the finished trials of the same runs '
                          'found in DIR (an experiment or sweep folder of this code); '
                          'may be given more than once')

    tune = sub.add_parser('tune', help="search a learner's open settings for its best return, "
                                       "or the judge's for Table 3's interjection rates")
    tune.add_argument('learner', choices=('flat', 'hrl', 'judge'), metavar='flat|hrl|judge')
    tune.add_argument('--space', type=_existing_file, default=None, metavar='FILE',
                      help='search space (default: the shipped config/tune/LEARNER.yaml)')
    tune.add_argument('--level', default=None, metavar='LEVEL',
                      help='judge: the judged level of preset shrl tuned (default tactician)')
    tune.add_argument('--seeds', default='1-5', metavar='FIRST-LAST',
                      help='tuning seeds (default 1-5)')
    tune.add_argument('--budget', type=_positive_int, default=16,
                      help='settings tried, the base included (default 16)')
    tune.add_argument('--sampler', choices=('grid', 'one-at-a-time', 'random', 'lhs', 'tpe'),
                      default='lhs')
    tune.add_argument('--sampler-seed', type=_seed, default=0)
    tune.add_argument('--batch', type=_positive_int, default=4,
                      help='settings per round of the tpe sampler (default 4)')
    tune.add_argument('--world', type=_world, default=None, metavar='WORLD')
    tune.add_argument('--episodes', type=_positive_int, default=150)
    tune.add_argument('--max-steps', type=_positive_int, default=None)
    tune.add_argument('--last', type=_positive_int, default=None,
                      help='flat, hrl: episodes at the end whose mean return is the score '
                           '(default 30)')
    tune.add_argument('--agent-config', type=_existing_file, default=None, metavar='FILE',
                      help='the base settings searched around (default: the defaults)')
    tune.add_argument('--out', default=None, help='tune folder (default: runs/tune_LEARNER)')
    tune.add_argument('--workers', type=_positive_int, default=None)
    tune.add_argument('--cluster', type=_cluster, default=None, help=CLUSTER_HELP)

    rep = sub.add_parser('report', help='tables and figures of a bag, a run or an experiment')
    rep.add_argument('path', type=_existing_path, metavar='PATH')
    rep.add_argument('--out', default=None)

    rpl = sub.add_parser('replay', help='republish a bag with its clock')
    rpl.add_argument('bag', type=_existing_path, metavar='BAG')
    rpl.add_argument('--rate', type=_positive_float, default=1.0)

    bag = sub.add_parser('bag', help='bag tools')
    bag_sub = bag.add_subparsers(dest='bag_command', metavar='COMMAND', parser_class=_Parser)
    bag_sub.required = True
    reindex = bag_sub.add_parser('reindex', help='rebuild index and metadata after a crash')
    reindex.add_argument('bag', type=_existing_path, metavar='BAG')

    bench = sub.add_parser('bench', help='print throughput figures (min and median)')
    bench.add_argument('what', nargs='?', default='all',
                       choices=('all', 'env', 'agents', 'graph', 'sweep'),
                       help='env: env core and node; agents: in-process steps/s per preset; '
                            'graph: lockstep ticks/s; sweep: trials/min of a small sweep on '
                            'the local pool and on Dask local:2 (default: all)')
    bench.add_argument('--repeats', type=_positive_int, default=5)
    bench.add_argument('--trials', type=_positive_int, default=16,
                       help='trials of the sweep bench (default 16)')

    world = sub.add_parser('world', help='world tools')
    world_sub = world.add_subparsers(dest='world_command', metavar='COMMAND', parser_class=_Parser)
    world_sub.required = True
    stats = world_sub.add_parser('stats', help="a random agent's figures on a world, with CIs")
    stats.add_argument('world', type=_world, metavar='WORLD',
                       help='world name (building, hall, open_room) or YAML file')
    stats.add_argument('--trials', type=_positive_int, default=10)
    stats.add_argument('--episodes', type=_positive_int, default=150)
    stats.add_argument('--seed', type=_seed, default=1)
    stats.add_argument('--max-steps', type=_positive_int, default=None,
                       help="episode step cap [command intervals] (default: the env's)")
    stats.add_argument('--workers', type=_positive_int, default=None)
    stats.add_argument('--sim-config', type=_existing_file, default=None, metavar='FILE',
                       help=SIM_CONFIG_HELP)
    stats.add_argument('--json', action='store_true', help='print the figures as JSON')
    stats.add_argument('--out', default=None, metavar='FILE', help='write the JSON to FILE')
    return parser


def _cmd_run(args) -> int:
    from aj_bringup.graph import run_graph
    from aj_bringup.presets import RunSpec
    spec = RunSpec(preset=args.preset, episodes=args.episodes, seed=args.seed,
                   judge_row=args.judge_preset, battery=True if args.battery else None,
                   world=args.world, max_steps=args.max_steps, mode=args.mode, rtf=args.rtf,
                   agent_config=args.agent_config, sim_config=args.sim_config,
                   tables=args.load_tables, greedy=args.greedy, freeze=args.freeze,
                   judge_file=args.judge_config)
    spec = spec.with_judge_switches(dict(args.judge)).validate()
    return run_graph(spec, out=args.out, record=not args.no_record, respawn=args.respawn)


def _cmd_experiment(args) -> int:
    from aj_bringup.experiment import run_experiment
    return run_experiment(args.target, episodes=args.episodes, trials=args.trials,
                          seed=args.seed, workers=args.workers, judge_row=args.judge_preset,
                          battery=args.battery, world=args.world, max_steps=args.max_steps,
                          agent_config=args.agent_config, sim_config=args.sim_config,
                          out=args.out, cluster=args.cluster,
                          save_tables=args.save_tables, tables=args.load_tables,
                          greedy=args.greedy, freeze=args.freeze,
                          judge_config=args.judge_config)


def _cmd_sweep(args) -> int:
    from aj_bringup.sweep import run_sweep
    return run_sweep(args.spec, out=args.out, workers=args.workers, cluster=args.cluster,
                     reuse=tuple(args.reuse))


def _cmd_tune(args) -> int:
    from aj_bringup.tune import run_tune
    return run_tune(args.learner, space=args.space, seeds=args.seeds, budget=args.budget,
                    sampler=args.sampler, sampler_seed=args.sampler_seed, batch=args.batch,
                    world=args.world, episodes=args.episodes, max_steps=args.max_steps,
                    last=args.last, agent_config=args.agent_config, out=args.out,
                    workers=args.workers, cluster=args.cluster, level=args.level)


def _cmd_report(args) -> int:
    from aj_analysis.reporting import report_path
    return report_path(args.path, out=args.out)


def _cmd_replay(args) -> int:
    from aj_bag.ros.replay import run_replay
    return run_replay(args.bag, rate=args.rate)


def _cmd_bag(args) -> int:
    from aj_bag.bag import reindex
    print(reindex(args.bag).summary())
    return 0


def _cmd_bench(args) -> int:
    from aj_bringup.bench import run_bench
    return run_bench(args.what, repeats=args.repeats, trials=args.trials)


def _cmd_world(args) -> int:
    from aj_bringup.world_stats import run_world_stats
    return run_world_stats(args.world, trials=args.trials, episodes=args.episodes,
                           seed=args.seed, max_steps=args.max_steps, workers=args.workers,
                           as_json=args.json, out=args.out, sim_config=args.sim_config)


COMMANDS = {'run': _cmd_run, 'experiment': _cmd_experiment, 'sweep': _cmd_sweep,
            'tune': _cmd_tune,
            'report': _cmd_report,
            'replay': _cmd_replay, 'bag': _cmd_bag, 'bench': _cmd_bench, 'world': _cmd_world}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except UsageError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    except (ValueError, FileNotFoundError) as exc:  # bad value found past argument parsing
        if os.environ.get('AJ_DEBUG'):
            raise
        print(f'error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print('interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
