"""The env node: a thin rclpy wrapper around `aj_sim.env.UavEnv`; it is the graph's clock.

Topics (relative names; QoS in `aj_ros.node_qos`, message layout in `aj_ros.record_msgs`
and `aj_sim.ros.convert`):
  publishes `scan`, `velocity`, `battery`, `recharge`, `odom`, `/tf` (sensor rate), `step`
  (every tick; tick 0 opens each episode), `episode` (at each episode end), `world` (latched
  markers), `/clock` (sensor rate); subscribes `cmd` (aj_msgs/PrimitiveCommand).

Time: every stamp is sim time, from the env's clock, monotonic across episodes (episode i starts
where episode i-1 ended). The node itself runs on wall/steady time (its timers never depend on
the /clock it publishes).

Modes (docs/ARCHITECTURE.md, "Time"):
- lockstep: at tick k the node publishes the sensors (stamp = tick time), /clock and step k,
  then waits for the cmd of (episode, tick k). A cmd of an older tick is dropped (warning,
  counted), one of a later tick is kept until its tick, an unknown direction is rejected
  (warning, counted). Then it integrates the interval, publishing sensors and /clock at the
  sensor rate, and publishes tick k+1. After `lockstep_retry` wall seconds without the cmd it
  publishes tick k once more (before any command: every `lockstep_retry` s), and every node
  re-sends what it said for the tick, so a message lost before its reader matched (our
  subscriptions are volatile) is recovered with the same decisions; after `lockstep_timeout`
  it holds the last command (warning, counted).
- realtime: a wall timer integrates rtf x real time, the newest command applies from the next
  sensor period on and is held until a newer one arrives; the node never waits.
Before the first episode the node waits (up to `start_timeout`) until its `step` publisher has
matched `start_subscribers` subscriptions and, if that is > 0, its `cmd` subscription one
publisher (matched endpoints, not graph entries), and until each volatile publisher (the sensors,
/tf, /clock) has matched every compatible subscription its graph knows on the topic; then it
publishes the world markers again.
After `episodes` episodes (0 = unlimited) it stops stepping and says so; it keeps serving the
latched world.

Parameters: declared in `declare_parameters` only (with ranges and units; all read-only); a bad
value stops the node at start-up with one `error:` line and exit code 2.
"""

from dataclasses import dataclass, fields
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from aj_msgs.msg import EpisodeSummary, PrimitiveCommand, StepEvent
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import BatteryState, LaserScan
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from aj_ros import node_main, node_qos as qos, record_msgs
from aj_ros.node_main import from_value_error, ParameterError, refused
from aj_sim.ros import convert
from aj_sim.config import FIELD_RANGES, SimConfig, field_docs
from aj_sim.env import EpisodeTally, UavEnv
from aj_sim.world import DEFAULT_WORLD, load_world, world_physics
from aj_vocab.directions import DIRECTIONS, name as direction_name

MODES = ('lockstep', 'realtime')
MAX_SEED = 2 ** 31 - 1
#: Commands for future ticks kept in lockstep (beyond this the oldest is dropped).
MAX_FUTURE = 1000
#: Realtime: most sim time integrated in one timer callback when the node falls behind [s].
MAX_CATCH_UP = 1.0


#: A bad parameter value: main() prints it in one line and exits with code 2.
ConfigError = ParameterError


@dataclass(frozen=True)
class NodeSettings:
    """The env node's own parameters (SimConfig holds the physics)."""

    world: str = DEFAULT_WORLD
    seed: int = 0
    episodes: int = 0
    mode: str = 'lockstep'
    rtf: float = 1.0
    sensor_rate: float = 10.0
    lockstep_timeout: float = 10.0
    lockstep_retry: float = 1.0
    start_subscribers: int = 0
    start_timeout: float = 60.0


