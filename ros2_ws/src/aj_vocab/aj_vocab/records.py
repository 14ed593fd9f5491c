"""The records that cross packages, plain frozen dataclasses mirrored field by field by
aj_msgs messages: what the env senses (`Observation`) and reports per command interval
(`StepInfo`, StepEvent), what an actor proposes (`Proposal`, PrimitiveCommand / OptionChoice) and
what a judge made of it (`Verdict`, JudgeVerdict). Conversion to and from the messages lives
beside the nodes, never here."""

from dataclasses import dataclass
from typing import Optional

#: StepInfo.command at tick 0 (no command executed yet); same as StepEvent's 255.
NO_COMMAND = 255


@dataclass(frozen=True)
class Observation:
    """What the agent senses at a tick (paper Section IV.B; no absolute position).

    ranges and battery are float32-rounded (they travel as float32 in LaserScan / StepEvent);
    velocity and recharge are float64 (TwistStamped / Vector3Stamped).
    """

    ranges: tuple    # (up, right, down, left) from the body surface, capped at max_range [m]
    velocity: tuple  # (vx, vy) in the map frame [m/s]
    battery: float   # battery level; 100 when the battery model is off [%]
    recharge: tuple  # (dx, dy) from the UAV centre to the recharge point [m]


@dataclass(frozen=True)
class StepInfo:
    """The outcome of one command interval; mirrors aj_msgs/StepEvent field by field.

    tick = k reports the transition from tick k-1 to tick k; tick 0 opens an episode (reward 0,
    command NO_COMMAND). `sim_time` is the message's header stamp. Float fields are
    float32-rounded like the message's (`f32`), so StepInfo -> StepEvent -> StepInfo is exact.
    """

    tick: int                  # command tick within the episode [-]
    episode: int               # episode index, from 0 [-]
    command: int               # direction executed over the interval; NO_COMMAND at tick 0 [-]
    reward: float              # -10 bounce or battery at its lower bound, 0 goal, -1 else [-]
    collision: bool            # at least one bounce during the interval [-]
    collisions: int            # number of bounces during the interval [-]
    impact_speed: float        # largest impact speed; NaN without collision [m/s]
    impact_speeds: tuple       # |v| at each bounce, in order [m/s]
    goal_reached: bool         # the centre entered the goal region (terminated) [-]
    battery_depleted: bool     # the battery reached its lower bound during the interval [-]
    battery: float             # battery level at tick k; 100 when the model is off [%]
    recharging: bool           # battery on and the UAV inside the recharge zone at tick k [-]
    done: bool                 # the episode ended at this tick (goal or step cap) [-]
    truncated: bool            # the episode ended at the step cap, not at the goal [-]
    sim_time: float = 0.0      # env clock at tick k, monotonic across episodes [s]
    velocity_x: float = 0.0    # velocity along x at tick k (float32-rounded) [m/s]
    velocity_y: float = 0.0    # velocity along y at tick k (float32-rounded) [m/s]
    impact_normal_speeds: tuple = ()  # normal speed v_n at each bounce, as impact_speeds [m/s]
    impact_walls: tuple = ()   # side of the UAV the wall was on at each bounce (UP..LEFT) [-]


@dataclass(frozen=True)
class Proposal:
    """An actor's proposal, mirrored by PrimitiveCommand / OptionChoice (Algorithm 1, line 3)."""

    #: Proposed primitive action (tactician) or option (strategist, root) [-].
    action: int
    #: The actor's discretised state, the key of the judge's probability table [-].
    state_key: str
    #: Active strategy of a tactician (0-3 directions, 4 RECHARGE), else 255 (NO_OPTION) [-].
    option: int
    #: Command tick the proposal is for [-].
    tick: int
    #: Episode index [-].
    episode: int
    #: The chooser's greedy value of its state, max over the options it may choose
    #: (strategist proposals; a tactician with ``end_value: strategist`` bootstraps on it);
    #: None: not given [-].
    value: Optional[float] = None


@dataclass(frozen=True)
class Verdict:
    """What the judge did with one proposal; mirrored by aj_msgs/JudgeVerdict."""

    #: Action the actor proposed [-].
    proposed: int
    #: Action passed on: the backup action when overruled, else the proposal [-].
    judged: int
    #: True when the judge replaced the proposal (Algorithm 1, line 9) [-].
    overruled: bool
    #: Overrule probability of the state used for this proposal [-].
    probability: float
    #: State the probability belongs to [-].
    state_key: str
    #: False when the judge was switched off and passed the proposal through [-].
    enabled: bool
    #: Overrules so far in this episode, this one included [-].
    interjections: int
    #: Command tick of the proposal [-].
    tick: int = 0
    #: Episode index of the proposal [-].
    episode: int = 0
    #: Hierarchy level of the judge ('tactician', 'strategist', 'root'; '' when not set) [-].
    level: str = ''
