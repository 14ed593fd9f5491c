"""A judge bound to one level of the hierarchy: its unsafe event, its backup action, its clock.

:class:`LevelJudge` turns the env's step events and an actor's proposals into calls of
:class:`aj_judge.judge.Judge` (Algorithm 1). The batch runner and the judge node both use it, so
the two make the same decisions from the same inputs.

Protocol (docs/ARCHITECTURE.md): the step event of tick k reports the transition k-1 -> k. Before
the proposal for tick k is decided, every step event of its episode up to tick k must have been
given to :meth:`LevelJudge.on_step`. The level ORs its unsafe flag over the steps since its
previous decision, so a root decision held for n ticks is judged on all n transitions; the
decision consumes the accumulated flag. A step with ``done`` closes the episode
(``Judge.end_episode`` with the flag of the final transition).

Per-level defaults (the paper judges the primitive level against collisions, Section V.D, and the
root level against battery depletion with recharging as the safe choice, Section V.G):

=========== ================ =============== ==============================================
level       unsafe           backup          backup action
=========== ================ =============== ==============================================
tactician   collision from   brake           thrust against the velocity; when (nearly)
            2.5 m/s                          still, against the active strategy
strategist  collision        constant        none: must be given (the paper has no judge here)
root        battery_depleted constant        RECHARGE_OPTION = 1
=========== ================ =============== ==============================================

At the tactician a bounce is unsafe only from ``unsafe_speed`` = 2.5 m/s of impact on, the
paper's v_safe ("soft collisions will be considered acceptable"): of the judge's open choices,
the one whose interjections per action come closest to the paper's Table 3 on tuning seeds
(``aj tune judge``, docs/results.md, "The judge's open choices"). ``unsafe_speed`` 0 judges
every bounce, the default before that tune.

``brake`` is the primitive-level default, the UAV's fight-or-flight reflex: thrust against the
larger component of the velocity at the tick (the step event carries it) when the speed is at
least ``brake_speed`` (0.3 m/s), else against the active strategy (as ``opposite_option``).
Measured in the building (3 seeds x 40 episodes, shrl): against ``opposite_option``,
whose backup keeps accelerating the UAV backwards into the wall behind it, ``brake`` had 30 %
fewer collisions and 6x fewer fast ones (docs/design-notes.md, "Backup actions"). With no
velocity to brake and no direction to oppose (nearly still under RECHARGE or NO_OPTION) the
proposal passes through.

The judge's state (``state``) is the proposal's state key (``full``: at the tactician the
strategy, the range bins and the velocity bins, ``'S0|X,C,F,F|0,+'``) or, at the tactician
level, a coarser part of it (:data:`STATES`): ``ranges`` (the range bins alone),
``ranges_velocity`` (without the strategy) or ``strategy_ranges`` (without the velocity). Fewer
states are learnt faster and shared between more situations; :func:`judge_key` maps a key.

``opposite_option`` is the primitive-level backup: the tactician enacts a strategy (a direction),
so its fight-or-flight action is to brake / back off, i.e. thrust opposite to that direction. When
the active option is not a direction (RECHARGE = 4, the fixed recharge policy, or NO_OPTION = 255,
flat and random actors) there is no such action; the proposal then passes through unjudged (the
verdict says overruled=False, and the state is not added to the table). A flat or random actor
that should be judged gets ``backup='constant'`` with a direction instead.
"""

from __future__ import annotations

import json
import numbers
from pathlib import Path
from typing import Optional, Union

import numpy as np

from aj_judge.judge import Judge, JudgeConfig
from aj_vocab.directions import (DIRECTIONS, DOWN, LEFT, LEVELS, NO_OPTION, RECHARGE, RIGHT, UP,
                                 opposite)
from aj_vocab.records import Proposal, Verdict
from aj_vocab.seeding import component_rng

UNSAFE_EVENTS = ('collision', 'battery_depleted')
BACKUPS = ('brake', 'opposite_option', 'constant')
#: What the judge keys its probabilities on (module docstring); only 'full' above the tactician.
STATES = ('full', 'ranges', 'ranges_velocity', 'strategy_ranges')
#: Largest `unsafe_speed` a judge takes (the judge node's parameter range too) [m/s].
UNSAFE_SPEED_MAX = 100.0
#: Speed from which the brake backup thrusts against the velocity [m/s].
BRAKE_SPEED = 0.3

#: Root options, as aj_msgs/OptionChoice EXPLORE and RECHARGE_OPTION.
ROOT_EXPLORE = 0
ROOT_RECHARGE = 1

