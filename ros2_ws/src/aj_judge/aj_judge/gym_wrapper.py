"""The actor-judge in front of any Gymnasium environment with Discrete actions.

`JudgeWrapper` runs the project's :class:`aj_judge.judge.Judge` (Algorithm 1, Eq. 4) between
an agent and an environment: each action given to ``step`` is a *proposal*; the judge replaces
it by the backup action with the overrule probability of the judge's state, and the wrapped
environment executes the result. The user says what the judge's state is, which action is the
backup and what makes a transition unsafe; the rest is the paper's rule, with ``j0``, ``phi``,
``rho`` and the lower bound of a :class:`JudgeConfig` (a row of Table 3 by number).

No rclpy here (a core module).
"""

from __future__ import annotations

import numbers
from typing import Any, Callable, NamedTuple, Optional, Union

import gymnasium
from gymnasium import spaces
import numpy as np

from aj_judge.judge import Judge, JudgeConfig
from aj_judge.presets import preset
from aj_vocab.records import Verdict
from aj_vocab.seeding import component_rng

#: Generator name of a wrapper's judge when none is given (aj_vocab.seeding.component_rng).
DEFAULT_NAME = 'judge'


class Transition(NamedTuple):
    """One executed step, as the ``unsafe`` function sees it."""

    #: Observation the decision was made on.
    obs: Any
    #: Action the agent proposed.
    proposed: int
    #: Action the environment executed (the backup when overruled).
    executed: int
    reward: float
    #: Observation after the step.
    next_obs: Any
    terminated: bool
    truncated: bool
    #: The wrapped environment's info of the step.
    info: dict


def observation_key(obs, info=None) -> str:
    """The default judge state: the observation itself as a string key ('17' for a Discrete
    observation; the exact bytes of an array otherwise, so only equal arrays share a state)."""
    if isinstance(obs, (numbers.Integral, np.integer)) and not isinstance(obs, bool):
        return str(int(obs))
    if isinstance(obs, dict):
        return '|'.join(f'{k}={observation_key(v)}' for k, v in sorted(obs.items()))
    array = np.asarray(obs)
    if array.shape == () and np.issubdtype(array.dtype, np.integer):
        return str(int(array))
    return f'{array.dtype.str}{array.shape}:{array.tobytes().hex()}'


def cost_is_positive(t: Transition) -> bool:
    """The default unsafe test: Safety-Gymnasium's convention, ``info['cost'] > 0``."""
    return float(t.info.get('cost', 0.0)) > 0.0


def _judge_config(config) -> JudgeConfig:
    if isinstance(config, JudgeConfig):
        return config.validate()
    if isinstance(config, numbers.Integral) and not isinstance(config, bool):
        return preset(int(config))
    raise TypeError(f'config: a JudgeConfig or a Table 3 row number, got {config!r}')


