"""The root (Algorithm 2, lines 14-16): SMDP SARSA over EXPLORE / RECHARGE_OPTION on battery
and recharge-distance bins; with the battery model off it always explores and learns nothing."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from aj_agent.checks import check_rng
from aj_agent.configs import RootConfig
from aj_agent.discretise import RootDiscretiser
from aj_agent.learner import OneTableLearner, take_verdict
from aj_agent.options import EXPLORE, REASON_EPISODE_END, ROOT_OPTIONS, Termination
from aj_agent.sarsa import Sarsa
from aj_vocab.directions import NO_OPTION
from aj_vocab.records import Proposal


class Root(OneTableLearner):
    """Chooses EXPLORE or RECHARGE_OPTION (SMDP SARSA, Algorithm 2 lines 14-16).

    Handlers: ``on_option_end(handback)``, ``propose(obs, tick, episode) -> Proposal``,
    ``on_verdict(verdict)``, ``end_episode()``. Without the battery model it always proposes
    EXPLORE (no draw, no learning).
    """

    level = 'root'

    def __init__(self, config: RootConfig, rng: np.random.Generator, battery: bool = False):
        self.config = config.validate()
        self.rng = check_rng(rng)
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
        battery (``mask_full``), where it would end at once (docs/design-notes.md,
        "Hierarchy")."""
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
            take_verdict(self, verdict)
        else:
            self.last_verdict = verdict
