"""`aj run`: start the node graph of a preset as real processes, record it, report it.

What a launch file would do, in Python: every node is its executable (`ros2 run` paths) started
with `--ros-args`, a generated parameter file (`<run>/params.yaml`) and remaps. Where a level has
a judge its actor publishes `<level>/proposed`, the judge node passes the judged action on to the
level's consumer and publishes `<level>/verdict`; where it has none, `<level>/proposed` is
remapped straight onto the consumer's topic. Same topics, types and rates either way.

The runner is itself a node (`/aj/aj_runner`, aj_bringup.ros.runner): it counts the run's step
events and verdicts with the same `RunMetrics` as the in-process runner and prints progress
after each episode. Between its spins the supervisor notices a node that dies (name, exit code,
last log lines: `check_nodes`), and on Ctrl-C stops every node cleanly, the recorder last so the
bag keeps everything the others said.
"""

import dataclasses
import os
import signal
import sys
import time

import yaml

from aj_bringup.presets import LEVELS, RunSpec
from aj_bringup.procs import NodeGroup, NodeSpec

NAMESPACE = '/aj'
#: Consumer of each level's output when the level has no judge.
CONSUMER = {'tactician': 'cmd', 'strategist': 'strategy', 'root': 'root_option'}
#: Wall seconds the env waits for a command in lockstep before it holds the last one.
LOCKSTEP_TIMEOUT = 10.0
#: Environment variable that overrides LOCKSTEP_TIMEOUT (fault tests, slow machines) [s].
LOCKSTEP_TIMEOUT_ENV = 'AJ_LOCKSTEP_TIMEOUT'
#: Nodes that are never restarted, even with --respawn: the env is the run's clock and holds
#: the episode's state (a new env would start the run again at episode 0), and a new recorder
#: could not append to the bag of the dead one.
NOT_RESPAWNED = ('env', 'recorder')
#: Restarts of one node after which --respawn gives up (a node that cannot start, e.g. a bad
#: parameter, would otherwise be restarted forever).
MAX_RESTARTS = 5
#: Wall seconds the graph goes on before it is stopped while a bag is recorded: longer than
#: Fast DDS's default heartbeat period (3 s). A recorder that lags under load loses UDP
#: datagrams (its receive buffer overflows); reliable delivery repairs them after the writer's
#: next heartbeat, and a gap holds back every later sample of that topic, so a writer that
#: exits before then takes them with it (seen: 60+ step events missing after a fault stop).
RECORDER_CATCH_UP = 3.5
#: Wall seconds every node gets after the last step before it is stopped [s].
NODE_SETTLE = 0.5
#: The env's sensor rate in lockstep [Hz, sim time]: one reading per command tick (every 1 s
#: of sim time), which is every reading a lockstep agent uses (it decides on the readings
#: stamped at the tick). The env node's own default (10 Hz) stays for realtime runs, where
#: agents act on the newest reading. In lockstep the readings between ticks only cost: every
#: one is a DDS message to each sensor subscriber and the recorder, and /clock goes with them
#: (a callback in every use_sim_time node); at 10 Hz they took two thirds of the graph's CPU
#: time per tick (docs/benchmarks.md).
LOCKSTEP_SENSOR_RATE = 1.0


class NodeDied(RuntimeError):
    """A node of the graph exited while the run was going on."""


def stamp() -> str:
    return time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())


