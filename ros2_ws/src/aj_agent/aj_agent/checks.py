"""Argument checks shared by the configs and the actors: one-line errors naming the field."""

from __future__ import annotations

import math
import numbers

import numpy as np


def check_number(name, value, low=None, high=None, integer=False, low_open=False):
    ok_type = numbers.Integral if integer else numbers.Real
    if isinstance(value, bool) or not isinstance(value, ok_type) or not math.isfinite(value):
        kind = 'an integer' if integer else 'a finite number'
        raise ValueError(f'{name}: must be {kind}, got {value!r}')
    if low is not None and (value <= low if low_open else value < low):
        raise ValueError(f'{name}: must be {">" if low_open else ">="} {low}, got {value!r}')
    if high is not None and value > high:
        raise ValueError(f'{name}: must be <= {high}, got {value!r}')


def check_bool(name, value):
    if not isinstance(value, bool):
        raise ValueError(f'{name}: must be a bool, got {value!r}')


def check_thresholds(name, values):
    values = tuple(values)
    if not values:
        raise ValueError(f'{name}: needs at least one threshold')
    for v in values:
        check_number(name, v, low=0.0, low_open=True)
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ValueError(f'{name}: thresholds must increase strictly, got {values!r}')


def check_rng(rng):
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f'rng must be a numpy.random.Generator, got {type(rng).__name__}')
    return rng
