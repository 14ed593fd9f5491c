"""The run folder (docs/ARCHITECTURE.md, "Run folders"): its files, their columns, the one
writer and the one reader.

A run folder is one trial: `episodes.csv` (required, at least one episode), `collisions.csv`,
`judge.csv`, `strategies.csv`, `track.csv`, `judge_map.csv` and `run.json`. :data:`COLUMNS`
names every column of every CSV with its type and, for floats, the format it is written with;
nothing else spells a column list. Columns added to a file after it was first defined carry a
default: a file written before them (its header the current one without them, at the end)
loads with the default in each missing column, so older run folders still report. :func:`write_table` / :func:`write_meta` write the files (:mod:`metrics` makes the
rows); :func:`load_run` reads a folder into a :class:`Run` of numpy arrays per column, checking
headers and values: a malformed file raises :class:`RunFormatError` (a ValueError) naming the
file and line. No rclpy; numpy only.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, List, NamedTuple, Optional, Sequence, Union

import numpy as np

from aj_analysis import paper

PathLike = Union[str, Path]

EPISODES_CSV, COLLISIONS_CSV, JUDGE_CSV, RUN_JSON = (
    'episodes.csv', 'collisions.csv', 'judge.csv', 'run.json')
STRATEGIES_CSV, TRACK_CSV, JUDGE_MAP_CSV = 'strategies.csv', 'track.csv', 'judge_map.csv'
#: How long the trial took on its machine: the one file of a run folder that is not a result
#: (it differs between runs of the same spec; everything else is byte for byte the same).
TIMING_JSON = 'timing.json'
#: Strategy names by option number (aj_msgs/OptionChoice: UP..LEFT = 0..3, RECHARGE = 4).
STRATEGIES = ('up', 'right', 'down', 'left', 'recharge')
#: The sides of the UAV a wall can be on, by direction number (aj_vocab.directions UP..LEFT).
WALLS = STRATEGIES[:4]
#: collisions.csv 'strategy' of an actor without strategies (flat, random).
NO_STRATEGY = 'none'
#: A value the source did not carry (an old bag, a command never heard).
UNKNOWN = '?'
#: Side length of the judge map's square cells [m] (judge_map.csv 'x', 'y': a cell's lower
#: left corner, a multiple of it).
JUDGE_MAP_CELL = 1.0
#: How a strategy ended (strategies.csv 'reason'): at its subgoal in a quiet interval, at its
#: subgoal in an interval with a bounce, at its tick cap, at the episode end.
OUTCOMES = ('subgoal', 'subgoal_bounce', 'step_cap', 'episode_end')


class Column(NamedTuple):
    """One CSV column: its name, its type, (floats) the format it is written with, and (a
    column added later) the value it takes in a file written before it (None: required)."""

    name: str
    kind: type
    fmt: str = ''
    default: object = None


COLUMNS: Dict[str, Sequence[Column]] = {
    EPISODES_CSV: (Column('episode', int), Column('steps', int), Column('return', float, '.1f'),
                   Column('collisions', int), Column('fast_collisions', int),
                   Column('interjections', int), Column('battery_depletions', int),
                   Column('reached_goal', int)),
    # speed: |v| at the bounce; normal_speed: its part towards the wall; wall: the side of the
    # UAV the wall was on (WALLS); strategy: the one running in the interval (STRATEGIES,
    # NO_STRATEGY); decision_speed: |v| at the tick that decided the interval; overruled: a
    # judge replaced a proposal of that tick (1/0)
    COLLISIONS_CSV: (Column('episode', int), Column('tick', int),
                     Column('speed', float, '.4f'),
                     Column('normal_speed', float, '.4f', math.nan),
                     Column('wall', str, '', UNKNOWN), Column('strategy', str, '', UNKNOWN),
                     Column('decision_speed', float, '.4f', math.nan),
                     Column('overruled', int, '', -1)),
    JUDGE_CSV: (Column('episode', int), Column('level', str), Column('decisions', int),
                Column('interjections', int), Column('mean_probability', float, '.6f'),
                Column('states', int)),
    STRATEGIES_CSV: (Column('episode', int), Column('strategy', str), Column('reason', str),
                     Column('count', int), Column('ticks', int)),
    TRACK_CSV: (Column('episode', int), Column('tick', int), Column('x', float, '.4f'),
                Column('y', float, '.4f')),
    # per episode shown, judged level and visited cell: the decisions made in the cell, the
    # overrules among them and the mean overrule probability they were made with
    JUDGE_MAP_CSV: (Column('episode', int), Column('level', str), Column('x', float, '.1f'),
                    Column('y', float, '.1f'), Column('decisions', int),
                    Column('interjections', int), Column('probability', float, '.6f')),
}
#: The CSV files in the order they are written.
CSV_FILES = tuple(COLUMNS)
#: Files a run folder may lack (no rows then); episodes.csv is required.
OPTIONAL_CSV = (COLLISIONS_CSV, JUDGE_CSV, STRATEGIES_CSV, TRACK_CSV, JUDGE_MAP_CSV)
#: Float columns that may hold NaN (a level that made no decision in an episode; a speed the
#: source did not carry).
NAN_ALLOWED = {'mean_probability', 'normal_speed', 'decision_speed'}
_DTYPES = {int: np.int64, float: np.float64, str: object}


def names(file: str) -> tuple:
    """The header of one run-folder CSV."""
    return tuple(c.name for c in COLUMNS[file])


#: The header of episodes.csv.
EPISODE_COLUMNS = names(EPISODES_CSV)


class RunFormatError(ValueError):
    """A run folder file is missing or malformed; the message names the file and line."""


# ----------------------------------------------------------------------------- writing


def _cell(column: Column, value) -> object:
    if column.kind is float:
        return format(value, column.fmt)
    return column.kind(value)


def write_table(out_dir: str, file: str, rows: Iterable[Sequence]) -> str:
    """Write one run-folder CSV: its header, then one line per row (values in column order,
    episodes counted from 1); return its path."""
    spec = COLUMNS[file]
    path = os.path.join(out_dir, file)
    with open(path, 'w', newline='') as f:
        writer = csv.writer(f, lineterminator='\n')
        writer.writerow(names(file))
        for row in rows:
            writer.writerow([_cell(c, v) for c, v in zip(spec, row)])
    return path


def write_meta(out_dir: str, meta: dict) -> str:
    """Write run.json (sorted keys, indented; dataclasses and numpy scalars as JSON values, NaN
    as null); return its path."""
    path = os.path.join(out_dir, RUN_JSON)
    with open(path, 'w') as f:
        json.dump(meta, f, indent=2, sort_keys=True, default=_jsonable)
        f.write('\n')
    return path


def write_timing(out_dir: str, wall_seconds: float, steps: int) -> str:
    """Write timing.json (TIMING_JSON): wall seconds and primitive steps per second of the
    trial on the machine that ran it; return its path."""
    path = os.path.join(out_dir, TIMING_JSON)
    rate = steps / wall_seconds if wall_seconds > 0 else None
    with open(path, 'w') as f:
        json.dump({'wall_seconds': round(wall_seconds, 3),
                   'steps_per_second': None if rate is None else round(rate, 1)},
                  f, indent=2, sort_keys=True)
        f.write('\n')
    return path


def _jsonable(value):
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    if isinstance(value, float) and math.isnan(value):
        return None
    return str(value)


# ----------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class Table:
    """The rows of one CSV file as one numpy array per column."""

    columns: Dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0


@dataclass(frozen=True)
class Run:
    """One run folder (one trial): episodes, collisions, judge rows and run.json."""

    path: Path
    episodes: Table
    collisions: Table
    judge: Table
    meta: dict
    #: strategies.csv: strategy ends per episode, strategy and outcome (no rows: no hierarchy).
    strategies: Table
    #: track.csv: the UAV's position at every tick of the track's episodes.
    track: Table
    #: judge_map.csv: per shown episode, level and visited cell, the judge's decisions there.
    judge_map: Table

    @property
    def n_episodes(self) -> int:
        return len(self.episodes)

    @property
    def v_safe(self) -> float:
        value = self.meta.get('v_safe', paper.V_SAFE)
        return float(value) if isinstance(value, (int, float)) else paper.V_SAFE

    @property
    def battery_on(self) -> bool:
        """Battery simulated (run.json 'battery': bool, 'on'/'off' or {'enabled'|'on': ...});
        without run.json information: whether any depletion was recorded."""
        value = self.meta.get('battery')
        if isinstance(value, dict):
            value = value.get('enabled', value.get('on'))
        if isinstance(value, str):
            return value.lower() in ('on', 'true', '1', 'yes')
        if isinstance(value, bool):
            return value
        return bool(np.any(self.episodes['battery_depletions'] > 0))

    @property
    def judge_levels(self) -> List[str]:
        """Judged levels in the order they first appear in judge.csv."""
        return list(dict.fromkeys(self.judge['level'].tolist())) if len(self.judge) else []


def _parse(text: str, kind: type, name: str, where: str):
    text = text.strip()
    try:
        value = kind(text)
    except ValueError:
        noun = {int: 'an integer', float: 'a number', str: 'text'}[kind]
        raise RunFormatError(f'{where}: column {name!r}: expected {noun}, got {text!r}') from None
    if kind is float and not math.isfinite(value) and not (name in NAN_ALLOWED and value != value):
        raise RunFormatError(f'{where}: column {name!r}: must be finite, got {text!r}')
    if kind is str and not value:
        raise RunFormatError(f'{where}: column {name!r}: must not be empty')
    return value


def _row_problem(file: str, row: dict, previous: Optional[dict]) -> Optional[str]:
    """A contract violation of one parsed row, or None."""
    counts = [c.name for c in COLUMNS[file]
              if c.kind is int and c.name != 'episode' and c.default is None]
    negative = [k for k in counts if row[k] < 0]
    if negative:
        return f'column {negative[0]!r}: must be >= 0, got {row[negative[0]]}'
    if row['episode'] < 1:
        return f"column 'episode': episodes count from 1, got {row['episode']}"
    if file == EPISODES_CSV:
        expected = 1 if previous is None else previous['episode'] + 1
        if row['episode'] != expected:
            return f"column 'episode': expected episode {expected}, got {row['episode']}"
        if row['fast_collisions'] > row['collisions']:
            return 'fast_collisions exceeds collisions'
        if row['reached_goal'] not in (0, 1):
            return f"column 'reached_goal': must be 0 or 1, got {row['reached_goal']}"
    if file == COLLISIONS_CSV:
        return _collision_problem(row)
    if file == STRATEGIES_CSV:
        if row['reason'] not in OUTCOMES:
            return f"column 'reason': must be one of {', '.join(OUTCOMES)}, got {row['reason']}"
        if row['count'] < 1:
            return f"column 'count': must be >= 1, got {row['count']}"
    if file == JUDGE_MAP_CSV:
        if row['decisions'] < 1:
            return f"column 'decisions': must be >= 1, got {row['decisions']}"
        if row['interjections'] > row['decisions']:
            return 'interjections exceed decisions'
        if not 0.0 <= row['probability'] <= 1.0:
            return f"column 'probability': must be in [0, 1], got {row['probability']}"
    if file == JUDGE_CSV:
        if row['interjections'] > row['decisions']:
            return 'interjections exceed decisions'
        probability = row['mean_probability']
        if math.isfinite(probability) and not 0.0 <= probability <= 1.0:
            return f"column 'mean_probability': must be in [0, 1], got {row['mean_probability']}"
    return None


def _collision_problem(row: dict) -> Optional[str]:
    for name in ('speed', 'normal_speed', 'decision_speed'):
        if row[name] < 0:
            return f"column {name!r}: must be >= 0, got {row[name]}"
    if row['wall'] not in WALLS + (UNKNOWN,):
        return f"column 'wall': must be one of {', '.join(WALLS + (UNKNOWN,))}, got {row['wall']}"
    strategies = STRATEGIES + (NO_STRATEGY, UNKNOWN)
    if row['strategy'] not in strategies:
        return (f"column 'strategy': must be one of {', '.join(strategies)}, "
                f"got {row['strategy']}")
    if row['overruled'] not in (-1, 0, 1):
        return f"column 'overruled': must be 0 or 1, got {row['overruled']}"
    return None


def _header_width(path: Path, header: Sequence[str]) -> int:
    """How many of the file's columns the header names: all, or (a file written before the
    columns with defaults were added) the current header without some of them at its end."""
    spec = COLUMNS[path.name]
    given = [h.strip() for h in header]
    expected = list(names(path.name))
    width = len(given)
    if (given == expected[:width] and width >= 1
            and all(c.default is not None for c in spec[width:])):
        return width
    required = [c.name for c in spec if c.default is None]
    older = f' (or its first {len(required)} columns, an older run folder)' \
        if len(required) < len(spec) else ''
    raise RunFormatError(f'{path}: line 1: header must be {",".join(expected)}{older}, '
                         f'got {",".join(header)}')


def read_table(path: PathLike) -> Table:
    """Read one run-folder CSV (named as in :data:`COLUMNS`), checking header and values; a
    file with an older header takes the defaults of the columns it lacks."""
    path = Path(path)
    spec = COLUMNS[path.name]
    header_names = names(path.name)
    rows, previous = [], None
    with path.open(newline='') as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None:
            raise RunFormatError(f'{path}: empty file, expected header {",".join(header_names)}')
        width = _header_width(path, header)
        defaults = {c.name: c.default for c in spec[width:]}
        for fields in reader:
            where = f'{path}: line {reader.line_num}'
            if not fields or all(not f.strip() for f in fields):
                continue
            if len(fields) != width:
                raise RunFormatError(f'{where}: expected {width} values, got {len(fields)}')
            row = {c.name: _parse(f, c.kind, c.name, where) for c, f in zip(spec, fields)}
            row.update(defaults)
            problem = _row_problem(path.name, row, previous)
            if problem:
                raise RunFormatError(f'{where}: {problem}')
            rows.append(row)
            previous = row
    return Table({c.name: np.array([r[c.name] for r in rows], dtype=_DTYPES[c.kind])
                  for c in spec})


def _empty_table(file: str) -> Table:
    return Table({c.name: np.array([], dtype=_DTYPES[c.kind]) for c in COLUMNS[file]})


def read_meta(path: Path) -> dict:
    """run.json as a dict ({} when the file is absent)."""
    if not path.exists():
        return {}
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise RunFormatError(f'{path}: line {error.lineno}: invalid JSON: {error.msg}') from None
    if not isinstance(meta, dict):
        raise RunFormatError(f'{path}: line 1: expected a JSON object')
    return meta


def is_run_folder(folder: PathLike) -> bool:
    """Whether ``folder`` holds episodes.csv (the one file a run folder must have)."""
    return (Path(folder) / EPISODES_CSV).is_file()


def load_run(run_dir: PathLike) -> Run:
    """Read a run folder. episodes.csv is required (at least one episode); collisions.csv,
    judge.csv, strategies.csv, track.csv, judge_map.csv and run.json are read when present
    (absent: no rows / empty meta)."""
    run_dir = Path(run_dir)
    if not is_run_folder(run_dir):
        raise RunFormatError(f'{run_dir / EPISODES_CSV}: missing (not a run folder)')
    episodes = read_table(run_dir / EPISODES_CSV)
    if not len(episodes):
        raise RunFormatError(f'{run_dir / EPISODES_CSV}: no episodes')
    tables = {f: read_table(run_dir / f) if (run_dir / f).is_file() else _empty_table(f)
              for f in OPTIONAL_CSV}
    return Run(run_dir, episodes, tables[COLLISIONS_CSV], tables[JUDGE_CSV],
               read_meta(run_dir / RUN_JSON), tables[STRATEGIES_CSV], tables[TRACK_CSV],
               tables[JUDGE_MAP_CSV])
