"""Recorder node: every topic of the run to a rosbag2 directory with MCAP storage.

Topics are discovered while the run goes (every `discovery_period` s of wall time): all topics
under `namespace` (default: the node's namespace, or /aj when it runs in /), plus /clock and
/tf, plus /rosout when `rosout` is true; `topics` restricts the set (relative names resolve against
`namespace`); in each sweep the volatile topics are subscribed before the transient local ones,
which replay what they published before the match. Subscriptions take raw CDR bytes and match
the publishers' QoS (aj_bag.ros.qos: reliable / transient local only where every publisher
offers it; a publisher that joins later with weaker QoS makes the recorder resubscribe).

Record time (the MCAP log time) follows `time_source`:
- `sim` (default): the newest /clock value received (the env node is the clock), i.e. the sim
  time at which the recorder got the message, as rosbag2 does with use_sim_time. Before the first
  /clock: the message's header stamp if its type has a std_msgs/Header, else 0.
- `wall`: system time.

Flush policy (aj_bag.bag.BagWriter): the open chunk is written and the file flushed after
`flush_messages` messages or `flush_period` s (wall) with a message pending, whichever comes
first; a SIGKILL loses at most that (`aj bag reindex` recovers the rest). SIGINT and SIGTERM close
the bag properly (summary, footer, metadata.yaml) and log the messages written per topic.
A bad parameter value prints one line `error: recorder: parameter '<name>': <reason>` (the form
of every node, aj_ros.node_main) and exits with code 2; a bag that cannot be created prints
`error: recorder: <reason>`, also exit 2. An unknown parameter name only gets a warning:
parameter files may hand every node a wildcard section.
"""

from __future__ import annotations

import importlib
import signal
import sys
import threading
import time
from datetime import datetime, timezone
from functools import partial
from pathlib import Path

import rclpy
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.signals import SignalHandlerOptions

from aj_bag.ros import qos as aj_qos
from aj_bag.bag import MAX_CHUNK_SIZE, BagError, BagWriter, leading_stamp_ns
from aj_ros import node_main, node_qos
from aj_ros.node_main import ParameterError, refused

CLOCK_TOPIC = '/clock'
#: The env's pose transforms (global, as viewers expect them); recorded like /clock.
TF_TOPIC = '/tf'
ROSOUT_TOPIC = '/rosout'
EXCLUDED = ('/parameter_events',)
TIME_SOURCES = ('sim', 'wall')


def _float(description, low, high):
    return ParameterDescriptor(
        description=description, read_only=True,
        floating_point_range=[FloatingPointRange(from_value=low, to_value=high, step=0.0)])


def _int(description, low, high):
    return ParameterDescriptor(
        description=description, read_only=True,
        integer_range=[IntegerRange(from_value=low, to_value=high, step=1)])


def _plain(description, kind=ParameterType.PARAMETER_STRING):
    return ParameterDescriptor(description=description, read_only=True, type=kind)


PARAMETERS = {
    'output': ('', _plain('bag directory to create; empty: bags/<UTC time>_<preset>')),
    'preset': ('run', _plain('preset name, for the default output name and the bag metadata')),
    'namespace': ('', _plain("namespace to record; empty: the node's own (or /aj when that is "
                            "/); '/': every topic")),
    'topics': ([''],
               _plain("only these topics (relative names resolve against namespace); ['']: all",
                     ParameterType.PARAMETER_STRING_ARRAY)),
    'rosout': (False, _plain('also record /rosout', ParameterType.PARAMETER_BOOL)),
    'time_source': ('sim', _plain("record time: 'sim' (newest /clock) or 'wall'"),
                    TIME_SOURCES),
    'discovery_period': (0.5, _float('topic discovery poll period (wall) [s]', 0.05, 10.0)),
    'flush_messages': (500, _int('write the open chunk after this many messages [-]', 1,
                                 1_000_000)),
    'flush_period': (0.5, _float('write the open chunk after this long (wall) [s]', 0.01,
                                 60.0)),
    'chunk_size': (MAX_CHUNK_SIZE, _int('write the open chunk at this size [bytes]', 1024,
                                        MAX_CHUNK_SIZE)),
    'queue_depth': (aj_qos.RECORD_DEPTH, _int('subscription queue depth [-]', 1, 100_000)),
}


