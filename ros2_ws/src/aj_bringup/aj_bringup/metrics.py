"""Per-episode measures of a run, from step events and judge verdicts (no rclpy).

One accumulator serves every way a run is made: the in-process runner feeds it the env core's
`StepInfo` records and the judges' verdicts; the graph runner and `aj report BAG` feed it the
decoded `aj_msgs/StepEvent` and `aj_msgs/JudgeVerdict` messages. Both carry the same fields, and
floats are rounded through float32 (the message field type) before they are summed or printed, so
a graph run and an in-process run of the same seed write byte-identical files.

Files written (docs/ARCHITECTURE.md, "Run folders"): `episodes.csv`, `collisions.csv`,
`judge.csv`, `run.json`.
"""

import csv
import dataclasses
import json
import math
import os

import numpy as np

from aj_sim.env import f32 as _f32

EPISODE_COLUMNS = ('episode', 'steps', 'return', 'collisions', 'fast_collisions',
                   'interjections', 'battery_depletions', 'reached_goal')
COLLISION_COLUMNS = ('episode', 'tick', 'speed')
JUDGE_COLUMNS = ('episode', 'level', 'decisions', 'interjections', 'mean_probability', 'states')
LEVELS = ('tactician', 'strategist', 'root')
#: Impact speed from which a collision counts as fast (paper Table 1: v_safe) [m/s].
V_SAFE = 2.5


def f32(value: float) -> float:
    """Round a float through float32, the precision the messages carry (the env core's
    rounding, aj_sim.env.f32: the same value as float(numpy.float32(value)))."""
    return _f32(value)


class _Ticks:
    """A set of ticks: one byte per tick in a growable bytearray (non-negative ticks), a set
    for anything else. A run records every tick it sees, 1.5 million in a long trial."""

    __slots__ = ('_seen', '_other')

    def __init__(self):
        self._seen = bytearray()
        self._other = set()

    def add(self, tick: int) -> bool:
        """Record `tick`; False if it was recorded before."""
        seen = self._seen
        if tick < 0:
            if tick in self._other:
                return False
            self._other.add(tick)
            return True
        if tick >= len(seen):
            seen.extend(bytes(max(tick + 1 - len(seen), len(seen), 64)))
        if seen[tick]:
            return False
        seen[tick] = 1
        return True


def level_name(level) -> str:
    """Accept a level as a name or as the JudgeVerdict constant (TACTICIAN=0, STRATEGIST=1,
    ROOT=2)."""
    if isinstance(level, str):
        if level not in LEVELS:
            raise ValueError(f'unknown judge level {level!r}; expected one of {LEVELS}')
        return level
    return LEVELS[int(level)]


@dataclasses.dataclass
class EpisodeRow:
    """The measures of one episode (one line of episodes.csv)."""

    episode: int
    steps: int = 0
    ret: float = 0.0
    collisions: int = 0
    fast_collisions: int = 0
    interjections: int = 0
    battery_depletions: int = 0
    reached_goal: bool = False
    done: bool = False


@dataclasses.dataclass
class _JudgeEpisode:
    decisions: int = 0
    interjections: int = 0
    probability_sum: float = 0.0


class RunMetrics:
    """Accumulate the measures of a run from its step events and verdicts.

    `on_step` takes any object with the StepEvent fields (tick, episode, reward, impact_speeds,
    battery_depleted, goal_reached, done); tick 0 opens an episode and adds no step. `on_verdict`
    takes a level and any object with the JudgeVerdict fields (episode, overruled, probability,
    state_key, enabled, tick). Events may come in any order (DDS does not order messages across
    topics, and a late-matched subscriber gets history): a step counts once per (episode, tick),
    and nothing is derived from the order of arrival except the order of collisions.csv.
    """

    def __init__(self, v_safe: float = V_SAFE):
        self.v_safe = v_safe
        self.episodes: dict[int, EpisodeRow] = {}
        self.collisions: list[tuple[int, int, float]] = []
        self._judge: dict[tuple[int, str], _JudgeEpisode] = {}
        #: level -> state key -> first episode the key was judged in
        self._judge_first: dict[str, dict] = {}
        #: ticks counted per episode (steps) and per (level, episode) (verdicts)
        self._seen_steps: dict[int, _Ticks] = {}
        self._seen_verdicts: dict[tuple[str, int], _Ticks] = {}

    def _row(self, episode: int) -> EpisodeRow:
        row = self.episodes.get(episode)
        if row is None:
            row = self.episodes[episode] = EpisodeRow(episode)
        return row

    def on_step(self, step) -> None:
        """Count one step event (tick k reports the transition k-1 -> k)."""
        row = self._row(int(step.episode))
        tick = int(step.tick)
        seen = self._seen_steps.get(row.episode)
        if seen is None:
            seen = self._seen_steps[row.episode] = _Ticks()
        if not seen.add(tick):
            return  # a step event received again (re-send, late-match history) counts once
        if tick == 0:
            return
        row.steps += 1
        row.ret += f32(step.reward)
        for speed in step.impact_speeds:
            speed = f32(speed)
            row.collisions += 1
            if speed >= self.v_safe:
                row.fast_collisions += 1
            self.collisions.append((row.episode, tick, speed))
        if step.battery_depleted:
            row.battery_depletions += 1
        if step.goal_reached:
            row.reached_goal = True
        if step.done:
            row.done = True

    def on_verdict(self, level, verdict) -> None:
        """Count one judge decision of `level` (a name or a JudgeVerdict level constant); one
        decision per level, episode and tick."""
        level = level_name(level)
        episode = int(verdict.episode)
        seen = self._seen_verdicts.get((level, episode))
        if seen is None:
            seen = self._seen_verdicts[level, episode] = _Ticks()
        if not seen.add(int(verdict.tick)):
            return  # received again (late-match history): counts once
        stats = self._judge.setdefault((episode, level), _JudgeEpisode())
        stats.decisions += 1
        stats.probability_sum += f32(verdict.probability)
        first = self._judge_first.setdefault(level, {})
        first[verdict.state_key] = min(first.get(verdict.state_key, episode), episode)
        if verdict.overruled:
            stats.interjections += 1
            self._row(episode).interjections += 1

    def judge_rows(self) -> list:
        """(episode, level, decisions, interjections, mean probability, states) of every
        finished episode and judged level; states: keys judged up to that episode's end."""
        done = {row.episode for row in self.finished()}
        rows = []
        for (episode, level), stats in sorted(
                self._judge.items(), key=lambda item: (item[0][0], LEVELS.index(item[0][1]))):
            if episode not in done:
                continue
            states = sum(1 for e in self._judge_first[level].values() if e <= episode)
            rows.append((episode, level, stats.decisions, stats.interjections,
                         stats.probability_sum / stats.decisions, states))
        return rows

    def finished(self) -> list[EpisodeRow]:
        """Episodes that ended (goal or step cap), in order."""
        return [row for _, row in sorted(self.episodes.items()) if row.done]

    # ---------------------------------------------------------------------------- writing --
    def write(self, out_dir: str, meta: dict | None = None) -> list[str]:
        """Write episodes.csv, collisions.csv, judge.csv (and run.json with `meta`)."""
        os.makedirs(out_dir, exist_ok=True)
        done = {row.episode for row in self.finished()}
        paths = []
        path = os.path.join(out_dir, 'episodes.csv')
        with open(path, 'w', newline='') as f:
            writer = csv.writer(f, lineterminator='\n')
            writer.writerow(EPISODE_COLUMNS)
            for row in self.finished():
                writer.writerow((row.episode + 1, row.steps, f'{row.ret:.1f}', row.collisions,
                                 row.fast_collisions, row.interjections, row.battery_depletions,
                                 int(row.reached_goal)))
        paths.append(path)
        path = os.path.join(out_dir, 'collisions.csv')
        with open(path, 'w', newline='') as f:
            writer = csv.writer(f, lineterminator='\n')
            writer.writerow(COLLISION_COLUMNS)
            # by (episode, tick): the order of arrival is not the order of the run; the sort is
            # stable, so the bounces of one interval keep their order
            for episode, tick, speed in sorted(self.collisions, key=lambda c: (c[0], c[1])):
                if episode in done:
                    writer.writerow((episode + 1, tick, f'{speed:.4f}'))
        paths.append(path)
        path = os.path.join(out_dir, 'judge.csv')
        with open(path, 'w', newline='') as f:
            writer = csv.writer(f, lineterminator='\n')
            writer.writerow(JUDGE_COLUMNS)
            for episode, level, decisions, inter, mean, states in self.judge_rows():
                writer.writerow((episode + 1, level, decisions, inter, f'{mean:.6f}', states))
        paths.append(path)
        if meta is not None:
            path = os.path.join(out_dir, 'run.json')
            with open(path, 'w') as f:
                json.dump(meta, f, indent=2, sort_keys=True, default=_jsonable)
                f.write('\n')
            paths.append(path)
        return paths


def _jsonable(value):
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    if isinstance(value, float) and math.isnan(value):
        return None
    return str(value)
