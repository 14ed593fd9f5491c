"""The map: walls, start, goal region and recharge point, loaded from YAML and validated.

Map frame `map` (REP-103): origin at the lower-left outer corner, x right, y up, metres. The outer
walls are implicit at the map border. YAML keys (see config/worlds/*.yaml)::

    name: building
    size: [25.0, 25.0]                 # map width, height [m]
    walls: [[x0, y0, x1, y1], ...]     # axis-aligned rectangles, x0 < x1, y0 < y1 [m]
    start: [x, y]                      # start of the UAV centre [m]
    goal: [x0, y0, x1, y1]             # goal region of the centre (paper: lower right) [m]
    recharge: {position: [x, y], radius: r}   # recharge zone [m]
    description: '...'                 # optional, free text
    physics: {drag: 0.198}             # optional: the world's own physics (PHYSICS_KEYS)

`physics` sets SimConfig fields for runs in this world, over the SimConfig defaults and under
any explicit setting (a `--sim-config` file, an env node parameter): a calibrated world
carries the physics it was calibrated with, and no other world's defaults change.

Any problem raises `WorldError('<file>: <key>: <problem>')`. Reachability is checked by a flood
fill of the free configuration space (walls inflated by the body half-width) on the grid whose
lines are the inflated wall edges: every cell of that grid is entirely free or entirely blocked,
so the check is exact, not sampled.
"""

from collections import deque
from dataclasses import dataclass
import math
from pathlib import Path

DEFAULT_WORLD = 'calibrated'
REQUIRED_KEYS = ('name', 'size', 'walls', 'start', 'goal', 'recharge')
OPTIONAL_KEYS = ('description', 'physics')
#: SimConfig fields a world's `physics` may set: the physics the paper leaves open (its mass,
#: force, v_max and command interval are given, so no world changes them).
PHYSICS_KEYS = ('drag', 'restitution', 'contact_speed')
#: Body half-width used by `load_world` for its reachability check (SimConfig default) [m].
DEFAULT_BODY_RADIUS = 0.2


class WorldError(ValueError):
    """A world file is malformed; the message reads '<file>: <key>: <problem>'."""


Rect = tuple  # (x0, y0, x1, y1)


