"""The runner node of `aj run` (`/aj/aj_runner`): it counts the run's step events, verdicts,
commands, strategy ends and poses with the same `RunMetrics` as the in-process runner, prints
each episode's line once it heard all of the episode (the line is its row) and measures each
process's CPU time per tick. The supervisor (aj_bringup.graph) starts the nodes, watches them
and spins this node between its checks.
"""

import os
import sys
import time

import rclpy
from rclpy.context import Context

from aj_analysis.metrics import RunMetrics
from aj_bringup.presets import RunSpec
from aj_bringup.procs import NodeGroup, cpu_seconds
from aj_msgs.msg import JudgeVerdict, OptionChoice, PrimitiveCommand, StepEvent
from aj_ros.node_main import make_executor
from aj_ros.node_qos import DECISION, subscription
from nav_msgs.msg import Odometry


class Runner:
    """The runner node, `aj_runner` in `namespace`: counts the run and prints progress; the CPU
    time of `group`'s processes (procs.NodeGroup) per tick."""

    def __init__(self, spec: RunSpec, group: NodeGroup, namespace: str, out=None):
        out = sys.stdout if out is None else out
        self.spec, self.group, self.out = spec, group, out
        self.metrics = RunMetrics(v_safe=spec.sim.v_safe)
        self.context = Context()
        rclpy.init(context=self.context, args=['--ros-args', '-r', f'__ns:={namespace}'])
        self.node = rclpy.create_node('aj_runner', context=self.context)
        self.executor = make_executor('events', self.context)
        self.executor.add_node(self.node)
        # Every subscription transient local as our publishers offer it (R, TL, 1000; like the
        # recorder and a latching viewer), so each message is counted once however late its
        # subscription matched. The verdicts, the track (odom, paired with the step events by
        # stamp), the commands (the strategy of each interval) and the strategy ends first;
        # `step` only once each of those has matched its publisher (or after MATCH_TIMEOUT s,
        # warned): the env starts when its step publisher
        # has matched this runner among its readers, so no publisher can say anything (and die,
        # a killed judge) before this runner hears it. An outside reader of `step` may count
        # among the env's readers in the runner's place; the step history then brings what the
        # runner missed.
        self._step = None
        self._first = []   # the subscriptions that must match before `step` is subscribed
        for level in spec.judged_levels:
            self._first.append(self._subscribe(
                JudgeVerdict, f'{level}/verdict',
                lambda msg, lv=level: self.metrics.on_verdict(lv, msg), DECISION))
        self._first.append(self._subscribe(Odometry, 'odom', self._on_odom, DECISION))
        self._first.append(self._subscribe(PrimitiveCommand, 'cmd', self.metrics.on_command,
                                           DECISION))
        if spec.agent == 'hrl':
            self._first.append(self._subscribe(OptionChoice, 'tactician/status',
                                               self.metrics.on_status, DECISION))
        self._first_since = None
        self.started = time.monotonic()
        self._finished_at = None   # wall time at which the last episode was counted
        self._unprinted = []       # (episode, wall time of its end, ticks/s then), in order
        self.ticks = 0
        self.first_step_at = None  # wall time of the first / newest step event [s]
        self.last_step_at = None
        # CPU time of every process at the first step event and at the newest episode end:
        # (ticks, wall s, {name: (pid, cpu s)}); the runner itself is named 'runner'.
        self._cpu_first = None
        self._cpu_last = None

    def _subscribe(self, kind, topic: str, callback, profile):
        """A subscription with the incompatible-QoS event logged (aj_ros.node_qos)."""
        return subscription(self.node, kind, topic, callback, profile)

    def ticks_per_second(self) -> float:
        """Steady-state rate: step events per wall second from the first to the newest
        (start-up and shut-down excluded)."""
        if self.ticks < 2:
            return 0.0
        return (self.ticks - 1) / max(self.last_step_at - self.first_step_at, 1e-9)

    def _cpu_snapshot(self) -> tuple:
        cpu = {node.spec.name: (node.pid, node.cpu_seconds()) for node in self.group.nodes}
        cpu['runner'] = (os.getpid(), cpu_seconds(os.getpid()))
        return self.ticks, time.monotonic(), cpu

    def cpu_per_tick(self) -> dict:
        """CPU time per tick of each process in the steady state [ms] (from the first step
        event to the newest episode end; a node restarted in between is left out)."""
        if self._cpu_first is None or self._cpu_last is None:
            return {}
        ticks = self._cpu_last[0] - self._cpu_first[0]
        if ticks < 1:
            return {}
        first, last = self._cpu_first[2], self._cpu_last[2]
        return {name: round((last[name][1] - first[name][1]) / ticks * 1e3, 3)
                for name in first
                if name in last and first[name][0] == last[name][0]
                and None not in (first[name][1], last[name][1])}

    def _on_odom(self, msg) -> None:
        stamp = msg.header.stamp
        position = msg.pose.pose.position
        self.metrics.on_pose(stamp.sec * 10**9 + stamp.nanosec, position.x, position.y)

    def _on_step(self, msg) -> None:
        self.ticks += 1
        self.last_step_at = time.monotonic()
        if self.first_step_at is None:
            self.first_step_at = self.last_step_at
            self._cpu_first = self._cpu_snapshot()
        self.metrics.on_step(msg)
        if msg.done:
            self._cpu_last = self._cpu_snapshot()
            # printed by spin() once the runner heard all of the episode
            self._unprinted.append((msg.episode, self.last_step_at, self.ticks_per_second()))

    def _complete(self, rows: list) -> bool:
        """Whether the runner heard everything of the episodes `rows` it waits for: (for a
        tactician judge) a verdict for every step and (in lockstep) the command of every step."""
        complete = all(self.metrics.judged_every_step(level, rows)
                       for level in self.spec.judged_levels if level == 'tactician')
        if complete and self.spec.mode == 'lockstep':
            complete = self.metrics.commanded_every_step(rows)
        return complete

    def _print_progress(self, force: bool = False) -> None:
        """Print the line of each ended episode, in order, once the runner heard all of it (so
        the line is the episode's row in episodes.csv), DRAIN s after its end or (`force`) now;
        a line printed before that says so."""
        while self._unprinted:
            episode, ended_at, rate = self._unprinted[0]
            row = self.metrics.episodes[episode]
            complete = self._complete([row])
            if not (complete or force or time.monotonic() - ended_at >= self.DRAIN):
                return
            self._unprinted.pop(0)
            self.out.write(f'episode {row.episode + 1}/{self.spec.episodes}: steps {row.steps}, '
                           f'return {row.ret:.1f}, collisions {row.collisions} '
                           f'(fast {row.fast_collisions}), interjections {row.interjections}, '
                           f'battery depletions {row.battery_depletions}'
                           f'{"" if row.reached_goal else ", step cap"} | {rate:,.0f} ticks/s'
                           f'{"" if complete else " (not every verdict or command heard yet)"}\n')
            self.out.flush()

    def flush_progress(self) -> None:
        """Print the line of every ended episode not printed yet (a run that ends early)."""
        self._print_progress(force=True)

    #: After an episode's end, how long the runner waits at most for its verdicts, statuses and
    #: poses still in flight [wall s] (their subscriptions may match after the env started).
    DRAIN = 10.0

    def done(self) -> bool:
        """Every episode finished and heard in full (see _complete), or DRAIN s have passed
        since the last episode (warned); the line of every episode is printed then."""
        if len(self.metrics.finished()) < self.spec.episodes:
            return False
        if self._finished_at is None:
            self._finished_at = time.monotonic()
        if self._complete(self.metrics.finished()):
            self.flush_progress()
            return True
        if time.monotonic() - self._finished_at < self.DRAIN:
            return False
        self.out.write(f'warning: the runner has not heard every verdict, command, status or pose '
                       f'{self.DRAIN:g} s after the last episode; writing what it has\n')
        self.flush_progress()
        return True

    #: Longest the runner waits for its verdict, odom, cmd and status subscriptions to match
    #: before it subscribes `step` anyway (and the env may start) [wall s].
    MATCH_TIMEOUT = 30.0

    def _subscribe_step(self) -> None:
        """Subscribe `step` once the other subscriptions matched (or MATCH_TIMEOUT passed)."""
        now = time.monotonic()
        if self._first_since is None:
            self._first_since = now
        waiting = [sub.topic_name for sub in self._first if sub.get_publisher_count() < 1]
        if waiting and now - self._first_since < self.MATCH_TIMEOUT:
            return
        if waiting:
            self.out.write(f'warning: the runner has no publisher of {", ".join(waiting)} after '
                           f'{self.MATCH_TIMEOUT:g} s; counting the run without waiting longer\n')
            self.out.flush()
        self._step = self._subscribe(StepEvent, 'step', self._on_step, DECISION)

    def spin(self, seconds: float) -> None:
        if self._step is None:
            self._subscribe_step()
        self.executor.spin_once(timeout_sec=seconds)
        self._print_progress()

    def received(self) -> str:
        """What the runner counted: distinct step events (tick 0 and every step of each
        episode), and the last episode and tick."""
        if not self.metrics.episodes:
            return '0 step events'
        rows = self.metrics.episodes
        last = max(rows)
        events = sum(row.steps + 1 for row in rows.values())
        return f'{events} step events (last: episode {last}, tick {rows[last].steps})'

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
