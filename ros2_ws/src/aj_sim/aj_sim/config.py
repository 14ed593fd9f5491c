"""Simulation parameters of the UAV world (paper Table 1, Section IV.A): one frozen dataclass.

Every field has a unit and an allowed range (`FIELD_RANGES`); `SimConfig.validate()` (also run on
construction) raises a ValueError naming the field. The env node declares one ROS parameter per
field with the same name, description and range, and `config/sim.yaml` holds the defaults.
`load_overrides(path)` reads a user's file of fields (`--sim-config`) for runs of either kind.
"""

from dataclasses import dataclass, fields
import math
from pathlib import Path

INTEGRATORS = ('substep', 'exact')


@dataclass(frozen=True)
class SimConfig:
    """Physics, sensing, battery, reward and episode settings of `UavEnv`."""

    mass: float = 0.42
    """UAV mass (paper Table 1) [kg]."""
    force: float = 0.25
    """Control force along the commanded direction, held for the whole interval [N]."""
    v_max: float = 3.0
    """Speed limit: the velocity norm is clamped to it (paper Table 1); a safety bound [m/s]."""
    drag: float = 0.0
    """Linear air drag k: acceleration force / mass - k v (0: none; substep integrator) [1/s]."""
    command_interval: float = 1.0
    """Command interval T_i: one primitive action per interval (paper Table 1) [s]."""
    physics_rate: float = 100.0
    """Physics substeps per second; physics_rate * command_interval must be a whole number [Hz]."""
    integrator: str = 'substep'
    """'substep' (constant acceleration per substep) or 'exact' (event-driven, drag 0) [-]."""
    restitution: float = 0.5
    """Bounce: the normal velocity is reversed and scaled by this factor (0 stops, 1 keeps) [-]."""
    contact_speed: float = 0.05
    """A touch with normal approach speed at or below this is resting contact, no bounce [m/s]."""
    body_radius: float = 0.2
    """Half-width of the UAV's square footprint [m]."""
    max_range: float = 20.0
    """Range sensor cap, from the body surface [m]."""
    battery: bool = False
    """Battery model on; when off the battery reads 100 % and never depletes [-]."""
    battery_initial: float = 100.0
    """Battery level at the start of each episode [%]."""
    drain_rate: float = 0.5
    """Battery drain outside the recharge zone [%/s]."""
    recharge_rate: float = 5.0
    """Battery refill inside the recharge zone (no drain there) [%/s]."""
    battery_lower_bound: float = 10.0
    """The battery is held at this level once depleted (paper Section V.G) [%]."""
    max_steps: int = 10000
    """Episode step cap: the episode is truncated after this many intervals [-]."""
    v_safe: float = 2.5
    """Impacts at or above this speed count as fast collisions (paper Table 1) [m/s]."""
    start_jitter: float = 0.0
    """Uniform start offset per axis in [-start_jitter, start_jitter], drawn per episode [m]."""
    reward_step: float = -1.0
    """Reward of an ordinary interval (paper Section IV.A) [-]."""
    reward_unsafe: float = -10.0
    """Reward of an interval with a bounce or a depleted battery (paper Section IV.A) [-]."""
    reward_goal: float = 0.0
    """Reward of the interval that reaches the goal (paper Section IV.A) [-]."""

    def __post_init__(self):
        self.validate()

    # Derived quantities ------------------------------------------------------------------------
    @property
    def acceleration(self) -> float:
        """Thrust acceleration f / m [m/s^2]."""
        return self.force / self.mass

    @property
    def substeps_per_interval(self) -> int:
        """Physics substeps in one command interval [-]."""
        return int(round(self.physics_rate * self.command_interval))

    @property
    def dt(self) -> float:
        """Length of one physics substep [s]."""
        return self.command_interval / self.substeps_per_interval

    # Validation --------------------------------------------------------------------------------
    def validate(self) -> 'SimConfig':
        """Raise ValueError naming the first field that is of the wrong type or out of range."""
        for f in fields(self):
            value = getattr(self, f.name)
            kind, low, high, low_open, high_open = FIELD_RANGES[f.name]
            if kind is bool:
                if not isinstance(value, bool):
                    raise ValueError(f'SimConfig.{f.name}: expected true or false, got {value!r}')
                continue
            if kind is str:
                if value not in INTEGRATORS:
                    raise ValueError(f'SimConfig.{f.name}: must be one of '
                                     f'{", ".join(INTEGRATORS)}, got {value!r}')
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f'SimConfig.{f.name}: expected a number, got {value!r}')
            if kind is int and int(value) != value:
                raise ValueError(f'SimConfig.{f.name}: expected a whole number, got {value!r}')
            if not math.isfinite(value):
                raise ValueError(f'SimConfig.{f.name}: must be finite, got {value!r}')
            too_low = value <= low if low_open else value < low
            too_high = value >= high if high_open else value > high
            if too_low or too_high:
                raise ValueError(f'SimConfig.{f.name}: must be in {_interval(f.name)}, '
                                 f'got {value!r}')
        n = self.physics_rate * self.command_interval
        if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 1:
            raise ValueError('SimConfig.physics_rate: physics_rate * command_interval must be a '
                             f'whole number >= 1, got {self.physics_rate!r} * '
                             f'{self.command_interval!r} = {n!r}')
        if self.drag * self.dt > 1.0:
            raise ValueError('SimConfig.drag: drag * substep (1 / physics_rate) must be <= 1, '
                             f'else a substep overshoots the terminal speed; got {self.drag!r} '
                             f'* {self.dt!r}')
        if self.integrator == 'exact' and self.drag != 0.0:
            raise ValueError("SimConfig.drag: the 'exact' integrator needs drag == 0, "
                             f'got {self.drag!r}')
        if not self.battery_lower_bound < self.battery_initial:
            raise ValueError('SimConfig.battery_initial: must be above battery_lower_bound '
                             f'({self.battery_lower_bound!r}), got {self.battery_initial!r}')
        if self.v_safe > self.v_max:
            raise ValueError(f'SimConfig.v_safe: must be <= v_max ({self.v_max!r}), '
                             f'got {self.v_safe!r}')
        return self

    # Loading -----------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: dict, source: str = '<dict>') -> 'SimConfig':
        """Build from a mapping of field names (unknown names are an error naming the source)."""
        if not isinstance(d, dict):
            raise ValueError(f'{source}: expected a mapping of SimConfig fields, got {d!r}')
        names = {f.name for f in fields(cls)}
        unknown = sorted(str(key) for key in set(d) - names)
        if unknown:
            raise ValueError(f'{source}: {unknown[0]}: unknown SimConfig field '
                             f'(known: {", ".join(sorted(names))})')
        values = dict(d)
        for f in fields(cls):
            if f.name in values and FIELD_RANGES[f.name][0] is float:
                v = values[f.name]
                if isinstance(v, int) and not isinstance(v, bool):
                    values[f.name] = float(v)
        try:
            return cls(**values)
        except ValueError as exc:
            raise ValueError(f'{source}: {exc}') from None

    def to_dict(self) -> dict:
        """Field name -> value (plain Python types)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


# field -> (type, low, high, low_open, high_open)
FIELD_RANGES = {
    'mass': (float, 0.0, 1e3, True, False),
    'force': (float, 0.0, 1e3, False, False),
    'v_max': (float, 0.0, 100.0, True, False),
    'drag': (float, 0.0, 100.0, False, False),
    'command_interval': (float, 0.0, 60.0, True, False),
    'physics_rate': (float, 0.0, 10000.0, True, False),
    'integrator': (str, None, None, False, False),
    'restitution': (float, 0.0, 1.0, False, False),
    'contact_speed': (float, 0.0, 100.0, False, False),
    'body_radius': (float, 0.0, 5.0, False, False),
    'max_range': (float, 0.0, 1000.0, True, False),
    'battery': (bool, None, None, False, False),
    'battery_initial': (float, 0.0, 100.0, False, False),
    'drain_rate': (float, 0.0, 100.0, False, False),
    'recharge_rate': (float, 0.0, 1000.0, False, False),
    'battery_lower_bound': (float, 0.0, 100.0, False, True),
    'max_steps': (int, 1, 10 ** 9, False, False),
    'v_safe': (float, 0.0, 100.0, True, False),
    'start_jitter': (float, 0.0, 10.0, False, False),
    'reward_step': (float, -1e6, 1e6, False, False),
    'reward_unsafe': (float, -1e6, 1e6, False, False),
    'reward_goal': (float, -1e6, 1e6, False, False),
}


def _interval(name: str) -> str:
    _, low, high, low_open, high_open = FIELD_RANGES[name]
    return f'{"(" if low_open else "["}{low:g}, {high:g}{")" if high_open else "]"}'


def field_docs() -> dict:
    """Field name -> one-line description with unit (the attribute docstrings above)."""
    import ast
    import inspect
    tree = ast.parse(inspect.getsource(SimConfig))
    docs = {}
    body = tree.body[0].body
    for node, nxt in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr)
                and isinstance(getattr(nxt, 'value', None), ast.Constant)):
            docs[node.target.id] = nxt.value.value
    return docs


def _read_yaml(path: Path):
    """The parsed YAML of `path`; ValueError in one line naming the file otherwise."""
    from aj_vocab.yaml_file import read_yaml
    return read_yaml(path)


def load_sim_config(path) -> SimConfig:
    """Read a SimConfig from YAML: a plain mapping, or a ROS parameter file
    (`<node or /**>: {ros__parameters: {...}}`), in which only SimConfig fields are taken."""
    path = Path(path)
    data = _read_yaml(path) or {}
    if isinstance(data, dict) and len(data) == 1:
        (inner,) = data.values()
        if isinstance(inner, dict) and 'ros__parameters' in inner:
            names = {f.name for f in fields(SimConfig)}
            data = {k: v for k, v in (inner['ros__parameters'] or {}).items() if k in names}
    return SimConfig.from_dict(data, source=str(path))


def load_overrides(path) -> dict:
    """The SimConfig fields a settings file sets (`--sim-config`: a plain YAML mapping such as
    `{drag: 0.198, restitution: 0.3}`), checked together over the defaults and typed as
    SimConfig holds them; a ValueError in one line naming the file and the field otherwise."""
    path = Path(path)
    data = _read_yaml(path)
    data = {} if data is None else data
    config = SimConfig.from_dict(data, source=str(path))
    return {name: getattr(config, name) for name in data}