@dataclass(frozen=True)
class World:
    """A validated map (see the module docstring for the meaning of the fields)."""

    name: str
    size: tuple           # (width, height) [m]
    walls: tuple          # ((x0, y0, x1, y1), ...) [m]
    start: tuple          # (x, y) [m]
    goal: tuple           # (x0, y0, x1, y1) [m]
    recharge_position: tuple  # (x, y) [m]
    recharge_radius: float    # [m]
    description: str = ''
    source: str = '<dict>'
    #: The world's own physics: sorted (SimConfig field, value) pairs; () for none.
    physics: tuple = ()

    # Construction ------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, d, source: str = '<dict>',
                  body_radius: float = DEFAULT_BODY_RADIUS) -> 'World':
        """Validate a mapping with the YAML keys and build the World (WorldError on a problem)."""
        def fail(key, problem):
            raise WorldError(f'{source}: {key}: {problem}')

        if not isinstance(d, dict):
            fail('<top level>', f'expected a mapping with keys {", ".join(REQUIRED_KEYS)}, '
                                f'got {type(d).__name__}')
        for key in REQUIRED_KEYS:
            if key not in d:
                fail(key, 'missing key')
        for key in d:
            if key not in REQUIRED_KEYS + OPTIONAL_KEYS:
                fail(key, f'unknown key (known: {", ".join(REQUIRED_KEYS + OPTIONAL_KEYS)})')

        name = d['name']
        if not isinstance(name, str) or not name:
            fail('name', f'expected a non-empty string, got {name!r}')
        description = d.get('description', '')
        if not isinstance(description, str):
            fail('description', f'expected a string, got {description!r}')

        physics = _physics(d.get('physics', {}), fail)

        width, height = _numbers(d['size'], 2, 'size', fail)
        if width <= 0 or height <= 0:
            fail('size', f'width and height must be positive, got {[width, height]}')

        if not isinstance(d['walls'], list):
            fail('walls', f'expected a list of [x0, y0, x1, y1], got {d["walls"]!r}')
        walls = []
        for i, w in enumerate(d['walls']):
            key = f'walls[{i}]'
            x0, y0, x1, y1 = _numbers(w, 4, key, fail)
            if not (x0 < x1 and y0 < y1):
                fail(key, f'degenerate wall {[x0, y0, x1, y1]}: needs x0 < x1 and y0 < y1')
            if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
                fail(key, f'wall {[x0, y0, x1, y1]} is outside the map '
                          f'[0, {width:g}] x [0, {height:g}]')
            walls.append((x0, y0, x1, y1))

        sx, sy = _numbers(d['start'], 2, 'start', fail)
        r = body_radius
        if not (r <= sx <= width - r and r <= sy <= height - r):
            fail('start', f'{[sx, sy]} is outside the map (the centre must be at least the body '
                          f'half-width {r:g} m inside [0, {width:g}] x [0, {height:g}])')
        for i, w in enumerate(walls):
            if _overlaps((sx - r, sy - r, sx + r, sy + r), w):
                fail('start', f'{[sx, sy]} is inside walls[{i}] {list(w)} '
                              f'(body half-width {r:g} m)')

        gx0, gy0, gx1, gy1 = _numbers(d['goal'], 4, 'goal', fail)
        if not (gx0 < gx1 and gy0 < gy1):
            fail('goal', f'degenerate region {[gx0, gy0, gx1, gy1]}: needs x0 < x1 and y0 < y1')
        if gx0 < 0 or gy0 < 0 or gx1 > width or gy1 > height:
            fail('goal', f'region {[gx0, gy0, gx1, gy1]} is outside the map '
                         f'[0, {width:g}] x [0, {height:g}]')

        rc = d['recharge']
        if not isinstance(rc, dict):
            fail('recharge', f'expected a mapping {{position: [x, y], radius: r}}, got {rc!r}')
        for key in ('position', 'radius'):
            if key not in rc:
                fail(f'recharge.{key}', 'missing key')
        for key in rc:
            if key not in ('position', 'radius'):
                fail(f'recharge.{key}', 'unknown key (known: position, radius)')
        px, py = _numbers(rc['position'], 2, 'recharge.position', fail)
        (radius,) = _numbers([rc['radius']], 1, 'recharge.radius', fail)
        if radius <= 0:
            fail('recharge.radius', f'must be positive, got {radius!r}')
        if not (0 <= px <= width and 0 <= py <= height):
            fail('recharge.position', f'{[px, py]} is outside the map '
                                      f'[0, {width:g}] x [0, {height:g}]')
        for i, w in enumerate(walls):
            if w[0] < px < w[2] and w[1] < py < w[3]:
                fail('recharge.position', f'{[px, py]} is inside walls[{i}] {list(w)}')

        world = cls(name=name, size=(width, height), walls=tuple(walls), start=(sx, sy),
                    goal=(gx0, gy0, gx1, gy1), recharge_position=(px, py),
                    recharge_radius=radius, description=description, source=str(source),
                    physics=physics)
        world.check_reachable(body_radius)
        return world

    def to_dict(self) -> dict:
        """The YAML mapping of this world."""
        d = {'name': self.name, 'size': list(self.size), 'walls': [list(w) for w in self.walls],
             'start': list(self.start), 'goal': list(self.goal),
             'recharge': {'position': list(self.recharge_position),
                          'radius': self.recharge_radius}}
        if self.description:
            d['description'] = self.description
        if self.physics:
            d['physics'] = dict(self.physics)
        return d

    # Geometry ----------------------------------------------------------------------------------
    def border_walls(self, thickness: float = 10.0) -> tuple:
        """The implicit outer walls: rectangles just outside the map (left, right, bottom, top)."""
        w, h, t = self.size[0], self.size[1], thickness
        return ((-t, -t, 0.0, h + t), (w, -t, w + t, h + t),
                (-t, -t, w + t, 0.0), (-t, h, w + t, h + t))

    def inflated_walls(self, body_radius: float, borders: bool = True) -> tuple:
        """Walls (and by default the border walls) grown by the body half-width on every side:
        the UAV's square footprint overlaps a wall iff its centre is inside the inflated one."""
        walls = self.walls + (self.border_walls() if borders else ())
        r = body_radius
        return tuple((x0 - r, y0 - r, x1 + r, y1 + r) for x0, y0, x1, y1 in walls)

    def is_free(self, x: float, y: float, body_radius: float) -> bool:
        """True when the footprint centred at (x, y) is inside the map and overlaps no wall."""
        r = body_radius
        if not (r <= x <= self.size[0] - r and r <= y <= self.size[1] - r):
            return False
        return not any(_overlaps((x - r, y - r, x + r, y + r), w) for w in self.walls)

    def in_goal(self, x: float, y: float) -> bool:
        """True when the point (x, y) is inside the closed goal region."""
        gx0, gy0, gx1, gy1 = self.goal
        return gx0 <= x <= gx1 and gy0 <= y <= gy1

    def check_reachable(self, body_radius: float) -> None:
        """Raise WorldError unless the goal and the recharge zone can be reached from the start
        by a body of this half-width (exact flood fill; see the module docstring)."""
        cells, reach = _flood_fill(self, body_radius)
        xs, ys = cells
        gx0, gy0, gx1, gy1 = self.goal
        goal_ok = False
        recharge_ok = False
        px, py = self.recharge_position
        for i, j in reach:
            cx0, cx1, cy0, cy1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
            if cx0 < gx1 and gx0 < cx1 and cy0 < gy1 and gy0 < cy1:
                goal_ok = True
            dx = max(cx0 - px, 0.0, px - cx1)
            dy = max(cy0 - py, 0.0, py - cy1)
            if math.hypot(dx, dy) <= self.recharge_radius:
                recharge_ok = True
            if goal_ok and recharge_ok:
                return
        if not goal_ok:
            raise WorldError(f'{self.source}: goal: region {list(self.goal)} is unreachable from '
                             f'start {list(self.start)} for a body of half-width '
                             f'{body_radius:g} m (flood fill of the free space)')
        raise WorldError(f'{self.source}: recharge: zone at {list(self.recharge_position)} '
                         f'(radius {self.recharge_radius:g} m) is unreachable from start '
                         f'{list(self.start)} for a body of half-width {body_radius:g} m')


