"""Discretisers: continuous observations -> table indices and readable state keys.

Paper Section IV.B: the four range readings are discretised at "sensor resolution 3" into
Critical / Close / Far, and the state also holds the velocity in the global x and y directions
(and, with the battery model, the battery level and the distance and direction to the recharge
point). The paper gives no numbers; the defaults here are this project's choices:

=================== ====================================================================
range (tactician,   Critical ``r < 1.0 m`` <= Close ``< 2.5 m`` <= Far (labels X, C, F).
flat)               With 0.25 N on 0.42 kg a tick of thrust changes a velocity component by
                    0.595 m/s and moves the UAV 0.3 m from rest, so "thrust, brake" moves
                    0.6 m and stops: a Critical zone wider than 0.6 m can always be entered
                    at rest without touching the wall, which makes the tactician's subgoal
                    ("stationary near a wall") reachable without a bounce. 2.5 m covers the
                    braking distance from 1.2 m/s (1.2 m: two ticks of braking, 0.9 m and
                    0.3 m) plus one tick of travel. (Measured: with 0.5 / 2.0 m the
                    tactician needed several times more ticks to learn its subgoal and
                    collided more; see docs/design-notes.md, "Discretisation".)
velocity per axis   ``|v| < 0.3`` still (0), ``0.3 <= |v| < 0.9`` slow (-, +), ``|v| >= 0.9``
                    fast (--, ++) [m/s]: the reachable speeds 0, 0.6, 1.2, ... fall inside
                    the bins, so "still" means at rest, "slow" one tick of thrust (the
                    speed that can be stopped in one tick), "fast" more.
range (strategist)  four bins at 1.5, 4.0, 8.0 m (labels 0-3): coarse and long, a room-scale
                    fingerprint of where the UAV stands when a strategy has ended.
battery (root)      bins at 25, 50, 75 % (labels 0-3); the battery is clamped at 10 %.
recharge distance   bins at 2, 6, 12 m (labels 0-3) from the UAV to the recharge point.
recharge direction  the dominant axis of the recharge vector: UP, RIGHT, DOWN, LEFT (0-3).
=================== ====================================================================

Every bin is closed below and open above: a reading equal to a threshold falls in the upper
bin (``bisect_right``). A discretiser maps an observation (duck-typed
``aj_vocab.records.Observation``: ``ranges`` (up, right, down, left) [m], ``velocity`` (vx, vy)
[m/s], ``battery`` [%], ``recharge`` (dx, dy) [m]) to ``(index, key)``: the index addresses a
Q-table row, the key is the string a judge keys its probabilities on (e.g. ``'X,F,F,C|0,+'``).
Plain Python for speed (four numbers per call); no numpy, no rclpy.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from typing import Sequence, Tuple

RANGE_LABELS = ('X', 'C', 'F')  # Critical, Close, Far (paper Section IV.B)
VELOCITY_LABELS = ('--', '-', '0', '+', '++')
CRITICAL = 0  # index of the Critical range bin


def _check_thresholds(name: str, values: Sequence[float], minimum: float = 0.0) -> None:
    if len(values) < 1:
        raise ValueError(f'{name}: needs at least one threshold')
    for value in values:
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ValueError(f'{name}: thresholds must be finite numbers, got {value!r}')
    if values[0] <= minimum:
        raise ValueError(f'{name}: thresholds must be > {minimum}, got {values[0]!r}')
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ValueError(f'{name}: thresholds must increase strictly, got {tuple(values)!r}')


@dataclass(frozen=True)
class Bins:
    """Thresholds t_0 < t_1 < ...: bin i holds t_{i-1} <= x < t_i (closed below)."""

    #: Increasing bin edges [unit of the quantity].
    thresholds: Tuple[float, ...]
    #: One label per bin (len(thresholds) + 1); the state key uses them.
    labels: Tuple[str, ...]

    def __post_init__(self):
        object.__setattr__(self, 'thresholds', tuple(float(t) for t in self.thresholds))
        object.__setattr__(self, 'labels', tuple(str(x) for x in self.labels))
        _check_thresholds('thresholds', self.thresholds, minimum=-math.inf)
        if len(self.labels) != len(self.thresholds) + 1:
            raise ValueError(f'labels: need {len(self.thresholds) + 1} labels for '
                             f'{len(self.thresholds)} thresholds, got {len(self.labels)}')

    @property
    def n(self) -> int:
        """Number of bins."""
        return len(self.labels)

    def bin(self, x: float) -> int:
        """Index of the bin holding x."""
        return bisect_right(self.thresholds, x)


def range_bins(thresholds=(1.0, 2.5), labels=None) -> Bins:
    """Range bins (paper resolution 3 by default: Critical < 1.0 m <= Close < 2.5 m <= Far).

    Labels X, C, F at resolution 3, else '0', '1', ... (bin 0 is always Critical).
    """
    thresholds = tuple(thresholds)
    _check_thresholds('range thresholds', thresholds)
    if labels is None:
        labels = RANGE_LABELS if len(thresholds) == 2 else tuple(
            str(i) for i in range(len(thresholds) + 1))
    return Bins(thresholds, tuple(labels))


def numbered(thresholds, prefix='') -> Bins:
    """Bins labelled '0', '1', ... (with an optional prefix)."""
    return Bins(tuple(thresholds), tuple(f'{prefix}{i}' for i in range(len(thresholds) + 1)))


@dataclass(frozen=True)
class SignedBins:
    """Bins of a signed quantity by magnitude and sign, symmetric about 0.

    With magnitudes (m_1, m_2): ``|v| < m_1`` still, ``m_1 <= |v| < m_2`` slow, ``|v| >= m_2``
    fast, each of slow and fast split by sign: 5 bins ordered fast-, slow-, still, slow+, fast+.
    """

    #: Increasing magnitude edges, > 0 [m/s].
    magnitudes: Tuple[float, ...] = (0.3, 0.9)

    def __post_init__(self):
        object.__setattr__(self, 'magnitudes', tuple(float(m) for m in self.magnitudes))
        _check_thresholds('velocity magnitudes', self.magnitudes)

    @property
    def n(self) -> int:
        return 2 * len(self.magnitudes) + 1

    @property
    def labels(self) -> Tuple[str, ...]:
        k = len(self.magnitudes)
        if k == 2:
            return VELOCITY_LABELS
        neg = tuple('-' + str(i) for i in range(k, 0, -1))
        return neg + ('0',) + tuple('+' + str(i) for i in range(1, k + 1))

    def bin(self, v: float) -> int:
        k = len(self.magnitudes)
        m = bisect_right(self.magnitudes, abs(v))  # 0 still, 1 slow, 2 fast, ...
        if m == 0:
            return k
        return k + m if v > 0 else k - m


class Discretiser:
    """Base: ``encode(obs, ...) -> (index, key)``, ``n_states``, ``settings()``."""

    kind = 'base'
    n_states = 0

    def settings(self) -> dict:
        """JSON-ready description (kind and bin edges), stored beside a saved Q table."""
        raise NotImplementedError

    def index(self, obs, *args) -> int:
        return self.encode(obs, *args)[0]

    def state_key(self, obs, *args) -> str:
        return self.encode(obs, *args)[1]


class MotionDiscretiser(Discretiser):
    """(4 ranges, vx, vy) of the flat agent and of each tactician table (Section IV.B).

    index = (((r_up * R + r_right) * R + r_down) * R + r_left) * V * V + vx * V + vy with R range
    bins and V velocity bins; key ``'X,C,F,F|0,+'`` (ranges up, right, down, left | vx, vy).
    Default: 3^4 * 5 * 5 = 2025 states.
    """

    kind = 'motion'

    def __init__(self, range_thresholds=(1.0, 2.5), velocity_magnitudes=(0.3, 0.9)):
        self.ranges = range_bins(tuple(range_thresholds))
        self.velocity = SignedBins(tuple(velocity_magnitudes))
        self.n_states = self.ranges.n ** 4 * self.velocity.n ** 2

    def settings(self) -> dict:
        return {'kind': self.kind, 'range_thresholds': list(self.ranges.thresholds),
                'velocity_magnitudes': list(self.velocity.magnitudes)}

    def range_bins_of(self, obs) -> Tuple[int, int, int, int]:
        b = self.ranges.bin
        up, right, down, left = obs.ranges
        return b(up), b(right), b(down), b(left)

    def encode(self, obs) -> Tuple[int, str]:
        rb, vb = self.ranges, self.velocity
        r = self.range_bins_of(obs)
        vx, vy = vb.bin(obs.velocity[0]), vb.bin(obs.velocity[1])
        nr, nv = rb.n, vb.n
        index = (((r[0] * nr + r[1]) * nr + r[2]) * nr + r[3]) * nv * nv + vx * nv + vy
        labels, vlabels = rb.labels, vb.labels
        key = (f'{labels[r[0]]},{labels[r[1]]},{labels[r[2]]},{labels[r[3]]}'
               f'|{vlabels[vx]},{vlabels[vy]}')
        return index, key


#: Unit vectors of the directions UP, RIGHT, DOWN, LEFT (aj_vocab.directions order) [-].
UNIT = ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))


class StrategyFrameDiscretiser(MotionDiscretiser):
    """The tactician's motion state in the frame of its strategy (``frame: strategy``).

    For strategy d (UP, RIGHT, DOWN, LEFT) the ranges are read ahead (direction d), to the
    right of it (d + 1) and to the left of it (d + 3), and the velocity is split into its
    component along d and across it (toward d + 1). The range behind is left out: a strategy
    flies away from it. Why: every strategy is the same task turned by a quarter, and what
    decides it -- the wall ahead, the walls beside, how fast the UAV closes on the wall and
    drifts sideways -- reads the same in every strategy's frame; 3^3 * 5 * 5 = 675 states
    instead of 2025 (each strategy keeps its own table). index = ((r_ahead * R + r_right) * R
    + r_left) * V * V + v_along * V + v_across; key ``'A:X,C,F|+,0'``.
    """

    kind = 'strategy_frame'

    def __init__(self, range_thresholds=(1.0, 2.5), velocity_magnitudes=(0.3, 0.9)):
        super().__init__(range_thresholds, velocity_magnitudes)
        self.n_states = self.ranges.n ** 3 * self.velocity.n ** 2

    def encode(self, obs, strategy: int = 0) -> Tuple[int, str]:
        if strategy not in (0, 1, 2, 3):
            strategy = 0  # no direction strategy active (e.g. RECHARGE): the world frame
        rb, vb = self.ranges, self.velocity
        b = rb.bin
        ranges = obs.ranges
        ahead, right, left = (b(ranges[strategy]), b(ranges[(strategy + 1) % 4]),
                              b(ranges[(strategy + 3) % 4]))
        ux, uy = UNIT[strategy]
        vx, vy = obs.velocity
        along = vb.bin(vx * ux + vy * uy)
        across = vb.bin(vx * uy - vy * ux)  # component toward the right of the strategy
        nr, nv = rb.n, vb.n
        index = ((ahead * nr + right) * nr + left) * nv * nv + along * nv + across
        labels, vlabels = rb.labels, vb.labels
        key = (f'A:{labels[ahead]},{labels[right]},{labels[left]}'
               f'|{vlabels[along]},{vlabels[across]}')
        return index, key


class StrategistDiscretiser(Discretiser):
    """The strategist's state: coarse long ranges, an optional landmark cell, the previous
    strategy.

    Why: a strategy ends with the UAV stationary against a wall (or at its step cap), so the
    velocity carries little information at the strategist's decision points, while the coarse
    distances to the four walls around the UAV (default edges 1.5, 4, 8 m) fingerprint where
    in the building it stands, and the previous strategy says which wall it is leaning on (and
    tells apart places that look alike). Optionally (``landmark_cell`` > 0) the recharge vector
    (dx, dy) -- the bearing of a known landmark, which the paper's agent tracks anyway (Section
    IV.B) -- binned into square cells of that size, clipped to +-``landmark_cells`` cells per
    axis, tells rooms apart that the ranges cannot.

    index = ((ranges) * L + landmark) * P^h + previous, with P = 6 previous values: UP, RIGHT,
    DOWN, LEFT, RECHARGE, none (start of a root option or episode), for each of the ``history``
    (h) last strategies, newest first. key ``'P1|0,3,2,3'`` (``'P1,2|...'`` with h = 2; or
    ``'P1|0,3,2,3|L-2,1'``). Default (h = 1): 4^4 * 6 = 1536 states.
    """

    kind = 'strategist'
    N_PREVIOUS = 6  # 0-3 directions, 4 RECHARGE, 5 none

    MAX_HISTORY = 3

    def __init__(self, range_thresholds=(1.5, 4.0, 8.0), landmark_cell=0.0, landmark_cells=5,
                 history=1):
        range_thresholds = tuple(range_thresholds)
        if range_thresholds:
            _check_thresholds('strategist range thresholds', range_thresholds)
        if isinstance(landmark_cell, bool) or not isinstance(landmark_cell, (int, float)) \
                or not math.isfinite(landmark_cell) or landmark_cell < 0:
            raise ValueError(f'landmark_cell: must be a number >= 0, got {landmark_cell!r}')
        if isinstance(landmark_cells, bool) or not isinstance(landmark_cells, int) \
                or landmark_cells < 1:
            raise ValueError(f'landmark_cells: must be an integer >= 1, got {landmark_cells!r}')
        if isinstance(history, bool) or not isinstance(history, int) \
                or not 1 <= history <= self.MAX_HISTORY:
            raise ValueError(f'history: must be an integer in [1, {self.MAX_HISTORY}], '
                             f'got {history!r}')
        self.history = int(history)
        self.ranges = numbered(range_thresholds) if range_thresholds else None
        self.landmark_cell = float(landmark_cell)
        self.landmark_cells = int(landmark_cells)
        self._n_range = self.ranges.n ** 4 if self.ranges else 1
        self._n_axis = 2 * self.landmark_cells if self.landmark_cell > 0 else 1
        self.n_states = self._n_range * self._n_axis ** 2 * self.N_PREVIOUS ** self.history

    def settings(self) -> dict:
        return {'kind': self.kind,
                'range_thresholds': list(self.ranges.thresholds) if self.ranges else [],
                'landmark_cell': self.landmark_cell, 'landmark_cells': self.landmark_cells,
                'history': self.history}

    def _cell(self, d: float) -> int:
        """Landmark cell index along one axis, -cells .. cells-1."""
        c = math.floor(d / self.landmark_cell)
        return max(-self.landmark_cells, min(self.landmark_cells - 1, c))

    def encode(self, obs, previous) -> Tuple[int, str]:
        """previous: the last strategy (an int), or the last ``history`` ones, newest first
        (missing ones count as none)."""
        index, key = 0, ''
        if self.ranges is not None:
            b = self.ranges.bin
            n = self.ranges.n
            up, right, down, left = obs.ranges
            r = (b(up), b(right), b(down), b(left))
            index = ((r[0] * n + r[1]) * n + r[2]) * n + r[3]
            key = f'|{r[0]},{r[1]},{r[2]},{r[3]}'
        if self.landmark_cell > 0:
            cx, cy = self._cell(obs.recharge[0]), self._cell(obs.recharge[1])
            k = self.landmark_cells
            index = (index * self._n_axis + cx + k) * self._n_axis + cy + k
            key += f'|L{cx},{cy}'
        recent = tuple(previous) if isinstance(previous, (tuple, list)) else (previous,)
        none = self.N_PREVIOUS - 1
        recent = (recent + (none,) * self.history)[:self.history]
        labels = []
        for p in recent:
            p = p if 0 <= p < none else none
            index = index * self.N_PREVIOUS + p
            labels.append(str(p) if p < none else '-')
        return index, 'P' + ','.join(labels) + key


def recharge_direction(dx: float, dy: float) -> int:
    """Dominant axis of the recharge vector as a direction (UP, RIGHT, DOWN, LEFT = 0..3).

    Ties (|dx| == |dy|) go to the x axis; (0, 0) is RIGHT.
    """
    if abs(dx) >= abs(dy):
        return 1 if dx >= 0 else 3
    return 0 if dy > 0 else 2


class RootDiscretiser(Discretiser):
    """Battery level and recharge distance (optionally direction): the root's state.

    Section IV.B: with the battery model the agent tracks "its battery level and distance and
    direction to recharge point". Default: 4 battery bins (25, 50, 75 %) x 4 distance bins
    (2, 6, 12 m) = 16 states; ``use_direction`` multiplies by 4 (dominant axis). key
    ``'B1|D2'`` or ``'B1|D2|R3'``.
    """

    kind = 'root'

    def __init__(self, battery_thresholds=(25.0, 50.0, 75.0),
                 distance_thresholds=(2.0, 6.0, 12.0), use_direction=False):
        _check_thresholds('battery thresholds', tuple(battery_thresholds))
        if battery_thresholds[-1] >= 100.0:
            raise ValueError('battery thresholds: must be < 100 %')
        _check_thresholds('distance thresholds', tuple(distance_thresholds))
        self.battery = numbered(tuple(battery_thresholds))
        self.distance = numbered(tuple(distance_thresholds))
        self.use_direction = bool(use_direction)
        self.n_states = self.battery.n * self.distance.n * (4 if self.use_direction else 1)

    def settings(self) -> dict:
        return {'kind': self.kind, 'battery_thresholds': list(self.battery.thresholds),
                'distance_thresholds': list(self.distance.thresholds),
                'use_direction': self.use_direction}

    def encode(self, obs) -> Tuple[int, str]:
        dx, dy = obs.recharge
        b = self.battery.bin(obs.battery)
        d = self.distance.bin(math.hypot(dx, dy))
        index = b * self.distance.n + d
        key = f'B{b}|D{d}'
        if self.use_direction:
            r = recharge_direction(dx, dy)
            index = index * 4 + r
            key += f'|R{r}'
        return index, key


KINDS = {'motion': MotionDiscretiser, 'strategy_frame': StrategyFrameDiscretiser,
         'strategist': StrategistDiscretiser,
         'root': RootDiscretiser}


def from_settings(settings: dict) -> Discretiser:
    """Rebuild a discretiser from its ``settings()`` (e.g. read back from a saved table)."""
    settings = dict(settings)
    kind = settings.pop('kind', None)
    if kind not in KINDS:
        raise ValueError(f'discretiser kind: must be one of {sorted(KINDS)}, got {kind!r}')
    return KINDS[kind](**settings)


def describe(discretiser: Discretiser) -> dict:
    """Settings plus the number of states (for reports)."""
    return {**discretiser.settings(), 'n_states': discretiser.n_states}


__all__ = ['UNIT', 'Bins', 'SignedBins', 'MotionDiscretiser',
           'StrategyFrameDiscretiser',
           'StrategistDiscretiser', 'RootDiscretiser',
           'range_bins', 'numbered', 'recharge_direction', 'from_settings', 'describe',
           'RANGE_LABELS', 'VELOCITY_LABELS', 'CRITICAL']
