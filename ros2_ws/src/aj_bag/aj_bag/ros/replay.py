"""Replay a recorded bag on its topics, with its clock: `replay BAG [--rate R]`.

Every message goes out as the raw CDR bytes it was recorded as, on its topic, with the type it
was recorded with; latched topics (recorded from transient-local publishers) are republished
transient local, best-effort ones best effort, the rest reliable (aj_bag.ros.qos.publisher_for).

Clock: before each message (recorded /clock messages included) whose record time is later than
the last /clock sent, replay publishes /clock = that record time, so `use_sim_time` consumers
follow the recorded sim time; the recorded /clock messages are not sent a second time (the record
time of each was its value). `clock=False` (`--no-clock`): no /clock at all.
Pacing: `rate` x recorded sim time; `rate` 0 (or inf) sends as fast as possible. With `loop` the
bag starts over (the clock jumps back to the bag's start).

Damaged bags: before anything is published the whole bag is read once (every chunk's checksum
and records, `aj_bag.bag.verify_bag`); a bag that fails is refused with one error line
naming the file and the damage, and nothing is sent. A half-replayed run would reach its
consumers as if it were the whole run, ending wherever the damage happens to be; a researcher
who wants the intact part says so with `aj bag reindex BAG` (it keeps every complete chunk)
and replays that. The check costs one extra read of the bag (no decoding).

Before the first message replay waits up to `wait` s (wall) until every topic has a subscriber
(discovery between fresh processes can take seconds); after the last it keeps its publishers
alive until every reliable message is acknowledged by every subscriber (at most
`ack_timeout` s; a datagram lost on a busy machine is repaired only at the writer's next
heartbeat), then `linger` s more.
"""

from __future__ import annotations

import argparse
import importlib
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from aj_bag.ros import qos as aj_qos
from aj_bag.bag import BagError, bag_info, read_bag, verify_bag
from aj_ros import node_qos

CLOCK_TOPIC = '/clock'
DEFAULT_NAMESPACE = '/aj'


@dataclass
class ReplayStats:
    """What a replay sent."""

    counts: dict[str, int] = field(default_factory=dict)  # output topic -> messages
    clock: int = 0          # /clock messages sent
    skipped: list[str] = field(default_factory=list)  # topics whose type is not importable
    passes: int = 0         # complete passes over the bag
    start_ns: int = 0       # first record time [ns]
    end_ns: int = 0         # last record time [ns]


def _message_class(msgtype: str):
    pkg, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def _remap(topic: str, recorded_ns: str, namespace: str | None) -> str:
    """Move a topic from the recorded namespace into `namespace` (None: unchanged)."""
    if not namespace or topic == CLOCK_TOPIC:
        return topic
    recorded_ns = recorded_ns.rstrip('/')
    namespace = '/' + namespace.strip('/') if namespace.strip('/') else ''
    if recorded_ns and (topic == recorded_ns or topic.startswith(recorded_ns + '/')):
        return (namespace + topic[len(recorded_ns):]) or '/'
    return topic


def _validate(rate: float, wait: float, linger: float) -> None:
    if math.isnan(rate) or rate < 0.0:
        raise ValueError(f'rate: must be >= 0 (0: as fast as possible), got {rate}')
    if not wait >= 0.0 or not linger >= 0.0:
        raise ValueError(f'wait and linger: must be >= 0 s, got {wait}, {linger}')


