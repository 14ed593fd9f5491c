"""The four actors of the paper as plain-Python learners (Sections III.C, IV.B, V).

No rclpy here: the batch runner (:mod:`aj_agent.hierarchy`) and the nodes (``*_node.py``) drive
these same classes through the same handler methods, so the same seed gives the same decisions.

Actors
======
* :class:`RandomAgent` -- a uniform primitive action every tick (Section V.A).
* :class:`FlatAgent` -- SARSA (Eq. 3) over (4 ranges, vx, vy) choosing primitive actions
  (Section V.B).
* The HAM hierarchy (Fig. 5, 9; Algorithm 2): :class:`Root` -> :class:`Strategist` ->
  :class:`Tactician`.

Design choices the paper leaves open (values are the defaults of the config dataclasses)
=====================================================================================
* **Tactician.** One Q table per strategy (Up, Right, Down, Left) over the motion state in the
  strategy's frame (``frame: strategy``, :class:`aj_agent.discretise.StrategyFrameDiscretiser`:
  ranges ahead / right / left, velocity along / across, 675 states x 4 primitives; ``frame:
  world`` is the paper-literal (4 ranges, vx, vy) of ``MotionDiscretiser``, 2025 states). It
  enacts the active strategy with primitive actions. A strategy terminates (Section IV.B: "when
  the agent is stationary near a wall") with REASON_SUBGOAL when the range in the strategy's
  direction is Critical (< 1.0 m) AND the velocity toward that wall is below
  ``stationary_speed`` (0.3 m/s; ``stationary_along: false``: the speed); with
  REASON_STEP_CAP after ``step_cap`` (30) ticks; with REASON_EPISODE_END when the episode ends.
  Learning signal: the env's primitive reward (-1 per tick, -10 per bounce, 0 at the goal) plus
  a pseudo-reward ``subgoal_reward`` (+20) on reaching the subgoal, plus ``bounce_penalty``
  (default 0) per bounce of the tick. Reaching the subgoal (or the
  goal) is terminal for the strategy's table; the step cap and the episode step cap are
  truncations (bootstrap on max_a Q(s', a), since the next action is never taken). alpha 0.3,
  gamma 0.98 (a strategy lasts 10-30 ticks: with gamma 0.9 every action of a far state valued
  about -1/(1 - gamma) = -10 and the tactician could not tell approaching from wandering), and
  the +20 lets the subgoal stand out from the -1/(1 - gamma) floor. Measured in a 4 x 12 m
  shuttle after 2000 strategies: subgoal reached in 82 % of strategies with exploration, 100 %
  and 0.02 bounces per strategy greedy (without the pseudo-reward: 44 %). Tables start at
  ``q_init`` (tactician -30, flat SARSA and strategist -100): pessimistic, so a learner keeps to
  the actions it has tried instead of trying every action of every state first. A bounce
  never ends a strategy at its subgoal (``bounce_subgoal``: a rebound is not stationary). The
  values are measured choices (docs/design-notes.md, "Hierarchy" and "Learning").
* **Recharge strategy** (option RECHARGE = 4): a fixed policy (:func:`recharge_action`) that
  flies to the recharge point along the recharge vector: a per-axis target speed toward the
  point (``recharge_gain`` * distance, at most ``recharge_speed``), thrust on the axis whose
  velocity error is larger -- so it accelerates along the larger component and brakes when
  close -- and, when the range ahead on that axis is Critical, it brakes away from the wall
  instead. It ends when the battery is full (>= ``full_battery`` = 99 %, REASON_SUBGOAL), at
  ``recharge_cap`` (300) ticks, or at the episode end. No learning.
* **Strategist.** SMDP SARSA over the strategies Up/Right/Down/Left (Algorithm 2, lines 10-12),
  alpha 0.3, gamma 0.99 per tick. State: coarse, long range bins (1.5, 4, 8 m) plus the previous
  strategy (:class:`aj_agent.discretise.StrategistDiscretiser`): strategies end at a wall, so
  velocity is uninformative at its decision points, while the long ranges fingerprint the place
  in the building and the previous strategy tells which wall the UAV leans on. Optionally
  (``landmark_cell`` > 0, off by default) the binned recharge vector is added as a landmark
  bearing. Only strategies whose subgoal does not already hold may be chosen
  (``mask_satisfied``; the initiation set of an option excludes its termination states), else a
  strategist in a corner can pick "into the wall" forever. Update: the option's reward summed
  with discount (R = sum gamma^i r_i, reported by the tactician) and gamma ** duration on the
  bootstrap. With the battery model it runs at most ``max_strategies`` (5) strategies per root
  EXPLORE option (Section V.G) and then hands back (REASON_HANDBACK); when the root chose
  RECHARGE_OPTION it runs the RECHARGE strategy until it ends and hands back.
  A strategy that ends with the episode is terminal (the OptionChoice messages carry no
  "truncated" flag, so the episode step cap is treated like the goal at this level: one update
  per capped episode). At a hand-back the last strategy's update waits for the strategist's
  next decision: if the root chose EXPLORE again, the strategist's SARSA chain simply continues
  (bootstrap on its next proposal); if it chose RECHARGE_OPTION, it is a truncation (greedy
  bootstrap).
* **Root.** SMDP SARSA over {EXPLORE = 0, RECHARGE_OPTION = 1} on (battery bins, recharge
  distance bins) (:class:`aj_agent.discretise.RootDiscretiser`), reward: the discounted sum
  over the option. Without the battery model the root always explores, draws nothing and
  learns nothing; it gets control only at the start of each episode.
* **Discounting across levels.** The tactician reports R discounted with the strategist's
  gamma (``report_gamma``); the strategist adds its strategies up with the same gamma for the
  root, so the strategist and the root must share gamma (checked by ``HierarchyConfig``).

Judge feedback (Section III.A)
==============================
"The agent uses a reward of 0.5 * r to update its value function with the proposed action if
this is not equal to the judged action." Every learner keeps the verdict of its last decision
(given to ``on_verdict``); at its next update the EXECUTED (judged) action is updated with r and
the PROPOSED action with 0.5 * r, both bootstrapping on the next proposed action
(:meth:`aj_agent.sarsa.Sarsa.learn`). Without a judge executed == proposed.

Call protocol (docs/ARCHITECTURE.md, "Level handlers"; :mod:`aj_agent.tick` is its one
executable form, which :class:`aj_agent.hierarchy.HierarchicalAgent` and the node drivers of
:mod:`aj_agent.sync` both call). At tick k, after the env step k:
tactician ``observe`` -> termination or None; on a termination strategist ``on_strategy_end`` ->
hand-back or None; on a hand-back root ``on_option_end``, root ``propose`` -> [judge] ->
strategist ``start_option``; then strategist ``propose`` -> [judge] -> tactician ``start``;
finally tactician ``propose`` -> [judge] -> cmd_k. A judged level gets its verdict through
``on_verdict`` before it is called for its next decision. Each level sees only these inputs and
its own generator ``component_rng(seed, '<level>')``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Optional, Tuple, Union

import numpy as np

from aj_agent.discretise import (CRITICAL, MotionDiscretiser, RootDiscretiser,
                                 StrategistDiscretiser, StrategyFrameDiscretiser,
                                 UNIT, from_settings)
from aj_agent.sarsa import Sarsa, SarsaConfig, load_tables, save_tables
from aj_judge.judge import Proposal
from aj_sim.directions import DIRECTIONS, DOWN, LEFT, NO_OPTION, RECHARGE, RIGHT, UP

#: State frames of the tactician's tables (TacticianConfig.frame).
FRAMES = ('world', 'strategy')

# aj_msgs/OptionChoice constants (mirrored; the cores do not import message types).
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


# -- configuration -----------------------------------------------------------------------------
def _check_number(name, value, low=None, high=None, integer=False, low_open=False):
    ok_type = numbers.Integral if integer else numbers.Real
    if isinstance(value, bool) or not isinstance(value, ok_type) or not math.isfinite(value):
        kind = 'an integer' if integer else 'a finite number'
        raise ValueError(f'{name}: must be {kind}, got {value!r}')
    if low is not None and (value <= low if low_open else value < low):
        raise ValueError(f'{name}: must be {">" if low_open else ">="} {low}, got {value!r}')
    if high is not None and value > high:
        raise ValueError(f'{name}: must be <= {high}, got {value!r}')


def _check_bool(name, value):
    if not isinstance(value, bool):
        raise ValueError(f'{name}: must be a bool, got {value!r}')


def _check_thresholds(name, values):
    values = tuple(values)
    if not values:
        raise ValueError(f'{name}: needs at least one threshold')
    for v in values:
        _check_number(name, v, low=0.0, low_open=True)
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ValueError(f'{name}: thresholds must increase strictly, got {values!r}')


@dataclass(frozen=True)
class FlatConfig:
    """Flat SARSA agent (Section V.B)."""

    #: SARSA hyper-parameters (Table 1: epsilon 0.05).
    sarsa: SarsaConfig = field(default_factory=lambda: SarsaConfig(alpha=0.2, gamma=0.99,
                                                                   q_init=-100.0))
    #: Range bin edges Critical|Close|Far [m].
    range_thresholds: Tuple[float, ...] = (1.0, 2.5)
    #: Velocity magnitude edges still|slow|fast per axis [m/s].
    velocity_magnitudes: Tuple[float, ...] = (0.3, 0.9)

    def validate(self) -> 'FlatConfig':
        self.sarsa.validate()
        _check_thresholds('range_thresholds', self.range_thresholds)
        _check_thresholds('velocity_magnitudes', self.velocity_magnitudes)
        return self


@dataclass(frozen=True)
class TacticianConfig:
    """Tactician: one SARSA table per strategy, the subgoal test, the recharge policy."""

    #: SARSA hyper-parameters of every strategy table (Table 1: epsilon 0.05).
    sarsa: SarsaConfig = field(default_factory=lambda: SarsaConfig(alpha=0.3, gamma=0.98,
                                                                   q_init=-30.0))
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
        _check_thresholds('range_thresholds', self.range_thresholds)
        _check_thresholds('velocity_magnitudes', self.velocity_magnitudes)
        _check_number('stationary_speed', self.stationary_speed, 0.0, low_open=True)
        _check_bool('stationary_along', self.stationary_along)
        _check_bool('bounce_subgoal', self.bounce_subgoal)
        if self.frame not in FRAMES:
            raise ValueError(f"frame: must be one of {', '.join(FRAMES)}, got {self.frame!r}")
        _check_number('step_cap', self.step_cap, 1, integer=True)
        _check_number('subgoal_reward', self.subgoal_reward)
        _check_number('bounce_penalty', self.bounce_penalty, high=0.0)
        _check_number('full_battery', self.full_battery, 0.0, 100.0, low_open=True)
        _check_number('recharge_cap', self.recharge_cap, 1, integer=True)
        _check_number('recharge_speed', self.recharge_speed, 0.0, low_open=True)
        _check_number('recharge_gain', self.recharge_gain, 0.0, low_open=True)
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
        _check_thresholds('range_thresholds', self.range_thresholds)
        _check_bool('use_ranges', self.use_ranges)
        _check_number('history', self.history, 1, StrategistDiscretiser.MAX_HISTORY,
                      integer=True)
        _check_number('landmark_cell', self.landmark_cell, 0.0)
        _check_number('landmark_cells', self.landmark_cells, 1, integer=True)
        if not self.use_ranges and self.landmark_cell == 0:
            raise ValueError('use_ranges: false with landmark_cell 0 leaves the strategist no '
                             'state')
        _check_bool('mask_satisfied', self.mask_satisfied)
        _check_number('subgoal_range', self.subgoal_range, 0.0, low_open=True)
        _check_number('stationary_speed', self.stationary_speed, 0.0, low_open=True)
        _check_bool('stationary_along', self.stationary_along)
        _check_number('max_strategies', self.max_strategies, 1, integer=True)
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
        _check_thresholds('battery_thresholds', self.battery_thresholds)
        if self.battery_thresholds[-1] >= 100.0:
            raise ValueError('battery_thresholds: must be < 100 %')
        _check_thresholds('distance_thresholds', self.distance_thresholds)
        _check_bool('use_direction', self.use_direction)
        _check_bool('mask_full', self.mask_full)
        _check_number('full_battery', self.full_battery, 0.0, 100.0, low_open=True)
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


def _check_rng(rng):
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f'rng must be a numpy.random.Generator, got {type(rng).__name__}')
    return rng


def _check_verdict(verdict, last, level):
    if last is not None and int(verdict.proposed) != last[2]:
        raise ValueError(f'{level}: verdict for proposal {verdict.proposed}, but the last '
                         f'proposal was {last[2]}')


# -- primitive-level actors --------------------------------------------------------------------
class RandomAgent:
    """A uniform primitive action each tick (Section V.A); one ``rng.integers(4)`` per tick."""

    level = 'random'

    def __init__(self, rng: np.random.Generator):
        self.rng = _check_rng(rng)
        self.last_verdict = None

    def observe(self, tick, episode, obs, step) -> None:
        """Nothing to learn."""
        return None

    def propose(self, obs, tick: int, episode: int) -> Proposal:
        action = int(self.rng.integers(len(DIRECTIONS)))
        return Proposal(action, 'random', NO_OPTION, int(tick), int(episode))

    def on_verdict(self, verdict) -> None:
        self.last_verdict = verdict

    def end_episode(self, *args, **kwargs) -> None:
        self.last_verdict = None


class FlatAgent:
    """Flat SARSA over (4 ranges, vx, vy) choosing primitive actions (Section V.B, Eq. 3).

    ``observe`` takes the reward of the transition into tick k; ``propose`` selects a_k and
    makes the Eq. 3 update of (s_{k-1}, a_{k-1}) bootstrapping on a_k. The goal is terminal,
    the episode step cap is a truncation (greedy bootstrap).
    """

    level = 'flat'

    def __init__(self, config: FlatConfig, rng: np.random.Generator):
        self.config = config.validate()
        self.rng = _check_rng(rng)
        self.discretiser = MotionDiscretiser(config.range_thresholds,
                                             config.velocity_magnitudes)
        self.table = Sarsa(self.discretiser.n_states, len(DIRECTIONS), config.sarsa, self.rng)
        self.last_verdict = None
        self._last = None      # (s, executed, proposed) of the previous decision
        self._pending = None   # reward of the transition since that decision

    def observe(self, tick, episode, obs, step) -> None:
        if int(step.tick) == 0:
            self.end_episode()
            return None
        r = float(step.reward)
        if step.done:
            if self._last is not None:
                s, executed, proposed = self._last
                s2 = self.discretiser.index(obs)
                self.table.learn(s, executed, proposed, r, s2, None,
                                 terminal=not bool(step.truncated))
            self.end_episode()
            return None
        self._pending = r
        return None

    def propose(self, obs, tick: int, episode: int) -> Proposal:
        s, key = self.discretiser.encode(obs)
        a = self.table.select(s)
        if self._pending is not None and self._last is not None:
            ls, executed, proposed = self._last
            self.table.learn(ls, executed, proposed, self._pending, s, a)  # Eq. 3
        self._pending = None
        self._last = (s, a, a)
        return Proposal(a, key, NO_OPTION, int(tick), int(episode))

    def on_verdict(self, verdict) -> None:
        _check_verdict(verdict, self._last, self.level)
        self.last_verdict = verdict
        if self._last is not None:
            self._last = (self._last[0], int(verdict.judged), int(verdict.proposed))

    def end_episode(self, *args, **kwargs) -> None:
        self._last = None
        self._pending = None
        self.last_verdict = None

    def set_greedy(self, flag: bool) -> None:
        self.table.greedy = bool(flag)

    def save(self, path) -> None:
        save_tables(path, {'q': self.table.q}, {'level': self.level,
                                                'config': config_to_dict(self.config),
                                                'discretiser': self.discretiser.settings()})

    def load(self, path) -> None:
        _load_into(path, self.level, {'q': self.table.q}, self.discretiser)


def _load_into(path, level, targets: dict, *discretisers) -> dict:
    arrays, meta = load_tables(path)
    if meta.get('level') != level:
        raise ValueError(f'{path}: holds the tables of {meta.get("level")!r}, not {level!r}')
    stored = meta.get('discretiser')
    stored = stored if isinstance(stored, list) else [stored]
    for d, s in zip(discretisers, stored):
        if from_settings(s).settings() != d.settings():
            raise ValueError(f'{path}: discretiser {s} differs from this agent\'s '
                             f'{d.settings()}')
    for name, target in targets.items():
        if name not in arrays:
            raise ValueError(f'{path}: no table {name!r}')
        if arrays[name].shape != target.shape:
            raise ValueError(f'{path}: table {name!r} has shape {arrays[name].shape}, this '
                             f'agent\'s has {target.shape}')
        target[...] = arrays[name]
    return meta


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


# -- the recharge policy -----------------------------------------------------------------------
def _target_speed(distance: float, cruise: float, gain: float) -> float:
    return math.copysign(min(cruise, gain * abs(distance)), distance)


def recharge_action(obs, cruise_speed: float = 1.2, gain: float = 0.5,
                    critical_range: float = 0.5) -> int:
    """The fixed recharge policy: a primitive action toward the recharge point.

    Per axis a target speed toward the point, ``gain`` * distance capped at ``cruise_speed``
    (so the UAV brakes as it closes in); thrust along the axis with the larger velocity error.
    If that thrust points at a wall closer than ``critical_range``, thrust away from that wall
    instead (brake). Deterministic; no learning.
    """
    dx, dy = obs.recharge
    vx, vy = obs.velocity
    ex = _target_speed(dx, cruise_speed, gain) - vx
    ey = _target_speed(dy, cruise_speed, gain) - vy
    if abs(ex) >= abs(ey):
        action = RIGHT if ex > 0 else LEFT
    else:
        action = UP if ey > 0 else DOWN
    if obs.ranges[action] < critical_range:
        action = (action + 2) % 4
    return action


# -- the hierarchy -----------------------------------------------------------------------------
class Tactician:
    """Enacts the active strategy with primitive actions (HAM tactician, Fig. 9c).

    Handlers: ``observe(tick, episode, obs, step) -> Termination | None``, ``start(strategy,
    tick)``, ``propose(obs, tick, episode) -> Proposal``, ``on_verdict(verdict)``,
    ``end_episode()``. ``observe`` returns a Termination with ``option == NO_OPTION`` when no
    strategy is active (episode start): the strategist must choose.
    """

    level = 'tactician'

    def __init__(self, config: TacticianConfig, rng: np.random.Generator,
                 report_gamma: Optional[float] = None):
        self.config = config.validate()
        self.rng = _check_rng(rng)
        frame_class = StrategyFrameDiscretiser if config.frame == 'strategy' \
            else MotionDiscretiser
        self.discretiser = frame_class(config.range_thresholds, config.velocity_magnitudes)
        self._framed = config.frame == 'strategy'
        n = self.discretiser.n_states
        self.tables = tuple(Sarsa(n, len(DIRECTIONS), config.sarsa, self.rng)
                            for _ in DIRECTIONS)
        self.report_gamma = float(config.sarsa.gamma if report_gamma is None else report_gamma)
        _check_number('report_gamma', self.report_gamma, 0.0, 1.0)
        self.strategy = NO_OPTION
        self.last_verdict = None
        self._critical = self.discretiser.ranges.thresholds[CRITICAL]
        self._reset_option()

    def _reset_option(self) -> None:
        self.start_tick = 0
        self.duration = 0
        self.discounted_reward = 0.0
        self._discount = 1.0
        self._last = None      # (s, executed, proposed) of the last decision of this strategy
        self._pending = None   # reward since that decision, awaiting the next action
        self._encoded = None   # (obs, s, key) cache

    def _encode(self, obs):
        strategy = self.strategy if self._framed else NO_OPTION
        if self._encoded is None or self._encoded[0] is not obs \
                or self._encoded[3] != strategy:
            if self._framed:
                s, key = self.discretiser.encode(obs, strategy)
            else:
                s, key = self.discretiser.encode(obs)
            self._encoded = (obs, s, key, strategy)
        return self._encoded[1], self._encoded[2]

    def key(self, strategy: int, obs) -> str:
        """State key the judge sees: strategy and motion state, e.g. 'S1|X,F,F,C|0,+'."""
        if self._framed and strategy != self.strategy:
            return f'S{strategy}|{self.discretiser.encode(obs, strategy)[1]}'
        return f'S{strategy}|{self._encode(obs)[1]}'

    def subgoal_reached(self, strategy: int, obs) -> bool:
        """Stationary near a wall in the strategy's direction (Section IV.B)."""
        return subgoal_holds(strategy, obs, self._critical, self.config.stationary_speed,
                             self.config.stationary_along)

    def observe(self, tick: int, episode: int, obs, step) -> Optional[Termination]:
        """Take the env step of tick k: learn, and report the end of the strategy if it ended."""
        tick, episode = int(tick), int(episode)
        if int(step.tick) == 0 or self.strategy == NO_OPTION:
            if int(step.tick) == 0:
                self.end_episode()
            return Termination(LEVEL_TACTICIAN, NO_OPTION, tick, episode,
                               self.key(NO_OPTION, obs), True, REASON_NONE, 0, 0.0)
        cfg = self.config
        strategy = self.strategy
        r = float(step.reward)
        self.discounted_reward += self._discount * r
        self._discount *= self.report_gamma
        if cfg.bounce_penalty and strategy in DIRECTIONS:
            r += cfg.bounce_penalty * int(step.collisions)  # the table's signal only
        self.duration += 1
        s2, key = self._encode(obs)
        reason = None
        if step.done:
            reason = REASON_EPISODE_END
        elif strategy == RECHARGE:
            if obs.battery >= cfg.full_battery:
                reason = REASON_SUBGOAL
            elif self.duration >= cfg.recharge_cap:
                reason = REASON_STEP_CAP
        elif self.subgoal_reached(strategy, obs) and (cfg.bounce_subgoal
                                                      or not int(step.collisions)):
            reason = REASON_SUBGOAL
        elif self.duration >= cfg.step_cap:
            reason = REASON_STEP_CAP
        if strategy in DIRECTIONS and self._last is not None:
            table = self.tables[strategy]
            s, executed, proposed = self._last
            if reason == REASON_SUBGOAL:
                table.learn(s, executed, proposed, r + cfg.subgoal_reward, s2, None,
                            terminal=True)
            elif reason == REASON_EPISODE_END:
                table.learn(s, executed, proposed, r, s2, None,
                            terminal=not bool(step.truncated))
            elif reason == REASON_STEP_CAP:
                table.learn(s, executed, proposed, r, s2, None)  # truncated
            else:
                self._pending = r
        if reason is None:
            return None
        termination = Termination(LEVEL_TACTICIAN, strategy, tick, episode,
                                  f'S{strategy}|{key}', True, reason, self.duration,
                                  self.discounted_reward)
        self.strategy = NO_OPTION
        self._reset_option()
        return termination

    def start(self, strategy: int, tick: int) -> None:
        """Begin enacting a strategy (0-3 direction, 4 RECHARGE) chosen at tick ``tick``."""
        if isinstance(strategy, bool) or int(strategy) not in STRATEGIES:
            raise ValueError(f'tactician: strategy must be one of {STRATEGIES}, got {strategy!r}')
        self.strategy = int(strategy)
        self._reset_option()
        self.start_tick = int(tick)

    def propose(self, obs, tick: int, episode: int) -> Proposal:
        """Choose the primitive action of tick k and learn from the transition into k."""
        strategy = self.strategy
        s, key = self._encode(obs)
        if strategy == RECHARGE:
            cfg = self.config
            a = recharge_action(obs, cfg.recharge_speed, cfg.recharge_gain, self._critical)
        elif strategy in DIRECTIONS:
            table = self.tables[strategy]
            a = table.select(s)
            if self._pending is not None and self._last is not None:
                ls, executed, proposed = self._last
                table.learn(ls, executed, proposed, self._pending, s, a)  # Eq. 3
        else:
            raise RuntimeError('tactician: propose() without an active strategy; call start()')
        self._pending = None
        self._last = (s, a, a)
        return Proposal(a, f'S{strategy}|{key}', strategy, int(tick), int(episode))

    def on_verdict(self, verdict) -> None:
        """The judge's verdict on the last proposal (executed = verdict.judged)."""
        _check_verdict(verdict, self._last, self.level)
        self.last_verdict = verdict
        if self._last is not None:
            self._last = (self._last[0], int(verdict.judged), int(verdict.proposed))

    def end_episode(self, *args, **kwargs) -> None:
        """Forget the per-episode state (the tables persist)."""
        self.strategy = NO_OPTION
        self.last_verdict = None
        self._reset_option()

    def set_greedy(self, flag: bool) -> None:
        for table in self.tables:
            table.greedy = bool(flag)

    def save(self, path) -> None:
        save_tables(path, {'q': np.stack([t.q for t in self.tables])},
                    {'level': self.level, 'config': config_to_dict(self.config),
                     'discretiser': self.discretiser.settings()})

    def load(self, path) -> None:
        q = np.stack([t.q for t in self.tables])
        _load_into(path, self.level, {'q': q}, self.discretiser)
        for table, rows in zip(self.tables, q):
            table.q[...] = rows


