"""Agent settings files: the learners' parameters for in-process runs and node graphs alike.

A YAML file with up to four sections, ``flat``, ``tactician``, ``strategist`` and ``root``,
each a mapping of the level's parameter names -- the same names the agent nodes declare (the
SARSA fields ``alpha``, ``gamma``, ``epsilon``, ``q_init`` flat beside the level's own), e.g.::

    tactician: {frame: strategy, stationary_along: true, q_init: -30.0}
    flat: {q_init: -20.0}

Sections and keys left out keep their defaults. ``load(path)`` returns an :class:`AgentSettings`
(the validated :class:`FlatConfig` and :class:`HierarchyConfig`); ``node_parameters(level)``
gives the ``ros__parameters`` of that level's node, so ``aj experiment`` and ``aj run`` read
one file the same way. Errors name the file, the section, the key and the reason. No rclpy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Union

from aj_agent.configs import (FlatConfig, HierarchyConfig, RootConfig, StrategistConfig,
                              TacticianConfig)
from aj_agent.sarsa import SarsaConfig

SECTIONS = {'flat': FlatConfig, 'tactician': TacticianConfig, 'strategist': StrategistConfig,
            'root': RootConfig}
#: Fields the hierarchy copies from the tactician into the strategist and the root (their
#: option masks); set on the tactician only.
_COPIED = {'strategist': ('subgoal_range', 'stationary_speed', 'stationary_along'),
           'root': ('full_battery',)}


class AgentConfigError(ValueError):
    """A malformed agent settings file (the message names file, section, key, reason)."""


def _coerce(default, value):
    """The file's value in the type of the default (lists -> tuples, ints -> floats)."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f'must be true or false, got {value!r}')
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f'must be a number, got {value!r}')
        return float(value)
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f'must be an integer, got {value!r}')
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f'must be a list, got {value!r}')
        return tuple(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f'must be a string, got {value!r}')
        return value
    return value


def _section(cls, values: dict, where: str):
    """A config dataclass from a flat mapping of node parameter names."""
    defaults = cls()
    sarsa_names = {f.name for f in dataclasses.fields(SarsaConfig)}
    own = {f.name for f in dataclasses.fields(cls) if f.name != 'sarsa'}
    known = own | (sarsa_names if hasattr(defaults, 'sarsa') else set())
    for level, copied in _COPIED.items():
        if cls is SECTIONS[level]:
            known -= set(copied)  # set on the tactician; the hierarchy copies them
    unknown = sorted(set(values) - known)
    if unknown:
        raise AgentConfigError(f'{where}: unknown key {unknown[0]!r}; known: '
                               f'{", ".join(sorted(known))}')
    kwargs, sarsa = {}, {}
    for key, value in values.items():
        target = sarsa if key in sarsa_names else kwargs
        default = getattr(defaults.sarsa if key in sarsa_names else defaults, key)
        try:
            target[key] = _coerce(default, value)
        except ValueError as exc:
            raise AgentConfigError(f'{where}.{key}: {exc}') from None
    if sarsa:
        kwargs['sarsa'] = dataclasses.replace(defaults.sarsa, **sarsa)
    try:
        return cls(**kwargs).validate()
    except ValueError as exc:
        raise AgentConfigError(f'{where}: {exc}') from None


@dataclass(frozen=True)
class AgentSettings:
    """The learners' settings of a run (defaults where a file said nothing)."""

    flat: FlatConfig = field(default_factory=FlatConfig)
    hierarchy: HierarchyConfig = field(default_factory=HierarchyConfig)
    #: The file's sections as given (for run.json and the node parameter files).
    raw: Dict[str, dict] = field(default_factory=dict)

    def node_parameters(self, level: str) -> dict:
        """Parameters of the node of ``level`` ('flat', 'tactician', 'strategist', 'root')
        that this file sets; the strategist and the root also get the tactician's values
        their option masks use."""
        if level not in SECTIONS:
            raise ValueError(f'level: must be one of {", ".join(SECTIONS)}, got {level!r}')
        values = dict(self.raw.get(level, {}))
        if level == 'strategist':
            tactician = self.hierarchy.tactician
            values.update(subgoal_range=float(tactician.range_thresholds[0]),
                          stationary_speed=float(tactician.stationary_speed),
                          stationary_along=bool(tactician.stationary_along))
        if level == 'root':
            values.update(full_battery=float(self.hierarchy.tactician.full_battery))
        return {key: list(value) if isinstance(value, tuple) else value
                for key, value in values.items()}


