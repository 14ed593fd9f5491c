"""The shared records (aj_vocab.records) <-> aj_msgs and standard messages, for the nodes of
every package; the cores never import messages.

- Time: integer nanoseconds <-> builtin_interfaces/Time. Every message of tick k carries the sim
  time of tick k; consumers pair messages by stamp.
- `step` (aj_msgs/StepEvent) <-> StepInfo, field by field (exact: the core's float fields are
  float32 already).
- Observation from the env's sensor messages: `scan` (LaserScan, frame `base_link`, whose axes
  are the map's: the UAV does not rotate): 4 beams, angle_min 0, angle_increment pi/2, beam
  order +x, +y, -x, -y (right, up, left, down), while Observation.ranges is (up, right, down,
  left); ranges from the body surface (range_min 0), capped at range_max = max_range (a capped
  beam reads exactly range_max, never +Inf). `velocity` (TwistStamped, frame `map`): linear.x,
  linear.y [m/s]. `recharge` (Vector3Stamped, frame `map`): (dx, dy, 0) UAV -> recharge point
  [m]. The battery level [%] comes from StepEvent.battery.
- Proposal <-> `PrimitiveCommand` (tactician level): `direction` <-> `Proposal.action`, `option`
  <-> `Proposal.option` (the active strategy), plus `tick`, `episode`, `state_key`; <->
  `OptionChoice` (strategist and root levels): `option` <-> `Proposal.action`, and
  `Proposal.option` is NO_OPTION (the message names no parent option).
- Verdict <-> `JudgeVerdict`; `level` as the message's TACTICIAN / STRATEGIST / ROOT.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped, Vector3Stamped
from sensor_msgs.msg import LaserScan

from aj_msgs.msg import JudgeVerdict, OptionChoice, PrimitiveCommand, StepEvent
from aj_vocab.directions import NO_OPTION
from aj_vocab.records import Observation, Proposal, StepInfo, Verdict

MAP_FRAME = 'map'
BODY_FRAME = 'base_link'
#: LaserScan beam i <- Observation.ranges[SCAN_ORDER[i]]: right, up, left, down.
SCAN_ORDER = (1, 0, 3, 2)
#: Observation.ranges[j] <- LaserScan beam OBS_ORDER[j]: up, right, down, left.
OBS_ORDER = (1, 0, 3, 2)


# Time -------------------------------------------------------------------------------------------
def time_msg(ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(stamp: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


# Step events ------------------------------------------------------------------------------------
#: The fields StepInfo and StepEvent share, each with the type it is read back as (the stamp is
#: StepInfo.sim_time).
STEP_FIELDS = {'tick': int, 'episode': int, 'command': int, 'reward': float, 'collision': bool,
               'collisions': int, 'impact_speed': float, 'goal_reached': bool,
               'battery_depleted': bool, 'battery': float, 'recharging': bool, 'done': bool,
               'truncated': bool, 'velocity_x': float, 'velocity_y': float}
#: The array fields they share, each with the type of its elements.
STEP_ARRAYS = {'impact_speeds': float, 'impact_normal_speeds': float, 'impact_walls': int}


def step_event(step: StepInfo, ns: int = None) -> StepEvent:
    """StepEvent from a StepInfo; stamp from `ns`, else from step.sim_time."""
    msg = StepEvent(**{name: getattr(step, name) for name in STEP_FIELDS},
                    **{name: list(getattr(step, name)) for name in STEP_ARRAYS})
    msg.header.stamp = time_msg(round(step.sim_time * 1e9) if ns is None else ns)
    msg.header.frame_id = MAP_FRAME
    return msg


def step_info(msg: StepEvent) -> StepInfo:
    """StepInfo from a StepEvent (exact: the core's float fields are float32 already)."""
    return StepInfo(**{name: kind(getattr(msg, name)) for name, kind in STEP_FIELDS.items()},
                    **{name: tuple(kind(v) for v in getattr(msg, name))
                       for name, kind in STEP_ARRAYS.items()},
                    sim_time=stamp_ns(msg.header.stamp) / 1e9)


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


def recharge_msg(vector, ns: int) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = MAP_FRAME
    msg.vector.x = float(vector[0])
    msg.vector.y = float(vector[1])
    return msg


def recharge_from_msg(msg) -> tuple:
    """(dx, dy) [m] of a Vector3Stamped."""
    return (msg.vector.x, msg.vector.y)


def observation(scan: LaserScan, velocity: TwistStamped, recharge: Vector3Stamped,
                battery: float) -> Observation:
    """The core's Observation from the tick's messages; `battery` [%] from StepEvent.battery."""
    return Observation(ranges=ranges_from_scan(scan), velocity=velocity_from_msg(velocity),
                       battery=float(battery), recharge=(recharge.vector.x, recharge.vector.y))


# Proposals and verdicts -------------------------------------------------------------------------
LEVEL_CODES = {
    'tactician': JudgeVerdict.TACTICIAN,
    'strategist': JudgeVerdict.STRATEGIST,
    'root': JudgeVerdict.ROOT,
}
LEVEL_NAMES = {code: name for name, code in LEVEL_CODES.items()}

#: OptionChoice.level of the actor whose choices a judge at each level receives.
CHOOSER_CODES = {'strategist': OptionChoice.STRATEGIST, 'root': OptionChoice.ROOT}


def message_type(level: str):
    """The proposal / output message type of a level."""
    if level not in LEVEL_CODES:
        raise ValueError(f'level: must be one of {tuple(LEVEL_CODES)}, got {level!r}')
    return PrimitiveCommand if level == 'tactician' else OptionChoice


def proposal_from_command(msg: PrimitiveCommand) -> Proposal:
    """A tactician-level proposal from a PrimitiveCommand."""
    return Proposal(action=int(msg.direction), state_key=str(msg.state_key),
                    option=int(msg.option), tick=int(msg.tick), episode=int(msg.episode))


def proposal_from_option(msg: OptionChoice) -> Proposal:
    """A strategist- or root-level proposal from an OptionChoice (a new choice)."""
    value = float(msg.value)
    return Proposal(action=int(msg.option), state_key=str(msg.state_key), option=NO_OPTION,
                    tick=int(msg.tick), episode=int(msg.episode),
                    value=None if math.isnan(value) else value)


def proposal_from_msg(msg) -> Proposal:
    """A proposal from either proposal message type."""
    if isinstance(msg, PrimitiveCommand):
        return proposal_from_command(msg)
    if isinstance(msg, OptionChoice):
        return proposal_from_option(msg)
    raise TypeError(f'not a proposal message: {type(msg).__name__}')


def command_from_proposal(proposal: Proposal, stamp=None) -> PrimitiveCommand:
    """The PrimitiveCommand an actor publishes for a proposal."""
    msg = PrimitiveCommand(direction=int(proposal.action), tick=int(proposal.tick),
                           episode=int(proposal.episode), option=int(proposal.option),
                           state_key=str(proposal.state_key))
    msg.header.frame_id = MAP_FRAME
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def option_from_proposal(proposal: Proposal, level: str, stamp=None) -> OptionChoice:
    """The OptionChoice a root or strategist publishes for a proposal (a new choice)."""
    msg = OptionChoice(level=CHOOSER_CODES[level], option=int(proposal.action),
                       tick=int(proposal.tick), episode=int(proposal.episode),
                       state_key=str(proposal.state_key), terminated=False,
                       value=math.nan if proposal.value is None else float(proposal.value))
    msg.header.frame_id = MAP_FRAME
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def judged_output(msg, verdict: Verdict):
    """A copy of the proposal message with the judged action in place of the proposed one."""
    out = type(msg)()
    for name in msg.get_fields_and_field_types():
        setattr(out, name, getattr(msg, name))
    if isinstance(out, PrimitiveCommand):
        out.direction = int(verdict.judged)
    else:
        out.option = int(verdict.judged)
    return out


def verdict_to_msg(verdict: Verdict, stamp=None) -> JudgeVerdict:
    """A JudgeVerdict message for a verdict."""
    msg = JudgeVerdict(level=LEVEL_CODES[verdict.level], tick=int(verdict.tick),
                       episode=int(verdict.episode), proposed=int(verdict.proposed),
                       judged=int(verdict.judged), overruled=bool(verdict.overruled),
                       enabled=bool(verdict.enabled), probability=float(verdict.probability),
                       state_key=str(verdict.state_key),
                       interjections=int(verdict.interjections))
    msg.header.frame_id = MAP_FRAME
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def verdict_from_msg(msg: JudgeVerdict) -> Verdict:
    """A Verdict from a JudgeVerdict message (probability is float32 on the wire)."""
    probability = float(msg.probability)
    if not math.isfinite(probability):
        raise ValueError(f'probability {probability!r} is not finite')
    return Verdict(proposed=int(msg.proposed), judged=int(msg.judged),
                   overruled=bool(msg.overruled), probability=probability,
                   state_key=str(msg.state_key), enabled=bool(msg.enabled),
                   interjections=int(msg.interjections), tick=int(msg.tick),
                   episode=int(msg.episode), level=LEVEL_NAMES.get(int(msg.level), ''))