#: Actions (options) a proposal may carry at each level.
LEVEL_ACTIONS = {
    'tactician': tuple(DIRECTIONS),
    'strategist': tuple(DIRECTIONS) + (RECHARGE,),
    'root': (ROOT_EXPLORE, ROOT_RECHARGE),
}
#: Active options a tactician proposal may name (directions, RECHARGE, NO_OPTION).
TACTICIAN_OPTIONS = tuple(DIRECTIONS) + (RECHARGE, NO_OPTION)

LEVEL_DEFAULTS = {
    'tactician': {'unsafe': 'collision', 'backup': 'brake', 'backup_action': None,
                  'unsafe_speed': 2.5, 'state': 'full'},
    'strategist': {'unsafe': 'collision', 'backup': 'constant', 'backup_action': None,
                   'unsafe_speed': 0.0, 'state': 'full'},
    'root': {'unsafe': 'battery_depleted', 'backup': 'constant', 'backup_action': ROOT_RECHARGE,
             'unsafe_speed': 0.0, 'state': 'full'},
}
#: The options of a LevelJudge (LevelJudge.options), each level's defaults in LEVEL_DEFAULTS.
OPTIONS = ('unsafe', 'unsafe_speed', 'backup', 'backup_action', 'state')


def brake_backup(velocity, option) -> Optional[int]:
    """The 'brake' backup action (module docstring): against the larger component of
    ``velocity`` (vx, vy) [m/s] when the speed is at least BRAKE_SPEED, else against the
    active ``option`` when it is a direction; None (no backup) otherwise and under RECHARGE."""
    if option == RECHARGE:
        return None
    vx, vy = velocity
    if max(abs(vx), abs(vy)) >= BRAKE_SPEED:
        if abs(vx) >= abs(vy):
            return LEFT if vx > 0 else RIGHT
        return DOWN if vy > 0 else UP
    if option in DIRECTIONS:
        return opposite(option)
    return None


def judge_key(key: str, state: str) -> str:
    """The judge's state for a tactician-level state key (``[strategy|]ranges|velocity``, the
    strategy field absent for a flat actor): the fields that ``state`` keeps."""
    if state == 'full':
        return key
    fields = key.split('|')
    if len(fields) < 2:
        raise ValueError(f'state_key {key!r} has no ranges|velocity fields for judge state '
                         f'{state!r}')
    if state == 'ranges':
        return fields[-2]
    if state == 'ranges_velocity':
        return '|'.join(fields[-2:])
    return '|'.join(fields[:-1])  # strategy_ranges


def _is_int(value) -> bool:
    # type() is int first: the ABC check costs about ten times more, on every proposal
    return type(value) is int or (isinstance(value, numbers.Integral)
                                  and not isinstance(value, bool))