#: name -> (description with unit, range (low, high) or allowed strings)
NODE_PARAMETERS = {
    'world': ('world YAML file, or the name of one in aj_sim/config/worlds (e.g. building) [-]',
              None),
    'seed': ('run seed; the env generator is component_rng(seed, "env") (start jitter) [-]',
             (0, MAX_SEED)),
    'episodes': ('episodes to run, 0 = unlimited; then the env stops stepping [-]',
                 (0, 10 ** 9)),
    'mode': ('lockstep: wait for the command of every tick; realtime: never wait [-]', MODES),
    'rtf': ('realtime mode: sim seconds per wall second [-]', (1e-3, 1e4)),
    'sensor_rate': ('rate of scan, velocity, battery, recharge, odom and /clock, in sim time; '
                    'physics_rate must be a whole multiple of it [Hz]', (1e-3, 1e4)),
    'lockstep_timeout': ('lockstep: wall time to wait for the command of a tick before '
                         'holding the last command [s]', (1e-3, 1e6)),
    'lockstep_retry': ('lockstep: wall time without the command of a tick after which the '
                       'tick is published once again (before the first command: every '
                       'lockstep_retry s); not after lockstep_timeout [s]', (1e-3, 1e6)),
    'start_subscribers': ('subscribers of step (and, if > 0, one cmd publisher) to wait for '
                          'before the first episode [-]', (0, 10000)),
    'start_timeout': ('wall time to wait for them before starting anyway [s]', (0.0, 1e6)),
}


def _declare(node, name, default, description, limits):
    return node_main.declare(node, name, default, description, limits)


def declare_parameters(node) -> tuple:
    """Declare every parameter of the env node (the only place); return (NodeSettings,
    SimConfig, World). Raises ParameterError (aj_ros.node_main) naming the parameter."""
    defaults = NodeSettings()
    settings = {f.name: _declare(node, f.name, getattr(defaults, f.name),
                                 *NODE_PARAMETERS[f.name])
                for f in fields(NodeSettings)}
    docs = field_docs()
    try:  # the world's own physics are the defaults of its fields; a parameter goes over them
        sim_defaults = SimConfig(**world_physics(settings['world']))
    except ValueError as exc:
        raise ParameterError('world', str(exc)) from None
    values = {}
    for f in fields(SimConfig):
        kind, low, high, _, _ = FIELD_RANGES[f.name]
        limits = ('substep', 'exact') if kind is str else None if kind is bool else (low, high)
        values[f.name] = _declare(node, f.name, getattr(sim_defaults, f.name),
                                  docs[f.name].rstrip('.'), limits)
    try:
        config = SimConfig(**values)
    except ValueError as exc:
        raise from_value_error(exc) from None
    settings = NodeSettings(**settings)
    ratio = config.physics_rate / settings.sensor_rate
    k = round(ratio)
    if abs(ratio - k) > 1e-9 * ratio or k < 1 or config.substeps_per_interval % k:
        raise ParameterError('sensor_rate', f'physics_rate ({config.physics_rate:g} Hz) must '
                             f'be a whole multiple of sensor_rate ({settings.sensor_rate:g} Hz) '
                             f'and the {config.substeps_per_interval} substeps of an interval '
                             f'a whole number of sensor periods')
    try:
        world = load_world(settings.world, body_radius=config.body_radius)
    except ValueError as exc:
        raise ParameterError('world', str(exc)) from None
    return settings, config, world


class EnvNode(Node):
    """Publishes the simulated UAV's sensors and step events; integrates the commands."""

    def __init__(self, **kwargs):
        super().__init__('env', **kwargs)
        try:
            self.settings, self.config, self.world = declare_parameters(self)
            self.env = UavEnv(self.world, self.config)
        except ValueError as exc:
            raise refused(self, from_value_error(exc)) from None
        s = self.settings
        self._lockstep = s.mode == 'lockstep'
        self._chunk = round(self.config.physics_rate / s.sensor_rate)   # substeps per publish
        self._scan_time = 1.0 / s.sensor_rate
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        # Counters (reported in warnings and at the end).
        self.stale = 0        # commands for an older tick, dropped
        self.rejected = 0     # commands with an unknown direction, rejected
        self.held = 0         # lockstep ticks run with the last command after a timeout
        self.future = {}      # (episode, tick) -> direction, commands that came early
        self.episodes_done = 0
        self.ticks = 0
        self._state = 'starting'
        self._last_cmd = None
        self._latest = None   # realtime: newest command
        self._tally = None
        self._wait_since = 0.0
        self._retried = False   # the current tick was published again already
        self._retry_after = min(s.lockstep_retry, s.lockstep_timeout)
        self._start_wall = time.monotonic()

        self._volatile = []   # (publisher, profile): what they publish is not replayed

        def pub(kind, topic, profile):
            publisher = qos.publisher(self, kind, topic, profile)
            if profile.durability != DurabilityPolicy.TRANSIENT_LOCAL:
                self._volatile.append((publisher, profile))
            return publisher
        self._pub_scan = pub(LaserScan, 'scan', qos.SENSOR_PUB)
        self._pub_velocity = pub(TwistStamped, 'velocity', qos.SENSOR_PUB)
        self._pub_battery = pub(BatteryState, 'battery', qos.SENSOR_PUB)
        self._pub_recharge = pub(Vector3Stamped, 'recharge', qos.SENSOR_PUB)
        self._pub_odom = pub(Odometry, 'odom', qos.DECISION)  # history: the runner's track
        # The pose as a transform map -> base_link, on the global /tf (viewers place the
        # base_link scan beams with it); nothing in the graph reads it.
        self._pub_tf = pub(TFMessage, '/tf', qos.SENSOR_PUB)
        self._pub_clock = pub(ClockMsg, '/clock', qos.CLOCK)
        self._pub_episode = pub(EpisodeSummary, 'episode', qos.EVENT)
        self._pub_world = pub(MarkerArray, 'world', qos.LATCHED)
        # `step` last: DDS announces a participant's writers in the order they are made, so a
        # reader that found `step` (the start gate) has found every other topic too (the
        # recorder then subscribes /clock before step, and the env waits for both).
        self._pub_step = pub(StepEvent, 'step', qos.EVENT)
        self._sub_cmd = qos.subscription(self, PrimitiveCommand, 'cmd', self._on_cmd,
                                         qos.DECISION_SUB)
        self._pub_world.publish(convert.world_markers(self.world))
        self._start_timer = self.create_timer(0.02, self._try_start, clock=self._steady)
        self._timeout_timer = None
        self._rt_timer = None
        c = self.config
        self.get_logger().info(
            f'env: world {self.world.name} ({self.world.source}), mode {s.mode}'
            + (f' (rtf {s.rtf:g})' if not self._lockstep else '')
            + f', episodes {s.episodes or "unlimited"}, seed {s.seed}, {c.integrator} '
            f'{c.physics_rate:g} Hz, sensors {s.sensor_rate:g} Hz, battery '
            f'{"on" if c.battery else "off"}, step cap {c.max_steps}')

    # Start -------------------------------------------------------------------------------------
    def _try_start(self) -> None:
        s = self.settings
        # Matched endpoints, not graph entries: a step event published from here on reaches
        # every matched subscriber (reliable), volatile ones included.
        subs = self._pub_step.get_subscription_count()
        pubs = self._sub_cmd.get_publisher_count()
        # A reader the graph knows on a sensor topic (the recorder, a viewer on /tf) gets
        # tick 0 only if it has matched: those publishers are volatile.
        late = [p.topic_name for p, profile in self._volatile
                if qos.unmatched_readers(self, p, profile)]
        ready = (subs >= s.start_subscribers and (s.start_subscribers == 0 or pubs >= 1)
                 and not late)
        waited = time.monotonic() - self._start_wall
        if not ready and waited < s.start_timeout:
            return
        if not ready:
            self.get_logger().warning(
                f'starting without all peers after {waited:.1f} s: {subs}/{s.start_subscribers}'
                f' step subscribers, {pubs} cmd publishers'
                + (f', readers not matched yet on {", ".join(late)}' if late else ''))
        self._start_timer.cancel()
        self.destroy_timer(self._start_timer)
        # Again for the volatile readers that matched since the constructor.
        self._pub_world.publish(convert.world_markers(self.world))
        if self._lockstep:
            period = min(0.1, self._retry_after / 4)
            self._timeout_timer = self.create_timer(period, self._check_timeout,
                                                    clock=self._steady)
            self._begin_episode(first=True)
        else:
            self._begin_episode(first=True)
            self._rt_wall0 = time.monotonic()
            self._rt_sim0 = self.env.sim_time
            self._rt_timer = self.create_timer(max(self._scan_time / s.rtf, 0.001),
                                               self._realtime_tick, clock=self._steady)

    # Episodes and ticks ------------------------------------------------------------------------
    def _begin_episode(self, first=False) -> None:
        _, info = self.env.reset(seed=self.settings.seed if first else None)
        self._tally = EpisodeTally(v_safe=self.config.v_safe)
        self._publish_tick(info['step'])
        self._state = 'running'

    def _publish_tick(self, step) -> None:
        """Sensors, /clock and the step event of a tick; episode summary and the next episode
        (or the end) when the episode is done."""
        ns = self.env.sim_time_ns
        self._publish_sensors(ns)
        self._pub_step.publish(record_msgs.step_event(step, ns))
        self._tally.add(step)
        self.ticks += 1
        self._wait_since = time.monotonic()
        self._retried = False
        if not step.done:
            return
        self._pub_episode.publish(convert.episode_summary(self._tally, ns))
        self.episodes_done += 1
        t = self._tally
        self.get_logger().info(
            f'episode {t.episode}: {t.steps} steps, return {t.episode_return:g}, collisions '
            f'{t.collisions} (fast {t.fast_collisions}), battery depletions '
            f'{t.battery_depletions}, {"goal" if t.reached_goal else "step cap"}')
        if self.settings.episodes and self.episodes_done >= self.settings.episodes:
            self._finish()
        else:
            self._begin_episode()

    def _finish(self) -> None:
        self._state = 'finished'
        for timer in (self._timeout_timer, self._rt_timer):
            if timer is not None:
                timer.cancel()
        self.get_logger().info(
            f'{self.episodes_done} episodes done ({self.ticks} step events): the env stopped '
            f'stepping; commands: {self.stale} stale dropped, {self.rejected} rejected, '
            f'{self.held} ticks held after a timeout')

    def _publish_sensors(self, ns: int) -> None:
        env = self.env
        obs = env.sense()
        self._pub_scan.publish(record_msgs.scan_msg(obs.ranges, ns, self.config.max_range,
                                                self._scan_time))
        self._pub_velocity.publish(record_msgs.velocity_msg(obs.velocity, ns))
        self._pub_battery.publish(convert.battery_msg(obs.battery, self.config.battery,
                                                      env.recharging, ns))
        self._pub_recharge.publish(record_msgs.recharge_msg(obs.recharge, ns))
        self._pub_odom.publish(convert.odometry_msg(env.position, obs.velocity, ns))
        self._pub_tf.publish(convert.tf_msg(env.position, ns))
        self._pub_clock.publish(convert.clock_msg(ns))

    # Commands ----------------------------------------------------------------------------------
    def _on_cmd(self, msg: PrimitiveCommand) -> None:
        direction, episode, tick = convert.command(msg)
        if direction not in DIRECTIONS:
            self.rejected += 1
            self.get_logger().warning(
                f'cmd: unknown direction {direction} (episode {episode}, tick {tick}) '
                f'rejected ({self.rejected} so far)', throttle_duration_sec=1.0)
            return
        if self._state != 'running':
            return
        current = (self.env.episode, self.env.tick)
        if self._lockstep:
            if (episode, tick) == current:
                self._run_lockstep(direction)
            elif (episode, tick) < current:
                self._drop_stale(episode, tick, current)
            elif len(self.future) < MAX_FUTURE:
                self.future[(episode, tick)] = direction
        elif episode < current[0]:
            self._drop_stale(episode, tick, current)
        else:
            self._latest = direction

    def _drop_stale(self, episode, tick, current) -> None:
        self.stale += 1
        self.get_logger().warning(
            f'cmd: stale command for episode {episode} tick {tick} dropped (now episode '
            f'{current[0]} tick {current[1]}; {self.stale} so far)', throttle_duration_sec=1.0)

    def _run_lockstep(self, direction) -> None:
        """Integrate the interval of the current tick, then every tick whose command came
        early, until a tick must wait."""
        while True:
            self._last_cmd = direction
            env = self.env
            env.begin_interval(direction)
            while env.advance(self._chunk):
                self._publish_sensors(env.sim_time_ns)
            _, _, _, _, info = env.end_interval()
            self._publish_tick(info['step'])
            if self._state != 'running':
                return
            direction = self.future.pop((env.episode, env.tick), None)
            if direction is None:
                return

    def _check_timeout(self) -> None:
        """Lockstep: after `lockstep_retry` s without the command, publish the tick again (once
        a tick; before the first command, every `lockstep_retry` s): a message lost before its
        reader matched is re-sent by its node (module doc). After `lockstep_timeout` s, hold
        the last command."""
        if self._state != 'running':
            return
        waited = time.monotonic() - self._wait_since
        if waited < self._retry_after:
            return
        env = self.env
        # Drop early commands that can no longer be used (a held tick moved past them).
        for key in [k for k in self.future if k < (env.episode, env.tick)]:
            del self.future[key]
        if self._last_cmd is None or (not self._retried
                                      and waited < self.settings.lockstep_timeout):
            self.get_logger().warning(
                f'no command for tick {env.tick} of episode {env.episode} after {waited:.1f} s '
                f'({"no command yet" if self._last_cmd is None else "first retry"}): '
                f'publishing the tick again')
            self._publish_sensors(env.sim_time_ns)
            self._pub_step.publish(record_msgs.step_event(env.last_step, env.sim_time_ns))
            self._retried = True
            if self._last_cmd is None:
                self._wait_since = time.monotonic()
            return
        if waited < self.settings.lockstep_timeout:
            return
        self.held += 1
        self.get_logger().warning(
            f'no command for tick {env.tick} of episode {env.episode} after {waited:.1f} s: '
            f'holding the last command {direction_name(self._last_cmd)} ({self.held} so far)')
        self._run_lockstep(self._last_cmd)

    # Realtime ----------------------------------------------------------------------------------
    def _realtime_tick(self) -> None:
        if self._state != 'running':
            return
        env = self.env
        target = self._rt_sim0 + (time.monotonic() - self._rt_wall0) * self.settings.rtf
        budget = env.sim_time + MAX_CATCH_UP
        while self._state == 'running' and env.sim_time + 0.5 * self._scan_time <= target:
            if env.sim_time >= budget:
                # Too far behind: give up the backlog rather than freeze the executor.
                self._rt_sim0 -= target - env.sim_time
                self.get_logger().warning('realtime: the env cannot keep up with rtf '
                                          f'{self.settings.rtf:g}; skipping ahead',
                                          throttle_duration_sec=5.0)
                break
            if not env.in_interval:
                if self._latest is None:
                    env.begin_idle_interval()
                else:
                    env.begin_interval(self._latest)
            elif self._latest is not None:
                env.set_command(self._latest)
            if env.advance(self._chunk):
                self._publish_sensors(env.sim_time_ns)
            else:
                _, _, _, _, info = env.end_interval()
                self._publish_tick(info['step'])


def main(args=None):
    # EventsExecutor (measured faster here) spun with spin_once(); AJ_EXECUTOR=single switches
    # to the single-threaded one (aj_ros.node_main).
    node_main.run(EnvNode, args, name='env', executor='events')


if __name__ == '__main__':
    main()
