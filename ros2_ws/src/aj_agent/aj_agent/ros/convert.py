"""The agent's own record <-> aj_msgs (beside the nodes; the cores never import messages):
``Termination`` <-> ``OptionChoice`` with ``terminated = true`` (``tactician/status``,
``strategist/status``), field for field (level, option, tick, episode, state_key, reason,
duration, discounted_reward). The shared records (proposals, verdicts, step events, sensor
readings, stamps) are converted by :mod:`aj_ros.record_msgs`.
"""

from __future__ import annotations

import math

from aj_agent.options import Termination
from aj_msgs.msg import OptionChoice
from aj_ros.record_msgs import MAP_FRAME, time_msg


def termination_to_msg(termination: Termination, stamp: int) -> OptionChoice:
    """An OptionChoice (terminated) for a Termination, stamped ``stamp`` [ns]."""
    msg = OptionChoice(level=int(termination.level), option=int(termination.option),
                       tick=int(termination.tick), episode=int(termination.episode),
                       state_key=str(termination.state_key), terminated=True,
                       reason=int(termination.reason), duration=int(termination.duration),
                       discounted_reward=float(termination.discounted_reward),
                       value=math.nan)
    msg.header.frame_id = MAP_FRAME
    msg.header.stamp = time_msg(stamp)
    return msg


def termination_from_msg(msg: OptionChoice) -> Termination:
    """The Termination an OptionChoice (terminated) carries."""
    return Termination(level=int(msg.level), option=int(msg.option), tick=int(msg.tick),
                       episode=int(msg.episode), state_key=str(msg.state_key),
                       terminated=bool(msg.terminated), reason=int(msg.reason),
                       duration=int(msg.duration),
                       discounted_reward=float(msg.discounted_reward))
