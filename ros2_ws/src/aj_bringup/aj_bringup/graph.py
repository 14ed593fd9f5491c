"""`aj run`: start the node graph of a preset as real processes, record it, report it.

What a launch file would do, in Python: every node is its executable (`ros2 run` paths) started
with `--ros-args`, a generated parameter file (`<run>/params.yaml`) and remaps. Where a level has
a judge its actor publishes `<level>/proposed`, the judge node passes the judged action on to the
level's consumer and publishes `<level>/verdict`; where it has none, `<level>/proposed` is
remapped straight onto the consumer's topic. Same topics, types and rates either way.

The runner is itself a node (`/aj/aj_runner`): it counts the run's step events and verdicts with
the same `RunMetrics` as the in-process runner, prints progress after each episode, notices a
node that dies (name, exit code, last log lines), and on Ctrl-C stops every node cleanly, the
recorder last so the bag keeps everything the others said.
"""

import os
import signal
import sys
import time

import yaml

from aj_bringup.metrics import RunMetrics
from aj_bringup.presets import LEVELS, RunSpec
from aj_bringup.procs import NodeGroup, NodeSpec

NAMESPACE = '/aj'
#: Consumer of each level's output when the level has no judge.
CONSUMER = {'tactician': 'cmd', 'strategist': 'strategy', 'root': 'root_option'}
#: Wall seconds the env waits for a command in lockstep before it holds the last one.
LOCKSTEP_TIMEOUT = 10.0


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
        nodes.append(NodeSpec('recorder', 'aj_bringup', 'recorder', NAMESPACE, params_file))
    for node in nodes:
        node.respawn = respawn and node.name != 'recorder'
    return nodes


def graph_params(spec: RunSpec, bag_dir: str | None, step_subscribers: int) -> dict:
    """The parameter file of a run: one section per node (ros__parameters)."""
    judged = spec.judged_levels
    common = {'use_sim_time': True, 'seed': spec.seed}
    env = {'use_sim_time': False, 'seed': spec.seed, 'world': spec.world_path,
           'episodes': spec.episodes, 'mode': spec.mode, 'rtf': float(spec.rtf),
           'battery': spec.battery_on, 'lockstep_timeout': LOCKSTEP_TIMEOUT,
           'start_subscribers': step_subscribers}
    if spec.max_steps is not None:
        env['max_steps'] = spec.max_steps
    params = {'env': env}
    if spec.agent in ('random', 'flat'):
        params[spec.agent] = dict(common, judged='tactician' in judged)
    else:
        for level in LEVELS:
            params[level] = dict(common, judged=level in judged, battery=spec.battery_on)
    for level in judged:  # the judge node takes j0, phi, rho, lower bound from the row
        params[f'judge_{level}'] = dict(common, level=level, preset=spec.judge_row)
    if bag_dir is not None:
        params['recorder'] = {'use_sim_time': True, 'output': os.path.abspath(bag_dir),
                              'preset': spec.preset}
    return {f'{NAMESPACE}/{name}': {'ros__parameters': values}
            for name, values in params.items()}


def _child_env() -> dict:
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('PYTHONUNBUFFERED', '1')
    return env


