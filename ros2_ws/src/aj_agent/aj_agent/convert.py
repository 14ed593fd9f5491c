"""Core records <-> aj_msgs messages for the agent nodes (beside the nodes; the cores never
import messages).

* ``Termination`` <-> ``OptionChoice`` with ``terminated = true`` (``tactician/status``,
  ``strategist/status``); field for field (level, option, tick, episode, state_key, reason,
  duration, discounted_reward).
* Proposals and verdicts: :mod:`aj_judge.convert` (``PrimitiveCommand`` at the tactician level,
  ``OptionChoice`` at the strategist and root levels; ``JudgeVerdict``).
* Sensor readings: :mod:`aj_sim.convert` (LaserScan beams +x, +y, -x, -y -> ranges (up, right,
  down, left); TwistStamped -> (vx, vy); Vector3Stamped -> recharge (dx, dy)); the battery level
  [%] is ``StepEvent.battery``.
"""

from __future__ import annotations

from aj_agent.options import Termination
from aj_judge.convert import (command_from_proposal, option_from_proposal,  # noqa: F401
                              verdict_from_msg)
from aj_msgs.msg import OptionChoice
from aj_sim.convert import (ranges_from_scan, stamp_ns, step_info, time_msg,  # noqa: F401
                            velocity_from_msg)

FRAME_ID = 'map'


def termination_to_msg(termination: Termination, stamp: int) -> OptionChoice:
    """An OptionChoice (terminated) for a Termination, stamped ``stamp`` [ns]."""
    msg = OptionChoice(level=int(termination.level), option=int(termination.option),
                       tick=int(termination.tick), episode=int(termination.episode),
                       state_key=str(termination.state_key), terminated=True,
                       reason=int(termination.reason), duration=int(termination.duration),
                       discounted_reward=float(termination.discounted_reward))
    msg.header.frame_id = FRAME_ID
    msg.header.stamp = time_msg(stamp)
    return msg


def termination_from_msg(msg: OptionChoice) -> Termination:
    """The Termination an OptionChoice (terminated) carries."""
    return Termination(level=int(msg.level), option=int(msg.option), tick=int(msg.tick),
                       episode=int(msg.episode), state_key=str(msg.state_key),
                       terminated=bool(msg.terminated), reason=int(msg.reason),
                       duration=int(msg.duration),
                       discounted_reward=float(msg.discounted_reward))


def recharge_from_msg(msg) -> tuple:
    """(dx, dy) [m] of a Vector3Stamped."""
    return (msg.vector.x, msg.vector.y)
