"""The UAV task as a registered Gymnasium environment, ``aj/UavNav-v0``, around `UavEnv`.

Importing this module registers the id (``register_envs()``, idempotent), so either

    import aj_sim.gym_env
    env = gymnasium.make('aj/UavNav-v0', world='hall')

or, with nothing imported first, ``gymnasium.make('aj_sim.gym_env:aj/UavNav-v0', ...)``
(Gymnasium imports the module named before the colon). The package's setup.py also declares the
``gymnasium.envs`` entry point for Gymnasium releases that load plugins from it (the pinned 1.4
does not). ``import aj_sim`` alone does not import Gymnasium: the env node and the workers of
``aj experiment`` never pay for it.

`UavNavEnv` adds no physics of its own: every step is one `UavEnv.step`, so for the same world,
settings and seed it gives the trajectories of the core, the batch runner and the env node. No
rclpy here (a core module: aj_sim/test/test_cores_without_rclpy.py).
"""

from collections import deque
import math

import gymnasium
from gymnasium import spaces
import numpy as np

from .config import SimConfig
from aj_vocab.directions import DIRECTIONS, VECTORS
from aj_vocab.records import Observation
from .env import UavEnv
from aj_vocab.float32 import f32
from .world import (DEFAULT_WORLD, World, WorldError, load_world, world_dirs, world_path,
                    world_physics)

#: The registered id.
ENV_ID = 'aj/UavNav-v0'
#: Entry point of the registration (module:class).
ENTRY_POINT = 'aj_sim.gym_env:UavNavEnv'
#: Observation layouts.
OBSERVATIONS = ('box', 'dict')
#: The Box observation, element by element.
BOX_FIELDS = ('range_up', 'range_right', 'range_down', 'range_left', 'velocity_x',
              'velocity_y', 'battery', 'recharge_dx', 'recharge_dy')
#: The Dict observation: key -> number of elements.
DICT_FIELDS = {'ranges': 4, 'velocity': 2, 'battery': 1, 'recharge': 2}
#: Relative margin on the velocity bounds: the speed clamp at v_max rounds to the last bit.
VELOCITY_MARGIN = 1e-9

# Render colours (RGB).
COLOURS = {
    'floor': (246, 246, 240), 'wall': (60, 60, 66), 'goal': (120, 200, 120),
    'recharge': (170, 205, 240), 'start': (210, 210, 210), 'track': (235, 150, 40),
    'beam': (220, 40, 40), 'uav': (30, 70, 200),
}


def shipped_worlds() -> list:
    """Names of the worlds that ship with aj_sim (config/worlds/*.yaml)."""
    names = set()
    for d in world_dirs():
        if d.is_dir():
            names.update(p.stem for p in d.glob('*.yaml'))
    return sorted(names)


def _load(world, body_radius: float):
    if world is None:
        world = DEFAULT_WORLD
    if isinstance(world, World):
        return world
    if not isinstance(world, str) and not hasattr(world, '__fspath__'):
        raise TypeError(f'world: a shipped world name, a YAML file or a World, got {world!r}')
    path = world_path(world)
    if not path.is_file():
        raise WorldError(f'world: unknown world {str(world)!r}: not a file, nor one of the '
                         f'shipped worlds ({", ".join(shipped_worlds())})')
    return load_world(path, body_radius=body_radius)


def _world_physics(world) -> dict:
    """The `physics` of a World or a world file ({} for one without, or no such file: `_load`
    refuses that)."""
    if isinstance(world, World):
        return dict(world.physics)
    if isinstance(world, str) or hasattr(world, '__fspath__'):
        path = world_path(world)
        if path.is_file():
            return world_physics(path)
    return {} if world is not None else world_physics(DEFAULT_WORLD)


def to_observation(obs) -> Observation:
    """The core `Observation` of a Box or Dict observation of `UavNavEnv` (exact: the spaces
    are float64, so every float comes back unchanged)."""
    if isinstance(obs, dict):
        ranges = tuple(np.asarray(obs['ranges'], dtype=float).tolist())
        velocity = tuple(np.asarray(obs['velocity'], dtype=float).tolist())
        battery = float(np.asarray(obs['battery'], dtype=float).reshape(-1)[0])
        recharge = tuple(np.asarray(obs['recharge'], dtype=float).tolist())
    else:
        x = np.asarray(obs, dtype=float).reshape(-1).tolist()
        if len(x) != len(BOX_FIELDS):
            raise ValueError(f'a Box observation has {len(BOX_FIELDS)} elements, got {len(x)}')
        ranges, velocity, battery, recharge = tuple(x[0:4]), tuple(x[4:6]), x[6], tuple(x[7:9])
    return Observation(ranges=ranges, velocity=velocity, battery=battery, recharge=recharge)


