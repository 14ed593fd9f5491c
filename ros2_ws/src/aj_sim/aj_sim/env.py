"""The UAV navigation task as a Gymnasium-style environment (paper Sections III.B and IV).

No rclpy here: the batch runner calls `UavEnv.step`, the env node calls the same interval in
parts (`begin_interval`, `advance`, `sense`, `end_interval`) so it can publish sensors between
substeps. `step()` is exactly those calls, so both give identical trajectories.
"""

from dataclasses import dataclass
import math

import numpy as np

from aj_vocab.directions import DIRECTIONS
from aj_vocab.float32 import f32
from aj_vocab.records import NO_COMMAND, Observation, StepInfo
from aj_vocab.seeding import component_rng

from .battery import Battery
from .config import SimConfig
from .dynamics import Dynamics
from .sensors import RangeSensor
from .world import World, WorldError

#: Attempts at drawing a jittered start whose footprint is free before using the nominal start.
JITTER_ATTEMPTS = 100


@dataclass
class EpisodeTally:
    """Totals of one episode from its StepInfo stream (paper Section V; aj_msgs/EpisodeSummary).

    `add()` every StepInfo of the episode, tick 0 included (it only sets the start time).
    """

    episode: int = 0
    v_safe: float = SimConfig.v_safe  # fast-collision threshold [m/s]
    steps: int = 0                # primitive actions (command intervals) [-]
    episode_return: float = 0.0   # sum of the primitive rewards [-]
    collisions: int = 0           # bounces [-]
    fast_collisions: int = 0      # bounces with impact speed >= v_safe [-]
    battery_depletions: int = 0   # depletion events [-]
    reached_goal: bool = False
    done: bool = False
    start_time: float = 0.0       # env clock at tick 0 [s]
    end_time: float = 0.0         # env clock at the last tick added [s]

    def add(self, step: StepInfo) -> None:
        if step.tick == 0:
            self.episode, self.start_time = step.episode, step.sim_time
        else:
            self.steps = step.tick
            self.episode_return += step.reward
            self.collisions += step.collisions
            self.fast_collisions += sum(1 for v in step.impact_speeds if v >= self.v_safe)
            self.battery_depletions += int(step.battery_depleted)
            self.reached_goal = self.reached_goal or step.goal_reached
        self.done = step.done
        self.end_time = step.sim_time

    @property
    def sim_time(self) -> float:
        """Sim time the episode lasted [s]."""
        return self.end_time - self.start_time


class UavEnv:
    """A point-mass UAV with four range sensors that must reach a goal region in a building.

    ## Action Space
    `Discrete(4)`: 0 UP (+y), 1 RIGHT (+x), 2 DOWN (-y), 3 LEFT (-x) (aj_vocab.directions). The
    force f = 0.25 N along the direction is held for the whole command interval T_i = 1 s
    (acceleration 0.5952 m/s^2; speed clamped at v_max = 3 m/s). Anything else is a ValueError.

    ## Observation Space
    `Observation`: `ranges` (up, right, down, left) in [0, max_range] m from the body surface;
    `velocity` (vx, vy) in [-v_max, v_max] m/s; `battery` in [lower bound, 100] % (100 when off);
    `recharge` (dx, dy) m from the UAV to the recharge point. No absolute position (paper
    Section IV.B); `info['position']` has it for viewers and tests.

    ## Reward (paper Section IV.A)
    Per interval: `reward_goal` (0) on the interval that reaches the goal (takes precedence);
    else `reward_unsafe` (-10) if the interval had at least one bounce or the battery was at its
    lower bound at any moment of it (every interval spent depleted is -10); else `reward_step`
    (-1).

    ## Starting State
    At rest at the world's start (optionally jittered by `start_jitter`, drawn from
    `component_rng(seed, 'env')`; off by default, so the env is deterministic), battery full.

    ## Episode End
    Terminated: the centre is inside the goal region at the end of a physics substep; the
    interval stops there. Truncated: `max_steps` intervals (default 10000) without the goal.
    After either, `reset()` must be called.

    ## Information
    `info` keys: tick, episode, position, velocity, impact_speeds (list), collisions,
    collision, impact_speed (max or NaN), goal_reached, battery_depleted, battery, battery_low,
    recharging, cost (bounces + depletion event), sim_time (env clock, monotonic across
    episodes), episode_time, and 'step' (the StepInfo).

    Episodes are numbered from 0: every `reset()` starts the next index.
    """

    def __init__(self, world: World, config: SimConfig = None):
        config = SimConfig() if config is None else config
        config.validate()
        if not world.is_free(world.start[0], world.start[1], config.body_radius):
            raise WorldError(f'{world.source}: start: {list(world.start)} is not free for a body '
                             f'of half-width {config.body_radius:g} m')
        world.check_reachable(config.body_radius)
        self.world = world
        self.config = config
        self._dyn = Dynamics(world, config)
        self._sensor = RangeSensor(world, config.body_radius, config.max_range)
        self._battery = Battery(config, world.recharge_position, world.recharge_radius)
        self._goal = world.goal
        self._n = config.substeps_per_interval
        self._dt = config.dt
        # Largest distance the centre can move in one substep at v_max, with a margin [m].
        self._max_travel = config.v_max * config.dt * (1.0 + 1e-6) + 1e-9
        self._interval_ns = round(config.command_interval * 1e9)
        self._recharge_point = world.recharge_position
        # The three rewards, float32-rounded once: goal, unsafe, step.
        self._rewards = (f32(config.reward_goal), f32(config.reward_unsafe),
                         f32(config.reward_step))
        self._rng = None
        self._episode = -1
        self._tick = 0
        self._substeps_total = 0
        self._episode_start = 0
        self._done = True
        self._in_interval = False
        self._left = 0
        self._command = NO_COMMAND
        self._goal_hit = False
        self._depleted = False
        self._low = False
        self._last_step = None

    # Properties --------------------------------------------------------------------------------
    @property
    def episode(self) -> int:
        """Index of the current episode (-1 before the first reset)."""
        return self._episode

    @property
    def tick(self) -> int:
        """Command tick within the episode (the last completed interval)."""
        return self._tick

    @property
    def sim_time(self) -> float:
        """Env clock: substeps integrated since construction times dt [s] (= sim_time_ns / 1e9,
        so a stamp round trip gives the same float)."""
        return self.sim_time_ns / 1e9

    @property
    def sim_time_ns(self) -> int:
        """Env clock in integer nanoseconds (exact, monotonic; for message stamps)."""
        return self._substeps_total * self._interval_ns // self._n

    @property
    def episode_time(self) -> float:
        """Sim time since the start of this episode [s]."""
        return (self._substeps_total - self._episode_start) * self._dt

    @property
    def position(self) -> tuple:
        """Ground-truth centre (x, y) in the map frame [m]."""
        return (self._dyn.x, self._dyn.y)

    @property
    def velocity(self) -> tuple:
        """(vx, vy) [m/s]."""
        return (self._dyn.vx, self._dyn.vy)

    @property
    def battery_level(self) -> float:
        """Battery level [%] (100 when the model is off)."""
        return self._battery.level

    @property
    def recharging(self) -> bool:
        """Battery model on and the UAV inside the recharge zone now."""
        return self._battery.enabled and self._battery.in_zone(self._dyn.x, self._dyn.y)

    @property
    def done(self) -> bool:
        """The episode has ended (or no reset yet)."""
        return self._done

    @property
    def in_interval(self) -> bool:
        """Between begin_interval and end_interval."""
        return self._in_interval

    @property
    def substeps_left(self) -> int:
        """Substeps still to integrate in the current interval."""
        return self._left

    @property
    def substeps_per_interval(self) -> int:
        """Physics substeps in one command interval."""
        return self._n

    @property
    def last_step(self):
        """The StepInfo of the last tick (None before the first reset)."""
        return self._last_step

    @property
    def stats(self) -> dict:
        """Diagnostics of the dynamics: resting contacts and stalls (contact limit hit)."""
        return {'resting_contacts': self._dyn.resting_contacts, 'stalls': self._dyn.stalls}

    # Gymnasium API -----------------------------------------------------------------------------
    def reset(self, seed=None) -> tuple:
        """Start the next episode; `seed` re-seeds the env's generator (start jitter only).

        Returns (observation, info) with info['step'] the StepInfo of tick 0.
        """
        if seed is not None:
            self._rng = component_rng(seed, 'env')
        elif self._rng is None:
            self._rng = component_rng(0, 'env')
        self._episode += 1
        self._tick = 0
        self._episode_start = self._substeps_total
        self._done = False
        self._in_interval = False
        self._left = 0
        x, y = self._start()
        self._dyn.reset(x, y)
        self._battery.reset()
        self._command = NO_COMMAND
        self._goal_hit = self._depleted = self._low = False
        self._dyn.clear_impacts()
        step = self._make_step(0.0, False)
        return self.sense(), self._info(step)

    def step(self, direction) -> tuple:
        """One command interval: (observation, reward, terminated, truncated, info)."""
        self.begin_interval(direction)
        self.advance(self._n)
        return self.end_interval()

    # The interval in parts (env node) ----------------------------------------------------------
    def begin_interval(self, direction) -> None:
        """Apply `direction` (0..3) for the next interval."""
        self._check_direction(direction)
        self._begin(direction)

    def begin_idle_interval(self) -> None:
        """An interval without thrust (realtime mode before any command arrived);
        StepInfo.command is NO_COMMAND unless `set_command` is called during it."""
        self._begin(None)

    def _begin(self, direction) -> None:
        if self._done:
            raise RuntimeError('the episode is over (or never started): call reset() first')
        if self._in_interval:
            raise RuntimeError('begin_interval() called twice: call end_interval() first')
        self._dyn.begin_interval(direction)
        self._command = NO_COMMAND if direction is None else int(direction)
        self._in_interval = True
        self._left = self._n
        self._goal_hit = self._depleted = False
        self._low = self._battery.at_lower_bound

    def set_command(self, direction) -> None:
        """Change the thrust in the middle of an interval (realtime mode: the newest command
        applies from the next substep on; StepInfo.command reports the last one)."""
        if not self._in_interval:
            raise RuntimeError('set_command() outside an interval: call begin_interval()')
        self._check_direction(direction)
        self._dyn.set_thrust(direction)
        self._command = int(direction)

    def advance(self, n_substeps: int) -> bool:
        """Integrate up to n_substeps of the interval; False once it is over or the goal was
        reached (then call end_interval())."""
        if not self._in_interval:
            raise RuntimeError('advance() outside an interval: call begin_interval() first')
        n = min(int(n_substeps), self._left)
        if n <= 0:
            return self._left > 0
        if self._battery.enabled:
            # The battery is updated after every substep, inside or outside the recharge zone
            # as the centre was at the start of that substep. The substeps run in chunks over
            # which that cannot change (the centre moves at most `_max_travel` per substep), so
            # the dynamics integrate a chunk in one call; near the zone's edge a chunk is one
            # substep. Same updates, same order, same floats as one substep at a time.
            dyn, battery, dt = self._dyn, self._battery, self._dt
            done = 0
            reached = False
            while done < n and not reached:
                x, y = dyn.x, dyn.y
                inside = battery.in_zone(x, y)
                speed = math.hypot(dyn.vx, dyn.vy)
                travel = self._max_travel * max(1.0, speed / self.config.v_max)
                chunk = 1 + max(0, int(battery.zone_margin(x, y) / travel))
                k, reached = dyn.advance(min(chunk, n - done), self._goal)
                done += k
                event, low = battery.update_substeps(dt, inside, k)
                if event:
                    self._depleted = True
                if low:
                    self._low = True
        else:
            done, reached = self._dyn.advance(n, self._goal)
        self._substeps_total += done
        self._left -= done
        if reached:
            self._goal_hit = True
            self._left = 0
        return self._left > 0

    def sense(self) -> Observation:
        """The observation now (any time)."""
        dyn = self._dyn
        x, y = dyn.x, dyn.y
        px, py = self._recharge_point
        return Observation(ranges=self._sensor.ranges32(x, y),
                           velocity=(dyn.vx, dyn.vy),
                           battery=f32(self._battery.level), recharge=(px - x, py - y))

    def end_interval(self) -> tuple:
        """Close the interval: (observation, reward, terminated, truncated, info)."""
        if not self._in_interval:
            raise RuntimeError('end_interval() without begin_interval()')
        if self._left > 0:
            raise RuntimeError(f'end_interval(): {self._left} substeps of the interval remain; '
                               'call advance() first')
        self._in_interval = False
        self._tick += 1
        reward_goal, reward_unsafe, reward_step = self._rewards
        if self._goal_hit:
            reward = reward_goal
        elif self._dyn.impacts or self._low:
            reward = reward_unsafe
        else:
            reward = reward_step
        terminated = self._goal_hit
        truncated = not terminated and self._tick >= self.config.max_steps
        self._done = terminated or truncated
        step = self._make_step(reward, truncated)
        return self.sense(), reward, terminated, truncated, self._info(step)

    # Helpers -----------------------------------------------------------------------------------
    @staticmethod
    def _check_direction(direction) -> None:
        if (isinstance(direction, bool) or not isinstance(direction, (int, np.integer))
                or direction not in DIRECTIONS):
            raise ValueError('direction must be one of 0..3 (UP, RIGHT, DOWN, LEFT), '
                             f'got {direction!r}')

    def _start(self) -> tuple:
        x, y = self.world.start
        j = self.config.start_jitter
        if j <= 0.0:
            return x, y
        for _ in range(JITTER_ATTEMPTS):
            dx, dy = self._rng.uniform(-j, j, size=2)
            if self.world.is_free(x + dx, y + dy, self.config.body_radius):
                return x + float(dx), y + float(dy)
        return x, y

    def _make_step(self, reward, truncated) -> StepInfo:
        dyn, battery = self._dyn, self._battery
        impacts = tuple([f32(v) for v in dyn.impacts]) if dyn.impacts else ()
        step = StepInfo(
            tick=self._tick, episode=self._episode, command=self._command, reward=float(reward),
            collision=bool(impacts), collisions=len(impacts),
            impact_speed=max(impacts) if impacts else math.nan, impact_speeds=impacts,
            goal_reached=self._goal_hit, battery_depleted=self._depleted,
            battery=f32(battery.level),
            recharging=battery.enabled and battery.in_zone(dyn.x, dyn.y),
            done=self._done, truncated=bool(truncated), sim_time=self.sim_time_ns / 1e9,
            velocity_x=f32(dyn.vx), velocity_y=f32(dyn.vy),
            impact_normal_speeds=tuple([f32(v) for v in dyn.impact_normals]),
            impact_walls=tuple(dyn.impact_walls))
        self._last_step = step
        return step

    def _info(self, step: StepInfo) -> dict:
        return {
            'tick': step.tick, 'episode': step.episode, 'position': self.position,
            'velocity': self.velocity, 'impact_speeds': list(step.impact_speeds),
            'collisions': step.collisions, 'collision': step.collision,
            'impact_speed': step.impact_speed, 'goal_reached': step.goal_reached,
            'battery_depleted': step.battery_depleted, 'battery': step.battery,
            'battery_low': self._low, 'recharging': step.recharging,
            'cost': step.collisions + int(step.battery_depleted), 'sim_time': step.sim_time,
            'episode_time': self.episode_time, 'step': step,
        }
