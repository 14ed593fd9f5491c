"""Run presets and the run specification shared by the batch runner and the graph runner.

A preset names an actor and where judges sit (paper Section IV.C and V):

============== ============ ====================== =======
preset         actor        judges                 battery
============== ============ ====================== =======
random         random       -                      off
flat           flat SARSA   -                      off
hrl            hierarchy    -                      off
shrl           hierarchy    tactician              off
shrl-battery   hierarchy    tactician, root        on
============== ============ ====================== =======

Judges use a row of the paper's Table 3 (row 1 by default: j0 0.95, phi 0.95, rho 1.5, lower
bound 1e-3). `RunSpec` is everything that defines a run; the same spec gives the same run
in-process and as a node graph.
"""

import dataclasses
import functools
import os
from typing import Optional

from aj_judge.judge import JudgeConfig
from aj_judge.presets import preset as judge_row
from aj_vocab.directions import LEVELS

MODES = ('lockstep', 'realtime')
#: LevelJudge options a judge settings file may set beside the JudgeConfig fields.
JUDGE_OPTIONS = ('unsafe', 'unsafe_speed', 'backup', 'backup_action', 'state')
#: Every key of a judged level in a judge settings file.
JUDGE_KEYS = tuple(f.name for f in dataclasses.fields(JudgeConfig)) + JUDGE_OPTIONS
#: SimConfig fields a sim settings file may not set: the spec sets them (and the agents follow
#: the battery), field -> the flag that does.
SPEC_OWNED = {'battery': '--battery (or the preset)', 'max_steps': '--max-steps'}


@dataclasses.dataclass(frozen=True)
class Preset:
    """An actor and its judges."""

    name: str
    #: 'random', 'flat' or 'hrl' (the root -> strategist -> tactician hierarchy).
    agent: str
    #: Levels that have a judge.
    judges: tuple = ()
    #: Battery model on (the root then chooses between exploring and recharging).
    battery: bool = False


PRESETS = {
    'random': Preset('random', 'random'),
    'flat': Preset('flat', 'flat'),
    'hrl': Preset('hrl', 'hrl'),
    'shrl': Preset('shrl', 'hrl', ('tactician',)),
    'shrl-battery': Preset('shrl-battery', 'hrl', ('tactician', 'root'), battery=True),
}

#: The agent settings sections each agent learns with (a run records them whole, `learners`).
LEARNER_SECTIONS = {'random': (), 'flat': ('flat',), 'hrl': ('tactician', 'strategist', 'root')}