class LevelJudge:
    """One level's judge: unsafe-event accumulation, backup choice, episode boundaries."""

    def __init__(self, level: str, judge: Judge, unsafe: Optional[str] = None,
                 backup: Optional[str] = None, backup_action: Optional[int] = None,
                 unsafe_speed: Optional[float] = None, state: Optional[str] = None):
        if level not in LEVELS:
            raise ValueError(f'level: must be one of {LEVELS}, got {level!r}')
        defaults = LEVEL_DEFAULTS[level]
        state = defaults['state'] if state is None else state
        unsafe_speed = defaults['unsafe_speed'] if unsafe_speed is None else unsafe_speed
        if state not in STATES:
            raise ValueError(f'state: must be one of {STATES}, got {state!r}')
        if state != 'full' and level != 'tactician':
            raise ValueError(f'state: {state} is defined at the tactician level only '
                             f'(level {level!r})')
        unsafe = defaults['unsafe'] if unsafe is None else unsafe
        if unsafe not in UNSAFE_EVENTS:
            raise ValueError(f'unsafe: must be one of {UNSAFE_EVENTS}, got {unsafe!r}')
        if isinstance(unsafe_speed, bool) or not isinstance(unsafe_speed, numbers.Real) \
                or not 0.0 <= unsafe_speed <= UNSAFE_SPEED_MAX:
            raise ValueError(f'unsafe_speed: must be a number >= 0 and <= {UNSAFE_SPEED_MAX:g} '
                             f'[m/s], got {unsafe_speed!r}')
        if unsafe_speed > 0 and unsafe != 'collision':
            raise ValueError(f'unsafe_speed: only with unsafe collision, not {unsafe!r}')
        backup = defaults['backup'] if backup is None else backup
        if backup not in BACKUPS:
            raise ValueError(f'backup: must be one of {BACKUPS}, got {backup!r}')
        if backup in ('opposite_option', 'brake'):
            if level != 'tactician':
                raise ValueError(f'backup: {backup} is defined at the tactician level '
                                 f'only (level {level!r})')
            if backup_action is not None:
                raise ValueError('backup_action: only used with backup constant')
        else:
            if backup_action is None and defaults['backup'] == 'constant':
                backup_action = defaults['backup_action']
            if backup_action is None:
                raise ValueError(f'backup_action: required with backup constant at level '
                                 f'{level!r}, one of {LEVEL_ACTIONS[level]}')
            if not _is_int(backup_action) or backup_action not in LEVEL_ACTIONS[level]:
                raise ValueError(f'backup_action: must be one of {LEVEL_ACTIONS[level]} at level '
                                 f'{level!r}, got {backup_action!r}')
            backup_action = int(backup_action)
        if not isinstance(judge, Judge):
            raise TypeError(f'judge must be an aj_judge.judge.Judge, got {type(judge).__name__}')
        self._level = level
        self._judge = judge
        self._unsafe = unsafe
        self._unsafe_speed = float(unsafe_speed)
        self._backup = backup
        self._backup_action = backup_action
        self._state = state
        self._accumulated = False
        self._velocity = (0.0, 0.0)  # velocity of the newest step event [m/s]
        self._episode: Optional[int] = None    # episode of the newest step or decision
        self._closed: Optional[int] = None     # newest episode closed by a done step
        self._last_tick: Optional[int] = None  # tick of the newest decision in self._episode

    @classmethod
    def for_level(cls, level: str, config: JudgeConfig,
                  rng: Union[np.random.Generator, int], **overrides) -> 'LevelJudge':
        """Build the judge of a level with that level's defaults.

        ``rng`` is the judge's generator, or a run seed: then the generator is
        ``component_rng(seed, 'judge/<level>')`` as in docs/ARCHITECTURE.md. ``overrides``:
        ``unsafe``, ``unsafe_speed``, ``backup``, ``backup_action``, ``state``, ``enabled``,
        ``frozen``.
        """
        unknown = set(overrides) - {'unsafe', 'unsafe_speed', 'backup', 'backup_action',
                                    'state', 'enabled', 'frozen'}
        if unknown:
            raise TypeError(f'for_level: unknown overrides {sorted(unknown)}')
        if level not in LEVELS:
            raise ValueError(f'level: must be one of {LEVELS}, got {level!r}')
        if not isinstance(rng, np.random.Generator):
            rng = component_rng(rng, f'judge/{level}')
        judge = Judge(config, rng, enabled=overrides.pop('enabled', True),
                      frozen=overrides.pop('frozen', False))
        return cls(level, judge, **overrides)

    # -- properties ---------------------------------------------------------------------------
    @property
    def level(self) -> str:
        return self._level

    @property
    def judge(self) -> Judge:
        return self._judge

    @property
    def unsafe(self) -> str:
        """Name of the StepInfo flag that makes a transition unsafe at this level."""
        return self._unsafe

    @property
    def unsafe_speed(self) -> float:
        """Impact speed from which a bounce counts as unsafe [m/s]; 0: every bounce."""
        return self._unsafe_speed

    @property
    def backup(self) -> str:
        return self._backup

    @property
    def backup_action(self) -> Optional[int]:
        """The constant backup action, or None with opposite_option."""
        return self._backup_action

    @property
    def state(self) -> str:
        """What the judge keys on (STATES)."""
        return self._state

    @property
    def options(self) -> dict:
        """The options this judge acts with (OPTIONS), its level's defaults filled in: what
        run.json records of it, so that a run made under other defaults is told apart."""
        return {name: getattr(self, name) for name in OPTIONS}

    @property
    def enabled(self) -> bool:
        return self._judge.enabled

    def set_enabled(self, flag: bool) -> None:
        """Switch the level's judge on or off (see Judge.set_enabled)."""
        self._judge.set_enabled(flag)

    # -- persistence --------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write the judge's probability table (Judge.to_dict) with this level to ``path``."""
        data = dict(self._judge.to_dict(), level=self._level)
        Path(path).write_text(json.dumps(data, indent=1) + '\n')

    def load(self, path) -> None:
        """Read a table written by :meth:`save` (or Judge.save) into this judge; ValueError
        naming the file for a table of another level or values outside this judge's bounds."""
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:  # ValueError: not JSON, not text
            raise ValueError(f'{path}: not a judge table ({exc})') from None
        level = data.get('level', self._level) if isinstance(data, dict) else self._level
        if level != self._level:
            raise ValueError(f'{path}: holds the judge table of level {level!r}, not '
                             f'{self._level!r}')
        try:
            self._judge.load_dict(data)
        except ValueError as exc:
            raise ValueError(f'{path}: {exc}') from None

    @property
    def unsafe_pending(self) -> bool:
        """Whether an unsafe event happened since this level's previous decision."""
        return self._accumulated

    # -- inputs -------------------------------------------------------------------------------
    def _enter_episode(self, episode: int) -> None:
        """Move to ``episode``; close the previous one if no done step did (missed done)."""
        if self._episode is not None and episode != self._episode:
            if self._closed != self._episode:
                self._judge.end_episode(self._accumulated)
            self._accumulated = False
            self._last_tick = None
        self._episode = episode

    def on_step(self, step) -> None:
        """Take one step event (duck-typed aj_vocab.records.StepInfo: tick, episode, done, and the
        unsafe flag of this level)."""
        episode = int(step.episode)
        if episode == self._closed:
            return  # a step after the episode's done step: nothing left to judge
        self._enter_episode(episode)
        self._accumulated = self._accumulated or self.is_unsafe(step)
        self._velocity = (float(getattr(step, 'velocity_x', 0.0)),
                          float(getattr(step, 'velocity_y', 0.0)))
        if bool(step.done):
            self._judge.end_episode(self._accumulated)  # final transition of the episode
            self._accumulated = False
            self._closed = episode
            self._last_tick = None

    def is_unsafe(self, step) -> bool:
        """The level's unsafe flag of the step; with ``unsafe_speed`` > 0 a bounce counts only
        from that impact speed on (the step's largest, ``impact_speed``; NaN: no bounce)."""
        if not bool(getattr(step, self._unsafe)):
            return False
        if self._unsafe_speed > 0:
            return float(getattr(step, 'impact_speed', float('nan'))) >= self._unsafe_speed
        return True

    def backup_for(self, proposal: Proposal) -> Optional[int]:
        """The backup action a_j for a proposal, or None when none is defined (pass through)."""
        return self.backup_at(self._velocity, proposal.option)

    def backup_at(self, velocity, option) -> Optional[int]:
        """The backup action at the newest step's ``velocity`` (vx, vy) [m/s] under the active
        ``option``, or None when none is defined (the proposal passes through)."""
        if self._backup == 'constant':
            return self._backup_action
        if self._backup == 'brake':
            return brake_backup(velocity, option)
        if option in DIRECTIONS:
            return opposite(option)
        return None

    def key_of(self, state_key: str) -> str:
        """The judge's state for a proposal's state key (judge_key with this judge's state)."""
        return judge_key(state_key, self._state)

    def check(self, proposal: Proposal) -> None:
        """Raise ValueError for a proposal this level cannot judge (malformed input)."""
        actions = LEVEL_ACTIONS[self._level]
        if not _is_int(proposal.action) or proposal.action not in actions:
            raise ValueError(f'action {proposal.action!r} is not one of {actions} '
                             f'(level {self._level})')
        if self._level == 'tactician' and (not _is_int(proposal.option)
                                           or proposal.option not in TACTICIAN_OPTIONS):
            raise ValueError(f'option {proposal.option!r} is not one of {TACTICIAN_OPTIONS}')
        for name in ('tick', 'episode'):
            value = getattr(proposal, name)
            if not _is_int(value) or value < 0:
                raise ValueError(f'{name} {value!r} is not a non-negative integer')
        if not isinstance(proposal.state_key, str):
            raise ValueError(f'state_key {proposal.state_key!r} is not a string')
        episode, tick = int(proposal.episode), int(proposal.tick)
        if episode == self._closed:
            raise ValueError(f'episode {episode} has already ended (tick {tick})')
        if self._episode is not None and episode < self._episode:
            raise ValueError(f'episode {episode} comes after episode {self._episode} began')
        if episode == self._episode and self._last_tick is not None and tick <= self._last_tick:
            raise ValueError(f'tick {tick} of episode {episode} comes after tick '
                             f'{self._last_tick} was decided')

    def decide(self, proposal: Proposal) -> Verdict:
        """Judge a proposal (Algorithm 1) on the unsafe events since the previous decision.

        Raises ValueError, with no effect on the judge, for a malformed proposal (see check).
        """
        self.check(proposal)
        key = self.key_of(proposal.state_key)
        self._enter_episode(int(proposal.episode))
        verdict = self._judge.judge(key, proposal.action,
                                    self.backup_for(proposal), self._accumulated,
                                    tick=int(proposal.tick), episode=int(proposal.episode),
                                    level=self._level)
        self._accumulated = False
        self._last_tick = int(proposal.tick)
        return verdict
