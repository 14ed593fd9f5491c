"""The learners' settings: one frozen, validated dataclass per level, and the hierarchy's.

Defaults are the measured choices of docs/design-notes.md ("Hierarchy", "Learning"); every
field is also a node parameter and a key of an ``--agent-config`` section
(:mod:`aj_agent.agent_config`). ``validate()`` returns the config or raises a one-line
ValueError naming the field.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Tuple

from aj_agent.checks import check_bool, check_number, check_thresholds
from aj_agent.discretise import StrategistDiscretiser
from aj_agent.sarsa import SarsaConfig

#: State frames of the tactician's tables (TacticianConfig.frame).
FRAMES = ('world', 'strategy')
#: What a direction strategy's last update bootstraps on when it ends at its subgoal or its
#: step cap (TacticianConfig.end_value).
END_VALUES = ('none', 'strategist')


@dataclass(frozen=True)
class FlatConfig:
    """Flat SARSA agent (Section V.B)."""

    #: SARSA hyper-parameters (Table 1: epsilon 0.05).
    sarsa: SarsaConfig = field(default_factory=lambda: SarsaConfig(alpha=0.1, gamma=0.995,
                                                                   q_init=-100.0))
    #: Range bin edges Critical|Close|Far [m].
    range_thresholds: Tuple[float, ...] = (1.0, 2.5)
    #: Velocity magnitude edges still|slow|fast per axis [m/s].
    velocity_magnitudes: Tuple[float, ...] = (0.3, 1.2)

    def validate(self) -> 'FlatConfig':
        self.sarsa.validate()
        check_thresholds('range_thresholds', self.range_thresholds)
        check_thresholds('velocity_magnitudes', self.velocity_magnitudes)
        return self


@dataclass(frozen=True)
class TacticianConfig:
    """Tactician: one SARSA table per strategy, the subgoal test, the recharge policy."""

    #: SARSA hyper-parameters of every strategy table (Table 1: epsilon 0.05).
    sarsa: SarsaConfig = field(default_factory=lambda: SarsaConfig(alpha=0.3, gamma=0.99,
                                                                   q_init=-100.0))
    #: Range bin edges Critical|Close|Far [m]; the first is the subgoal's "near a wall".
    range_thresholds: Tuple[float, ...] = (1.0, 2.5)
    #: Velocity magnitude edges still|slow|fast per axis [m/s].
    velocity_magnitudes: Tuple[float, ...] = (0.3, 0.9)
    #: Speed below which the UAV counts as stationary for the subgoal test [m/s].
    stationary_speed: float = 0.3
    #: Subgoal test on the velocity toward the wall only (false: on the speed) [-].
    stationary_along: bool = True
    #: Whether an interval with a bounce can end a strategy at its subgoal (false: a rebound
    #: off the wall is not "stationary near a wall", the strategy goes on) [-].
    bounce_subgoal: bool = False
    #: State frame of the strategy tables: 'world' (4 ranges, vx, vy) or 'strategy' (ranges
    #: ahead / right / left, velocity along / across the strategy) [-].
    frame: str = 'strategy'
    #: Maximum ticks of one direction strategy (then REASON_STEP_CAP) [ticks].
    step_cap: int = 30
    #: Pseudo-reward added to the primitive reward when the subgoal is reached [-].
    subgoal_reward: float = 20.0
    #: Pseudo-reward added per bounce of a tick to the tactician's own learning signal; <= 0
    #: (0: the env's -10 only; the strategist and the reported return never see it) [-].
    bounce_penalty: float = 0.0
    #: What the last update of a direction strategy that ends at its subgoal or its step cap
    #: bootstraps on: 'none' (nothing at the subgoal, the table's own value at the cap) or
    #: 'strategist' (gamma times the strategist's greedy value where the strategy ended, so
    #: that the table values where it stops, as in HAMQ) [-].
    end_value: str = 'strategist'
    #: Battery level at which the RECHARGE strategy ends (REASON_SUBGOAL) [%].
    full_battery: float = 99.0
    #: Maximum ticks of the RECHARGE strategy [ticks].
    recharge_cap: int = 300
    #: Cruise speed of the recharge policy [m/s].
    recharge_speed: float = 1.2
    #: Target speed per metre of distance of the recharge policy (braking near the point) [1/s].
    recharge_gain: float = 0.5

    def validate(self) -> 'TacticianConfig':
        self.sarsa.validate()
        check_thresholds('range_thresholds', self.range_thresholds)
        check_thresholds('velocity_magnitudes', self.velocity_magnitudes)
        check_number('stationary_speed', self.stationary_speed, 0.0, low_open=True)
        check_bool('stationary_along', self.stationary_along)
        check_bool('bounce_subgoal', self.bounce_subgoal)
        if self.frame not in FRAMES:
            raise ValueError(f"frame: must be one of {', '.join(FRAMES)}, got {self.frame!r}")
        check_number('step_cap', self.step_cap, 1, integer=True)
        check_number('subgoal_reward', self.subgoal_reward)
        check_number('bounce_penalty', self.bounce_penalty, high=0.0)
        if self.end_value not in END_VALUES:
            raise ValueError(f"end_value: must be one of {', '.join(END_VALUES)}, "
                             f'got {self.end_value!r}')
        check_number('full_battery', self.full_battery, 0.0, 100.0, low_open=True)
        check_number('recharge_cap', self.recharge_cap, 1, integer=True)
        check_number('recharge_speed', self.recharge_speed, 0.0, low_open=True)
        check_number('recharge_gain', self.recharge_gain, 0.0, low_open=True)
        return self


@dataclass(frozen=True)
class StrategistConfig:
    """Strategist: SMDP SARSA over the four direction strategies."""

    #: SARSA hyper-parameters (gamma per primitive tick; shared with the root).
    sarsa: SarsaConfig = field(default_factory=lambda: SarsaConfig(alpha=0.3, gamma=0.99,
                                                                   q_init=-100.0))
    #: Coarse range bin edges of the strategist's state [m].
    range_thresholds: Tuple[float, ...] = (1.5, 4.0, 8.0)
    #: Put the binned ranges in the state (false: landmark cell and previous strategy only).
    use_ranges: bool = True
    #: Previous strategies in the state, newest first (1: the last one only) [-].
    history: int = 1
    #: Cell size of the recharge-landmark bearing in the state; 0: not in the state [m].
    landmark_cell: float = 0.0
    #: Landmark cells per half-axis (the bearing is clipped to +- this many cells) [-].
    landmark_cells: int = 5
    #: Offer only strategies whose subgoal does not already hold (option initiation sets) [-].
    mask_satisfied: bool = True
    #: The tactician's subgoal test, for the mask (HierarchicalAgent copies the tactician's
    #: values here): Critical range edge [m].
    subgoal_range: float = 1.0
    #: Subgoal test of the tactician, for the mask: stationary speed [m/s].
    stationary_speed: float = 0.3
    #: Subgoal test of the tactician, for the mask: velocity toward the wall only [-].
    stationary_along: bool = True
    #: Strategies per root EXPLORE option with the battery model (Section V.G: 5) [-].
    max_strategies: int = 5

    def validate(self) -> 'StrategistConfig':
        self.sarsa.validate()
        check_thresholds('range_thresholds', self.range_thresholds)
        check_bool('use_ranges', self.use_ranges)
        check_number('history', self.history, 1, StrategistDiscretiser.MAX_HISTORY,
                      integer=True)
        check_number('landmark_cell', self.landmark_cell, 0.0)
        check_number('landmark_cells', self.landmark_cells, 1, integer=True)
        if not self.use_ranges and self.landmark_cell == 0:
            raise ValueError('use_ranges: false with landmark_cell 0 leaves the strategist no '
                             'state')
        check_bool('mask_satisfied', self.mask_satisfied)
        check_number('subgoal_range', self.subgoal_range, 0.0, low_open=True)
        check_number('stationary_speed', self.stationary_speed, 0.0, low_open=True)
        check_bool('stationary_along', self.stationary_along)
        check_number('max_strategies', self.max_strategies, 1, integer=True)
        return self


@dataclass(frozen=True)
class RootConfig:
    """Root: SMDP SARSA over EXPLORE / RECHARGE_OPTION (battery model only)."""

    #: SARSA hyper-parameters (gamma per primitive tick; equal to the strategist's).
    sarsa: SarsaConfig = field(default_factory=lambda: SarsaConfig(alpha=0.2, gamma=0.99))
    #: Battery bin edges [%].
    battery_thresholds: Tuple[float, ...] = (25.0, 50.0, 75.0)
    #: Recharge-distance bin edges [m].
    distance_thresholds: Tuple[float, ...] = (2.0, 6.0, 12.0)
    #: Add the dominant direction of the recharge vector to the state (x 4 states) [-].
    use_direction: bool = False
    #: Offer RECHARGE_OPTION only below ``full_battery``, where it would not end at once
    #: (option initiation set) [-].
    mask_full: bool = True
    #: The recharge option's end, for the mask (HierarchicalAgent copies the tactician's
    #: full_battery here) [%].
    full_battery: float = 99.0

    def validate(self) -> 'RootConfig':
        self.sarsa.validate()
        check_thresholds('battery_thresholds', self.battery_thresholds)
        if self.battery_thresholds[-1] >= 100.0:
            raise ValueError('battery_thresholds: must be < 100 %')
        check_thresholds('distance_thresholds', self.distance_thresholds)
        check_bool('use_direction', self.use_direction)
        check_bool('mask_full', self.mask_full)
        check_number('full_battery', self.full_battery, 0.0, 100.0, low_open=True)
        return self


@dataclass(frozen=True)
class HierarchyConfig:
    """The three levels of the HAM hierarchy."""

    #: Tactician settings.
    tactician: TacticianConfig = field(default_factory=TacticianConfig)
    #: Strategist settings.
    strategist: StrategistConfig = field(default_factory=StrategistConfig)
    #: Root settings.
    root: RootConfig = field(default_factory=RootConfig)

    def validate(self) -> 'HierarchyConfig':
        self.tactician.validate()
        self.strategist.validate()
        self.root.validate()
        if self.root.sarsa.gamma != self.strategist.sarsa.gamma:
            raise ValueError(f'root.sarsa.gamma: must equal strategist.sarsa.gamma '
                             f'({self.strategist.sarsa.gamma}): the strategist discounts the '
                             f'reward it hands back, got {self.root.sarsa.gamma}')
        return self


def config_to_dict(config) -> dict:
    """A config dataclass as a nested, JSON-ready dict."""
    return asdict(config)


def config_from_dict(cls, data: dict):
    """Build config dataclass ``cls`` from a nested dict (unknown keys raise ValueError)."""
    if not isinstance(data, dict):
        raise ValueError(f'{cls.__name__}: expected a mapping, got {data!r}')
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ValueError(f'{cls.__name__}: unknown keys {unknown}')
    kwargs = {}
    for name, value in data.items():
        ftype = known[name].type
        sub = {'SarsaConfig': SarsaConfig, 'TacticianConfig': TacticianConfig,
               'StrategistConfig': StrategistConfig, 'RootConfig': RootConfig}.get(str(ftype))
        if sub is not None:
            value = config_from_dict(sub, value)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[name] = value
    return cls(**kwargs).validate() if hasattr(cls, 'validate') else cls(**kwargs)