def from_dict(data, source: str = '<dict>') -> AgentSettings:
    """Settings from a parsed mapping (see the module docstring)."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise AgentConfigError(f'{source}: must be a mapping of sections '
                               f'({", ".join(SECTIONS)}), got {type(data).__name__}')
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise AgentConfigError(f'{source}: unknown section {unknown[0]!r}; one of '
                               f'{", ".join(SECTIONS)}')
    configs, raw = {}, {}
    for name, cls in SECTIONS.items():
        values = data.get(name) or {}
        if not isinstance(values, dict):
            raise AgentConfigError(f'{source}: {name}: must be a mapping of parameters, got '
                                   f'{type(values).__name__}')
        configs[name] = _section(cls, values, f'{source}: {name}')
        raw[name] = dict(values)
    try:
        hierarchy = HierarchyConfig(configs['tactician'], configs['strategist'],
                                    configs['root']).validate()
    except ValueError as exc:
        raise AgentConfigError(f'{source}: {exc}') from None
    return AgentSettings(configs['flat'], hierarchy, raw)


def full_sections(settings: AgentSettings) -> Dict[str, dict]:
    """Every key of every section of ``settings``, as a settings file would spell them (lists
    for tuples): ``from_dict`` of the result gives the same configs, whatever the defaults of
    the code that reads it."""
    configs = {'flat': settings.flat, 'tactician': settings.hierarchy.tactician,
               'strategist': settings.hierarchy.strategist, 'root': settings.hierarchy.root}
    out = {}
    for name, config in configs.items():
        copied = set(_COPIED.get(name, ()))
        values = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)
                  if f.name != 'sarsa' and f.name not in copied}
        if hasattr(config, 'sarsa'):
            values.update(dataclasses.asdict(config.sarsa))
        out[name] = {key: list(value) if isinstance(value, tuple) else value
                     for key, value in values.items()}
    return out


def evaluation_overrides(greedy: bool, freeze: bool) -> dict:
    """The SARSA fields that fly learnt tables: greedy -> epsilon 0 (no exploration; the
    selection still makes its one draw, so the generator streams stay the same), freeze ->
    alpha 0 (every update leaves the table as it is). The nodes' ``greedy`` / ``freeze``
    parameters and ``aj run`` / ``aj experiment --greedy --freeze`` both apply exactly these."""
    return {**({'epsilon': 0.0} if greedy else {}), **({'alpha': 0.0} if freeze else {})}


def for_evaluation(settings: AgentSettings, greedy: bool, freeze: bool) -> AgentSettings:
    """``settings`` with :func:`evaluation_overrides` in every section; ``raw`` stays the
    file's (the nodes get greedy / freeze as parameters of their own)."""
    overrides = evaluation_overrides(greedy, freeze)
    if not overrides:
        return settings
    raw = {name: dict(settings.raw.get(name, {}), **overrides) for name in SECTIONS}
    return dataclasses.replace(from_dict(raw, 'greedy/freeze'), raw=settings.raw)


def load(path: Union[str, Path, None]) -> AgentSettings:
    """Settings from a YAML file; None gives the defaults."""
    if path is None:
        return AgentSettings()
    from aj_vocab.yaml_file import read_yaml
    return from_dict(read_yaml(path, AgentConfigError), str(path))


__all__ = ['AgentConfigError', 'AgentSettings', 'SECTIONS', 'evaluation_overrides',
           'for_evaluation', 'from_dict', 'full_sections', 'load']
