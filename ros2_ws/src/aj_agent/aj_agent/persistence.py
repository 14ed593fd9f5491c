"""A learner's tables on disk: where they go, and saving / loading them with their level,
config and discretiser, checked on load. The file format is :func:`aj_agent.sarsa.save_tables`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Union

from aj_agent.configs import config_to_dict
from aj_agent.discretise import from_settings
from aj_agent.sarsa import load_tables, save_tables


def save_path(directory: Union[str, Path], level: str) -> Path:
    """Where a level's tables go inside a run directory: ``<dir>/q_<level>.npz``."""
    return Path(directory) / f'q_{level}.npz'


def save_level(path, learner, arrays: dict) -> None:
    """Write ``arrays`` (name -> Q table) with the learner's level, config and discretiser."""
    save_tables(path, arrays, {'level': learner.level,
                               'config': config_to_dict(learner.config),
                               'discretiser': learner.discretiser.settings()})


def load_level(path, level, targets: dict, *discretisers) -> dict:
    """Fill each ``targets`` array (name -> array) from ``path`` in place, after checking that
    the file holds ``level``'s tables, made with equal discretisers and of the same shapes
    (ValueError naming the file otherwise); returns the file's metadata."""
    arrays, meta = load_tables(path)
    if meta.get('level') != level:
        raise ValueError(f'{path}: holds the tables of {meta.get("level")!r}, not {level!r}')
    stored = meta.get('discretiser')
    stored = stored if isinstance(stored, list) else [stored]
    for d, s in zip(discretisers, stored):
        if from_settings(s).settings() != d.settings():
            raise ValueError(f'{path}: discretiser {s} differs from this agent\'s '
                             f'{d.settings()}')
    for name, target in targets.items():
        if name not in arrays:
            raise ValueError(f'{path}: no table {name!r}')
        if arrays[name].shape != target.shape:
            raise ValueError(f'{path}: table {name!r} has shape {arrays[name].shape}, this '
                             f'agent\'s has {target.shape}')
        target[...] = arrays[name]
    return meta
