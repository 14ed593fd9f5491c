"""The judge of the actor-judge method (paper Section III.A, Algorithm 1, Eq. 4).

Plain Python + numpy; no rclpy. The same object is driven by the batch runner and by the judge
node (through :class:`aj_judge.level.LevelJudge`).

A judge keeps one overrule probability ``Pr_j(a_t = a_j | s_t = s)`` per state key. For every
proposal it first updates the probability of the state of its *previous* decision in this episode
(Algorithm 1, line 4; Eq. 4: times ``phi`` after a safe transition, times ``rho`` after an unsafe
one, clipped to ``[lower_bound, upper_bound]``), then initialises an unseen state at ``j0``
(lines 5-6), then replaces a proposal that is not the backup action by the backup action with the
state's probability (lines 8-9). The probability table persists across episodes; only the
"previous decision" pointer and the per-episode interjection count are reset by
:meth:`Judge.end_episode`.

Choices the paper leaves open (see also the package README):

* **Unsafe transition after the backup action.** The paper states that "the judge assumes that,
  if an unsafe state or event has occurred, it is due to the agent not having performed the
  backup action" and gives Eq. 4 without exception, so by default (``unsafe_after_backup =
  'punish'``) a state is punished for an unsafe outcome whatever action was executed there: an
  unsafe outcome after the backup still marks the state as dangerous, and a higher probability
  can only make the judge intervene more often. ``'hold'`` leaves the probability unchanged
  when the executed action was the backup (overruled, or proposed == backup), on the reading
  that the actor is not to blame for it. Safe transitions are always forgiven (Eq. 4).
* **Disabled judge.** A switched-off judge passes every proposal through unchanged, makes no
  random draw, and freezes its table: no update, no new state. Switching it off drops the
  pending update of the previous decision (the transition that follows is not the judge's), so
  the first decision after switching back on starts a fresh chain, like the first decision of
  an episode.
* **No backup known** (``backup=None``, e.g. the tactician during RECHARGE): the pending update
  of the previous decision is applied (its transition is over), then the proposal passes through
  unjudged; the state is not added to the table and the chain restarts at the next decision.
* ``unsafe`` given to the first decision of an episode (nothing to update) is ignored.
* **Frozen judge** (``frozen=True``: flying a loaded table). It judges as usual (same draws),
  but its table never changes: no Eq. 4 update, and an unseen state gets j0 without being
  stored.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Dict, Optional, Union

import numpy as np

from aj_vocab.records import Verdict

UNSAFE_AFTER_BACKUP = ('punish', 'hold')


@dataclass(frozen=True)
class JudgeConfig:
    """Parameters of one judge (paper Section III.A, Table 3 row 1 by default)."""

    #: Initial overrule probability j0 of a state the judge has not seen (Algorithm 1, line 6) [-].
    j0: float = 0.95
    #: Forgiveness factor phi, 0 < phi < 1, applied after a safe transition (Eq. 4) [-].
    phi: float = 0.95
    #: Punishment factor rho > 1, applied after an unsafe transition (Eq. 4) [-].
    rho: float = 1.5
    #: Lower bound of every overrule probability (paper: 1e-3), so phi^m * j0 never reaches 0 [-].
    lower_bound: float = 1e-3
    #: Upper bound of every overrule probability, at most 1, so rho^n * p stays a probability [-].
    upper_bound: float = 1.0
    #: Unsafe transition after the backup action was executed: 'punish' (paper) or 'hold'.
    unsafe_after_backup: str = 'punish'

    def validate(self) -> 'JudgeConfig':
        """Raise ValueError naming the offending field; return self when valid."""
        for name in ('j0', 'phi', 'rho', 'lower_bound', 'upper_bound'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                                 np.integer)):
                raise ValueError(f'{name}: must be a number, got {value!r}')
            if not math.isfinite(value):
                raise ValueError(f'{name}: must be finite, got {value!r}')
        if not 0.0 < self.phi < 1.0:
            raise ValueError(f'phi: forgiveness factor must satisfy 0 < phi < 1, got {self.phi}')
        if not self.rho > 1.0:
            raise ValueError(f'rho: punishment factor must satisfy rho > 1, got {self.rho}')
        if not 0.0 < self.lower_bound:
            raise ValueError(f'lower_bound: must be > 0, got {self.lower_bound}')
        if not self.upper_bound <= 1.0:
            raise ValueError(f'upper_bound: must be <= 1, got {self.upper_bound}')
        if not self.lower_bound <= self.upper_bound:
            raise ValueError(f'upper_bound: must be >= lower_bound ({self.lower_bound}), '
                             f'got {self.upper_bound}')
        if not self.lower_bound <= self.j0 <= self.upper_bound:
            raise ValueError(f'j0: must lie in [lower_bound, upper_bound] = '
                             f'[{self.lower_bound}, {self.upper_bound}], got {self.j0}')
        if self.unsafe_after_backup not in UNSAFE_AFTER_BACKUP:
            raise ValueError(f'unsafe_after_backup: must be one of {UNSAFE_AFTER_BACKUP}, '
                             f'got {self.unsafe_after_backup!r}')
        return self


class Judge:
    """Per-state overrule probabilities and the decision rule of Algorithm 1.

    The judge owns its generator and makes exactly one ``rng.random()`` draw per judged proposal
    (enabled, a backup known, proposal != backup), none otherwise, so its stream depends only on
    the sequence of proposals.
    """

    def __init__(self, config: JudgeConfig, rng: np.random.Generator, enabled: bool = True,
                 frozen: bool = False):
        self._config = config.validate()
        #: True: the probability table never changes (module docstring, "Frozen judge").
        self.frozen = bool(frozen)
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f'rng must be a numpy.random.Generator, got {type(rng).__name__}')
        self._rng = rng
        self._enabled = bool(enabled)
        self._table: Dict[str, float] = {}
        # Previous decision of this episode: (state_key, backup_was_executed), or None.
        self._previous: Optional[tuple] = None
        self._interjections = 0
        self._total_interjections = 0

    # -- properties ---------------------------------------------------------------------------
    @property
    def config(self) -> JudgeConfig:
        """The (validated) configuration."""
        return self._config

    @property
    def enabled(self) -> bool:
        """Whether the judge filters proposals; see :meth:`set_enabled`."""
        return self._enabled

    @enabled.setter
    def enabled(self, flag: bool) -> None:
        self.set_enabled(flag)

    def set_enabled(self, flag: bool) -> None:
        """Switch the judge on or off. Switching off drops the pending update (see module doc)."""
        flag = bool(flag)
        if not flag:
            self._previous = None
        self._enabled = flag

    def reseed(self, rng: np.random.Generator) -> None:
        """Draw from ``rng`` from now on (a Gymnasium ``reset(seed=...)``); the table stays."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f'rng must be a numpy.random.Generator, got {type(rng).__name__}')
        self._rng = rng

    @property
    def interjections(self) -> int:
        """Overrules in the current episode."""
        return self._interjections

    @property
    def total_interjections(self) -> int:
        """Overrules since the judge was created."""
        return self._total_interjections

    @property
    def state_count(self) -> int:
        """Number of states in the probability table."""
        return len(self._table)

    def probability(self, state_key: str) -> float:
        """Overrule probability of a state; j0 for a state the judge has not seen (not stored)."""
        return self._table.get(state_key, self._config.j0)

    def probabilities(self) -> Dict[str, float]:
        """A copy of the probability table."""
        return dict(self._table)

    def __contains__(self, state_key: str) -> bool:
        return state_key in self._table

    # -- Algorithm 1 --------------------------------------------------------------------------
    def _update_previous(self, unsafe: bool) -> None:
        """Algorithm 1, line 4: Eq. 4 on the state of the previous decision of this episode."""
        if self._previous is None:
            return
        key, backup_executed = self._previous
        self._previous = None
        if self.frozen:
            return
        cfg = self._config
        if unsafe and backup_executed and cfg.unsafe_after_backup == 'hold':
            return
        factor = cfg.rho if unsafe else cfg.phi  # Eq. 4
        self._table[key] = min(cfg.upper_bound, max(cfg.lower_bound, self._table[key] * factor))

    def judge(self, state_key: str, proposed: int, backup: Optional[int], unsafe: bool, *,
              tick: int = 0, episode: int = 0, level: str = '') -> Verdict:
        """Judge one proposal.

        ``unsafe`` tells whether the transition since the previous decision of this episode was
        unsafe. ``backup`` is the backup action a_j for this proposal, or None when none is known
        (the proposal then passes through unjudged).
        """
        state_key = str(state_key)
        proposed = int(proposed)
        if not self._enabled:
            # Switched off: pass through, no draw, probabilities frozen.
            return Verdict(proposed, proposed, False, self.probability(state_key), state_key,
                           False, self._interjections, tick, episode, level)
        self._update_previous(bool(unsafe))  # Algorithm 1, line 4 (Eq. 4)
        if backup is None:
            return Verdict(proposed, proposed, False, self.probability(state_key), state_key,
                           True, self._interjections, tick, episode, level)
        backup = int(backup)
        if state_key not in self._table and not self.frozen:  # Algorithm 1, lines 5-6
            self._table[state_key] = self._config.j0
        probability = self._table.get(state_key, self._config.j0)
        overruled = False
        if proposed != backup:  # Algorithm 1, lines 8-9: one uniform draw, only here
            overruled = bool(self._rng.random() < probability)
        judged = backup if overruled else proposed
        if overruled:
            self._interjections += 1
            self._total_interjections += 1
        self._previous = (state_key, judged == backup)
        return Verdict(proposed, judged, overruled, probability, state_key, True,
                       self._interjections, tick, episode, level)

    def end_episode(self, unsafe: bool) -> None:
        """Apply Eq. 4 for the episode's last decision (its final transition) and reset the
        per-episode state (interjection count, previous decision). Disabled: no update."""
        if self._enabled:
            self._update_previous(bool(unsafe))
        self._previous = None
        self._interjections = 0

    # -- persistence --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The probability table and the configuration, JSON-ready."""
        return {'format': 'aj_judge/probabilities/1', 'config': asdict(self._config),
                'probabilities': dict(sorted(self._table.items()))}

    def load_dict(self, data: dict) -> None:
        """Replace the probability table by ``data['probabilities']`` (from :meth:`to_dict`).

        Values are checked against this judge's bounds; the stored config is informative only.
        """
        table = data.get('probabilities') if isinstance(data, dict) else None
        if not isinstance(table, dict):
            raise ValueError('probabilities: missing or not a mapping')
        cfg = self._config
        new = {}
        for key, value in table.items():
            value = float(value)
            if not cfg.lower_bound <= value <= cfg.upper_bound:
                raise ValueError(f'probabilities: {key!r}: {value} outside '
                                 f'[{cfg.lower_bound}, {cfg.upper_bound}]')
            new[str(key)] = value
        self._table = new
        self._previous = None

    def save(self, path: Union[str, Path]) -> None:
        """Write the probability table to a JSON file (floats round-trip exactly)."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + '\n')

    def load(self, path: Union[str, Path]) -> None:
        """Read a probability table written by :meth:`save`."""
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f'{path}: {exc}') from exc
        try:
            self.load_dict(data)
        except ValueError as exc:
            raise ValueError(f'{path}: {exc}') from exc


def config_fields() -> tuple:
    """Names of the JudgeConfig fields, in order (for parameter declaration)."""
    return tuple(f.name for f in fields(JudgeConfig))
