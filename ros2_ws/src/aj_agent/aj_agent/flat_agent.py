"""The flat actor (Section V.B): SARSA (Eq. 3) over (4 ranges, vx, vy) choosing primitive
actions every tick."""

from __future__ import annotations

import numpy as np

from aj_agent.checks import check_rng
from aj_agent.configs import FlatConfig
from aj_agent.discretise import MotionDiscretiser
from aj_agent.learner import OneTableLearner
from aj_agent.sarsa import Sarsa
from aj_vocab.directions import DIRECTIONS, NO_OPTION
from aj_vocab.records import Proposal


class FlatAgent(OneTableLearner):
    """Flat SARSA over (4 ranges, vx, vy) choosing primitive actions (Section V.B, Eq. 3).

    ``observe`` takes the reward of the transition into tick k; ``propose`` selects a_k and
    makes the Eq. 3 update of (s_{k-1}, a_{k-1}) bootstrapping on a_k. The goal is terminal,
    the episode step cap is a truncation (greedy bootstrap).
    """

    level = 'flat'

    def __init__(self, config: FlatConfig, rng: np.random.Generator):
        self.config = config.validate()
        self.rng = check_rng(rng)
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

    def end_episode(self, *args, **kwargs) -> None:
        self._last = None
        self._pending = None
        self.last_verdict = None
