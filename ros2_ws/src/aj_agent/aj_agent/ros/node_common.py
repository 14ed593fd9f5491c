"""Shared plumbing of the five agent nodes: parameters, subscriptions, publishing, main().

Every agent node is an :class:`AgentNode`: it declares its parameters here (one table, with
descriptions, units and ranges, all read-only), builds its level's core from a validated config
dataclass and wraps it in the level's driver (:mod:`aj_agent.sync`, pure logic), then only
translates messages to driver calls and the driver's outputs back to messages. A bad parameter
value ends the node at start-up with one line ``error: <node>: parameter '<name>': <reason>``
and exit code 2 (:mod:`aj_ros.node_main`, shared with the env and judge nodes).

Topics (relative; the graph runner puts them in ``/aj`` and remaps ``<level>/proposed`` onto the
consumer when the level has no judge):

============ ======================================================= ==========================
node         subscribes                                              publishes
============ ======================================================= ==========================
random       step [, tactician/verdict]                              tactician/proposed
flat         scan, velocity, step [, tactician/verdict]              tactician/proposed
tactician    scan, velocity, recharge, step, strategy                tactician/proposed,
             [, tactician/verdict]                                   tactician/status
strategist   scan, velocity, recharge, step, tactician/status,       strategist/proposed,
             root_option [, strategist/verdict]                      strategist/status
root         recharge, step, strategist/status [, root/verdict]      root/proposed
============ ======================================================= ==========================

Every node subscribes ``step`` (the env waits for all step subscribers before the first
episode); the battery level of a tick is taken from its step event. Time: the nodes run on sim
time (``use_sim_time``, set by the runner); in realtime mode the primitive-level node decides on
a timer of ``command_interval`` seconds of sim time.
"""

from __future__ import annotations

import dataclasses
import inspect
import re

from rclpy.node import Node

from aj_agent.ros import convert
from aj_agent.agent_config import evaluation_overrides
from aj_agent.sarsa import SarsaConfig
from aj_ros import node_main, node_qos as qos, record_msgs
from aj_ros.node_main import from_value_error, ParameterError, refused

MODES = ('lockstep', 'realtime')
MAX_SEED = 2 ** 31 - 1

#: A bad parameter value: run() prints it in one line (aj_ros.node_main) and exits with code 2.
ConfigError = ParameterError


# -- parameter table ---------------------------------------------------------------------------
#: Ranges of the config fields (inclusive; the dataclass validate() checks open ends, array
#: contents and cross-field rules). Descriptions come from the dataclasses' field comments.
FIELD_RANGES = {
    'alpha': (0.0, 1.0), 'gamma': (0.0, 1.0), 'epsilon': (0.0, 1.0),
    'proposed_factor': (0.0, 1.0),
    'stationary_speed': (0.0, 10.0), 'step_cap': (1, 1_000_000),
    'subgoal_reward': (-1e6, 1e6), 'bounce_penalty': (-1e6, 0.0),
    'full_battery': (0.0, 100.0),
    'recharge_cap': (1, 1_000_000), 'recharge_speed': (0.0, 10.0),
    'recharge_gain': (0.0, 100.0), 'landmark_cell': (0.0, 100.0), 'landmark_cells': (1, 1000),
    'history': (1, 3),
    'subgoal_range': (0.0, 100.0), 'max_strategies': (1, 1_000_000),
    'report_gamma': (0.0, 1.0), 'command_interval': (1e-3, 3600.0), 'seed': (0, MAX_SEED),
}


def field_comments(cls) -> dict:
    """Field name -> its ``#:`` comment in the dataclass source (the one-line docs)."""
    docs, pending = {}, []
    for line in inspect.getsource(cls).splitlines():
        stripped = line.strip()
        if stripped.startswith('#:'):
            pending.append(stripped[2:].strip())
            continue
        match = re.match(r'(\w+)\s*:', stripped)
        if match and pending:
            docs[match.group(1)] = ' '.join(pending)
        pending = []
    return docs


def declare(node: Node, name: str, default, description: str):
    """Declare one read-only parameter, in the range FIELD_RANGES gives its name (if any);
    ParameterError (one line) on a wrong type or range."""
    return node_main.declare(node, name, default, description, FIELD_RANGES.get(name))