def _message_class(msgtype: str):
    """Import the rclpy message class for 'pkg/msg/Type' (rosidl_runtime_py's get_message)."""
    pkg, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


class Recorder(Node):
    """Subscribes every topic of the run (raw) and writes it to a BagWriter."""

    def __init__(self, **kwargs) -> None:
        super().__init__('recorder', **kwargs)
        try:
            p = {name: node_main.declare(self, name, spec[0], parameter_descriptor=spec[1],
                                         limits=spec[2] if len(spec) > 2 else None)
                 for name, spec in PARAMETERS.items()}
            namespace = p['namespace'] or (self.get_namespace()
                                           if self.get_namespace() != '/' else '/aj')
            if not namespace.startswith('/'):
                raise ParameterError('namespace', 'must be absolute (start with /), got '
                                     f'{namespace!r}')
        except ParameterError as exc:
            raise refused(self, exc) from None
        # An unknown name is most likely a typo; only a warning, because a parameter file's
        # wildcard section (/**) legitimately hands every node parameters it does not use.
        known = set(PARAMETERS) | {'use_sim_time', 'start_type_description_service'}
        for name in sorted(set(getattr(self, '_parameter_overrides', {})) - known):
            self.get_logger().warn(f'unknown parameter {name!r} ignored (known: '
                                   f'{", ".join(sorted(PARAMETERS))})')
        self._namespace = namespace.rstrip('/') or '/'
        topics = [t for t in (p['topics'] or []) if t]
        self._topics = {self._resolve(t) for t in topics} if topics else None
        self._rosout = p['rosout']
        self._sim = p['time_source'] == 'sim'
        self._depth = p['queue_depth']
        preset = p['preset']
        output = p['output'] or str(Path('bags') / (
            datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%SZ') + f'_{preset}'))
        self._bag = BagWriter(
            output, flush_messages=p['flush_messages'], flush_period=p['flush_period'],
            chunk_size=p['chunk_size'],
            custom_data={'preset': preset, 'namespace': self._namespace,
                         'time_source': p['time_source'], 'recorder': 'aj_bag recorder'})
        self._subs: dict[str, tuple[object, object]] = {}
        self._skipped: set[str] = set()
        self._clock_ns = None
        self._header: dict[str, bool] = {}
        self._warned_clock = False
        self._no_clock_after = time.monotonic() + 5.0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p['discovery_period'], self._discover, clock=steady)
        self.create_timer(max(0.01, p['flush_period'] / 4.0), self._bag.poll, clock=steady)
        self.get_logger().info(
            f'recording {self._namespace} (+{CLOCK_TOPIC}'
            f'{" +" + ROSOUT_TOPIC if self._rosout else ""}) to {self._bag.path} '
            f'(time: {p["time_source"]}; flush every {p["flush_messages"]} messages or '
            f'{p["flush_period"]} s)')
        self._discover()

    @property
    def bag_path(self) -> Path:
        """The bag directory being written."""
        return self._bag.path

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far per topic."""
        return dict(self._bag.counts)

    def _resolve(self, topic: str) -> str:
        if topic.startswith('/'):
            return topic
        return (self._namespace.rstrip('/') + '/' + topic.lstrip('~/')) or '/'

    def _selected(self, name: str) -> bool:
        """Whether the topic's messages go into the bag."""
        if self._topics is not None:
            return name in self._topics
        if name in (CLOCK_TOPIC, TF_TOPIC):
            return True
        if name == ROSOUT_TOPIC:
            return self._rosout
        if name in EXCLUDED:
            return False
        return self._namespace == '/' or name.startswith(self._namespace + '/')

    def _discover(self) -> None:
        """Subscribe every new wanted topic that has a publisher; fix QoS mismatches."""
        self._check_clock()
        me = (self.get_name(), self.get_namespace())
        found = []
        for name, _ in self.get_topic_names_and_types():
            wanted = self._selected(name) or (self._sim and name == CLOCK_TOPIC)
            if not wanted or name in self._skipped:
                continue
            infos = [i for i in self.get_publishers_info_by_topic(name)
                     if (i.node_name, i.node_namespace) != me]
            if infos:
                found.append((name, infos))
        # Volatile topics first: what they publish before we match is lost, while a topic we
        # record transient local replays its history. The env starts once its (transient
        # local) `step` has matched its readers, and by then it knows our volatile
        # subscriptions and waits for them to match too (aj_sim.ros.env_node).
        found.sort(key=lambda item: aj_qos.subscription_for(
            [i.qos_profile for i in item[1]]).durability == DurabilityPolicy.TRANSIENT_LOCAL)
        for name, infos in found:
            offered = [i.qos_profile for i in infos]
            if name in self._subs:
                _, requested = self._subs[name]
                if all(aj_qos.matches(requested, o) for o in offered):
                    continue
                self.get_logger().warn(f'{name}: a publisher offers weaker QoS, resubscribing')
                self.destroy_subscription(self._subs.pop(name)[0])
            self._subscribe(name, infos)

    def _subscribe(self, name: str, infos) -> None:
        types = sorted({i.topic_type for i in infos})
        msgtype = types[0]
        if len(types) > 1:
            self.get_logger().warn(f'{name}: publishers of several types {types}; '
                                   f'recording {msgtype} only')
        try:
            msg_class = _message_class(msgtype)
            if self._selected(name):
                self._bag.add_topic(name, msgtype,
                                    [aj_qos.to_bag_qos(i.qos_profile) for i in infos])
                self._header[name] = self._bag.library.has_header(msgtype)
        except (ImportError, AttributeError, ValueError) as err:
            self._skipped.add(name)
            self.get_logger().error(f'{name}: cannot record {msgtype}: {err}')
            return
        requested = aj_qos.subscription_for([i.qos_profile for i in infos], self._depth)
        sub = node_qos.subscription(self, msg_class, name, partial(self._on_message, name),
                                    requested, raw=True)
        self._subs[name] = (sub, requested)
        self.get_logger().info(
            f'subscribed {name} [{msgtype}] ({requested.reliability.name.lower()}, '
            f'{requested.durability.name.lower()}, depth {requested.depth})')

    def _check_clock(self) -> None:
        """Warn once when messages come but /clock does not (sim time then stays at 0)."""
        waiting = self._sim and self._clock_ns is None and not self._warned_clock
        if (waiting and sum(self._bag.counts.values())
                and time.monotonic() > self._no_clock_after):
            self._warned_clock = True
            self.get_logger().warn('no /clock received yet: record times are header stamps '
                                   'or 0 (time_source:=wall records system time)')

    def _stamp(self, name: str, data: bytes) -> int:
        if not self._sim:
            return time.time_ns()
        if self._clock_ns is not None:
            return self._clock_ns
        if self._header.get(name):
            return leading_stamp_ns(data) or 0
        return 0

    def _on_message(self, name: str, data: bytes) -> None:
        if name == CLOCK_TOPIC and self._sim:
            stamp = leading_stamp_ns(data)
            if stamp is not None:
                self._clock_ns = stamp
        if name in self._bag.counts and self._bag.is_open:
            self._bag.write(name, self._stamp(name, data), data)

    def close(self) -> dict[str, int]:
        """Close the bag (summary, footer, metadata.yaml) and log the counts per topic."""
        if not self._bag.is_open:
            return dict(self._bag.counts)
        counts = self._bag.close()
        total = sum(counts.values())
        self.get_logger().info(f'closed {self._bag.path}: {total} messages on '
                               f'{len(counts)} topics')
        for topic in sorted(counts):
            self.get_logger().info(f'  {topic}: {counts[topic]} [{self._bag.types[topic]}]')
        return counts


def _error_line(err: BaseException) -> str:
    return ' '.join(str(err).split()) or type(err).__name__


def main(args=None) -> int:
    """Entry point of `ros2 run aj_bag recorder` (the Jazzy form of aj_ros.node_main)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, lambda *_: stop.set())
    try:
        node = Recorder()
    except ParameterError as err:  # one line of the form every node uses (aj_ros.node_main)
        sys.stderr.write(err.line('recorder') + '\n')
        rclpy.try_shutdown()
        return 2
    except BagError as err:
        sys.stderr.write(f'error: recorder: {_error_line(err)}\n')
        rclpy.try_shutdown()
        return 2
    executor = node_main.make_executor('events')  # a dozen messages per tick
    executor.add_node(node)
    try:
        while rclpy.ok() and not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.close()
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