class Strategist:
    """Chooses strategies (SMDP SARSA, Algorithm 2 lines 10-12); runs RECHARGE for the root.

    Handlers: ``start_option(option, tick)``, ``on_strategy_end(termination) -> hand-back |
    None``, ``propose(obs, tick, episode) -> Proposal``, ``on_verdict(verdict)``,
    ``end_episode()``. At the episode start (a tactician termination with NO_OPTION) it hands
    back at once with NO_OPTION / REASON_NONE so that the root chooses the first option.
    """

    level = 'strategist'

    def __init__(self, config: StrategistConfig, rng: np.random.Generator,
                 battery: bool = False):
        self.config = config.validate()
        self.rng = _check_rng(rng)
        self.battery = bool(battery)
        self.discretiser = StrategistDiscretiser(
            config.range_thresholds if config.use_ranges else (), config.landmark_cell,
            config.landmark_cells, config.history)
        self.table = Sarsa(self.discretiser.n_states, len(DIRECTIONS), config.sarsa, self.rng)
        self._gamma = float(config.sarsa.gamma)
        self.last_verdict = None
        self.end_episode()

    def end_episode(self, *args, **kwargs) -> None:
        """Forget the per-episode state (the table persists)."""
        self.root_option = None
        self.previous = NO_OPTION
        self.recent = (NO_OPTION,) * self.config.history  # the last strategies, newest first
        self.last_verdict = None
        self._last = None      # (s, executed, proposed) of the last direction strategy chosen
        self._pending = None   # (R, duration) of that strategy, awaiting the next decision
        self._key = ''
        self._start_root_option(None, 0)

    def _start_root_option(self, option, tick) -> None:
        self.root_option = option
        self.option_start = int(tick)
        self.n_strategies = 0
        self.option_reward = 0.0
        self.option_duration = 0
        self._option_discount = 1.0

    def start_option(self, option: int, tick: int) -> None:
        """Run root option EXPLORE (choose strategies) or RECHARGE_OPTION (run RECHARGE)."""
        if isinstance(option, bool) or int(option) not in ROOT_OPTIONS:
            raise ValueError(f'strategist: root option must be one of {ROOT_OPTIONS}, '
                             f'got {option!r}')
        self._start_root_option(int(option), tick)

    def _handback(self, termination, reason) -> Termination:
        option = NO_OPTION if self.root_option is None else self.root_option
        return Termination(LEVEL_STRATEGIST, option, int(termination.tick),
                           int(termination.episode), self._key, True, reason,
                           self.option_duration, self.option_reward)

    def _learn(self, s2, a2, terminal=False) -> None:
        R, duration = self._pending
        s, executed, proposed = self._last
        if executed not in DIRECTIONS:  # a judge substituted a non-table option (RECHARGE)
            executed = None
        self.table.learn(s, executed, proposed, R, s2, a2, terminal=terminal,
                         duration=duration)

    def on_strategy_end(self, termination: Termination) -> Optional[Termination]:
        """A strategy ended (tactician status): learn later, and hand back to the root if due."""
        if termination.option == NO_OPTION:  # episode start: nothing ran, the root chooses
            self.end_episode()
            return self._handback(termination, REASON_NONE)
        duration = int(termination.duration)
        R = float(termination.discounted_reward)
        self.option_reward += self._option_discount * R
        self._option_discount *= self._gamma ** duration
        self.option_duration += duration
        self.previous = int(termination.option)
        self.recent = (self.previous,) + self.recent[:-1]
        reason = int(termination.reason)
        if termination.option in DIRECTIONS:
            self.n_strategies += 1
        if termination.option in DIRECTIONS and self._last is not None:
            self._pending = (R, duration)
            if reason == REASON_EPISODE_END:
                self._learn(0, None, terminal=True)
                self._pending = self._last = None
        if reason == REASON_EPISODE_END:
            return self._handback(termination, REASON_EPISODE_END)
        if self.root_option == RECHARGE_OPTION:
            return self._handback(termination, reason)
        if self.root_option is None or (
                self.battery and self.n_strategies >= self.config.max_strategies):
            return self._handback(termination, REASON_HANDBACK)
        return None

    def available(self, obs) -> Optional[Tuple[int, ...]]:
        """Strategies that may be chosen in obs (None: all): without those whose subgoal
        already holds -- their option would end at once (initiation set, options framework)."""
        if not self.config.mask_satisfied:
            return None
        cfg = self.config
        allowed = tuple(d for d in DIRECTIONS
                        if not subgoal_holds(d, obs, cfg.subgoal_range, cfg.stationary_speed,
                                             cfg.stationary_along))
        return allowed if 0 < len(allowed) < len(DIRECTIONS) else None

    def propose(self, obs, tick: int, episode: int) -> Proposal:
        """Choose the next strategy (or RECHARGE under RECHARGE_OPTION) and learn."""
        s, key = self.discretiser.encode(obs, self.recent)
        self._key = key
        if self.root_option == RECHARGE_OPTION:
            if self._pending is not None and self._last is not None:
                self._learn(s, None)  # truncated: the root switched to recharging
            self._pending = self._last = None
            return Proposal(RECHARGE, key, NO_OPTION, int(tick), int(episode))
        if self.root_option != EXPLORE:
            raise RuntimeError('strategist: propose() without a root option; call '
                               'start_option()')
        a = self.table.select(s, self.available(obs))
        if self._pending is not None and self._last is not None:
            self._learn(s, a)  # SMDP SARSA: R + gamma ** duration * Q(s', a')
        self._pending = None
        self._last = (s, a, a)
        return Proposal(a, key, NO_OPTION, int(tick), int(episode))

    def on_verdict(self, verdict) -> None:
        if self.root_option == RECHARGE_OPTION:
            self.last_verdict = verdict
            return
        _check_verdict(verdict, self._last, self.level)
        self.last_verdict = verdict
        if self._last is not None:
            self._last = (self._last[0], int(verdict.judged), int(verdict.proposed))

    def set_greedy(self, flag: bool) -> None:
        self.table.greedy = bool(flag)

    def save(self, path) -> None:
        save_tables(path, {'q': self.table.q}, {'level': self.level,
                                                'config': config_to_dict(self.config),
                                                'discretiser': self.discretiser.settings()})

    def load(self, path) -> None:
        _load_into(path, self.level, {'q': self.table.q}, self.discretiser)


