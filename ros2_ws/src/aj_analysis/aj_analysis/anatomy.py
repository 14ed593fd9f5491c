"""The anatomy of a run's collisions and the judge's map (issue 15, "Reports that show why").

* :func:`anatomy` classifies every collision of one or more runs (collisions.csv) along the
  axes of :data:`AXES`: the strategy running in the interval, the wall hit in the strategy's
  frame (:func:`wall_frame`), the speed at the tick that decided the interval
  (:data:`SPEED_EDGES`), soft or hard (normal impact speed below or from
  :data:`HARD_NORMAL_SPEED`) and whether a judge overruled a proposal of that tick. A
  collision whose file lacks a value (a run folder written before these columns) counts as
  not recorded on that axis.
* :func:`judge_map` groups judge_map.csv into one :class:`MapFrame` per shown episode and
  judged level: the visited cells and the mean overrule probability of the judge's decisions
  made in each.

Numbers only: :mod:`figures` draws them, :mod:`markdown` tabulates them. No rclpy; numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

import numpy as np

from aj_analysis.run_folder import JUDGE_MAP_CELL, NO_STRATEGY, STRATEGIES, WALLS, Run
from aj_vocab.directions import LEVELS

#: A bounce is hard from this normal impact speed on (below it, soft) [m/s].
HARD_NORMAL_SPEED = 0.3
#: Edges of the bins of the speed |v| at the deciding tick [m/s] (the discretiser's 0.3 and
#: 0.9, then up to v_safe 2.5).
SPEED_EDGES = (0.3, 0.9, 1.5, 2.5)
NO_FRAME = 'no frame'
#: Axis -> its categories, in the order of the tables and figures.
AXES: Dict[str, Tuple[str, ...]] = {
    'strategy': STRATEGIES + (NO_STRATEGY,),
    'wall': ('ahead', 'side', 'behind', NO_FRAME),
    'speed': tuple([f'< {SPEED_EDGES[0]:g}']
                   + [f'{a:g}-{b:g}' for a, b in zip(SPEED_EDGES, SPEED_EDGES[1:])]
                   + [f'>= {SPEED_EDGES[-1]:g}']),
    'hardness': ('soft', 'hard'),
    'overruled': ('not overruled', 'overruled'),
}
#: Short names of the axes (the figures' titles).
AXIS_SHORT = {'strategy': 'strategy', 'wall': "wall hit (strategy's frame)",
              'speed': 'speed at the deciding tick', 'hardness': 'soft / hard',
              'overruled': 'overruled'}
#: What each axis means (the figures' axis labels).
AXIS_LABELS = {
    'strategy': 'strategy running',
    'wall': "wall hit, in the strategy's frame",
    'speed': 'speed at the deciding tick [m/s]',
    'hardness': f'normal impact speed (hard from {HARD_NORMAL_SPEED:g} m/s)',
    'overruled': 'interval overruled by a judge',
}


def wall_frame(strategy: str, wall: str) -> str:
    """The wall hit (the side of the UAV it was on, one of WALLS) in the frame of the
    strategy: 'ahead' (the strategy's direction), 'behind', 'side'; 'no frame' for a
    strategy without a direction (recharge, none)."""
    if strategy not in WALLS:
        return NO_FRAME
    ahead, hit = WALLS.index(strategy), WALLS.index(wall)
    return 'ahead' if hit == ahead else 'behind' if hit == (ahead + 2) % 4 else 'side'


def _codes(table) -> Dict[str, np.ndarray]:
    """Per collision, its category index on each axis (-1: not recorded)."""
    strategies, walls = table['strategy'].tolist(), table['wall'].tolist()
    index = {axis: {name: i for i, name in enumerate(names)} for axis, names in AXES.items()}
    strategy = np.array([index['strategy'].get(s, -1) for s in strategies], dtype=np.int64)
    wall = np.array([index['wall'][wall_frame(s, w)] if s in index['strategy'] and w in WALLS
                     else -1 for s, w in zip(strategies, walls)], dtype=np.int64)
    speed = table['decision_speed']
    speed_code = np.where(np.isfinite(speed), np.searchsorted(SPEED_EDGES, speed, 'right'), -1)
    normal = table['normal_speed']
    hard = np.where(np.isfinite(normal), (normal >= HARD_NORMAL_SPEED).astype(np.int64), -1)
    return {'strategy': strategy, 'wall': wall, 'speed': speed_code.astype(np.int64),
            'hardness': hard, 'overruled': table['overruled'].astype(np.int64)}


@dataclass(frozen=True)
class Anatomy:
    """The collisions of ``trials`` runs, each with its category on every axis of AXES."""

    trials: int
    #: Axis -> category index per collision (-1: not recorded).
    codes: Dict[str, np.ndarray]

    @property
    def collisions(self) -> int:
        return int(self.codes['strategy'].size)

    def recorded(self, axis: str) -> int:
        """Collisions whose category on ``axis`` is known."""
        return int(np.sum(self.codes[axis] >= 0))

    def counts(self, axis: str, where=None) -> np.ndarray:
        """Collisions per category of ``axis`` (among ``where``, a boolean mask)."""
        codes = self.codes[axis] if where is None else self.codes[axis][where]
        return np.bincount(codes[codes >= 0], minlength=len(AXES[axis]))

    def crosstab(self, rows: str, columns: str) -> np.ndarray:
        """Collisions per category of ``rows`` (first index) and of ``columns``."""
        return np.array([self.counts(columns, self.codes[rows] == i)
                         for i in range(len(AXES[rows]))])

    def shares(self, axis: str) -> np.ndarray:
        """counts / recorded on ``axis`` (NaN when nothing is recorded)."""
        known = self.recorded(axis)
        return self.counts(axis) / known if known else np.full(len(AXES[axis]), np.nan)


def anatomy(runs: Sequence[Run]) -> Anatomy:
    """The anatomy of every collision of ``runs`` (of their episodes in episodes.csv)."""
    parts = []
    for run in runs:
        table = run.collisions
        keep = table['episode'] <= run.n_episodes
        parts.append({axis: codes[keep] for axis, codes in _codes(table).items()})
    codes = {axis: np.concatenate([p[axis] for p in parts]) if parts
             else np.array([], dtype=np.int64) for axis in AXES}
    return Anatomy(len(runs), codes)


@dataclass(frozen=True)
class MapFrame:
    """One judged level in one episode: the cells it decided in (lower left corners [m])."""

    episode: int
    level: str
    x: np.ndarray
    y: np.ndarray
    #: Mean overrule probability of the decisions made in each cell.
    probability: np.ndarray
    decisions: np.ndarray
    interjections: np.ndarray
    cell: float = JUDGE_MAP_CELL


def judge_map(run: Run) -> List[MapFrame]:
    """judge_map.csv as one frame per (level, episode), levels in LEVELS order, episodes
    ascending; [] for a run without a judge (or written before judge_map.csv)."""
    table = run.judge_map
    frames = []
    for level in LEVELS:
        for episode in sorted(set(table['episode'][table['level'] == level].tolist())):
            rows = (table['level'] == level) & (table['episode'] == episode)
            frames.append(MapFrame(int(episode), level, table['x'][rows], table['y'][rows],
                                   table['probability'][rows], table['decisions'][rows],
                                   table['interjections'][rows]))
    return frames
