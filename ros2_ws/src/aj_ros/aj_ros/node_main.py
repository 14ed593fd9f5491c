"""What every node executable shares: parameters that refuse a bad value in one line, and main().

A node declares each parameter with :func:`declare` (a read-only ParameterDescriptor with the
description, unit and range; rclpy itself rejects out-of-range values) and turns a failed
cross-field check (a config dataclass's ``validate()``, ``'name: reason'``) into a
:class:`ParameterError` with :func:`from_value_error`. :func:`start` (init + construct) prints a
refused start as exactly one line on stderr and exits with status 2, no traceback::

    error: <node>: parameter '<name>': <reason>

where ``<node>`` is the node's name (after remapping, e.g. ``judge_tactician``) and ``<reason>``
one of ``must be in [low, high], got <value>``, ``must be one of a, b, got '<value>'``,
``expected <type>, got <value>`` or the config's own rule. :func:`run` is the whole Jazzy entry
point: start, spin, a clean shutdown on Ctrl-C / SIGTERM.

Executors (:func:`make_executor`): a node spins rclpy's EventsExecutor unless it asks for the
single-threaded one (``run(..., executor='single')``: the judge, whose SetBool service crashes
this rclpy's EventsExecutor with "SystemError: null argument to internal routine"; rclpy 7.1.11
has the fix) or ``AJ_EXECUTOR=single`` is set, which puts every node back on the
single-threaded executor. The EventsExecutor takes messages in C++ and costs about half the CPU
time per message (docs/benchmarks.md). Either is spun with ``spin_once()`` in a loop: this
rclpy's ``EventsExecutor.spin()`` busy-loops without running callbacks.

Shutdown: :func:`run` handles SIGINT and SIGTERM itself (rclpy's own signal handler is off): the
signal only ends the spin loop, and the node is destroyed and the context shut down after it
(within SHUTDOWN_GRACE s, or the process exits with an error line).
rclpy's handler shuts the context down under a running executor instead, which now and then
made ``take_message`` raise a RuntimeError (a traceback and exit status 1 after a good run).

Node infrastructure (package aj_ros), shared by the nodes of aj_sim, aj_judge, aj_agent and
aj_bringup; the cores never import it (it imports rclpy).
"""

from __future__ import annotations

import os
import re
import signal
import sys
import threading
import time
from typing import Callable, Optional

import rclpy
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

#: How a parameter's type is named in an error (by the type of its default).
#: Environment variable: 'single' puts every node on rclpy's SingleThreadedExecutor.
EXECUTOR_ENV = 'AJ_EXECUTOR'
#: The executors a node can ask for.
EXECUTORS = ('events', 'single')
#: Signals that end :func:`run`'s spin loop (a clean shutdown).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: Longest a spin_once call blocks, i.e. the most a stop signal waits to be noticed [s].
SPIN_PERIOD = 0.1

KINDS = {float: 'a floating-point number (e.g. 1.0)', int: 'an integer', bool: 'true or false',
         str: 'a string', tuple: 'a list of numbers', list: 'a list of numbers'}


class ParameterError(ValueError):
    """A parameter value a node refuses: :func:`start` prints it in one line, exit status 2."""

    def __init__(self, name: str, reason: str, node: Optional[str] = None):
        self.name = str(name)
        self.reason = ' '.join(str(reason).split())
        #: Name of the node that refused it (set by :func:`refused`).
        self.node = node
        super().__init__(f"parameter '{self.name}': {self.reason}")

    def line(self, node: Optional[str] = None) -> str:
        """The one line a refused start prints (``node``: the name if the error has none)."""
        return f'error: {self.node or node or "node"}: {self}'


def from_value_error(exc: ValueError, default_name: str = '?') -> ParameterError:
    """A config's ``validate()`` error (``'name: reason'``, ``'SimConfig.name: reason'``) as a
    ParameterError of that name."""
    if isinstance(exc, ParameterError):
        return exc
    text = ' '.join(str(exc).split())
    name, sep, reason = text.partition(': ')
    if not sep or not re.fullmatch(r'[\w.\[\]]+', name):
        return ParameterError(default_name, text)
    return ParameterError(name.rsplit('.', 1)[-1] if '[' not in name else name, reason)


def descriptor(description: str, default, limits=None, read_only: bool = True,
               **extra) -> ParameterDescriptor:
    """A ParameterDescriptor: ``limits`` (low, high) for a number, allowed strings for a str."""
    d = ParameterDescriptor(description=description, read_only=read_only, **extra)
    if limits is None:
        return d
    if isinstance(default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(limits[0]),
                                                     to_value=float(limits[1]), step=0.0)]
    elif isinstance(default, int) and not isinstance(default, bool):
        d.integer_range = [IntegerRange(from_value=int(limits[0]), to_value=int(limits[1]),
                                        step=1)]
    elif isinstance(default, str) and not d.additional_constraints:
        d.additional_constraints = 'one of ' + ', '.join(limits)
    return d


def _limits_text(d: ParameterDescriptor) -> Optional[str]:
    for r in d.floating_point_range:
        return f'[{r.from_value:g}, {r.to_value:g}]'
    for r in d.integer_range:
        return f'[{r.from_value}, {r.to_value}]'
    return None


def _kind(default) -> str:
    """How the type of a parameter with this default is named in an error."""
    if isinstance(default, (list, tuple)) and default and all(isinstance(v, str)
                                                              for v in default):
        return 'a list of strings'
    return KINDS[type(default)]