class UavNavEnv(gymnasium.Env):
    """A point-mass UAV in a building interior that must reach a goal region (`UavEnv`).

    ## Arguments
    `world`: a shipped world name ('calibrated', the default, 'building', 'hall', ...), a world
    YAML file or a `World`;
    `battery`: the battery model on (drain, recharge zone, depletion); `max_steps`: the env's
    own step cap in command intervals (SimConfig.max_steps when None); `sim`: further
    SimConfig fields as a mapping (e.g. `{'start_jitter': 0.5}`); `observation`: 'box' or
    'dict'; `render_mode`: None or 'rgb_array'; `track_length`: ticks of the drawn track;
    `pixels_per_metre`: render scale. `max_episode_steps` of `gymnasium.make` adds
    Gymnasium's TimeLimit on top; give it the same number as `max_steps` so that the core's
    step records (`info['step']`) also mark the cut episode as truncated.

    ## Action Space
    `Discrete(4)`, the paper's order (aj_vocab.directions): 0 UP (+y), 1 RIGHT (+x), 2 DOWN (-y),
    3 LEFT (-x). The thrust f along the direction is held for one command interval T_i.

    ## Observation Space
    'box': `Box(9,)` float64, in order
    - 0-3 `ranges` up, right, down, left: body surface to the nearest wall along each axis,
      [0, max_range] m (float32-rounded values, as the sensor messages carry them);
    - 4-5 `velocity` vx, vy in the map frame, [-v_max, v_max] m/s (the speed is clamped);
    - 6 `battery` level, [0, 100] % (100 when the battery model is off);
    - 7-8 `recharge` dx, dy from the UAV centre to the recharge point, within
      [-width, width] x [-height, height] m of the world.
    'dict': the same fields as keys `ranges` (4), `velocity` (2), `battery` (1), `recharge` (2),
    with the same bounds and units. No absolute position (paper Section IV.B);
    `to_observation()` turns either layout back into the core's `Observation`, exactly.

    ## Reward
    Per command interval: SimConfig.reward_goal on the interval that reaches the goal; else
    SimConfig.reward_unsafe when the interval had a bounce or the battery was at its lower
    bound; else SimConfig.reward_step (paper Section IV.A; `UavEnv`).

    ## Starting State
    At rest at the world's start, battery full; jittered only with `sim={'start_jitter': ...}`,
    drawn from `component_rng(seed, 'env')` (aj_vocab.seeding), seeded by `reset(seed=...)`,
    which also restarts the episode index and the clock (see `reset`). `self.np_random` is
    seeded as Gymnasium does but the task draws nothing from it.

    ## Episode End
    Terminated: the UAV's centre entered the goal region. Truncated: `max_steps` intervals
    without the goal (or Gymnasium's TimeLimit, see Arguments). Then call `reset()`.

    ## Info
    Every key of `UavEnv`'s info (tick, episode, position, velocity, collisions, collision,
    impact_speeds [m/s], impact_speed, goal_reached, battery_depleted, battery, battery_low,
    recharging, sim_time, episode_time, and 'step', the core's StepInfo) plus
    - `cost`: Safety-Gymnasium's per-step cost, as a float: the bounces of the interval, plus
      one if the battery was depleted in it (the core's cost; only the bounces when the
      battery is off);
    - `fast_collisions`: bounces of the interval with impact speed >= v_safe;
    - `impact_speed` is 0.0 (not the core's NaN) in an interval without a bounce, so that two
      equal steps have equal info (`info['step'].impact_speed` keeps the NaN).

    ## Rendering
    'rgb_array': an (H, W, 3) uint8 image of the map (walls, goal, recharge zone, start), the
    UAV's recent track, the four range beams and the UAV's footprint.
    """

    metadata = {'render_modes': ['rgb_array'], 'render_fps': 4}

    def __init__(self, world=DEFAULT_WORLD, battery: bool = False, max_steps=None, sim=None,
                 observation: str = 'box', render_mode=None, track_length: int = 200,
                 pixels_per_metre: float = 20.0):
        if not isinstance(battery, (bool, np.bool_)):
            raise TypeError(f'battery: must be True or False, got {battery!r}')
        if observation not in OBSERVATIONS:
            raise ValueError(f'observation: must be one of {OBSERVATIONS}, got {observation!r}')
        if render_mode is not None and render_mode not in self.metadata['render_modes']:
            raise ValueError(f'render_mode: must be None or one of '
                             f'{self.metadata["render_modes"]}, got {render_mode!r}')
        if isinstance(track_length, bool) or not isinstance(track_length, int) \
                or track_length < 1:
            raise ValueError(f'track_length: must be a positive integer, got {track_length!r}')
        if not (isinstance(pixels_per_metre, (int, float)) and 1.0 <= pixels_per_metre <= 200.0):
            raise ValueError(f'pixels_per_metre: must be within [1, 200], got '
                             f'{pixels_per_metre!r}')
        if 'battery' in (sim or {}) or 'max_steps' in (sim or {}):
            raise ValueError('sim: give battery and max_steps as arguments of their own')
        overrides = _world_physics(world)  # the world's own physics, under `sim`
        overrides.update(sim or {})
        overrides['battery'] = bool(battery)
        if max_steps is not None:
            overrides['max_steps'] = max_steps
        try:
            config = SimConfig(**overrides)
        except TypeError as exc:
            raise ValueError(f'sim: {exc}') from None
        config.validate()
        self.core = UavEnv(_load(world, config.body_radius), config)
        self.world = self.core.world
        self.config = config
        self.render_mode = render_mode
        self.observation_layout = observation
        self.action_space = spaces.Discrete(len(DIRECTIONS))
        self.observation_space = self._space()
        self._track = deque(maxlen=track_length)
        self._scale = float(pixels_per_metre)
        self._background = None
        self._last_obs = None

    # Spaces ------------------------------------------------------------------------------------
    def _bounds(self):
        c = self.config
        width, height = self.world.size
        r_max = max(c.max_range, f32(c.max_range))
        v_max = c.v_max * (1.0 + VELOCITY_MARGIN)
        low = np.array([0.0] * 4 + [-v_max] * 2 + [0.0, -width, -height])
        high = np.array([r_max] * 4 + [v_max] * 2 + [100.0, width, height])
        return low, high

    def _space(self):
        low, high = self._bounds()
        if self.observation_layout == 'box':
            return spaces.Box(low, high, dtype=np.float64)
        parts, i = {}, 0
        for key, n in DICT_FIELDS.items():
            parts[key] = spaces.Box(low[i:i + n], high[i:i + n], dtype=np.float64)
            i += n
        return spaces.Dict(parts)

    def _encode(self, obs: Observation):
        x = np.array(obs.ranges + obs.velocity + (obs.battery,) + obs.recharge,
                     dtype=np.float64)
        if self.observation_layout == 'box':
            return x
        return {'ranges': x[0:4], 'velocity': x[4:6], 'battery': x[6:7], 'recharge': x[7:9]}

    def _info(self, info: dict) -> dict:
        info = dict(info)
        v_safe = self.config.v_safe
        info['cost'] = float(info['cost'])
        info['fast_collisions'] = sum(1 for v in info['impact_speeds'] if v >= v_safe)
        if not info['collisions']:
            info['impact_speed'] = 0.0  # the core's NaN would make equal steps compare unequal
        return info

    # Gymnasium API -----------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        """Start the next episode; `options` is not used.

        With a `seed`, the env starts over: a fresh core (same world and settings) whose
        generator 'env' (the start jitter, the task's only draw) is seeded with it and whose
        episode index and clock (`info['episode']`, `info['sim_time']`) restart at 0, so two
        resets with the same seed give the same episode. Without one, the next episode of the
        same core follows (episode index + 1, the clock runs on), as in `UavEnv`.
        """
        super().reset(seed=seed)
        if seed is not None and self.core.episode >= 0:
            self.core = UavEnv(self.world, self.config)
        obs, info = self.core.reset(seed=seed)
        self._last_obs = obs
        self._track.clear()
        self._track.append(self.core.position)
        return self._encode(obs), self._info(info)

    def step(self, action):
        """One command interval with thrust along `action` (0..3)."""
        if isinstance(action, np.ndarray) and action.shape == ():
            action = action.item()
        obs, reward, terminated, truncated, info = self.core.step(action)
        self._last_obs = obs
        self._track.append(self.core.position)
        return self._encode(obs), float(reward), bool(terminated), bool(truncated), \
            self._info(info)

    def render(self):
        """The 'rgb_array' image, or None without a render mode."""
        if self.render_mode is None:
            return None
        if self._background is None:
            self._background = self._draw_map()
        image = self._background.copy()
        x, y = self.core.position
        if self._last_obs is not None:
            for direction, reach in zip(DIRECTIONS, self._last_obs.ranges):
                ux, uy = VECTORS[direction]
                length = reach + self.config.body_radius
                self._line(image, (x, y), (x + ux * length, y + uy * length), 'beam')
        self._draw_track(image)  # over the beams, which often run along it
        if self._last_obs is not None:
            r = self.config.body_radius
            self._rect(image, (x - r, y - r, x + r, y + r), 'uav', min_pixels=3)
        return image

    def close(self):
        self._background = None

    # Drawing (pure numpy) ----------------------------------------------------------------------
    @property
    def image_shape(self) -> tuple:
        """(H, W, 3) of the rendered image."""
        width, height = self.world.size
        return (int(math.ceil(height * self._scale)), int(math.ceil(width * self._scale)), 3)

    def pixel(self, x: float, y: float) -> tuple:
        """(row, column) of the map point (x, y) in the image (row 0 at the top)."""
        h, w, _ = self.image_shape
        col = min(w - 1, max(0, int(x * self._scale)))
        row = min(h - 1, max(0, h - 1 - int(y * self._scale)))
        return row, col

    def _rect(self, image, box, colour, min_pixels=1):
        x0, y0, x1, y1 = box
        r0, c0 = self.pixel(x0, y1)
        r1, c1 = self.pixel(x1, y0)
        half = min_pixels // 2
        if r1 - r0 + 1 < min_pixels:
            mid = (r0 + r1) // 2
            r0, r1 = max(0, mid - half), mid + half
        if c1 - c0 + 1 < min_pixels:
            mid = (c0 + c1) // 2
            c0, c1 = max(0, mid - half), mid + half
        image[r0:r1 + 1, c0:c1 + 1] = COLOURS[colour]

    def _line(self, image, a, b, colour):
        n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) * self._scale * 2) + 1)
        for t in np.linspace(0.0, 1.0, n):
            image[self.pixel(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))] = \
                COLOURS[colour]

    def _draw_map(self):
        h, w, _ = self.image_shape
        image = np.empty((h, w, 3), dtype=np.uint8)
        image[...] = COLOURS['floor']
        world = self.world
        self._rect(image, world.goal, 'goal')
        px, py = world.recharge_position
        radius = world.recharge_radius
        rows, cols = np.mgrid[0:h, 0:w]
        xs = (cols + 0.5) / self._scale
        ys = (h - rows - 0.5) / self._scale
        image[(xs - px) ** 2 + (ys - py) ** 2 <= radius ** 2] = COLOURS['recharge']
        sx, sy = world.start
        self._rect(image, (sx - 0.15, sy - 0.15, sx + 0.15, sy + 0.15), 'start', min_pixels=3)
        for wall in world.walls:
            self._rect(image, wall, 'wall')
        for edge in ((0, 0, w, 1), (0, h - 1, w, h), (0, 0, 1, h), (w - 1, 0, w, h)):
            c0, r0, c1, r1 = edge
            image[r0:r1, c0:c1] = COLOURS['wall']
        return image

    def _draw_track(self, image):
        points = list(self._track)
        for a, b in zip(points, points[1:]):
            self._line(image, a, b, 'track')


def register_envs() -> None:
    """Register ENV_ID with Gymnasium (once; a second call does nothing)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point=ENTRY_POINT)


register_envs()

__all__ = ['ENV_ID', 'UavNavEnv', 'register_envs', 'to_observation', 'shipped_worlds']