def graph_nodes(spec: RunSpec, params_file: str, bag_dir: str | None,
                respawn: bool = False) -> list:
    """The NodeSpecs of a run (env first, recorder last)."""
    judged = spec.judged_levels
    nodes = [NodeSpec('env', 'aj_sim', 'env', NAMESPACE, params_file)]
    if spec.agent in ('random', 'flat'):
        remaps = {} if 'tactician' in judged else {'tactician/proposed': 'cmd'}
        nodes.append(NodeSpec(spec.agent, 'aj_agent', spec.agent, NAMESPACE, params_file,
                              remaps=remaps))
    else:
        for level in ('root', 'strategist', 'tactician'):
            remaps = {} if level in judged else {f'{level}/proposed': CONSUMER[level]}
            nodes.append(NodeSpec(level, 'aj_agent', level, NAMESPACE, params_file,
                                  remaps=remaps))
    for level in judged:
        nodes.append(NodeSpec(f'judge_{level}', 'aj_judge', 'judge', NAMESPACE, params_file,
                              remaps={'proposed': f'{level}/proposed',
                                      'output': CONSUMER[level],
                                      'verdict': f'{level}/verdict'}))
    if bag_dir is not None:
        nodes.append(NodeSpec('recorder', 'aj_bag', 'recorder', NAMESPACE, params_file))
    for node in nodes:
        node.respawn = respawn and node.name not in NOT_RESPAWNED
    return nodes


def lockstep_timeout() -> float:
    """The env's lockstep timeout [wall s]: LOCKSTEP_TIMEOUT or $AJ_LOCKSTEP_TIMEOUT."""
    text = os.environ.get(LOCKSTEP_TIMEOUT_ENV, '').strip()
    if not text:
        return LOCKSTEP_TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = float('nan')
    if not 1e-3 <= value <= 1e6:  # the env node's range for lockstep_timeout
        raise ValueError(f'{LOCKSTEP_TIMEOUT_ENV}: expected seconds in [0.001, 1e6], '
                         f'got {text!r}')
    return value


def graph_params(spec: RunSpec, bag_dir: str | None, step_subscribers: int) -> dict:
    """The parameter file of a run: one section per node (ros__parameters)."""
    judged = spec.judged_levels
    # Realtime: every node runs on the env's /clock. Lockstep: no node but the env reads a
    # clock (decisions go by the tick and stamp in each message, the recorder's record time by
    # its own /clock subscription), so they leave /clock alone: a use_sim_time node takes
    # every /clock message in Python, one more callback per tick in each of them.
    sim_time = spec.mode != 'lockstep'
    common = {'use_sim_time': sim_time, 'seed': spec.seed}
    agent_common = dict(common, mode=spec.mode)
    env = dict(spec.sim_settings)  # the sim settings file, as the env node's parameters
    env.update({'use_sim_time': False, 'seed': spec.seed, 'world': spec.world_path,
                'episodes': spec.episodes, 'mode': spec.mode, 'rtf': float(spec.rtf),
                'battery': spec.battery_on, 'lockstep_timeout': lockstep_timeout(),
                'start_subscribers': step_subscribers})
    if spec.mode == 'lockstep':
        env['sensor_rate'] = LOCKSTEP_SENSOR_RATE
    if spec.max_steps is not None:
        env['max_steps'] = spec.max_steps
    params = {'env': env}
    settings = spec.agent_settings if spec.agent_config else None
    if spec.agent in ('random', 'flat'):
        params[spec.agent] = dict(agent_common, judged='tactician' in judged)
        if settings is not None and spec.agent == 'flat':
            params['flat'].update(settings.node_parameters('flat'))
    else:
        for level in LEVELS:
            params[level] = dict(agent_common, judged=level in judged, battery=spec.battery_on)
            if settings is not None:  # the agent settings file, as node parameters
                params[level].update(settings.node_parameters(level))
    for level in judged:  # the judge node takes j0, phi, rho, lower bound from the row
        params[f'judge_{level}'] = dict(common, level=level, preset=spec.judge_row)
        if spec.judge_settings.get(level):  # and the judge settings over it, all of them
            params[f'judge_{level}'].update(dataclasses.asdict(spec.judge_config_of(level)))
            options = spec.judge_options_of(level)
            if options.get('backup_action', 0) is None:
                options['backup_action'] = -1  # the node's "none / level default"
            params[f'judge_{level}'].update(options)
    _table_params(spec, params)
    if bag_dir is not None:
        params['recorder'] = {'use_sim_time': sim_time, 'output': os.path.abspath(bag_dir),
                              'preset': spec.preset}
    return {f'{NAMESPACE}/{name}': {'ros__parameters': values}
            for name, values in params.items()}