class Root:
    """Chooses EXPLORE or RECHARGE_OPTION (SMDP SARSA, Algorithm 2 lines 14-16).

    Handlers: ``on_option_end(handback)``, ``propose(obs, tick, episode) -> Proposal``,
    ``on_verdict(verdict)``, ``end_episode()``. Without the battery model it always proposes
    EXPLORE (no draw, no learning).
    """

    level = 'root'

    def __init__(self, config: RootConfig, rng: np.random.Generator, battery: bool = False):
        self.config = config.validate()
        self.rng = _check_rng(rng)
        self.battery = bool(battery)
        self.discretiser = RootDiscretiser(config.battery_thresholds,
                                           config.distance_thresholds, config.use_direction)
        self.table = Sarsa(self.discretiser.n_states, len(ROOT_OPTIONS), config.sarsa,
                           self.rng)
        self.end_episode()

    def end_episode(self, *args, **kwargs) -> None:
        self.last_verdict = None
        self._last = None
        self._pending = None

    def on_option_end(self, handback: Termination) -> None:
        """The strategist handed back (option done, or episode start / end)."""
        if handback.option == NO_OPTION:
            self.end_episode()
            return
        if not self.battery or self._last is None:
            return
        self._pending = (float(handback.discounted_reward), int(handback.duration))
        if int(handback.reason) == REASON_EPISODE_END:
            self._learn(0, None, terminal=True)
            self._pending = self._last = None

    def _learn(self, s2, a2, terminal=False) -> None:
        R, duration = self._pending
        s, executed, proposed = self._last
        self.table.learn(s, executed, proposed, R, s2, a2, terminal=terminal,
                         duration=duration)

    def available(self, obs) -> Optional[Tuple[int, ...]]:
        """Options that may be chosen in obs (None: both): not RECHARGE_OPTION with a full
        battery, where it would end at once -- a no-op the root could repeat for ever at -1 a
        tick (measured before this mask: 3,056 of 3,504 root decisions in 20 shrl-battery
        episodes were such recharges)."""
        if self.config.mask_full and obs.battery >= self.config.full_battery:
            return (EXPLORE,)
        return None

    def propose(self, obs, tick: int, episode: int) -> Proposal:
        s, key = self.discretiser.encode(obs)
        if not self.battery:
            return Proposal(EXPLORE, key, NO_OPTION, int(tick), int(episode))
        a = self.table.select(s, self.available(obs))
        if self._pending is not None and self._last is not None:
            self._learn(s, a)
        self._pending = None
        self._last = (s, a, a)
        return Proposal(a, key, NO_OPTION, int(tick), int(episode))

    def on_verdict(self, verdict) -> None:
        if self.battery:
            _check_verdict(verdict, self._last, self.level)
        self.last_verdict = verdict
        if self.battery and self._last is not None:
            self._last = (self._last[0], int(verdict.judged), int(verdict.proposed))

    def set_greedy(self, flag: bool) -> None:
        self.table.greedy = bool(flag)

    def save(self, path) -> None:
        save_tables(path, {'q': self.table.q}, {'level': self.level,
                                                'config': config_to_dict(self.config),
                                                'discretiser': self.discretiser.settings()})

    def load(self, path) -> None:
        _load_into(path, self.level, {'q': self.table.q}, self.discretiser)


def save_path(directory: Union[str, Path], level: str) -> Path:
    """Where a level's tables go inside a run directory: ``<dir>/q_<level>.npz``."""
    return Path(directory) / f'q_{level}.npz'