class Runner:
    """The runner node: counts the run, prints progress, watches the processes."""

    def __init__(self, spec: RunSpec, group: NodeGroup, out=sys.stdout):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from aj_msgs.msg import JudgeVerdict, StepEvent
        from aj_bringup.qos import EVENT

        self.spec, self.group, self.out = spec, group, out
        self.metrics = RunMetrics()
        self.context = Context()
        rclpy.init(context=self.context, args=['--ros-args', '-r', f'__ns:={NAMESPACE}'])
        self.node = rclpy.create_node('aj_runner', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.node.create_subscription(StepEvent, 'step', self._on_step, EVENT)
        for level in spec.judged_levels:
            self.node.create_subscription(JudgeVerdict, f'{level}/verdict',
                                          lambda msg, lv=level: self.metrics.on_verdict(lv, msg),
                                          EVENT)
        self.started = time.monotonic()
        self.ticks = 0

    def _on_step(self, msg) -> None:
        self.ticks += 1
        self.metrics.on_step(msg)
        if msg.done:
            row = self.metrics.episodes[msg.episode]
            rate = self.ticks / max(time.monotonic() - self.started, 1e-9)
            self.out.write(f'episode {row.episode + 1}/{self.spec.episodes}: steps {row.steps}, '
                           f'return {row.ret:.1f}, collisions {row.collisions} '
                           f'(fast {row.fast_collisions}), interjections {row.interjections}, '
                           f'battery depletions {row.battery_depletions}'
                           f'{"" if row.reached_goal else ", step cap"} | {rate:,.0f} ticks/s\n')
            self.out.flush()

    def done(self) -> bool:
        return len(self.metrics.finished()) >= self.spec.episodes

    def spin(self, seconds: float) -> None:
        self.executor.spin_once(timeout_sec=seconds)

    def check_nodes(self) -> None:
        for node, code in self.group.dead():
            if node.spec.respawn:
                node.restarts += 1
                self.out.write(f'warning: node {node.spec.name!r} exited with code {code}; '
                               f'restarting it (restart {node.restarts})\n')
                node.start()
                continue
            tail = '\n'.join(f'    {line}' for line in node.tail(10))
            raise NodeDied(f'node {node.spec.name!r} exited with code {code}; last log lines '
                           f'({node.log_path}):\n{tail}')

    def close(self) -> None:
        import rclpy
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def run_graph(spec: RunSpec, out: str | None = None, record: bool = True,
              respawn: bool = False, report: bool = True, stream=sys.stdout) -> int:
    """Run the graph of `spec` until its episodes are done; return the exit status."""
    spec.validate()
    name = f'{stamp()}_{spec.preset}'
    run_dir = out or os.path.join('runs', name)
    bag_dir = None
    if record:
        bag_dir = os.path.join(run_dir, 'bag') if out else os.path.join('bags', name)
        if os.path.exists(bag_dir):
            raise ValueError(f'--out: {bag_dir} exists already; choose another folder')
    os.makedirs(run_dir, exist_ok=True)
    params_file = os.path.abspath(os.path.join(run_dir, 'params.yaml'))
    specs = graph_nodes(spec, params_file, bag_dir, respawn)
    subscribers = step_subscriber_count(specs)
    with open(params_file, 'w') as f:
        yaml.safe_dump(graph_params(spec, bag_dir, subscribers), f, sort_keys=True)
    group = NodeGroup(specs, os.path.join(run_dir, 'logs'), env=_child_env())
    stream.write(f'aj run {spec.preset}: {spec.episodes} episodes, seed {spec.seed}, '
                 f'{spec.mode}, judges: {", ".join(spec.judged_levels) or "none"}; '
                 f'nodes: {", ".join(s.name for s in specs)}\n')
    stream.flush()
    runner = Runner(spec, group, out=stream)
    status = 0
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        group.start()
        while not runner.done():
            runner.spin(0.05)
            runner.check_nodes()
        settle(runner, 1.0)  # let the recorder take the last messages
    except NodeDied as exc:
        stream.write(f'error: {exc}\n')
        status = 1
    except KeyboardInterrupt:
        stream.write('interrupted: stopping every node (the recorder last)\n')
        status = 130
    finally:
        signal.signal(signal.SIGTERM, previous)
        codes = group.stop(last=('recorder',))
        runner.close()
    meta = dict(spec.meta(), runner='graph', bag=bag_dir, exit_codes=codes)
    paths = runner.metrics.write(run_dir, meta=meta)
    if report and runner.metrics.finished():
        from aj_bringup.reporting import report_run
        paths += report_run(run_dir, stream=stream)
    stream.write(f'run folder: {run_dir}\n')
    if bag_dir:
        stream.write(f'bag: {bag_dir}\n')
    for path in paths:
        stream.write(f'  {path}\n')
    stream.flush()
    return status


def step_subscriber_count(specs: list) -> int:
    """Subscribers of `step` the env waits for before the first episode: every agent and
    judge node, the recorder and the runner itself."""
    return sum(1 for s in specs if s.name != 'env') + 1


def settle(runner: Runner, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        runner.spin(0.05)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt
