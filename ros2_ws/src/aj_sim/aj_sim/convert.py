"""Core records <-> messages for the env node and its consumers (beside the node; the core never
imports messages).

Conventions (REP-103, REP-117):
- `scan` (sensor_msgs/LaserScan, frame `base_link`, whose axes are the map's: the UAV does not
  rotate): 4 beams, angle_min 0, angle_increment pi/2, beam order +x, +y, -x, -y (right, up,
  left, down); the core's `Observation.ranges` order is (up, right, down, left). Ranges are
  measured from the body surface (0 at contact, so range_min = 0) and capped at range_max =
  max_range (a capped beam reads exactly range_max: "nothing nearer", never +Inf).
- `velocity` (TwistStamped, frame `map`): linear.x, linear.y [m/s].
- `battery` (BatteryState, frame `base_link`): percentage in 0..1; power_supply_status CHARGING
  inside the recharge zone, DISCHARGING outside, FULL when the battery model is off. Agents take
  the exact level [%] from StepEvent.battery (float32, equal to the core's value).
- `recharge` (Vector3Stamped, frame `map`): (dx, dy, 0) from the UAV to the recharge point [m].
- `odom` (Odometry, frame `map`, child `base_link`): ground truth for viewers and tests.
- `/tf` (tf2_msgs/TFMessage): the same pose as the transform map -> base_link, for viewers.
- `step` (aj_msgs/StepEvent) mirrors `aj_vocab.records.StepInfo`; `episode` (EpisodeSummary) mirrors
  `aj_sim.env.EpisodeTally`.
Every message of tick k is stamped with the sim time of tick k; the sensor messages of tick k
are published before its step event, so a consumer pairs them by stamp.
"""

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped, TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, LaserScan
from std_msgs.msg import ColorRGBA
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from aj_msgs.msg import EpisodeSummary, PrimitiveCommand, StepEvent
from aj_sim.env import EpisodeTally
from aj_vocab.records import Observation, StepInfo

MAP_FRAME = 'map'
BODY_FRAME = 'base_link'
#: LaserScan beam i <- Observation.ranges[SCAN_ORDER[i]]: right, up, left, down.
SCAN_ORDER = (1, 0, 3, 2)
#: Observation.ranges[j] <- LaserScan beam OBS_ORDER[j]: up, right, down, left.
OBS_ORDER = (1, 0, 3, 2)
#: Height of the wall markers [m] (the world is 2-D; only for viewers).
WALL_HEIGHT = 2.5


