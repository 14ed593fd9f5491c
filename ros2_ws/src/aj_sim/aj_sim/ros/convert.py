"""The env node's own messages (beside the node; the core never imports messages). The
messages of the shared records (`step`, `scan`, `velocity`, `recharge`, time stamps) are
converted by aj_ros.record_msgs, which every node shares.

Conventions (REP-103, REP-117):
- `battery` (BatteryState, frame `base_link`): percentage in 0..1; power_supply_status CHARGING
  inside the recharge zone, DISCHARGING outside, FULL when the battery model is off. Agents take
  the exact level [%] from StepEvent.battery (float32, equal to the core's value).
- `odom` (Odometry, frame `map`, child `base_link`): ground truth for viewers and tests.
- `/tf` (tf2_msgs/TFMessage): the same pose as the transform map -> base_link, for viewers.
- `episode` (EpisodeSummary) mirrors `aj_sim.env.EpisodeTally`; `/clock`; `cmd`
  (PrimitiveCommand) as the env reads it; `world` (MarkerArray) for viewers.
Every message of tick k is stamped with the sim time of tick k; the sensor messages of tick k
are published before its step event, so a consumer pairs them by stamp.
"""

import math

from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState
from std_msgs.msg import ColorRGBA
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from aj_msgs.msg import EpisodeSummary, PrimitiveCommand
from aj_ros.record_msgs import BODY_FRAME, MAP_FRAME, time_msg
from aj_sim.env import EpisodeTally

#: Height of the wall markers [m] (the world is 2-D; only for viewers).
WALL_HEIGHT = 2.5


# Clock ------------------------------------------------------------------------------------------
def clock_msg(ns: int) -> Clock:
    return Clock(clock=time_msg(ns))


# Episodes and commands ------------------------------------------------------------------------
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


# Battery and pose -------------------------------------------------------------------------------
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