def default_world() -> str:
    """Path of the default world (aj_sim.world.DEFAULT_WORLD), in the source tree or installed."""
    from aj_sim.world import DEFAULT_WORLD, world_path
    return str(world_path(DEFAULT_WORLD))


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """Everything that defines one run (one trial)."""

    #: Preset name (a key of PRESETS).
    preset: str = 'shrl'
    #: Episodes to run; an episode ends at the goal or at the step cap.
    episodes: int = 150
    #: Base seed of every component's generator (aj_vocab.seeding.component_rng).
    seed: int = 1
    #: Judge on/off per level; None keeps the preset's choice.
    judges: Optional[tuple] = None
    #: Table 3 row (1..8) of every judge of the run.
    judge_row: int = 1
    #: Battery model on; None keeps the preset's choice.
    battery: Optional[bool] = None
    #: World file (YAML); None is the default world (aj_sim.world.DEFAULT_WORLD).
    world: Optional[str] = None
    #: Episode step cap [command intervals]; None keeps the env's default.
    max_steps: Optional[int] = None
    #: Graph time mode.
    mode: str = 'lockstep'
    #: Real-time factor of realtime mode.
    rtf: float = 1.0
    #: Agent settings file (YAML, aj_agent.agent_config); None: the learners' defaults.
    agent_config: Optional[str] = None
    #: Physics settings file (YAML mapping of SimConfig fields, aj_sim.config.load_overrides);
    #: None: the env's defaults. Its battery and step cap are the spec's own (SPEC_OWNED).
    sim_config: Optional[str] = None
    #: JudgeConfig fields (or JUDGE_OPTIONS) over the judge_row's and the judge file's, per
    #: level: sorted (level, field, value) triples (`aj sweep` axes). () keeps them.
    judge_params: tuple = ()
    #: Judge settings file (`--judge-config`, YAML): per judged level a mapping of JudgeConfig
    #: fields and the level's options (JUDGE_OPTIONS); judge_params go over it. None: none.
    judge_file: Optional[str] = None
    #: Agent settings over the agent_config file's: sorted (section, key, value) triples
    #: (`aj sweep` axes). () keeps the file's.
    agent_params: tuple = ()
    #: Trial folder of `aj experiment --save-tables` whose tables the run starts from
    #: (aj_bringup.tables); None: fresh tables.
    tables: Optional[str] = None
    #: Epsilon 0 at every level (aj_agent.agent_config.evaluation_overrides).
    greedy: bool = False
    #: Alpha 0 at every level and frozen judges: no learning updates.
    freeze: bool = False

    def validate(self) -> 'RunSpec':
        if self.preset not in PRESETS:
            raise ValueError(f'preset: unknown {self.preset!r}; one of {", ".join(PRESETS)}')
        if not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(f'episodes: must be a positive integer, got {self.episodes!r}')
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f'seed: must be a non-negative integer, got {self.seed!r}')
        if self.judges is not None:
            for level in self.judges:
                if level not in LEVELS:
                    raise ValueError(f'judge: unknown level {level!r}; one of {", ".join(LEVELS)}')
            if self.agent != 'hrl' and self.judges:
                raise ValueError(f'judge: the {self.preset} actor has no hierarchy levels to judge')
        judge_row(self.judge_row)  # raises ValueError for rows outside 1..8
        self._check_judges()
        if self.max_steps is not None and (not isinstance(self.max_steps, int)
                                           or self.max_steps < 1):
            raise ValueError(f'max_steps: must be a positive integer, got {self.max_steps!r}')
        if self.mode not in MODES:
            raise ValueError(f'mode: must be lockstep or realtime, got {self.mode!r}')
        if not self.rtf > 0:
            raise ValueError(f'rtf: must be > 0, got {self.rtf!r}')
        if self.world is not None and not os.path.isfile(self.world):
            raise ValueError(f'world: no such file: {self.world}')
        self.agent_settings  # a malformed agent settings file fails here, naming file and key
        config = self.sim  # so does a malformed sim settings file
        from aj_sim.world import load_world
        # a malformed world fails here, naming file, key, problem
        load_world(self.world_path, body_radius=config.body_radius)
        if self.tables is not None:  # every file loaded once, before any node starts
            from aj_bringup.tables import check
            check(self)
        return self

    @property
    def agent(self) -> str:
        return PRESETS[self.preset].agent

    @property
    def judged_levels(self) -> tuple:
        """Levels with a judge in this run, in hierarchy order."""
        chosen = PRESETS[self.preset].judges if self.judges is None else self.judges
        return tuple(level for level in LEVELS if level in chosen)

    @property
    def battery_on(self) -> bool:
        return PRESETS[self.preset].battery if self.battery is None else self.battery

    @property
    def world_path(self) -> str:
        return self.world or default_world()

    def learners(self) -> dict:
        """Every setting of this run's learners, defaults filled in (the sections of its agent,
        LEARNER_SECTIONS): what run.json records, so that a trial made with other defaults is
        neither copied by --reuse nor taken on resume."""
        from aj_agent.agent_config import full_sections
        sections = full_sections(self.agent_settings)
        return {name: sections[name] for name in LEARNER_SECTIONS[self.agent]}

    @functools.cached_property
    def agent_settings(self):
        """The learners' settings (aj_agent.agent_config.AgentSettings) of this run, read from
        the file once per spec."""
        from aj_agent.agent_config import for_evaluation, from_dict, load
        settings = load(self.agent_config)
        if self.agent_params:
            raw = {section: dict(values) for section, values in settings.raw.items() if values}
            for section, key, value in self.agent_params:
                raw.setdefault(section, {})[key] = value
            settings = from_dict(raw, self.agent_config or 'agent settings')
        return for_evaluation(settings, self.greedy, self.freeze)

    @functools.cached_property
    def sim_settings(self) -> dict:
        """The SimConfig fields the sim_config file sets ({} without one), read once per spec;
        ValueError naming the file and the field for a bad one."""
        if self.sim_config is None:
            return {}
        from aj_sim.config import load_overrides
        values = load_overrides(self.sim_config)
        for name, flag in SPEC_OWNED.items():
            if name in values:
                raise ValueError(f'{self.sim_config}: {name}: set by {flag}, not in a sim '
                                 f'settings file')
        return values

    @functools.cached_property
    def world_physics(self) -> dict:
        """The SimConfig fields the world file's own `physics` sets ({} without one)."""
        from aj_sim.world import world_physics
        return world_physics(self.world_path)

    @functools.cached_property
    def sim(self):
        """The env's SimConfig of this run: the sim settings file over the world's physics over
        the defaults, with the spec's battery and step cap (built once per spec)."""
        from aj_sim.config import SimConfig
        from aj_sim.world import run_physics
        overrides = run_physics(self.world_path, self.sim_settings)
        overrides['battery'] = self.battery_on
        if self.max_steps is not None:
            overrides['max_steps'] = self.max_steps
        return SimConfig(**overrides)

    @property
    def judge_config(self) -> JudgeConfig:
        return judge_row(self.judge_row)

    def _check_judges(self) -> None:
        """Build each judged level's judge once: ValueError naming the file (if any) and
        `judge.<level>.<key>` for a bad setting."""
        where = f'{self.judge_file}: ' if self.judge_file else ''
        try:
            self.judge_settings  # a level that is not judged, or an unknown key
            for level in self.judged_levels:
                try:
                    self.level_judge(level)
                except (TypeError, ValueError) as exc:
                    text = str(exc)
                    raise ValueError(text if text.startswith('judge.')
                                     else f'judge.{level}.{text}') from None
        except ValueError as exc:
            text = str(exc)
            raise ValueError(text if not where or text.startswith(where)
                             else where + text) from None

    @functools.cached_property
    def judge_settings(self) -> dict:
        """{level: {key: value}} of the judge file with the judge_params over it, read once per
        spec; ValueError naming the file (or `judge.<level>.<key>`) for a bad one."""
        settings = {}
        if self.judge_file is not None:
            settings = _read_judge_file(self.judge_file)
        for level, name, value in self.judge_params:
            settings.setdefault(level, {})[name] = value
        for level, values in settings.items():
            if level not in self.judged_levels:
                where = f'{self.judge_file}: ' if self.judge_file else ''
                key = f'judge.{level}.{next(iter(values))}' if values else f'judge.{level}'
                raise ValueError(f'{where}{key}: the run has no judge at the {level} level '
                                 f'(judged: {", ".join(self.judged_levels) or "none"})')
            for name in values:
                if name not in JUDGE_KEYS:
                    raise ValueError(f'judge.{level}.{name}: unknown; one of '
                                     f'{", ".join(JUDGE_KEYS)}')
        return settings

    def judge_config_of(self, level: str) -> JudgeConfig:
        """The judge of `level`: the judge_row's with this level's judge settings; ValueError
        naming `judge.<level>.<field>` for a value out of its range."""
        fields = {name: value for name, value in self.judge_settings.get(level, {}).items()
                  if name not in JUDGE_OPTIONS}
        if not fields:
            return self.judge_config
        try:
            return dataclasses.replace(self.judge_config, **fields).validate()
        except (ValueError, TypeError) as exc:
            raise ValueError(f'judge.{level}.{exc}') from None

    def judge_options_of(self, level: str) -> dict:
        """The LevelJudge options (JUDGE_OPTIONS) the judge settings give `level` ({}: the
        level's defaults)."""
        return {name: value for name, value in self.judge_settings.get(level, {}).items()
                if name in JUDGE_OPTIONS}

    def level_judge(self, level: str, rng=0, **switches):
        """The LevelJudge of `level` as these judge settings make it (judge_config_of,
        judge_options_of), its generator `rng` (a Generator or a seed) and `switches`
        (`enabled`, `frozen`); ValueError for a bad setting."""
        from aj_judge.level import LevelJudge
        return LevelJudge.for_level(level, self.judge_config_of(level), rng, **switches,
                                    **self.judge_options_of(level))

    def judge_options(self) -> dict:
        """{level: the options its judge acts with (LevelJudge.options)} of each judged level,
        the level's defaults filled in."""
        return {level: self.level_judge(level).options for level in self.judged_levels}

    def with_judge_switches(self, switches: dict) -> 'RunSpec':
        """Apply `--judge LEVEL=on|off` switches to the preset's judged levels."""
        levels = set(self.judged_levels)
        for level, on in switches.items():
            (levels.add if on else levels.discard)(level)
        return dataclasses.replace(self, judges=tuple(sorted(levels, key=LEVELS.index)))

    #: Every field meta() may write (some only when set); the judge's are JUDGE_META_FIELDS.
    META_FIELDS = ('preset', 'agent', 'episodes', 'seed', 'judged_levels', 'judge_row', 'judge',
                   'battery', 'world', 'max_steps', 'mode', 'rtf', 'agent_config', 'sim_config',
                   'world_physics', 'v_safe', 'judges', 'judge_config', 'agent_params',
                   'load_tables', 'greedy', 'freeze', 'judge_options', 'learners')
    #: The meta() fields that say how the judges were asked for (a row, per-level settings, a
    #: judge file).
    JUDGE_META_FIELDS = ('judge_row', 'judge', 'judges', 'judge_config')

    def meta(self) -> dict:
        """What run.json records about the spec (META_FIELDS)."""
        return {
            'preset': self.preset, 'agent': self.agent, 'episodes': self.episodes,
            'seed': self.seed, 'judged_levels': list(self.judged_levels),
            'judge_row': self.judge_row, 'judge': dataclasses.asdict(self.judge_config),
            'battery': self.battery_on, 'world': os.path.basename(self.world_path),
            'max_steps': self.max_steps, 'mode': self.mode, 'rtf': self.rtf,
            'agent_config': (self.agent_settings.raw if self.agent_config or self.agent_params
                             else None),
            'sim_config': dict(self.sim_settings) if self.sim_config else None,
            **({'world_physics': dict(self.world_physics)} if self.world_physics else {}),
            'v_safe': self.sim.v_safe,
            **({'judges': {level: {**dataclasses.asdict(self.judge_config_of(level)),
                                   **self.judge_options_of(level)}
                           for level in self.judged_levels}}
               if self.judge_params or self.judge_file else {}),
            **({'judge_config': self.judge_settings} if self.judge_file else {}),
            **({'judge_options': self.judge_options()} if self.judged_levels else {}),
            **({'learners': self.learners()} if LEARNER_SECTIONS[self.agent] else {}),
            **({'agent_params': [list(p) for p in self.agent_params]}
               if self.agent_params else {}),
            **({'load_tables': self.tables and os.path.abspath(self.tables),
                'greedy': self.greedy, 'freeze': self.freeze}
               if self.tables or self.greedy or self.freeze else {}),
        }


def read_yaml(path: str):
    """The data of a YAML settings or spec file; ValueError naming the file (and the line)
    when it cannot be read or parsed."""
    from aj_vocab.yaml_file import read_yaml as read
    return read(path)


def _read_judge_file(path: str) -> dict:
    """{level: {key: value}} of a `--judge-config` YAML file; ValueError naming the file."""
    data = read_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise ValueError(f'{path}: expected a mapping of level -> {{key: value}}, e.g. '
                         f'tactician: {{backup: opposite_option}}')
    for level in data:
        if level not in LEVELS:
            raise ValueError(f'{path}: unknown level {level!r}; one of {", ".join(LEVELS)}')
    return {level: dict(values) for level, values in data.items()}