def declare_config(node: Node, cls, defaults=None):
    """Declare one parameter per field of a config dataclass (SarsaConfig fields flattened:
    alpha, gamma, epsilon) and return the validated config. ConfigError on a bad value."""
    defaults = defaults if defaults is not None else cls()
    docs = {**field_comments(SarsaConfig), **field_comments(cls)}
    values = {}
    for f in dataclasses.fields(cls):
        default = getattr(defaults, f.name)
        if isinstance(default, SarsaConfig):
            sub = {g.name: declare(node, g.name, getattr(default, g.name), docs[g.name])
                   for g in dataclasses.fields(SarsaConfig)}
            # greedy / freeze (AgentNode) over the declared values, as aj run --greedy --freeze
            sub.update(evaluation_overrides(getattr(node, 'greedy', False),
                                            getattr(node, 'freeze', False)))
            values[f.name] = SarsaConfig(**sub)
        else:
            values[f.name] = declare(node, f.name, default, docs.get(f.name, f.name))
    try:
        return cls(**values).validate()
    except ValueError as exc:
        raise from_value_error(exc) from None


# -- the node ------------------------------------------------------------------------------------
class AgentNode(Node):
    """One agent level as a node: parameters -> core -> driver; messages <-> driver calls.

    Subclasses (the ``*_node.py`` modules) give ``level`` (the topic prefix), ``configure()``
    (declare the level's own parameters, return the driver) and the extra subscriptions.
    """

    #: Topic prefix: 'tactician' for random / flat / tactician, else the level.
    topic_level = 'tactician'
    #: Proposal message type and its conversion ('command' or 'option').
    proposal_kind = 'command'
    #: Level code of OptionChoice proposals ('strategist' / 'root').
    option_level = None

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        try:
            self.seed = declare(self, 'seed', 0, 'run seed; the generator is '
                                'component_rng(seed, "<level>") [-]')
            self.judged = declare(self, 'judged', False, 'a judge sits at this level: wait for '
                                  'the verdict of tick k before learning from k -> k+1 [-]')
            self.mode = declare(self, 'mode', 'lockstep', 'lockstep: decide once every input '
                                'of the tick is held; realtime: decide on a sim-time timer '
                                'with the newest inputs [-]')
            if self.mode not in MODES:
                raise ParameterError('mode', f'must be one of {", ".join(MODES)}, '
                                     f'got {self.mode!r}')
            self.command_interval = declare(self, 'command_interval', 1.0,
                                            'realtime mode: decision period in sim time [s]')
            self.tables = ''
            if self.learns:
                self.tables = declare(self, 'tables', '', 'Q table file to start from (q_<level>'
                                      '.npz of `aj experiment --save-tables`); empty: a fresh '
                                      'table [-]')
                self.greedy = declare(self, 'greedy', False, 'epsilon 0: always the greedy '
                                      'action (overrides epsilon) [-]')
                self.freeze = declare(self, 'freeze', False, 'alpha 0: no learning updates, '
                                      'the table stays as loaded (overrides alpha) [-]')
            self.driver = self.configure()
            if self.tables:
                try:
                    self.driver.core.load(self.tables)  # the core's own check and load
                except ValueError as exc:
                    raise ParameterError('tables', str(exc)) from None
        except ParameterError as exc:
            raise refused(self, exc) from None
        from aj_msgs.msg import JudgeVerdict, OptionChoice, PrimitiveCommand, StepEvent
        from geometry_msgs.msg import TwistStamped, Vector3Stamped
        from sensor_msgs.msg import LaserScan
        self._OptionChoice = OptionChoice
        lockstep = self.mode == 'lockstep'
        sensor_qos = qos.LOCKSTEP_SENSOR if lockstep else qos.SENSOR
        needs = self.driver.sensors.needs
        # Sensors before the step subscription: the env waits for step subscribers only.
        if 'scan' in needs:
            self.subscribe(LaserScan, 'scan', self._on_scan, sensor_qos)
        if 'velocity' in needs:
            self.subscribe(TwistStamped, 'velocity', self._on_velocity, sensor_qos)
        if 'recharge' in needs:
            self.subscribe(Vector3Stamped, 'recharge', self._on_recharge, sensor_qos)
        if self.judged:
            self.subscribe(JudgeVerdict, f'{self.topic_level}/verdict', self._on_verdict)
        proposal_type = PrimitiveCommand if self.proposal_kind == 'command' else OptionChoice
        self._pub_proposed = qos.publisher(self, proposal_type, f'{self.topic_level}/proposed',
                                           qos.COMMAND)
        self._pub_status = None
        if self.has_status:
            self._pub_status = qos.publisher(self, OptionChoice, f'{self.topic_level}/status',
                                             qos.EVENT)
        self.subscribe_inputs(OptionChoice)
        self.subscribe(StepEvent, 'step', self._on_step)
        if not lockstep and self.timer_driven:
            self.create_timer(self.command_interval, self._on_timer)
        self.get_logger().info(
            f'{name}: seed {self.seed}, mode {self.mode}, judged {self.judged}'
            + self.describe())
        if self.tables:
            self.get_logger().info(f'{name}: loaded tables {self.tables}, greedy '
                                   f'{self.greedy}, freeze {self.freeze}')

    # -- subclass interface -----------------------------------------------------------------
    #: Publishes a status topic (tactician, strategist).
    has_status = False
    #: Decides on the realtime timer (random, flat, tactician).
    timer_driven = True
    #: Has Q tables: declares ``tables``, ``greedy`` and ``freeze`` (all but random).
    learns = True

    def configure(self):
        raise NotImplementedError

    def subscribe_inputs(self, option_type) -> None:
        """Extra subscriptions of the level (strategy, statuses, root option)."""

    def subscribe(self, msg_type, topic, callback, profile=qos.DECISION_SUB):
        """A subscription with the incompatible-QoS event logged (aj_ros.node_qos); decision
        topics by default."""
        return qos.subscription(self, msg_type, topic, callback, profile)

    def describe(self) -> str:
        return ''

    # -- callbacks --------------------------------------------------------------------------
    def _on_scan(self, msg) -> None:
        self._emit(self.driver.on_sensor('scan', record_msgs.stamp_ns(msg.header.stamp),
                                         record_msgs.ranges_from_scan(msg)))

    def _on_velocity(self, msg) -> None:
        self._emit(self.driver.on_sensor('velocity', record_msgs.stamp_ns(msg.header.stamp),
                                         record_msgs.velocity_from_msg(msg)))

    def _on_recharge(self, msg) -> None:
        self._emit(self.driver.on_sensor('recharge', record_msgs.stamp_ns(msg.header.stamp),
                                         record_msgs.recharge_from_msg(msg)))

    def _on_step(self, msg) -> None:
        self._emit(self.driver.on_step(record_msgs.stamp_ns(msg.header.stamp),
                                       record_msgs.step_info(msg)))

    def _on_lower_status(self, msg) -> None:
        """The status of the level below (an ended option: the strategist's of the tactician,
        the root's of the strategist)."""
        self._emit(self.driver.on_status(record_msgs.stamp_ns(msg.header.stamp),
                                         convert.termination_from_msg(msg)))

    def _on_verdict(self, msg) -> None:
        try:
            verdict = record_msgs.verdict_from_msg(msg)
        except ValueError as exc:
            self.get_logger().warning(f'verdict dropped: {exc}')
            return
        self._emit(self.driver.on_verdict(verdict))

    def _on_timer(self) -> None:
        self._emit(self.driver.on_timer(self.get_clock().now().nanoseconds))

    def _emit(self, outs) -> None:
        for out in outs:
            stamp = record_msgs.time_msg(out.stamp)
            if out.kind == 'status':
                self._pub_status.publish(convert.termination_to_msg(out.payload, out.stamp))
            elif self.proposal_kind == 'command':
                self._pub_proposed.publish(record_msgs.command_from_proposal(out.payload, stamp))
            else:
                self._pub_proposed.publish(record_msgs.option_from_proposal(
                    out.payload, self.option_level, stamp))
        while self.driver.warnings:
            self.get_logger().warning(self.driver.warnings.pop(0))


def run(node_class, args=None) -> None:
    """The Jazzy entry point, shared with every node: aj_ros.node_main.run (exit 2
    with one line on a bad parameter). Spins rclpy's EventsExecutor (with spin_once(); about
    half the CPU time per message of the single-threaded executor, docs/benchmarks.md);
    AJ_EXECUTOR=single switches back."""
    node_main.run(node_class, args, executor='events')
