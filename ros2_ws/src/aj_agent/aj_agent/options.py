"""The options of the hierarchy: their numbers, how one ends, and the subgoal test.

The numbers mirror aj_msgs/OptionChoice (the cores import no message types). A
:class:`Termination` is the status a level sends up when its option ends; :func:`subgoal_holds`
is the direction strategies' end (Section IV.B), which the strategist's mask also uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from aj_agent.discretise import UNIT
from aj_vocab.directions import DIRECTIONS, RECHARGE

# aj_msgs/OptionChoice constants (mirrored; the cores do not import message types); the levels
# are numbered so in every aj_msgs message (JudgeVerdict too).
LEVEL_ROOT, LEVEL_STRATEGIST, LEVEL_TACTICIAN = 0, 1, 2
EXPLORE, RECHARGE_OPTION = 0, 1
ROOT_OPTIONS = (EXPLORE, RECHARGE_OPTION)
STRATEGIES = tuple(DIRECTIONS) + (RECHARGE,)
REASON_NONE = 0
REASON_SUBGOAL = 1
REASON_STEP_CAP = 2
REASON_EPISODE_END = 3
REASON_HANDBACK = 4
REASON_NAMES = ('none', 'subgoal', 'step_cap', 'episode_end', 'handback')


@dataclass(frozen=True)
class Termination:
    """The end of an option (or "none active"), mirroring aj_msgs/OptionChoice (terminated).

    Sent tactician -> strategist (``tactician/status``) and strategist -> root
    (``strategist/status``). ``option == NO_OPTION`` with REASON_NONE means no option was active
    (episode start): the receiver must choose.
    """

    #: Whose machine ended (LEVEL_ROOT, LEVEL_STRATEGIST, LEVEL_TACTICIAN) [-].
    level: int
    #: The option that ended (strategy 0-4, root option 0-1), or NO_OPTION [-].
    option: int
    #: Command tick at which it ended [-].
    tick: int
    #: Episode index [-].
    episode: int
    #: The sender's discretised state at the end [-].
    state_key: str = ''
    #: Always True for a termination (OptionChoice.terminated) [-].
    terminated: bool = True
    #: REASON_* constant [-].
    reason: int = REASON_NONE
    #: Ticks the option ran [-].
    duration: int = 0
    #: sum_{i < duration} gamma^i r_{i+1} over the option, gamma of the receiving level [-].
    discounted_reward: float = 0.0


def subgoal_holds(strategy: int, obs, critical_range: float, stationary_speed: float,
                  along: bool = False) -> bool:
    """Stationary near a wall in the strategy's direction (Section IV.B): the range that way
    is Critical (< ``critical_range``) and the speed is below ``stationary_speed`` -- or,
    with ``along``, the velocity component toward that wall is (sideways drift allowed)."""
    if obs.ranges[strategy] >= critical_range:
        return False
    vx, vy = obs.velocity
    if along:
        ux, uy = UNIT[strategy]
        return abs(vx * ux + vy * uy) < stationary_speed
    return math.hypot(vx, vy) < stationary_speed
