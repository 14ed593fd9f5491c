"""Seeded generators: one per component, the same in the batch runner and in the nodes."""

import zlib

import numpy as np


def component_rng(seed: int, name: str) -> np.random.Generator:
    """Return the generator of component `name` (e.g. 'tactician', 'judge/root') for a run seed.

    The stream depends only on (seed, name), so a node and the in-process runner that are given
    the same seed draw the same numbers, whatever the other components do.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f'seed must be a non-negative integer, got {seed!r}')
    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(name.encode())]))
