"""The random actor (Section V.A): a uniform primitive action every tick, nothing learnt."""

from __future__ import annotations

import numpy as np

from aj_agent.checks import check_rng
from aj_vocab.directions import DIRECTIONS, NO_OPTION
from aj_vocab.records import Proposal


class RandomAgent:
    """A uniform primitive action each tick (Section V.A); one ``rng.integers(4)`` per tick."""

    level = 'random'

    def __init__(self, rng: np.random.Generator):
        self.rng = check_rng(rng)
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
