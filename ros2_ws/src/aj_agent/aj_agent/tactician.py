"""The tactician (Fig. 9c): enacts the active strategy with primitive actions, one SARSA table
per direction strategy, and the fixed recharge policy for the RECHARGE strategy.

A direction strategy ends at its subgoal (:func:`aj_agent.options.subgoal_holds`, with the
``subgoal_reward`` pseudo-reward), at ``step_cap`` or at the episode end; RECHARGE ends at
``full_battery``, at ``recharge_cap`` or at the episode end. The reported reward is discounted
with the strategist's gamma (``report_gamma``). With ``end_value: strategist`` (the default)
the last update of a strategy that ended at its subgoal or cap waits for the next strategy's
choice (``start(strategy, tick, value)``) and bootstraps on gamma times the strategist's value
there; it is dropped if no choice comes. With ``end_value: none`` the subgoal is terminal and
the cap a truncation. The goal is terminal, the episode step cap a truncation.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from aj_agent.checks import check_number, check_rng
from aj_agent.configs import TacticianConfig
from aj_agent.discretise import CRITICAL, MotionDiscretiser, StrategyFrameDiscretiser
from aj_agent.learner import take_verdict
from aj_agent.options import (LEVEL_TACTICIAN, REASON_EPISODE_END, REASON_NONE,
                              REASON_STEP_CAP, REASON_SUBGOAL, STRATEGIES, Termination,
                              subgoal_holds)
from aj_agent.persistence import load_level, save_level
from aj_agent.sarsa import Sarsa
from aj_vocab.directions import DIRECTIONS, DOWN, LEFT, NO_OPTION, RECHARGE, RIGHT, UP
from aj_vocab.records import Proposal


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
        self.rng = check_rng(rng)
        frame_class = StrategyFrameDiscretiser if config.frame == 'strategy' \
            else MotionDiscretiser
        self.discretiser = frame_class(config.range_thresholds, config.velocity_magnitudes)
        self._framed = config.frame == 'strategy'
        n = self.discretiser.n_states
        self.tables = tuple(Sarsa(n, len(DIRECTIONS), config.sarsa, self.rng)
                            for _ in DIRECTIONS)
        self.report_gamma = float(config.sarsa.gamma if report_gamma is None else report_gamma)
        check_number('report_gamma', self.report_gamma, 0.0, 1.0)
        self.strategy = NO_OPTION
        self.last_verdict = None
        self._critical = self.discretiser.ranges.thresholds[CRITICAL]
        self._end_value = config.end_value == 'strategist'
        self._final = None  # (table, s, executed, proposed, r, s2, reason) awaiting a value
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
            self._final = None  # no strategy came after the last one (a given-up wait)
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
            if reason in (REASON_SUBGOAL, REASON_STEP_CAP):
                self._final = (table, s, executed, proposed, r, s2, reason)
                if not self._end_value:
                    self._learn_final(None)  # else in start(), with the strategist's value
            elif reason == REASON_EPISODE_END:
                table.learn(s, executed, proposed, r, s2, None,
                            terminal=not bool(step.truncated))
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

    def start(self, strategy: int, tick: int, value: Optional[float] = None) -> None:
        """Begin enacting a strategy (0-3 direction, 4 RECHARGE) chosen at tick ``tick``.

        ``value``: the strategist's greedy value where the last strategy ended (its
        proposal's), for that strategy's last update under ``end_value: strategist``; None
        makes that update the one of ``end_value: none``.
        """
        if isinstance(strategy, bool) or int(strategy) not in STRATEGIES:
            raise ValueError(f'tactician: strategy must be one of {STRATEGIES}, got {strategy!r}')
        if self._final is not None:
            self._learn_final(value)
        self.strategy = int(strategy)
        self._reset_option()
        self.start_tick = int(tick)

    def _learn_final(self, value: Optional[float]) -> None:
        """The last update of a strategy ended at its subgoal or cap (``_final``); with a
        value, bootstrapped on gamma times it."""
        table, s, executed, proposed, r, s2, reason = self._final
        self._final = None
        if reason == REASON_SUBGOAL:
            r += self.config.subgoal_reward
        if value is not None:
            table.learn(s, executed, proposed, r, s2, None,
                        after=self.config.sarsa.gamma * float(value))
        elif reason == REASON_SUBGOAL:
            table.learn(s, executed, proposed, r, s2, None, terminal=True)
        else:
            table.learn(s, executed, proposed, r, s2, None)  # truncated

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
        take_verdict(self, verdict)

    def end_episode(self, *args, **kwargs) -> None:
        """Forget the per-episode state (the tables persist)."""
        self.strategy = NO_OPTION
        self.last_verdict = None
        self._final = None
        self._reset_option()

    def set_greedy(self, flag: bool) -> None:
        for table in self.tables:
            table.greedy = bool(flag)

    def save(self, path) -> None:
        save_level(path, self, {'q': np.stack([t.q for t in self.tables])})

    def load(self, path) -> None:
        q = np.stack([t.q for t in self.tables])
        load_level(path, self.level, {'q': q}, self.discretiser)
        for table, rows in zip(self.tables, q):
            table.q[...] = rows
