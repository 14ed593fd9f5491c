"""Tabular SARSA (paper Section II.B, Eq. 3) and its SMDP form for temporally extended options.

Plain numpy; no rclpy. One :class:`Sarsa` is one dense Q table ``q[state, action]`` initialised
at ``q_init`` (default 0: optimistic here, since every reward of the task is <= 0, so untried
actions look best and the learner tries every action of a state before it repeats one; a
negative ``q_init`` near -1 / (1 - gamma), the value of wandering for ever, makes untried
actions look as bad as that, so the learner keeps to what it has tried and explores only with
epsilon -- measured in docs/design-notes.md, "Hierarchy" and "Learning"; the agents set -100
(flat, strategist) and -30 (tactician)). The learner draws only from the generator it was
given:

* :meth:`Sarsa.select` makes one ``rng.random()`` draw (explore or not), then either one
  ``rng.integers(n_actions)`` draw (explore: uniform over all actions) or, when several actions
  share the greedy value, one ``rng.integers(len(ties))`` draw (ties broken at random).
* The updates draw nothing.

Judge feedback (Section III.A) is :meth:`Sarsa.learn`: when a judge replaced the proposed action,
the executed action is updated with ``r`` and the proposed action with ``0.5 * r``, both
bootstrapping on the next proposed action.

Greedy evaluation mode (:attr:`Sarsa.greedy`): epsilon 0 (ties still broken by the rng) and no
learning.
"""

from __future__ import annotations

import io
import json
import math
import numbers
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from aj_agent.checks import check_rng

FORMAT = 'aj_agent/q/1'

#: Reward factor of the proposed action when a judge overruled it (paper Section III.A).
PROPOSED_REWARD_FACTOR = 0.5