def replay(bag, rate: float = 1.0, namespace: str | None = None, loop: bool = False, *,
           context: Context | None = None, wait: float = 2.0, linger: float = 0.5,
           ack_timeout: float = 10.0, clock: bool = True,
           stop: threading.Event | None = None) -> ReplayStats:
    """Republish `bag` (see the module docstring); rclpy must be initialised in `context`.

    Returns what was sent; raises BagError for a bag that cannot be read, ValueError for bad
    arguments. `stop` (an Event) ends the replay early.
    """
    _validate(rate, wait, linger)
    if not ack_timeout >= 0.0:
        raise ValueError(f'ack_timeout: must be >= 0 s, got {ack_timeout}')
    info = bag_info(bag)
    verify_bag(bag)   # a damaged bag is refused before anything is published
    stop = stop or threading.Event()
    recorded_ns = info.custom_data.get('namespace', DEFAULT_NAMESPACE)
    node = rclpy.create_node('replay', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    log = node.get_logger()
    stats = ReplayStats(start_ns=info.start_ns, end_ns=info.end_ns)
    try:
        pubs = {}
        for topic in info.topics.values():
            if topic.name == CLOCK_TOPIC:  # replaced by the clock made from record times
                continue
            try:
                cls = _message_class(topic.msgtype)
            except (ImportError, AttributeError, ValueError):
                stats.skipped.append(topic.name)
                log.warn(f'{topic.name}: type {topic.msgtype} is not installed; not replayed')
                continue
            out = _remap(topic.name, recorded_ns, namespace)
            depth = max(10, min(topic.count, aj_qos.RECORD_DEPTH))
            pubs[topic.name] = (node_qos.publisher(
                node, cls, out, aj_qos.publisher_for(topic.qos, depth)), out)
            stats.counts[out] = 0
        clock_pub = None
        if clock:
            from rosgraph_msgs.msg import Clock
            clock_pub = node_qos.publisher(
                node, Clock, CLOCK_TOPIC, QoSProfile(depth=100,
                                               reliability=ReliabilityPolicy.RELIABLE))
        waiting = [p for p, _ in pubs.values()] + ([clock_pub] if clock_pub else [])
        deadline = time.monotonic() + wait
        while (not stop.is_set() and time.monotonic() < deadline
               and any(p.get_subscription_count() == 0 for p in waiting)):
            executor.spin_once(timeout_sec=0.05)
        log.info(f'replaying {info.path} ({info.message_count} messages, '
                 f'{(info.end_ns - info.start_ns) / 1e9:.1f} s) at rate '
                 f'{rate if 0 < rate < math.inf else "max"}')
        while not stop.is_set():
            _one_pass(bag, pubs, clock_pub, rate, executor, stop, stats)
            if stop.is_set():
                break
            stats.passes += 1
            if not loop:
                break
        # every reliable message acknowledged by every subscriber (a datagram lost on a busy
        # machine is only repaired at the writer's next heartbeat), then a short grace
        deadline = time.monotonic() + ack_timeout
        pending = list(waiting)
        while pending and not stop.is_set() and time.monotonic() < deadline:
            pending = [p for p in pending if not p.wait_for_all_acked(Duration(seconds=0))]
            if pending:
                executor.spin_once(timeout_sec=0.02)
        if pending and not stop.is_set():
            log.warn(f'{len(pending)} topics not acknowledged by every subscriber within '
                     f'{ack_timeout} s')
        end = time.monotonic() + linger
        while not stop.is_set() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        log.info(f'replayed {sum(stats.counts.values())} messages and {stats.clock} clock '
                 f'messages on {len(stats.counts)} topics')
        return stats
    finally:
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown(timeout_sec=0.0)


def _one_pass(bag, pubs, clock_pub, rate, executor, stop, stats) -> None:
    """Send the bag once, paced at `rate` x record time."""
    paced = 0.0 < rate < math.inf
    wall0 = time.monotonic()
    t0 = None
    last_clock = None
    if clock_pub is not None:
        from rosgraph_msgs.msg import Clock
    # the recorded /clock messages are read too: their record times (= their values) are
    # clock values even when no other message was recorded at that time
    for topic, _, stamp, data in read_bag(bag, topics=list(pubs) + [CLOCK_TOPIC],
                                          decode=False):
        if stop.is_set():
            return
        if t0 is None:
            t0 = stamp
        if paced:
            target = wall0 + (stamp - t0) / 1e9 / rate
            while not stop.is_set() and (left := target - time.monotonic()) > 0.0:
                executor.spin_once(timeout_sec=min(left, 0.05))
        if clock_pub is not None and (last_clock is None or stamp > last_clock):
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(stamp, 1_000_000_000)
            clock_pub.publish(msg)
            stats.clock += 1
            last_clock = stamp
        if topic == CLOCK_TOPIC:
            continue
        pub, out = pubs[topic]
        pub.publish(bytes(data))
        stats.counts[out] += 1


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2 (docs/running.md, "Command line")."""

    def error(self, message):
        sys.stderr.write(f'error: {self.prog}: {message}\n')
        raise SystemExit(2)


def build_parser(prog: str = 'replay') -> argparse.ArgumentParser:
    """Arguments of `replay` (and `aj replay`)."""
    parser = _Parser(prog=prog, description='Republish a recorded bag with its /clock.')
    parser.add_argument('bag', help='bag directory (rosbag2, MCAP storage)')
    parser.add_argument('--rate', type=float, default=1.0,
                        help='x recorded sim time; 0: as fast as possible (default 1)')
    parser.add_argument('--namespace', default=None,
                        help='republish the recorded namespace (e.g. /aj) under this one')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--wait', type=float, default=2.0,
                        help='wait up to S seconds for subscribers first (default 2)')
    parser.add_argument('--linger', type=float, default=0.5,
                        help='keep publishers S seconds after the last acknowledgement '
                        '(default 0.5)')
    parser.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    return parser


def run_replay(bag, rate: float = 1.0, namespace: str | None = None, loop: bool = False, *,
               wait: float = 2.0, linger: float = 0.5, clock: bool = True,
               ros_args: list[str] | None = None, prog: str = 'replay') -> int:
    """Replay in a context of its own, stopping on SIGINT/SIGTERM; return an exit code.

    0: done (or interrupted); 2: a user's mistake (missing or damaged bag, bad value), printed
    as one line `error: ...`.
    """
    try:
        _validate(rate, wait, linger)
        if not Path(bag).exists():
            raise BagError(f'{bag}: no such bag directory')
    except (BagError, ValueError) as err:
        sys.stderr.write(f'error: {prog}: {err}\n')
        return 2
    context = Context()
    rclpy.init(args=ros_args, context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: stop.set())
    try:
        replay(bag, rate, namespace, loop, context=context, wait=wait, linger=linger,
               clock=clock, stop=stop)
    except (BagError, ValueError) as err:
        sys.stderr.write(f'error: {prog}: {err}\n')
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        rclpy.try_shutdown(context=context)
    return 0


def main(args=None) -> int:
    """Entry point of `ros2 run aj_bag replay BAG [--rate R] [--ros-args ...]`."""
    argv = sys.argv if args is None else args
    ros_args = list(argv)
    opts = build_parser().parse_args(remove_ros_args(argv)[1:])
    return run_replay(opts.bag, opts.rate, opts.namespace, opts.loop, wait=opts.wait,
                      linger=opts.linger, clock=not opts.no_clock, ros_args=ros_args)


if __name__ == '__main__':
    sys.exit(main())
