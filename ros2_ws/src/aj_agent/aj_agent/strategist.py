"""The strategist (Algorithm 2, lines 10-12): SMDP SARSA over the direction strategies under
the root's EXPLORE; under RECHARGE_OPTION it runs the RECHARGE strategy. It hands back to the
root at the episode start and end, after a recharge, and (battery model) after
``max_strategies`` strategies."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from aj_agent.checks import check_rng
from aj_agent.configs import StrategistConfig
from aj_agent.discretise import StrategistDiscretiser
from aj_agent.learner import OneTableLearner, take_verdict
from aj_agent.options import (EXPLORE, LEVEL_STRATEGIST, REASON_EPISODE_END, REASON_HANDBACK,
                              REASON_NONE, RECHARGE_OPTION, ROOT_OPTIONS, Termination,
                              subgoal_holds)
from aj_agent.sarsa import Sarsa
from aj_vocab.directions import DIRECTIONS, NO_OPTION, RECHARGE
from aj_vocab.records import Proposal


class Strategist(OneTableLearner):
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
        self.rng = check_rng(rng)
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
        allowed = self.available(obs)
        value = self.table.value(s, allowed)  # before this decision's update
        if self.root_option == RECHARGE_OPTION:
            if self._pending is not None and self._last is not None:
                self._learn(s, None)  # truncated: the root switched to recharging
            self._pending = self._last = None
            return Proposal(RECHARGE, key, NO_OPTION, int(tick), int(episode), value)
        if self.root_option != EXPLORE:
            raise RuntimeError('strategist: propose() without a root option; call '
                               'start_option()')
        a = self.table.select(s, allowed)
        if self._pending is not None and self._last is not None:
            self._learn(s, a)  # SMDP SARSA: R + gamma ** duration * Q(s', a')
        self._pending = None
        self._last = (s, a, a)
        return Proposal(a, key, NO_OPTION, int(tick), int(episode), value)

    def on_verdict(self, verdict) -> None:
        if self.root_option == RECHARGE_OPTION:
            self.last_verdict = verdict
            return
        take_verdict(self, verdict)