@dataclass(frozen=True)
class SarsaConfig:
    """Hyper-parameters of one SARSA learner (Eq. 3; Table 1)."""

    #: Learning rate alpha of Eq. 3, 0 <= alpha <= 1 (0: frozen, every update leaves the
    #: table as it is: flying learnt tables) [-].
    alpha: float = 0.1
    #: Discount factor gamma of Eq. 3 per primitive tick (SMDP: gamma ** duration), 0..1 [-].
    gamma: float = 0.95
    #: Exploration probability of the epsilon-greedy policy (Table 1: 0.05), 0..1 [-].
    epsilon: float = 0.05
    #: Initial value of every Q entry (0: optimistic for this task's rewards <= 0) [-].
    q_init: float = 0.0
    #: Judge feedback: the proposed action that a judge overruled learns with this factor
    #: times the executed action's reward (paper Section III.A: 0.5), 0..1 [-].
    proposed_factor: float = PROPOSED_REWARD_FACTOR

    def validate(self) -> 'SarsaConfig':
        """Raise ValueError naming the offending field; return self when valid."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not math.isfinite(value):
                raise ValueError(f'{f.name}: must be a finite number, got {value!r}')
        if not 0.0 <= self.alpha <= 1.0:
            raise ValueError(f'alpha: learning rate must satisfy 0 <= alpha <= 1, '
                             f'got {self.alpha}')
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f'gamma: discount must satisfy 0 <= gamma <= 1, got {self.gamma}')
        if not 0.0 <= self.epsilon <= 1.0:
            raise ValueError(f'epsilon: must satisfy 0 <= epsilon <= 1, got {self.epsilon}')
        if not 0.0 <= self.proposed_factor <= 1.0:
            raise ValueError(f'proposed_factor: must satisfy 0 <= proposed_factor <= 1, '
                             f'got {self.proposed_factor}')
        return self


class Sarsa:
    """A dense Q table with epsilon-greedy selection and the SARSA / SMDP-SARSA updates."""

    def __init__(self, n_states: int, n_actions: int, config: SarsaConfig,
                 rng: np.random.Generator):
        for name, value in (('n_states', n_states), ('n_actions', n_actions)):
            if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
                raise ValueError(f'{name}: must be a positive integer, got {value!r}')
        self.config = config.validate()
        self.rng = check_rng(rng)
        self.n_states = int(n_states)
        self.n_actions = int(n_actions)
        self.q = np.full((self.n_states, self.n_actions), float(self.config.q_init))
        # The updates read and write single entries through a flat view of the same memory:
        # plain floats, the same IEEE arithmetic as numpy scalars, without their overhead. The
        # table is only ever written in place (load: q[...] = ...), so the view stays valid.
        self._flat = memoryview(self.q).cast('B').cast('d')
        #: Greedy evaluation mode: epsilon 0 and no learning.
        self.greedy = False
        self._alpha = float(config.alpha)
        self._gamma = float(config.gamma)
        self._epsilon = float(config.epsilon)
        self._proposed_factor = float(config.proposed_factor)

    # -- policy -------------------------------------------------------------------------------
    def greedy_action(self, s: int, allowed: Optional[Sequence[int]] = None) -> int:
        """An action of maximal Q in state s (among ``allowed``, if given); ties broken at
        random (one draw, only if tied)."""
        row = self.q[s].tolist()  # plain floats: faster than numpy for a handful of actions
        if allowed is None:
            best = max(row)
            ties = [a for a, value in enumerate(row) if value == best]
        else:
            best = max(row[a] for a in allowed)
            ties = [a for a in allowed if row[a] == best]
        if len(ties) == 1:
            return int(ties[0])
        return int(ties[self.rng.integers(len(ties))])

    def select(self, s: int, allowed: Optional[Sequence[int]] = None) -> int:
        """Epsilon-greedy action in state s (Table 1: epsilon 0.05).

        ``allowed`` restricts the choice to some actions (e.g. the options whose initiation
        set holds s); exploration is then uniform over them.
        """
        epsilon = 0.0 if self.greedy else self._epsilon
        if self.rng.random() < epsilon:
            if allowed is None:
                return int(self.rng.integers(self.n_actions))
            return int(allowed[self.rng.integers(len(allowed))])
        return self.greedy_action(s, allowed)

    def value(self, s: int, allowed: Optional[Sequence[int]] = None) -> float:
        """Greedy value max_a Q(s, a) (the bootstrap of a truncated transition), over
        ``allowed`` actions if given."""
        if allowed is None:
            return float(self.q[s].max())
        row = self.q[s].tolist()
        return float(max(row[a] for a in allowed))

    # -- updates ------------------------------------------------------------------------------
    def update(self, s: int, a: int, r: float, s2: int, a2: int, terminal: bool = False) -> None:
        """One SARSA update (Eq. 3): the SMDP update over one tick (gamma ** 1 is gamma);
        a terminal transition bootstraps on nothing."""
        self.smdp_update(s, a, r, 1, s2, a2, terminal)

    def smdp_update(self, s: int, o: int, discounted_reward: float, duration: int, s2: int,
                    o2: int, terminal: bool = False) -> None:
        """SMDP SARSA over an option that ran ``duration`` ticks (Algorithm 2, lines 10-12).

        ``discounted_reward`` is R = sum_{i<duration} gamma^i r_{t+i+1}; the target is
        R + gamma^duration * Q(s2, o2), or R when terminal.
        """
        if self.greedy:
            return
        q, alpha, gamma, n = self._flat, self._alpha, self._gamma, self.n_actions
        so = s * n + o  # q[s, o]
        if terminal:
            q[so] += alpha * (discounted_reward - q[so])
        else:
            q[so] += alpha * (discounted_reward + gamma ** duration * q[s2 * n + o2] - q[so])

    def truncated_update(self, s: int, a: int, r: float, s2: int, duration: int = 1) -> None:
        """Update for a transition after which the learner does not act (a step cap).

        The next action is never taken, so the SARSA bootstrap Q(s2, a2) is replaced by the
        greedy value max_a Q(s2, a); no draw. ``r`` is discounted over ``duration`` ticks.
        """
        if self.greedy:
            return
        q, alpha = self._flat, self._alpha
        sa = s * self.n_actions + a  # q[s, a]
        q[sa] += alpha * (r + self._gamma ** duration * self.value(s2) - q[sa])

    def learn(self, s: int, executed: Optional[int], proposed: int, r: float, s2: int,
              a2: Optional[int], terminal: bool = False, duration: int = 1,
              after: Optional[float] = None) -> None:
        """Eq. 3 with judge feedback (paper Section III.A): the one update every learner calls.

        The executed action gets reward r; when a judge replaced the proposal, the proposed
        action also gets ``proposed_factor`` * r (0.5); both bootstrap on the next proposed
        action a2 (gamma ** duration for an option). ``executed=None``: the judge executed
        something that has no entry in this table (the strategist's RECHARGE), so only the
        proposed action learns, with ``proposed_factor`` * r. ``a2=None`` with
        ``terminal=False`` means truncated (greedy bootstrap). ``after``: a bootstrap given
        from outside, the discounted value of what follows: the target is the action's reward
        plus ``after`` (the proposed action's reward is scaled, ``after`` is not).
        Executed first, then proposed.
        """
        if self.greedy:
            return
        pairs = ((executed, r), (proposed, self._proposed_factor * r))
        for action, reward in pairs if executed is not None else pairs[1:]:
            if after is not None:
                self.smdp_update(s, action, reward + after, duration, s2, 0, terminal=True)
            elif terminal:
                self.smdp_update(s, action, reward, duration, s2, 0, terminal=True)
            elif a2 is None:
                self.truncated_update(s, action, reward, s2, duration)
            else:
                self.smdp_update(s, action, reward, duration, s2, a2)
            if proposed == executed:
                break

    # -- persistence --------------------------------------------------------------------------
    def save(self, path: Union[str, Path], discretiser: Optional[dict] = None,
             **extra) -> None:
        """Write the table, the configuration and the discretiser settings to ``path`` (.npz)."""
        save_tables(path, {'q': self.q}, {'config': asdict(self.config),
                                          'discretiser': discretiser, **extra})

    @classmethod
    def load(cls, path: Union[str, Path], rng: np.random.Generator,
             config: Optional[SarsaConfig] = None) -> Tuple['Sarsa', dict]:
        """Read a table written by :meth:`save`; return (learner, metadata).

        ``config`` overrides the stored configuration (e.g. to continue with another alpha);
        ``metadata['discretiser']`` holds the discretiser settings.
        """
        arrays, meta = load_tables(path)
        if 'q' not in arrays:
            raise ValueError(f'{path}: no Q table "q"')
        q = arrays['q']
        if q.ndim != 2:
            raise ValueError(f'{path}: Q table must be 2-D, got shape {q.shape}')
        if config is None:
            config = SarsaConfig(**meta.get('config', {}))
        learner = cls(q.shape[0], q.shape[1], config, rng)
        learner.q[...] = q
        return learner, meta


def save_tables(path: Union[str, Path], arrays: dict, meta: dict) -> None:
    """Write named arrays plus JSON metadata to exactly ``path`` (no '.npz' appended)."""
    buffer = io.BytesIO()
    payload = {name: np.asarray(a, dtype=float) for name, a in arrays.items()}
    payload['meta'] = np.array(json.dumps({'format': FORMAT, **meta}, sort_keys=True))
    np.savez(buffer, **payload)
    path = Path(path)
    tmp = path.with_name(path.name + '.tmp')
    tmp.write_bytes(buffer.getvalue())
    os.replace(tmp, path)


def load_tables(path: Union[str, Path]) -> Tuple[dict, dict]:
    """Read what :func:`save_tables` wrote: (arrays, metadata). ValueError on a bad file."""
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files if name != 'meta'}
            meta = json.loads(str(data['meta'])) if 'meta' in data.files else None
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f'{path}: not a saved Q table ({exc})') from exc
    if not isinstance(meta, dict) or meta.get('format') != FORMAT:
        raise ValueError(f'{path}: not a saved Q table (format {FORMAT!r} expected)')
    return arrays, meta