def _table_params(spec: RunSpec, params: dict) -> None:
    """Learnt tables (`--load-tables`, `--greedy`, `--freeze`) as node parameters: each
    learner and judge node its own file (`tables`), `greedy` and `freeze`; the nodes load and
    override as the in-process runner does (aj_bringup.tables, aj_agent.agent_config)."""
    if not (spec.tables or spec.greedy or spec.freeze):
        return
    from aj_bringup.tables import judge_files, learner_files
    files = learner_files(spec) if spec.tables else {}
    for level in ('flat',) + LEVELS:
        if level in params and spec.agent != 'random':
            params[level].update(greedy=spec.greedy, freeze=spec.freeze)
            if level in files:
                params[level]['tables'] = os.path.abspath(files[level])
    judges = judge_files(spec) if spec.tables else {}
    for level in spec.judged_levels:
        params[f'judge_{level}']['freeze'] = spec.freeze
        if level in judges:
            params[f'judge_{level}']['tables'] = os.path.abspath(judges[level])


def _child_env() -> dict:
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('PYTHONUNBUFFERED', '1')
    return env


def check_nodes(group: NodeGroup, out) -> None:
    """Restart a dead node that may be restarted (--respawn), else raise NodeDied naming
    the node, its exit code and the last lines of its log."""
    for node, code in group.dead():
        name = node.spec.name
        if node.spec.respawn and node.restarts < MAX_RESTARTS:
            node.restarts += 1
            out.write(f'warning: node {name!r} exited with code {code}'
                      f'{_signal_name(code)}; restarting it (restart {node.restarts} '
                      f'of at most {MAX_RESTARTS}; it starts afresh: a learner with '
                      f'empty tables, a judge with no state probabilities)\n')
            out.flush()
            node.start()
            continue
        if node.spec.respawn:
            why = f' (restarted {node.restarts} times: giving up)'
        elif name in NOT_RESPAWNED and any(n.spec.respawn for n in group.nodes):
            why = f' (--respawn never restarts the {name})'
        else:
            why = ''
        tail = '\n'.join(f'    {line}' for line in node.tail(10))
        raise NodeDied(f'node {name!r} exited with code {code}{_signal_name(code)}{why}; '
                       f'last log lines ({node.log_path}):\n{tail}')