def declare(node, name: str, default, description: str = '', limits=None, read_only=True,
            parameter_descriptor: Optional[ParameterDescriptor] = None, **extra):
    """Declare one parameter and return its value; ParameterError (one line) on a wrong type,
    a value out of range or a string not in ``limits``. Tuples are declared as lists and
    returned as tuples of floats."""
    d = parameter_descriptor or descriptor(description, default, limits, read_only, **extra)
    param_default = list(default) if isinstance(default, tuple) else default
    try:
        value = node.declare_parameter(name, param_default, d).value
    except InvalidParameterTypeException as exc:
        got = re.search(r"to '(.*)' of type '(\w+)'", str(exc))
        got = f", got '{got.group(1)}' ({got.group(2).lower()})" if got else ''
        raise ParameterError(name, f'expected {_kind(default)}{got}') from None
    except InvalidParameterValueException as exc:
        got = re.search(r'value: (.*?):', str(exc)) or re.search(r'value \((.*?)\)', str(exc))
        got = f', got {got.group(1)}' if got else ''
        limits_text = _limits_text(d)
        reason = f'must be in {limits_text}' if limits_text else 'invalid value'
        raise ParameterError(name, reason + got) from None
    except ParameterException as exc:
        raise ParameterError(name, str(exc)) from None
    if isinstance(default, str) and limits is not None and value not in limits:
        raise ParameterError(name, f'must be one of {", ".join(limits)}, got {value!r}')
    if isinstance(default, tuple):
        value = tuple(float(v) for v in value)
    return value


def refused(node, exc: ParameterError) -> ParameterError:
    """In a node's constructor: name the node in the error and destroy the node; re-raise it."""
    if exc.node is None:
        try:
            exc.node = node.get_name()
        except Exception:  # noqa: BLE001 - the name is a nicety; the error must get out
            pass
    node.destroy_node()
    return exc


def make_executor(kind: str = 'events', context=None):
    """An executor on ``context`` (None: the default one): the EventsExecutor for 'events'
    (unless $AJ_EXECUTOR is 'single' or this rclpy has none), a SingleThreadedExecutor for
    'single'."""
    if kind not in EXECUTORS:
        raise ValueError(f'executor: must be one of {", ".join(EXECUTORS)}, got {kind!r}')
    if kind == 'events' and os.environ.get(EXECUTOR_ENV, 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(context=context)
        except (ImportError, AttributeError, RuntimeError):
            pass
    return SingleThreadedExecutor(context=context)


def start(node_class: Callable, args=None, name: Optional[str] = None,
          signal_handlers: bool = True):
    """rclpy.init and build the node; on a ParameterError print its one line on stderr and
    exit with status 2 (``name``: the node's name if the error does not carry one).
    ``signal_handlers``: install rclpy's SIGINT/SIGTERM handlers (False: the caller has its
    own, as :func:`run`)."""
    options = SignalHandlerOptions.ALL if signal_handlers else SignalHandlerOptions.NO
    rclpy.init(args=args, signal_handler_options=options)
    try:
        return node_class()
    except ParameterError as exc:
        sys.stderr.write(exc.line(name) + '\n')
        sys.stderr.flush()
        rclpy.try_shutdown()
        sys.exit(2)


def _shutting_down(wait: float = 1.0) -> bool:
    """Whether the default context is (or, within ``wait`` s, gets) shut down: rcl_shutdown
    tears rmw down before it marks the context invalid, so a take can fail while rclpy.ok()
    is still true."""
    deadline = time.monotonic() + wait
    while rclpy.ok():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.01)
    return True


#: Longest a clean shutdown may take after a stop signal before the node exits anyway, with
#: an error line and status 1 [s]; SHUTDOWN_GRACE + 5 s later the kernel ends it (SIGALRM)
#: even if the interpreter is stuck in native code. A node that hangs in its shutdown would
#: otherwise outlive a runner killed with SIGKILL (procs: PDEATHSIG sends it SIGTERM).
SHUTDOWN_GRACE = 10.0


def _exit_if_stuck(name: Optional[str]) -> threading.Timer:
    """Arm the shutdown watchdog (SHUTDOWN_GRACE) for this process; cancel the returned timer
    and signal.alarm(0) when the shutdown is done."""
    def expire() -> None:
        sys.stderr.write(f'error: {name or "node"}: the clean shutdown did not finish '
                         f'{SHUTDOWN_GRACE:g} s after the stop signal; exiting\n')
        sys.stderr.flush()
        os._exit(1)
    timer = threading.Timer(SHUTDOWN_GRACE, expire)
    timer.daemon = True
    timer.start()
    signal.alarm(int(SHUTDOWN_GRACE) + 5)
    return timer


def run(node_class: Callable, args=None, name: Optional[str] = None,
        executor: str = 'events') -> None:
    """The Jazzy entry point: :func:`start`, spin (``executor``: 'events' or
    'single', see :func:`make_executor`) until SIGINT, SIGTERM or an external shutdown, then
    destroy the node and shut the context down; no traceback on any of those."""
    stop = threading.Event()
    watchdog = []

    def on_stop(*_) -> None:
        if not stop.is_set():
            watchdog.append(_exit_if_stuck(name))
        stop.set()

    previous = {sig: signal.signal(sig, on_stop) for sig in STOP_SIGNALS}
    node = start(node_class, args, name, signal_handlers=False)
    spinner = make_executor(executor)
    spinner.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            spinner.spin_once(timeout_sec=SPIN_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # The context was shut down under the executor (by something other than our signals,
        # e.g. rclpy.shutdown() elsewhere): a shutdown like the others, not a crash.
        if not _shutting_down():
            raise
    finally:
        spinner.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for timer in watchdog:
            timer.cancel()
            signal.alarm(0)