def _numbers(value, n, key, fail):
    if (not isinstance(value, (list, tuple)) or len(value) != n
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
        what = 'a number' if n == 1 else f'a list of {n} numbers'
        fail(key, f'expected {what}, got {value!r}')
    out = [float(v) for v in value]
    if not all(math.isfinite(v) for v in out):
        fail(key, f'numbers must be finite, got {value!r}')
    return out


def _physics(value, fail) -> tuple:
    """The `physics` mapping as sorted (field, value) pairs, checked over the SimConfig
    defaults (`fail` on a problem)."""
    from .config import SimConfig
    if not isinstance(value, dict):
        fail('physics', f'expected a mapping of {", ".join(PHYSICS_KEYS)}, got {value!r}')
    for key in value:
        if key not in PHYSICS_KEYS:
            fail(f'physics.{key}', f'unknown key (known: {", ".join(PHYSICS_KEYS)})')
    for key, v in value.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            fail(f'physics.{key}', f'expected a number, got {v!r}')
    try:
        config = SimConfig.from_dict(value)
    except ValueError as exc:
        key = next((k for k in value if f'SimConfig.{k}:' in str(exc)), None)
        fail(f'physics.{key}' if key else 'physics', str(exc).split(': ', 1)[-1])
    return tuple(sorted((key, getattr(config, key)) for key in value))


def run_physics(world, settings=None) -> dict:
    """The SimConfig fields a run in `world` (file or shipped name) sets: a sim settings
    mapping (`--sim-config`) over the world's own `physics` (over the SimConfig defaults)."""
    return {**world_physics(world), **dict(settings or {})}


def world_physics(path) -> dict:
    """The `physics` of a world file (or shipped world name) as a dict ({} without one), read
    without the rest of the world's checks (`load_world` makes those); WorldError naming the
    file for an unreadable file or a bad `physics`."""
    path = world_path(path)
    data = _read(path)
    if not isinstance(data, dict) or 'physics' not in data:
        return {}

    def fail(key, problem):
        raise WorldError(f'{path}: {key}: {problem}')
    return dict(_physics(data['physics'], fail))


def _read(path):
    from aj_vocab.yaml_file import read_yaml
    return read_yaml(path, WorldError, ('<file>: ', '<yaml>: '))


def _overlaps(a, b) -> bool:
    """Open rectangles a and b share interior points (touching edges do not count)."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _flood_fill(world: World, r: float):
    """Cells of the free configuration space reachable from the start.

    Grid lines: the inflated wall edges, the shrunk map border and the goal edges, so each cell
    is inside or outside every inflated wall as a whole. Neighbours share an edge of positive
    length (4-connectivity); passing through a single corner point is not counted.
    Returns ((xs, ys), reachable {(i, j)}); cell (i, j) = [xs[i], xs[i+1]] x [ys[j], ys[j+1]].
    """
    width, height = world.size
    rects = world.inflated_walls(r, borders=False)
    lo_x, hi_x, lo_y, hi_y = r, width - r, r, height - r

    def lines(lo, hi, values):
        return sorted({lo, hi} | {v for v in values if lo < v < hi})

    gx0, gy0, gx1, gy1 = world.goal
    xs = lines(lo_x, hi_x, [v for w in rects for v in (w[0], w[2])] + [gx0, gx1])
    ys = lines(lo_y, hi_y, [v for w in rects for v in (w[1], w[3])] + [gy0, gy1])
    nx, ny = len(xs) - 1, len(ys) - 1
    if nx < 1 or ny < 1:
        return (xs, ys), set()
    free = [[True] * ny for _ in range(nx)]
    for i in range(nx):
        cx = 0.5 * (xs[i] + xs[i + 1])
        for j in range(ny):
            cy = 0.5 * (ys[j] + ys[j + 1])
            for x0, y0, x1, y1 in rects:
                if x0 < cx < x1 and y0 < cy < y1:
                    free[i][j] = False
                    break
    sx, sy = world.start
    seeds = [(i, j) for i in range(nx) if xs[i] <= sx <= xs[i + 1]
             for j in range(ny) if ys[j] <= sy <= ys[j + 1] and free[i][j]]
    reach = set(seeds)
    queue = deque(seeds)
    while queue:
        i, j = queue.popleft()
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < nx and 0 <= b < ny and free[a][b] and (a, b) not in reach:
                reach.add((a, b))
                queue.append((a, b))
    return (xs, ys), reach


def load_world(path, body_radius: float = DEFAULT_BODY_RADIUS) -> World:
    """Read and validate a world YAML file (WorldError naming the file, the key and the problem).

    `path` may also be a bare world name such as 'building' (see `world_path`).
    """
    path = world_path(path)
    return World.from_dict(_read(path), source=str(path), body_radius=body_radius)


def world_dirs() -> list:
    """Folders searched for bare world names: the source tree, then every ament prefix."""
    from aj_vocab.config_dirs import config_dirs
    return config_dirs(Path(__file__).parent, 'aj_sim', 'worlds')


def world_path(name_or_path) -> Path:
    """A path as given if it names a file (or has a directory or suffix); otherwise the file
    `<name>.yaml` in the first of `world_dirs()` that has it."""
    p = Path(name_or_path)
    if p.exists() or p.suffix or len(p.parts) > 1:
        return p
    for d in world_dirs():
        candidate = d / f'{p.name}.yaml'
        if candidate.is_file():
            return candidate
    return p