def run_graph(spec: RunSpec, out: str | None = None, record: bool = True,
              respawn: bool = False, report: bool = True, stream=None) -> int:
    """Run the graph of `spec` until its episodes are done; return the exit status."""
    stream = sys.stdout if stream is None else stream
    spec.validate()
    from aj_bringup.batch import check_tables
    check_tables(spec)  # every table file loaded once, before any node starts
    name = f'{stamp()}_{spec.preset}'
    run_dir = out or os.path.join('runs', name)
    bag_dir = None
    if record:
        bag_dir = os.path.join(run_dir, 'bag') if out else os.path.join('bags', name)
    specs = prepare_graph(spec, run_dir, bag_dir, respawn)
    group = NodeGroup(specs, os.path.join(run_dir, 'logs'), env=_child_env())
    stream.write(f'aj run {spec.preset}: {spec.episodes} episodes, seed {spec.seed}, '
                 f'{spec.mode}, judges: {", ".join(spec.judged_levels) or "none"}; '
                 f'nodes: {", ".join(s.name for s in specs)}\n')
    stream.flush()
    from aj_bringup.ros.runner import Runner
    runner = Runner(spec, group, NAMESPACE, out=stream)
    status = 0
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        group.start()
        while not runner.done():
            runner.spin(0.05)
            check_nodes(group, stream)
        _catch_up(runner, group, bag_dir)  # let the recorder take the last messages
    except NodeDied as exc:
        stream.write(f'error: {exc}\n')
        fault = str(exc).split(';')[0]
        status = 1
        _catch_up(runner, group, bag_dir)
    except KeyboardInterrupt:
        stream.write('interrupted: stopping every node (the recorder last)\n')
        fault = 'interrupted'
        status = 130
        _catch_up(runner, group, bag_dir)
    finally:
        signal.signal(signal.SIGTERM, previous)
        runner.flush_progress()
        codes = group.stop(last=('recorder',))
        runner.close()
    meta = dict(spec.meta(), runner='graph', bag=bag_dir, exit_codes=codes,
                step_events=runner.ticks, ticks_per_second=round(runner.ticks_per_second(), 1),
                cpu_ms_per_tick=runner.cpu_per_tick())
    if status:
        meta['fault'] = fault
        stream.write(f'runner: {runner.received()} before the run ended; episodes.csv has the '
                     f'{len(runner.metrics.finished())} finished episodes\n')
        if bag_dir and codes.get('recorder') not in (0, None):
            stream.write(f'warning: the recorder did not close the bag (exit code '
                         f'{codes.get("recorder")}): recover it with `aj bag reindex {bag_dir}`'
                         f'\n')
    paths = runner.metrics.write(run_dir, meta=meta)
    if report and runner.metrics.finished():
        from aj_analysis.reporting import report_run
        paths += report_run(run_dir, stream=stream)
    stream.write(f'run folder: {run_dir}\n')
    if bag_dir:
        stream.write(f'bag: {bag_dir}\n')
    for path in paths:
        stream.write(f'  {path}\n')
    stream.flush()
    return status


def prepare_graph(spec: RunSpec, run_dir: str, bag_dir: str | None, respawn: bool = False,
                  runner: bool = True) -> list:
    """Create `run_dir`, write its parameter file (`params.yaml`) and return the NodeSpecs of
    the run: what `aj run` starts and what `launch/shrl.launch.py` hands to ros2 launch.
    `runner`: the env also waits for the runner's step subscription (False under ros2 launch,
    where there is no runner). ValueError if `bag_dir` exists (a bag is never overwritten)."""
    if bag_dir is not None and os.path.exists(bag_dir):
        raise ValueError(f'--out: {bag_dir} exists already; choose another folder')
    os.makedirs(run_dir, exist_ok=True)
    params_file = os.path.abspath(os.path.join(run_dir, 'params.yaml'))
    specs = graph_nodes(spec, params_file, bag_dir, respawn)
    subscribers = step_subscriber_count(specs, runner)
    with open(params_file, 'w') as f:
        yaml.safe_dump(graph_params(spec, bag_dir, subscribers), f, sort_keys=True)
    return specs


def step_subscriber_count(specs: list, runner: bool = True) -> int:
    """Subscribers of `step` the env waits for before the first episode: every agent and
    judge node, the recorder and (``runner``) the runner itself."""
    return sum(1 for s in specs if s.name != 'env') + int(runner)


def _catch_up(runner, group: NodeGroup, bag_dir: str | None) -> None:
    """Before the nodes are stopped: give a running recorder RECORDER_CATCH_UP seconds to
    receive what was sent, and every node NODE_SETTLE seconds to finish what it does after
    the last step (the env logs its command counts); a second Ctrl-C cuts it short."""
    seconds = NODE_SETTLE
    try:
        recorder = group['recorder']
    except KeyError:
        recorder = None
    if bag_dir is not None and recorder is not None and recorder.poll() is None:
        seconds = RECORDER_CATCH_UP
    try:
        settle(runner, seconds)
    except KeyboardInterrupt:
        pass


def settle(runner, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        runner.spin(0.05)


def _signal_name(code) -> str:
    """' (killed by SIGKILL)' for a negative exit code, else ''."""
    if code is None or code >= 0:
        return ''
    try:
        return f' (killed by {signal.Signals(-code).name})'
    except ValueError:
        return ''


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt
