"""Per-episode measures of a run, from step events and judge verdicts (no rclpy).

One accumulator serves every way a run is made: the in-process runner feeds it the env core's
`StepInfo` records and the judges' verdicts; the graph runner and `aj report BAG` feed it the
decoded `aj_msgs/StepEvent` and `aj_msgs/JudgeVerdict` messages. Both carry the same fields, and
floats are rounded through float32 (the message field type) before they are summed or printed, so
a graph run and an in-process run of the same seed write byte-identical files.

Files written (docs/ARCHITECTURE.md, "Run folders") through :mod:`run_folder`, which defines
them: `episodes.csv`, `collisions.csv`, `judge.csv`, `strategies.csv`, `track.csv`,
`judge_map.csv`, `run.json`; this module makes their rows. Positions come as poses keyed by
their stamp (`on_pose`: the env's `odom`, or `UavEnv.position` in-process, given before the
tick's step event), strategy ends as the tactician's terminations (`on_status`:
`tactician/status`, or the hierarchy's `last_termination` in-process), the strategy each
command served as the primitive-level commands (`on_command`: `cmd`, or the controller's
`last_proposal` in-process).
"""

import dataclasses
import math
import os
from array import array

from aj_analysis.run_folder import (COLLISIONS_CSV, EPISODES_CSV, JUDGE_CSV, JUDGE_MAP_CELL,
                                   JUDGE_MAP_CSV, NO_STRATEGY, OUTCOMES, STRATEGIES,
                                   STRATEGIES_CSV, TRACK_CSV, UNKNOWN, WALLS, write_meta,
                                   write_table)
from aj_sim.config import SimConfig
from aj_vocab.directions import LEVELS
from aj_vocab.float32 import f32 as _f32

#: OptionChoice.reason -> outcome (REASON_SUBGOAL, REASON_STEP_CAP, REASON_EPISODE_END).
_REASONS = {1: 'subgoal', 2: 'step_cap', 3: 'episode_end'}
#: Poses older than this before the newest step event are dropped unused [ns of sim time].
POSE_WINDOW_NS = 100 * 10**9
#: Impact speed from which a collision counts as fast (paper Table 1: v_safe) [m/s]: the
#: env's default.
V_SAFE = SimConfig.v_safe
#: The episodes the judge map shows (counted from 1), when the run has them, and its last.
JUDGE_MAP_EPISODES = (1, 10, 50, 150)
#: _Decisions.option of a tick whose command has not been heard (aj_msgs NO_OPTION is 255).
_UNHEARD = 254
_NO_OPTION = 255


def f32(value: float) -> float:
    """Round a float through float32, the precision the messages carry (the env core's
    rounding, aj_vocab.float32.f32: the same value as float(numpy.float32(value)))."""
    return _f32(value)


class _Ticks:
    """A set of ticks: one byte per tick in a growable bytearray (non-negative ticks), a set
    for anything else. A run records every tick it sees, 1.5 million in a long trial."""

    __slots__ = ('_seen', '_other')

    def __init__(self):
        self._seen = bytearray()
        self._other = set()

    def __contains__(self, tick: int) -> bool:
        if tick < 0:
            return tick in self._other
        return tick < len(self._seen) and bool(self._seen[tick])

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


class _Decisions:
    """What decided each interval of one episode, by the tick that decided it: the speed |v|
    at that tick (its step event; NaN until heard), the strategy its command served (option;
    _UNHEARD until heard) and whether a judge overruled a proposal of it."""

    __slots__ = ('speed', 'option', 'overruled')

    def __init__(self):
        self.speed = array('d')
        self.option = bytearray()
        self.overruled = bytearray()

    @staticmethod
    def _grow(values, tick: int, fill) -> None:
        if tick >= len(values):
            values.extend(fill * (tick + 1 - len(values)))

    def set_speed(self, tick: int, speed: float) -> None:
        self._grow(self.speed, tick, array('d', [math.nan]))
        self.speed[tick] = speed

    def set_option(self, tick: int, option: int) -> None:
        self._grow(self.option, tick, bytes([_UNHEARD]))
        if self.option[tick] == _UNHEARD:  # the first command heard for the tick stands
            self.option[tick] = min(max(option, 0), _NO_OPTION)

    def set_overruled(self, tick: int) -> None:
        self._grow(self.overruled, tick, b'\0')
        self.overruled[tick] = 1

    def of(self, tick: int) -> tuple:
        """(strategy name, speed, overruled 0/1) of the interval decided at `tick`."""
        speed = self.speed[tick] if 0 <= tick < len(self.speed) else math.nan
        option = self.option[tick] if 0 <= tick < len(self.option) else _UNHEARD
        strategy = (STRATEGIES[option] if option < len(STRATEGIES) else
                    NO_STRATEGY if option == _NO_OPTION else UNKNOWN)
        overruled = int(0 <= tick < len(self.overruled) and self.overruled[tick])
        return strategy, speed, overruled


def stamp_ns(event):
    """The sim-time stamp of a step event in integer ns: a message's header stamp, a
    StepInfo's `sim_time` (the same instant); None for an event that has neither."""
    header = getattr(event, 'header', None)
    if header is not None:
        return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)
    sim_time = getattr(event, 'sim_time', None)
    return None if sim_time is None else round(sim_time * 1e9)


#: Level names by the aj_msgs level constants (OptionChoice / JudgeVerdict: ROOT 0,
#: STRATEGIST 1, TACTICIAN 2), mirrored as the cores do not import message types.
LEVEL_BY_CODE = ('root', 'strategist', 'tactician')


def level_name(level) -> str:
    """Accept a level as a name or as the aj_msgs level constant (LEVEL_BY_CODE)."""
    if isinstance(level, str):
        if level not in LEVELS:
            raise ValueError(f'unknown judge level {level!r}; expected one of {LEVELS}')
        return level
    if not 0 <= int(level) < len(LEVEL_BY_CODE):
        raise ValueError(f'unknown judge level {level!r}; expected 0 (root), 1 (strategist) '
                         f'or 2 (tactician)')
    return LEVEL_BY_CODE[int(level)]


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
        #: (episode, tick, speed, normal speed, wall number or -1) of every bounce
        self.collisions: list[tuple] = []
        #: episode -> what decided each of its intervals (collisions.csv's anatomy columns)
        self._decisions: dict[int, _Decisions] = {}
        #: episode -> [(tick, level, probability, overruled)] of the episodes the judge map
        #: may show
        self._map_verdicts: dict[int, list] = {}
        self._judge: dict[tuple[int, str], _JudgeEpisode] = {}
        #: level -> state key -> first episode the key was judged in
        self._judge_first: dict[str, dict] = {}
        #: ticks counted per episode (steps) and per (level, episode) (verdicts)
        self._seen_steps: dict[int, _Ticks] = {}
        self._seen_verdicts: dict[tuple[str, int], _Ticks] = {}
        #: stamp -> distinct positions at that stamp, in arrival order (an episode's last tick
        #: and the next episode's tick 0 share a stamp)
        self._poses: dict[int, list] = {}
        #: (stamp, index) -> (episode, tick) of step events whose pose has not come yet
        self._pose_wanted: dict[tuple[int, int], tuple[int, int]] = {}
        self._newest_stamp = 0
        #: episode -> tick -> (x, y), kept for the episodes the track may show
        self._track: dict[int, dict[int, tuple]] = {}
        self._track_dropped: set = set()
        #: (episode, strategy, outcome) -> [count, ticks]; terminations waiting for their step
        self._strategies: dict[tuple[int, int, str], list] = {}
        self._status_waiting: dict[tuple[int, int], tuple[int, int, int]] = {}
        self._seen_status: dict[int, _Ticks] = {}
        self._bounce_ticks: set = set()
        #: The map as run.json's 'world_map', when the source carries it (a bag's markers).
        self.world_map: dict | None = None

    def _row(self, episode: int) -> EpisodeRow:
        row = self.episodes.get(episode)
        if row is None:
            row = self.episodes[episode] = EpisodeRow(episode)
        return row

    def _decided(self, episode: int) -> _Decisions:
        decisions = self._decisions.get(episode)
        if decisions is None:
            decisions = self._decisions[episode] = _Decisions()
        return decisions

    def on_command(self, command) -> None:
        """The primitive command of a tick: any object with the PrimitiveCommand fields
        (tick, episode, option) of `cmd`, or the actor's proposal (aj_judge Proposal); its
        option names the strategy the interval it starts serves (NO_OPTION: none)."""
        self._decided(int(command.episode)).set_option(int(command.tick), int(command.option))

    def on_step(self, step) -> None:
        """Count one step event (tick k reports the transition k-1 -> k)."""
        row = self._row(int(step.episode))
        tick = int(step.tick)
        seen = self._seen_steps.get(row.episode)
        if seen is None:
            seen = self._seen_steps[row.episode] = _Ticks()
        if not seen.add(tick):
            return  # a step event received again (re-send, late-match history) counts once
        stamp = stamp_ns(step)
        if stamp is not None:
            self._place(row.episode, tick, stamp, bool(step.done))
        vx, vy = getattr(step, 'velocity_x', math.nan), getattr(step, 'velocity_y', math.nan)
        self._decided(row.episode).set_speed(tick, math.hypot(f32(vx), f32(vy)))
        if tick == 0:
            return
        row.steps += 1
        row.ret += f32(step.reward)
        speeds = step.impact_speeds
        normals = getattr(step, 'impact_normal_speeds', ())
        walls = getattr(step, 'impact_walls', ())
        if len(normals) != len(speeds) or len(walls) != len(speeds):  # not carried (old bag)
            normals, walls = [math.nan] * len(speeds), [-1] * len(speeds)
        for speed, normal, wall in zip(speeds, normals, walls):
            speed = f32(speed)
            row.collisions += 1
            if speed >= self.v_safe:
                row.fast_collisions += 1
            self.collisions.append((row.episode, tick, speed, f32(normal), int(wall)))
            self._bounce_ticks.add((row.episode, tick))
        if step.battery_depleted:
            row.battery_depletions += 1
        if step.goal_reached:
            row.reached_goal = True
        if step.done:
            row.done = True
            self._keep_tracks()
        waiting = self._status_waiting.pop((row.episode, tick), None) \
            if self._status_waiting else None
        if waiting is not None:
            self._count_strategy(row.episode, tick, *waiting)

    # ----------------------------------------------------------------------- the track --
    def on_pose(self, stamp: int, x: float, y: float) -> None:
        """The UAV's position at sim time `stamp` [ns] (odom, or the env core's position);
        paired with the step event of the same stamp, in whichever order they come."""
        stamp, pose = int(stamp), (float(x), float(y))
        poses = self._poses.setdefault(stamp, [])
        if pose in poses:
            return  # the same reading again (a re-sent tick)
        poses.append(pose)
        wanted = self._pose_wanted.pop((stamp, len(poses) - 1), None)
        if wanted is not None:
            self._set_pose(*wanted, pose)

    def _place(self, episode: int, tick: int, stamp: int, done: bool) -> None:
        # tick 0 of episode e > 0 shares its stamp with the last tick of episode e - 1, whose
        # pose came first: it takes the second pose of the stamp, every other tick the first
        index = 1 if tick == 0 and episode > 0 else 0
        poses = self._poses.get(stamp)
        if poses is not None and len(poses) > index:
            self._set_pose(episode, tick, poses[index])
            if not done:  # a done tick's stamp is wanted again by the next tick 0
                del self._poses[stamp]
        else:
            self._pose_wanted[stamp, index] = (episode, tick)
        if stamp > self._newest_stamp:
            self._newest_stamp = stamp
            if len(self._poses) > 1000:  # readings no step event will take (realtime)
                old = self._newest_stamp - POSE_WINDOW_NS
                for key in [k for k in self._poses if k < old]:
                    del self._poses[key]
                for key in [k for k in self._pose_wanted if k[0] < old]:
                    del self._pose_wanted[key]

    def _set_pose(self, episode: int, tick: int, pose: tuple) -> None:
        if episode not in self._track_dropped:  # the track's and the judge map's episodes
            self._track.setdefault(episode, {})[tick] = pose

    def track_episodes(self) -> list[int]:
        """The episodes the track shows (indices from 0): the first, the best (highest
        return; the earlier on ties) and the last of the finished episodes."""
        done = self.finished()
        if not done:
            return []
        best = max(done, key=lambda row: (row.ret, -row.episode))
        return sorted({done[0].episode, best.episode, done[-1].episode})

    def judge_map_episodes(self) -> list[int]:
        """The episodes the judge map shows (indices from 0): those of JUDGE_MAP_EPISODES
        that finished, and the last finished episode."""
        done = self.finished()
        if not done:
            return []
        chosen = {e - 1 for e in JUDGE_MAP_EPISODES}
        return sorted({row.episode for row in done if row.episode in chosen} | {done[-1].episode})

    def _keep_tracks(self) -> None:
        """Drop the positions (and judge-map verdicts) of finished episodes that neither the
        track nor the judge map can show any more."""
        keep = set(self.track_episodes()) | set(self.judge_map_episodes())
        for episode in [e for e, row in self.episodes.items() if row.done and e not in keep]:
            self._track.pop(episode, None)
            self._map_verdicts.pop(episode, None)
            self._track_dropped.add(episode)

    def track_rows(self) -> list[tuple]:
        """(episode, tick, x, y) of the track's episodes, by episode and tick."""
        return [(episode, tick, *pose) for episode in self.track_episodes()
                for tick, pose in sorted(self._track.get(episode, {}).items())]

    # ------------------------------------------------------------------ strategy outcomes --
    def on_status(self, status) -> None:
        """Count the end of a strategy: any object with the OptionChoice fields (option,
        tick, episode, terminated, reason, duration) of `tactician/status`; "none active"
        (NO_OPTION at an episode start) is not a strategy. Counted once per episode and tick;
        a subgoal reached in an interval with a bounce is 'subgoal_bounce'."""
        option, reason = int(status.option), int(status.reason)
        if not status.terminated or option >= len(STRATEGIES) or reason not in _REASONS:
            return
        episode, tick = int(status.episode), int(status.tick)
        seen = self._seen_status.get(episode)
        if seen is None:
            seen = self._seen_status[episode] = _Ticks()
        if not seen.add(tick):
            return
        steps = self._seen_steps.get(episode)
        if steps is not None and tick in steps:  # its step event has been counted
            self._count_strategy(episode, tick, option, reason, int(status.duration))
        else:  # wait for the step event (it says whether the interval had a bounce)
            self._status_waiting[episode, tick] = (option, reason, int(status.duration))

    def _count_strategy(self, episode, tick, option, reason, duration) -> None:
        outcome = _REASONS[reason]
        if outcome == 'subgoal' and (episode, tick) in self._bounce_ticks:
            outcome = 'subgoal_bounce'
        counts = self._strategies.setdefault((episode, option, outcome), [0, 0])
        counts[0] += 1
        counts[1] += duration

    def strategy_rows(self) -> list[tuple]:
        """(episode, strategy name, outcome, count, ticks) of every finished episode, by
        episode, strategy and outcome (the orders of STRATEGIES and OUTCOMES)."""
        done = {row.episode for row in self.finished()}
        return [(episode, STRATEGIES[option], outcome, count, ticks)
                for (episode, option, outcome), (count, ticks) in sorted(
                    self._strategies.items(),
                    key=lambda item: (item[0][0], item[0][1], OUTCOMES.index(item[0][2])))
                if episode in done]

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
            self._decided(episode).set_overruled(int(verdict.tick))
        if episode not in self._track_dropped:
            self._map_verdicts.setdefault(episode, []).append(
                (int(verdict.tick), LEVELS.index(level), f32(verdict.probability),
                 bool(verdict.overruled)))

    def judged_every_step(self, level: str, rows: list | None = None) -> bool:
        """Whether every finished episode (or each of `rows`) has a `level` verdict for each of
        its steps (true of a primitive-level judge, which judges every command; the graph
        runner waits for it)."""
        return all(self._judge.get((row.episode, level), _JudgeEpisode()).decisions >= row.steps
                   for row in (self.finished() if rows is None else rows))

    def commanded_every_step(self, rows: list | None = None) -> bool:
        """Whether every finished episode (or each of `rows`) has the command of each of its
        steps (ticks 0 to steps - 1; the graph runner waits for them in lockstep)."""
        for row in (self.finished() if rows is None else rows):
            decided = self._decisions.get(row.episode)
            options = decided.option[:row.steps] if decided is not None else b''
            if len(options) < row.steps or _UNHEARD in options:
                return False
        return True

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

    def collision_rows(self) -> list[tuple]:
        """(episode, tick, speed, normal speed, wall, strategy, decision speed, overruled) of
        every bounce of the finished episodes, by episode and tick (the bounces of one
        interval in their order); the last four from the tick that decided the interval."""
        done = {row.episode for row in self.finished()}
        # the order of arrival is not the order of the run; the sort is stable
        rows = []
        for episode, tick, speed, normal, wall in sorted(self.collisions,
                                                         key=lambda c: (c[0], c[1])):
            if episode not in done:
                continue
            decided = self._decisions.get(episode)
            at = decided.of(tick - 1) if decided is not None else (UNKNOWN, math.nan, 0)
            rows.append((episode, tick, speed, normal,
                         WALLS[wall] if 0 <= wall < len(WALLS) else UNKNOWN, *at))
        return rows

    def judge_map_rows(self) -> list[tuple]:
        """(episode, level, cell x, cell y, decisions, interjections, mean probability) of
        each episode of judge_map_episodes, judged level and visited cell (JUDGE_MAP_CELL
        squares, lower left corner): the judge's decisions made at a position in the cell
        (the pose of the decision's tick), by episode, level, x and y."""
        rows = []
        for episode in self.judge_map_episodes():
            poses = self._track.get(episode, {})
            cells = {}
            for tick, level, probability, overruled in sorted(
                    self._map_verdicts.get(episode, ()), key=lambda v: (v[1], v[0])):
                pose = poses.get(tick)
                if pose is None:
                    continue
                key = (level, math.floor(pose[0] / JUDGE_MAP_CELL) * JUDGE_MAP_CELL,
                       math.floor(pose[1] / JUDGE_MAP_CELL) * JUDGE_MAP_CELL)
                cell = cells.setdefault(key, [0, 0, 0.0])
                cell[0] += 1
                cell[1] += int(overruled)
                cell[2] += probability
            rows += [(episode, LEVELS[level], x, y, n, overrules, total / n)
                     for (level, x, y), (n, overrules, total) in sorted(cells.items())]
        return rows

    def finished(self) -> list[EpisodeRow]:
        """Episodes that ended (goal or step cap), in order."""
        return [row for _, row in sorted(self.episodes.items()) if row.done]

    # ---------------------------------------------------------------------------- writing --
    def write(self, out_dir: str, meta: dict | None = None) -> list[str]:
        """Write episodes.csv, collisions.csv, judge.csv, strategies.csv, track.csv,
        judge_map.csv (and run.json with `meta`) through :mod:`run_folder`; episodes count
        from 1 there."""
        os.makedirs(out_dir, exist_ok=True)
        tables = {
            EPISODES_CSV: ((row.episode + 1, row.steps, row.ret, row.collisions,
                            row.fast_collisions, row.interjections, row.battery_depletions,
                            row.reached_goal) for row in self.finished()),
            COLLISIONS_CSV: ((row[0] + 1, *row[1:]) for row in self.collision_rows()),
            JUDGE_CSV: ((row[0] + 1, *row[1:]) for row in self.judge_rows()),
            STRATEGIES_CSV: ((row[0] + 1, *row[1:]) for row in self.strategy_rows()),
            TRACK_CSV: ((row[0] + 1, *row[1:]) for row in self.track_rows()),
            JUDGE_MAP_CSV: ((row[0] + 1, *row[1:]) for row in self.judge_map_rows()),
        }
        paths = [write_table(out_dir, file, rows) for file, rows in tables.items()]
        if meta is not None:
            paths.append(write_meta(out_dir, meta))
        return paths