# Time -------------------------------------------------------------------------------------------
def time_msg(ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(stamp: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def clock_msg(ns: int) -> Clock:
    return Clock(clock=time_msg(ns))


# Step events ------------------------------------------------------------------------------------
def step_event(step: StepInfo, ns: int = None) -> StepEvent:
    """StepEvent from a StepInfo; stamp from `ns`, else from step.sim_time."""
    msg = StepEvent()
    msg.header.stamp = time_msg(round(step.sim_time * 1e9) if ns is None else ns)
    msg.header.frame_id = MAP_FRAME
    msg.tick = step.tick
    msg.episode = step.episode
    msg.command = step.command
    msg.reward = step.reward
    msg.collision = step.collision
    msg.collisions = step.collisions
    msg.impact_speed = step.impact_speed
    msg.impact_speeds = list(step.impact_speeds)
    msg.impact_normal_speeds = list(step.impact_normal_speeds)
    msg.impact_walls = list(step.impact_walls)
    msg.goal_reached = step.goal_reached
    msg.battery_depleted = step.battery_depleted
    msg.battery = step.battery
    msg.recharging = step.recharging
    msg.done = step.done
    msg.truncated = step.truncated
    msg.velocity_x = step.velocity_x
    msg.velocity_y = step.velocity_y
    return msg


def step_info(msg: StepEvent) -> StepInfo:
    """StepInfo from a StepEvent (exact: the core's float fields are float32 already)."""
    return StepInfo(
        tick=int(msg.tick), episode=int(msg.episode), command=int(msg.command),
        reward=float(msg.reward), collision=bool(msg.collision), collisions=int(msg.collisions),
        impact_speed=float(msg.impact_speed),
        impact_speeds=tuple(float(v) for v in msg.impact_speeds),
        impact_normal_speeds=tuple(float(v) for v in msg.impact_normal_speeds),
        impact_walls=tuple(int(w) for w in msg.impact_walls),
        goal_reached=bool(msg.goal_reached), battery_depleted=bool(msg.battery_depleted),
        battery=float(msg.battery), recharging=bool(msg.recharging), done=bool(msg.done),
        truncated=bool(msg.truncated), sim_time=stamp_ns(msg.header.stamp) / 1e9,
        velocity_x=float(msg.velocity_x), velocity_y=float(msg.velocity_y))


def episode_summary(tally: EpisodeTally, ns: int) -> EpisodeSummary:
    msg = EpisodeSummary()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = MAP_FRAME
    msg.episode = tally.episode
    msg.steps = tally.steps
    msg.episode_return = float(tally.episode_return)
    msg.collisions = tally.collisions
    msg.fast_collisions = tally.fast_collisions
    msg.v_safe = float(tally.v_safe)
    msg.battery_depletions = tally.battery_depletions
    msg.reached_goal = tally.reached_goal
    msg.sim_time = float(tally.sim_time)
    return msg


def command(msg: PrimitiveCommand) -> tuple:
    """(direction, episode, tick) of a command."""
    return int(msg.direction), int(msg.episode), int(msg.tick)


def command_msg(direction: int, episode: int, tick: int, ns: int = 0) -> PrimitiveCommand:
    msg = PrimitiveCommand()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = MAP_FRAME
    msg.direction = int(direction)
    msg.episode = int(episode)
    msg.tick = int(tick)
    msg.option = PrimitiveCommand.NO_OPTION
    return msg


# Sensors ----------------------------------------------------------------------------------------
def scan_msg(ranges, ns: int, max_range: float, scan_time: float = 0.0) -> LaserScan:
    """LaserScan from Observation.ranges (up, right, down, left)."""
    msg = LaserScan()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = BODY_FRAME
    msg.angle_min = 0.0
    msg.angle_increment = math.pi / 2
    msg.angle_max = 3 * math.pi / 2
    msg.time_increment = 0.0
    msg.scan_time = float(scan_time)
    msg.range_min = 0.0
    msg.range_max = float(max_range)
    msg.ranges = [float(ranges[j]) for j in SCAN_ORDER]
    return msg


def ranges_from_scan(msg: LaserScan) -> tuple:
    """Observation.ranges order (up, right, down, left) from a 4-beam LaserScan."""
    if len(msg.ranges) != 4:
        raise ValueError(f'expected a 4-beam scan, got {len(msg.ranges)} beams')
    return tuple(float(msg.ranges[i]) for i in OBS_ORDER)


def velocity_msg(velocity, ns: int) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = MAP_FRAME
    msg.twist.linear.x = float(velocity[0])
    msg.twist.linear.y = float(velocity[1])
    return msg


def velocity_from_msg(msg: TwistStamped) -> tuple:
    return (msg.twist.linear.x, msg.twist.linear.y)


def battery_msg(level: float, enabled: bool, recharging: bool, ns: int) -> BatteryState:
    msg = BatteryState()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = BODY_FRAME
    nan = math.nan
    msg.voltage = msg.temperature = msg.current = nan
    msg.charge = msg.capacity = msg.design_capacity = nan
    msg.percentage = float(level) / 100.0
    if not enabled:
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_FULL
    elif recharging:
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_CHARGING
    else:
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    msg.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_UNKNOWN
    msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN
    msg.present = True
    return msg


def recharge_msg(vector, ns: int) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = MAP_FRAME
    msg.vector.x = float(vector[0])
    msg.vector.y = float(vector[1])
    return msg


def odometry_msg(position, velocity, ns: int) -> Odometry:
    msg = Odometry()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = MAP_FRAME
    msg.child_frame_id = BODY_FRAME
    msg.pose.pose.position.x = float(position[0])
    msg.pose.pose.position.y = float(position[1])
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x = float(velocity[0])   # base_link is parallel to map
    msg.twist.twist.linear.y = float(velocity[1])
    return msg


def tf_msg(position, ns: int) -> TFMessage:
    """The UAV's pose as one transform map -> base_link (/tf): the odom position, no rotation
    (base_link is parallel to map)."""
    t = TransformStamped()
    t.header.stamp = time_msg(ns)
    t.header.frame_id = MAP_FRAME
    t.child_frame_id = BODY_FRAME
    t.transform.translation.x = float(position[0])
    t.transform.translation.y = float(position[1])
    t.transform.rotation.w = 1.0
    return TFMessage(transforms=[t])


def observation(scan: LaserScan, velocity: TwistStamped, recharge: Vector3Stamped,
                battery: float) -> Observation:
    """The core's Observation from the tick's messages; `battery` [%] from StepEvent.battery."""
    return Observation(ranges=ranges_from_scan(scan), velocity=velocity_from_msg(velocity),
                       battery=float(battery), recharge=(recharge.vector.x, recharge.vector.y))


# World markers ----------------------------------------------------------------------------------
def _color(r, g, b, a=1.0) -> ColorRGBA:
    return ColorRGBA(r=float(r), g=float(g), b=float(b), a=float(a))


def _box(ns, i, rect, z, height, color) -> Marker:
    x0, y0, x1, y1 = rect
    m = Marker()
    m.header.frame_id = MAP_FRAME
    m.ns, m.id, m.type, m.action = ns, i, Marker.CUBE, Marker.ADD
    m.pose.position.x, m.pose.position.y = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    m.pose.position.z = z
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = x1 - x0, y1 - y0, height
    m.color = color
    m.frame_locked = True
    return m


def world_markers(world) -> MarkerArray:
    """The walls (ns 'walls'), the border walls ('border', 0.2 m thick outside the map), the goal
    region ('goal'), the recharge zone ('recharge') and the start ('start'), in frame map."""
    out = MarkerArray()
    grey = _color(0.55, 0.55, 0.6)
    for i, w in enumerate(world.walls):
        out.markers.append(_box('walls', i, w, 0.5 * WALL_HEIGHT, WALL_HEIGHT, grey))
    width, height = world.size
    t = 0.2
    border = [(-t, -t, 0.0, height + t), (width, -t, width + t, height + t),
              (0.0, -t, width, 0.0), (0.0, height, width, height + t)]
    for i, w in enumerate(border):
        out.markers.append(_box('border', i, w, 0.5 * WALL_HEIGHT, WALL_HEIGHT,
                                _color(0.3, 0.3, 0.35)))
    out.markers.append(_box('goal', 0, world.goal, 0.01, 0.02, _color(0.1, 0.8, 0.2, 0.6)))
    px, py = world.recharge_position
    r = world.recharge_radius
    m = _box('recharge', 0, (px - r, py - r, px + r, py + r), 0.01, 0.02,
             _color(1.0, 0.8, 0.1, 0.6))
    m.type = Marker.CYLINDER
    out.markers.append(m)
    sx, sy = world.start
    m = _box('start', 0, (sx - 0.2, sy - 0.2, sx + 0.2, sy + 0.2), 0.2, 0.4,
             _color(0.2, 0.4, 1.0, 0.8))
    m.type = Marker.SPHERE
    out.markers.append(m)
    return out