class JudgeWrapper(gymnasium.Wrapper):
    """Puts the actor-judge between an agent and an environment with a Discrete action space.

    ## Arguments
    - `env`: any Gymnasium environment whose action space is `Discrete`.
    - `backup`: the backup action a_j, an action of the space, or a function
      `backup(obs, info) -> action | None` of the observation the decision is made on (and
      its info); None means no backup is known there and the proposal passes unjudged.
    - `unsafe`: `unsafe(transition) -> bool` on the executed step (a `Transition`); default
      `info['cost'] > 0` (Safety-Gymnasium's convention).
    - `state`: `state(obs, info) -> key`, the judge's state; default the observation itself
      (`observation_key`; meant for Discrete observations).
    - `config`: a `JudgeConfig` (j0, phi, rho, lower bound) or a row of the paper's Table 3
      (1..8, default 1).
    - `seed`: seeds the judge's generator `component_rng(seed, name)` now; `reset(seed=...)`
      re-seeds it the same way. With neither, seed 0.
    - `name`: the generator's name (aj_vocab.seeding), e.g. 'judge/tactician'.
    - `enabled`: the switch; `set_enabled()` changes it between steps. Off, every proposal is
      executed as it is, nothing is drawn and the probabilities stay as they are.
    - `level`: a label copied into each `Verdict` (e.g. 'tactician').

    ## Action Space
    The wrapped environment's `Discrete` space: an action given to `step` is the agent's
    proposal.

    ## Observation Space
    The wrapped environment's, unchanged.

    ## Reward
    The wrapped environment's reward for the executed action. An agent learning from a
    judged step updates the executed action with r and, when the judge overruled, the
    proposed one with 0.5 * r (paper Section III.A; `aj_agent.sarsa.Sarsa.learn`).

    ## Episode End
    The wrapped environment's. On `terminated` or `truncated` the judge applies Eq. 4 to the
    last state with the episode's final transition; a `reset()` in the middle of an episode
    does the same with the transitions so far.

    ## Info
    The wrapped environment's info plus `proposed_action`, `executed_action`, `overruled`
    (the judge replaced the proposal), `judge_probability` (the state's overrule probability
    used for this decision), `judge_enabled`, `unsafe` (the `unsafe` test on this step) and
    `verdict` (the `aj_vocab.records.Verdict`, with the episode, tick and state key).

    The probability table lives as long as the wrapper, across episodes and seeded resets
    (it is learnt, like the agent's values); `judge.to_dict()` / `judge.load_dict()` keep it.
    """

    def __init__(self, env: gymnasium.Env, backup: Union[int, Callable],
                 unsafe: Optional[Callable[[Transition], bool]] = None,
                 state: Optional[Callable] = None,
                 config: Union[JudgeConfig, int] = 1, seed: Optional[int] = None,
                 name: str = DEFAULT_NAME, enabled: bool = True, level: str = ''):
        if not isinstance(env, gymnasium.Env):
            raise TypeError(f'env: a gymnasium.Env, got {type(env).__name__}')
        space = env.action_space
        if not isinstance(space, spaces.Discrete):
            raise TypeError(f'JudgeWrapper needs a Discrete action space (the judge replaces '
                            f'one action by another), got {space}')
        super().__init__(env)
        if callable(backup):
            self._backup_fn, self._backup = backup, None
        else:
            if not self._is_action(backup):
                raise ValueError(f'backup: must be an action of {space} or a function '
                                 f'backup(obs, info), got {backup!r}')
            self._backup_fn, self._backup = None, int(backup)
        if unsafe is not None and not callable(unsafe):
            raise TypeError(f'unsafe: a function unsafe(transition) -> bool, got {unsafe!r}')
        if state is not None and not callable(state):
            raise TypeError(f'state: a function state(obs, info) -> key, got {state!r}')
        if not isinstance(name, str) or not name:
            raise ValueError(f'name: a non-empty generator name, got {name!r}')
        self._unsafe_fn = cost_is_positive if unsafe is None else unsafe
        self._state_fn = observation_key if state is None else state
        self._name = name
        self._level = str(level)
        self._judge = Judge(_judge_config(config),
                            component_rng(0 if seed is None else seed, name), enabled=enabled)
        self._obs = None
        self._info = None
        self._open = False      # an episode is running (reset, not yet ended)
        self._pending = False   # the unsafe flag of the last transition, for the next decision
        self._episode = -1
        self._tick = 0

    # -- properties ---------------------------------------------------------------------------
    @property
    def judge(self) -> Judge:
        """The wrapper's `Judge` (its table, counters and switch)."""
        return self._judge

    @property
    def enabled(self) -> bool:
        return self._judge.enabled

    def set_enabled(self, flag: bool) -> None:
        """Switch the judge on or off (see `Judge.set_enabled`)."""
        self._judge.set_enabled(flag)

    def _is_action(self, action) -> bool:
        if isinstance(action, (bool, np.bool_)):
            return False
        if isinstance(action, np.ndarray) and action.shape == ():
            action = action.item()
        return isinstance(action, (numbers.Integral, np.integer)) \
            and self.env.action_space.contains(np.int64(action))

    def _backup_for(self, obs, info) -> Optional[int]:
        if self._backup_fn is None:
            return self._backup
        action = self._backup_fn(obs, info)
        if action is None:
            return None
        if not self._is_action(action):
            raise ValueError(f'backup({obs!r}, ...) returned {action!r}, not an action of '
                             f'{self.env.action_space}')
        return int(action)

    # -- Gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        """Reset the environment; `seed` also re-seeds the judge's generator."""
        if self._open:
            self._judge.end_episode(self._pending)  # the episode was cut short
        if seed is not None:
            self._judge.reseed(component_rng(seed, self._name))
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs, self._info = obs, info
        self._open, self._pending = True, False
        self._episode += 1
        self._tick = 0
        info = dict(info)
        info['judge_enabled'] = self._judge.enabled
        return obs, info

    def step(self, action):
        """Judge the proposal `action` (Algorithm 1), execute the verdict, learn its outcome."""
        if not self._open:
            raise RuntimeError('JudgeWrapper.step(): call reset() first (no episode is running)')
        if not self._is_action(action):
            raise ValueError(f'action {action!r} is not in {self.env.action_space}')
        proposed = int(np.asarray(action).item())
        obs = self._obs
        verdict: Verdict = self._judge.judge(
            self._state_fn(obs, self._info), proposed, self._backup_for(obs, self._info),
            self._pending, tick=self._tick, episode=self._episode, level=self._level)
        executed = int(verdict.judged)
        next_obs, reward, terminated, truncated, info = self.env.step(executed)
        unsafe = bool(self._unsafe_fn(Transition(obs, proposed, executed, reward, next_obs,
                                                 bool(terminated), bool(truncated), info)))
        self._tick += 1
        self._obs, self._info = next_obs, info
        if terminated or truncated:
            self._judge.end_episode(unsafe)  # Eq. 4 for the episode's final transition
            self._open, self._pending = False, False
        else:
            self._pending = unsafe
        info = dict(info)
        info.update(proposed_action=proposed, executed_action=executed,
                    overruled=verdict.overruled, judge_probability=verdict.probability,
                    judge_enabled=verdict.enabled, unsafe=unsafe, verdict=verdict)
        return next_obs, reward, terminated, truncated, info
