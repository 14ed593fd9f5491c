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
point (STYLE.md): start, spin, a clean shutdown on Ctrl-C / SIGTERM.

This module lives in aj_sim because every node package depends on aj_sim (aj_judge must not
depend on aj_agent); the cores never import it (it imports rclpy).
"""

from __future__ import annotations

import re
import sys
from typing import Callable, Optional

import rclpy
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.executors import ExternalShutdownException
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

#: How a parameter's type is named in an error (by the type of its default).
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
        raise ParameterError(name, f'expected {KINDS[type(default)]}{got}') from None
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


def start(node_class: Callable, args=None, name: Optional[str] = None):
    """rclpy.init and build the node; on a ParameterError print its one line on stderr and
    exit with status 2 (``name``: the node's name if the error does not carry one)."""
    rclpy.init(args=args)
    try:
        return node_class()
    except ParameterError as exc:
        sys.stderr.write(exc.line(name) + '\n')
        sys.stderr.flush()
        rclpy.try_shutdown()
        sys.exit(2)


def run(node_class: Callable, args=None, spin: Optional[Callable] = None,
        name: Optional[str] = None) -> None:
    """The Jazzy entry point (STYLE.md): :func:`start`, spin (``rclpy.spin`` unless given),
    a clean shutdown on Ctrl-C or an external shutdown."""
    node = start(node_class, args, name)
    try:
        (spin or rclpy.spin)(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # A signal shut the context down while the executor was taking a message (this rclpy
        # then fails inside take_message): a shutdown like the others, not a crash.
        if rclpy.ok():
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
