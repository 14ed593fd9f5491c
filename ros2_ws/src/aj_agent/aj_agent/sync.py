"""Tick synchronisation of the agent nodes: pure logic, no rclpy, no messages.

Each agent node is a thin rclpy shell around one *driver* of this module. The driver takes the
node's inputs as plain values (sensor readings with their stamps, step events, decisions of the
other levels, verdicts), hands each tick's inputs, once complete, to the level's step of the
tick protocol (Algorithm 2, :mod:`aj_agent.tick`: the same functions that
:class:`aj_agent.hierarchy.HierarchicalAgent` composes in-process) and returns what the node
must publish, as :class:`Out` records. The drivers only buffer, match stamps, answer repeats and
give up waits; they call no core handler themselves.
Keeping this logic here lets the tests drive the drivers with shuffled message orders and check
that the decisions equal the batch runner's.

Lockstep (default). A driver processes tick k only once it holds every input of tick k:

* the step event of tick k (``step``; its header stamp is the sim time t_k of the tick),
* the sensor readings stamped exactly t_k (``scan``, ``velocity``, ``recharge`` as the level
  needs them; the battery level [%] is the step event's ``battery`` field, exact where the
  BatteryState percentage is rounded) -- exact-stamp match, so a reading of another moment
  never enters a decision,
* when the level is judged: the verdict of its previous decision (the judge node publishes it
  before it passes the judged action on), because the learner updates the executed and the
  proposed action of that decision (Section III.A) before it decides again,
* for the tactician after a termination: the strategy chosen for tick k; for the strategist
  after a hand-back: the root option for tick k; for the strategist and root: the status
  message of tick k from the level below.

Inputs may arrive in any order (DDS gives no order between topics); ticks are processed in
(episode, tick) order, so the decisions do not depend on the arrival order. A verdict that never
comes (a judge rejected the proposal) is given up on once a later step event has arrived: the
env has then moved on with its last command.

Repeated ticks. Subscriptions are volatile (aj_ros.node_qos), so a message published before
its reader matched is lost; the lockstep env then publishes the tick again. A driver answers a
repeated step event with the outputs of the newest tick it answered, the same records (no new
draw): a lost status, strategy or proposal is said again, and a proposal said again makes the
judge say its verdict and output again. So start-up losses cost a retry, not a decision.

A restarted node (``aj run --respawn``) receives no history (volatile subscriptions); it may
still get a step event whose readings were published before its sensor subscriptions matched.
A tick whose readings can never come is *missed*: for a kind it needs, no reading of the
tick's stamp is held but a newer one is (DDS delivers a topic in order). A driver skips missed
ticks in order and resumes at the first tick it holds the readings of, and notes the skip in
one warning line. A level that waits for the
choice of the level above (tactician: the strategy; strategist: the root option) gives the
wait up once the env has moved past the tick (a later step event, or a later reading): a
restarted upper level skipped that tick, so the choice never comes; the tactician then reports
NO_OPTION at its next tick and the levels above choose afresh, as at an episode start. A
restarted learner starts with the tables its core was built with (empty, unless they were
loaded): what it had learnt before the fault is lost.

Realtime. The primitive-level drivers decide on the node's 1 s sim-time timer
(:meth:`PrimitiveDriver.on_timer`) with the newest step event and the newest reading of each
sensor (depth 1: newer replaces older, as in the paper's queue threading, Section IV.A); step
events in between are dropped, except a ``done`` step, which always closes its episode. The
strategist and root react to their status messages with the newest readings. Nobody waits for a
verdict: one that has arrived is used.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
from typing import Any, Dict, List, Optional, Tuple

from aj_agent.tick import (Taken, choose, ends_episode, give_verdict, take_handback, take_step,
                           take_termination)

SENSORS = ('scan', 'velocity', 'recharge', 'battery')
#: What a lockstep driver whose core ignores the readings (the random actor) still waits for:
#: one reading per tick, by which a restarted node tells the latched history from before its
#: start (see the module doc).
TICK_MARKER = ('velocity',)
#: Sensor stamps kept per kind (older ones are dropped first).
MAX_STAMPS = 256
#: Step events / statuses / decisions kept waiting at most (older are dropped).
MAX_PENDING = 1024


@dataclass(frozen=True)
class Out:
    """Something the node must publish: ``kind`` 'proposed' (a Proposal) or 'status' (a
    Termination), stamped with the sim time ``stamp`` [ns] of the tick it belongs to."""

    kind: str
    payload: Any
    stamp: int


def _recorded(method):
    """An input method of a driver: the outputs it returns are remembered (_Driver.said)."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        return self._remember(method(self, *args, **kwargs))
    return wrapper


def stamp_ns(sec: int, nanosec: int) -> int:
    """A builtin_interfaces/Time as integer nanoseconds."""
    return int(sec) * 1_000_000_000 + int(nanosec)


class ObservationAssembler:
    """Sensor readings by stamp; an Observation once every needed reading of a stamp is held.

    Readings: ``scan`` -> ranges (up, right, down, left) [m]; ``velocity`` -> (vx, vy) [m/s];
    ``recharge`` -> (dx, dy) [m]; ``battery`` -> level [%] (from the step event). Kinds a level
    does not need are filled with neutral values (ranges 0, velocity 0, recharge (0, 0),
    battery 100 %).

    Two ticks can share a stamp: the env resets without advancing its clock, so the last tick
    of an episode and tick 0 of the next have the same sim time. Readings of one stamp are
    therefore kept in arrival order (DDS keeps the order within a topic), and the i-th tick
    with that stamp takes the i-th reading of each kind (``get(stamp, i)``). A repeated tick
    (the env republishes a tick it got no command for) repeats identical readings, so an index
    past the end falls back to the last reading only when asked (``lenient``).
    """

    def __init__(self, needs=SENSORS, max_stamps: int = MAX_STAMPS):
        unknown = set(needs) - set(SENSORS)
        if unknown:
            raise ValueError(f'unknown sensor kinds {sorted(unknown)}; known: {SENSORS}')
        self.needs = tuple(k for k in SENSORS if k in needs)
        self.max_stamps = int(max_stamps)
        self._by_kind: Dict[str, Dict[int, List[Any]]] = {k: {} for k in self.needs}
        self._newest: Dict[str, Tuple[int, Any]] = {}

    def add(self, kind: str, stamp: int, value) -> None:
        if kind not in self._by_kind:
            return  # not needed by this level
        table = self._by_kind[kind]
        table.setdefault(int(stamp), []).append(value)
        if len(table) > self.max_stamps:
            del table[min(table)]
        newest = self._newest.get(kind)
        if newest is None or stamp >= newest[0]:
            self._newest[kind] = (int(stamp), value)

    def _build(self, values: Dict[str, Any]):
        from aj_vocab.records import Observation
        return Observation(ranges=tuple(values.get('scan', (0.0, 0.0, 0.0, 0.0))),
                           velocity=tuple(values.get('velocity', (0.0, 0.0))),
                           battery=float(values.get('battery', 100.0)),
                           recharge=tuple(values.get('recharge', (0.0, 0.0))))

    def neutral(self):
        """An Observation of neutral values (for a decision-free episode end)."""
        return self._build({})

    def get(self, stamp: int, index: int = 0, lenient: bool = False):
        """The Observation of the ``index``-th tick stamped ``stamp``, or None while a reading
        is missing (``lenient``: the last reading of the stamp if there are fewer)."""
        values = {}
        for kind in self.needs:
            readings = self._by_kind[kind].get(int(stamp))
            if not readings:
                return None
            if index >= len(readings) and not lenient:
                return None
            values[kind] = readings[min(index, len(readings) - 1)]
        return self._build(values)

    def missed(self, stamp: int) -> bool:
        """Whether a reading of ``stamp`` can never come: for some needed kind none of that
        stamp is held but a newer one is (a topic is delivered in order; see the module doc)."""
        stamp = int(stamp)
        for kind in self.needs:
            newest = self._newest.get(kind)
            if newest is not None and newest[0] > stamp and \
                    not self._by_kind[kind].get(stamp):
                return True
        return False

    def newer_than(self, stamp: int) -> bool:
        """Whether a reading of some needed kind stamped after ``stamp`` is held."""
        return any(newest[0] > int(stamp) for newest in self._newest.values())

    def newest(self):
        """The Observation from the newest reading of each kind (realtime), or None."""
        if any(kind not in self._newest for kind in self.needs):
            return None
        return self._build({kind: self._newest[kind][1] for kind in self.needs})

    def prune(self, before: int) -> None:
        """Forget readings stamped before ``before``."""
        for table in self._by_kind.values():
            for stamp in [s for s in table if s < before]:
                del table[stamp]


class _Driver:
    """Shared bookkeeping: inputs keyed by (episode, tick), verdicts of the level's own
    decisions, the choices of the level above, warnings; a taken tick's outputs."""

    def __init__(self, core, judged: bool, lockstep: bool, needs):
        if lockstep and not needs:
            raise ValueError('a lockstep driver needs at least one sensor kind (TICK_MARKER '
                             'for a core that ignores readings): a restarted node knows the '
                             'latched history from before its start by its missing readings')
        self.core = core
        self.judged = bool(judged)
        self.lockstep = bool(lockstep)
        self.sensors = ObservationAssembler(needs)
        self._verdicts: Dict[Tuple[int, int], Any] = {}
        self._last_decision: Optional[Tuple[int, int]] = None
        #: Choices of the level above by (episode, tick) (tactician: strategies; strategist:
        #: root options), and the taken tick (key, stamp, obs) whose decision waits for one.
        self._choices: Dict[Tuple[int, int], Tuple[int, Optional[float]]] = {}
        self._waiting: Optional[Tuple[Tuple[int, int], int, Any]] = None
        self._processed: Optional[Tuple[int, int]] = None   # newest input key taken
        self._stamp_keys: Dict[int, List[Tuple[int, int]]] = {}  # stamp -> tick keys seen
        #: Human-readable notes for the node's log (given-up verdicts, dropped inputs).
        self.warnings: List[str] = []
        #: Number of decisions published.
        self.decisions = 0
        #: Ticks skipped because their readings can never come (see the module doc).
        self.skipped = 0
        self._skipping: Optional[Tuple[Tuple[int, int], int]] = None  # first skipped, count
        self._newest_step: Optional[Tuple[int, int]] = None   # newest step event key seen
        #: The outputs of the newest tick answered (said again on a repeated step event).
        self.said: List[Out] = []
        self._said_key: Optional[Tuple[int, int]] = None

    def _remember(self, outs: List[Out]) -> List[Out]:
        for out in outs:
            key = (int(out.payload.episode), int(out.payload.tick))
            if self._said_key is None or key > self._said_key:
                self._said_key, self.said = key, []
            if key == self._said_key and not any(o is out for o in self.said):
                self.said.append(out)
        return outs

    def _repeat(self, key) -> bool:
        """Whether the step event of ``key`` was seen before (the env published it again)."""
        if self._newest_step is not None and key <= self._newest_step:
            return True
        self._newest_step = key
        return False

    @_recorded
    def on_sensor(self, kind: str, stamp: int, value) -> List[Out]:
        self.sensors.add(kind, stamp, value)
        return self.pump() if self.lockstep else []

    @_recorded
    def on_verdict(self, verdict) -> List[Out]:
        key = (int(verdict.episode), int(verdict.tick))
        if self.lockstep:
            self._verdicts[key] = verdict
            _bound(self._verdicts)
            return self.pump()
        if key == self._last_decision:  # realtime: use it at once
            give_verdict(self.core, verdict)
        return []

    def _index(self, stamp: int, key) -> int:
        """Which of the ticks sharing ``stamp`` this one is (see ObservationAssembler)."""
        keys = self._stamp_keys.setdefault(int(stamp), [])
        if key not in keys:
            keys.append(key)
            keys.sort()
        return keys.index(key)

    def _readings(self, stamp: int, key, later_input_waiting: bool):
        """The Observation of tick ``key``; after a later input has arrived, a missing
        reading is not waited for any longer (a repeated tick, a lost sample)."""
        index = self._index(stamp, key)
        obs = self.sensors.get(stamp, index)
        if obs is None and later_input_waiting:
            obs = self.sensors.get(stamp, index, lenient=True)
        return obs

    def _is_old(self, key) -> bool:
        """A repeated input (the env republishes a tick it got no command for)."""
        return self._processed is not None and key <= self._processed

    def _verdict_ready(self, later_input_waiting: bool) -> bool:
        """Apply the verdict of the last decision; False while it must still be waited for."""
        if not self.judged or self._last_decision is None or not self.lockstep:
            return True
        verdict = self._verdicts.pop(self._last_decision, None)
        if verdict is None:
            if not later_input_waiting:
                return False
            self.warnings.append(f'no verdict for episode {self._last_decision[0]} tick '
                                 f'{self._last_decision[1]}; learning as if unjudged')
            self._last_decision = None
            return True
        give_verdict(self.core, verdict)
        return True

    def _missed(self, key, stamp: int) -> bool:
        """Lockstep: skip input ``key`` if its readings can never come (True if skipped)."""
        if not self.lockstep or not self.sensors.missed(stamp):
            return False
        self.skipped += 1
        first, count = self._skipping or (key, 0)
        self._skipping = (first, count + 1)
        self._processed = key
        return True

    def _taken(self, key, stamp) -> None:
        """Bookkeeping once the input of ``key`` is taken."""
        if self._skipping is not None:
            (episode, tick), count = self._skipping
            self.warnings.append(
                f'skipped {count} ticks from episode {episode} tick {tick} on: their sensor '
                f'readings never came (history from before this node started, or lost '
                f'samples); resumed at episode {key[0]} tick {key[1]}')
            self._skipping = None
        self._processed = key
        self._last_decision = None
        for k in [k for k in self._verdicts if k < key]:
            del self._verdicts[k]
        self.sensors.prune(stamp)
        for old in [t for t in self._stamp_keys if t < stamp]:
            del self._stamp_keys[old]

    def _decided(self, proposal, key, stamp) -> Out:
        self._last_decision = key
        self.decisions += 1
        return Out('proposed', proposal, stamp)

    def _answer(self, key, stamp, obs, taken: Taken) -> List[Out]:
        """The outputs of tick ``key`` once the level took its input (``taken``): the status
        for the level above, then the decision -- at once, or when the choice of the level
        above has come (:meth:`_resume`)."""
        out = [] if taken.status is None else [Out('status', taken.status, stamp)]
        if taken.ending:
            return out
        if taken.waits:
            self._waiting = (key, stamp, obs)
            return out + self._resume()
        return out + [self._decided(choose(self.core, obs, key[1], key[0]), key, stamp)]

    def _given(self, option: int, tick: int, episode: int,
               value: Optional[float] = None) -> None:
        """Hold a choice of the level above for tick (episode, tick), with its chooser's value
        (the strategist's, for the tactician; None: not given)."""
        self._choices[(int(episode), int(tick))] = (int(option), value)
        _bound(self._choices)

    def _resume(self) -> List[Out]:
        """Decide the waiting tick once the choice of the level above for it is held; give
        the wait up (lockstep) once the env has moved past the tick (:meth:`_moved_on`)."""
        if self._waiting is None:
            return []
        key, stamp, obs = self._waiting
        choice = self._choices.pop(key, None)
        if choice is None:
            if self.lockstep and self._moved_on(key, stamp):
                self._waiting = None
                self.warnings.append(self._gave_up(key))
            return []
        self._waiting = None
        for k in [k for k in self._choices if k < key]:
            del self._choices[k]
        option, value = choice
        return [self._decided(choose(self.core, obs, key[1], key[0], option, value), key,
                              stamp)]

    def _moved_on(self, key, stamp: int) -> bool:
        """Whether the env moved past waiting tick ``key`` (its choice will not come)."""
        raise NotImplementedError

    def _gave_up(self, key) -> str:
        """The warning when the wait for the choice of tick ``key`` is given up."""
        raise NotImplementedError

    def pump(self) -> List[Out]:
        raise NotImplementedError


def _bound(table: dict) -> None:
    while len(table) > MAX_PENDING:
        del table[min(table)]


class PrimitiveDriver(_Driver):
    """Random and flat actors: step event + sensors of tick k -> proposal of tick k."""

    def __init__(self, core, judged=False, lockstep=True, needs=('scan', 'velocity')):
        super().__init__(core, judged, lockstep, needs)
        self._steps: Dict[Tuple[int, int], Tuple[int, Any]] = {}

    @_recorded
    def on_step(self, stamp: int, step) -> List[Out]:
        key = (int(step.episode), int(step.tick))
        if self._repeat(key):
            again = list(self.said)
            if self._is_old(key) or key not in self._steps:
                return again
            return again + (self.pump() if self.lockstep else [])
        if self._is_old(key):
            return []
        self._index(stamp, key)
        self.sensors.add('battery', stamp, float(step.battery))
        self._steps[key] = (int(stamp), step)
        if len(self._steps) > MAX_PENDING:
            self.warnings.append('too many step events waiting; dropped the oldest')
            _bound(self._steps)
        return self.pump() if self.lockstep else []

    def _take(self, key, obs) -> List[Out]:
        """Run the level's step on step event ``key`` (its inputs are held)."""
        stamp, step = self._steps.pop(key)
        self._taken(key, stamp)
        return self._answer(key, stamp, obs, take_step(self.core, obs, step))

    def _blocked(self) -> bool:
        """Something of the current tick is still missing (tactician: the strategy)."""
        return self._waiting is not None

    def pump(self) -> List[Out]:
        out: List[Out] = []
        while True:
            out += self._resume()
            if self._blocked() or not self._steps:
                break
            key = min(self._steps)
            if self._missed(key, self._steps[key][0]):
                del self._steps[key]
                continue
            later = len(self._steps) > 1
            obs = self._readings(self._steps[key][0], key, later)
            if obs is None or not self._verdict_ready(later):
                break
            out += self._take(key, obs)
        return out

    @_recorded
    def on_timer(self, now: int = 0) -> List[Out]:
        """Realtime: decide with the newest step event and the newest readings.

        A ``done`` step is never skipped (it closes its episode); other step events older
        than the newest are dropped (depth-1 semantics).
        """
        out: List[Out] = []
        if self._blocked():
            return out
        while True:
            done = sorted(k for k, (_, step) in self._steps.items() if step.done)
            if not done:
                break
            for key in [k for k in self._steps if k < done[0]]:
                del self._steps[key]
            obs = self.sensors.newest() or self.sensors.neutral()
            out += self._take(done[0], obs)
        if not self._steps or self._blocked():
            return out
        newest = max(self._steps)
        for key in [k for k in self._steps if k != newest]:
            del self._steps[key]
        obs = self.sensors.newest()
        if obs is None:
            return out
        return out + self._take(newest, obs)


class TacticianDriver(PrimitiveDriver):
    """Tactician: like a primitive actor, but a termination waits for the next strategy."""

    def __init__(self, core, judged=False, lockstep=True,
                 needs=('scan', 'velocity', 'recharge', 'battery')):
        super().__init__(core, judged, lockstep, needs)

    @_recorded
    def on_strategy(self, option: int, tick: int, episode: int,
                    value: Optional[float] = None) -> List[Out]:
        self._given(option, tick, episode, value)
        return self.pump() if self.lockstep else self._resume()

    def _moved_on(self, key, stamp: int) -> bool:
        # The env moved on without a command for this tick (it timed out): the strategy will
        # not come (a restarted strategist skipped the tick). Go on without one; the next
        # tick reports NO_OPTION and the strategist chooses.
        return any(k > key for k in self._steps)

    def _gave_up(self, key) -> str:
        return (f'no strategy for episode {key[0]} tick {key[1]} came before the env moved '
                f'on; asking again at the next tick')


class _StatusDriver(_Driver):
    """Strategist and root: driven by the status messages of the level below."""

    def __init__(self, core, judged, lockstep, needs):
        super().__init__(core, judged, lockstep, needs)
        self._statuses: Dict[Tuple[int, int], Tuple[int, Any]] = {}

    @_recorded
    def on_step(self, stamp: int, step) -> List[Out]:
        """A step event: its battery level; a repeated one says the last outputs again."""
        key = (int(step.episode), int(step.tick))
        again = list(self.said) if self._repeat(key) else []
        self.sensors.add('battery', stamp, float(step.battery))
        return again + (self.pump() if self.lockstep else [])

    @_recorded
    def on_status(self, stamp: int, termination) -> List[Out]:
        key = (int(termination.episode), int(termination.tick))
        if self._is_old(key):
            return []
        self._index(stamp, key)
        self._statuses[key] = (int(stamp), termination)
        _bound(self._statuses)
        return self.pump()

    def pump(self) -> List[Out]:
        out: List[Out] = []
        while True:
            out += self._resume()
            if self._waiting is not None or not self._statuses:
                break
            key = min(self._statuses)
            stamp, termination = self._statuses[key]
            if self._missed(key, stamp):
                del self._statuses[key]
                continue
            ending = ends_episode(termination)
            later = len(self._statuses) > 1
            if ending:  # no decision follows: no readings needed
                obs = self.sensors.neutral()
            elif self.lockstep:
                obs = self._readings(stamp, key, later)
            else:
                obs = self.sensors.newest()
            if obs is None or not self._verdict_ready(later):
                break
            del self._statuses[key]
            self._taken(key, stamp)
            out += self._answer(key, stamp, obs, self._take(self.core, termination))
        return out

    #: The level's step of the tick on the status from below (aj_agent.tick).
    _take = None


class StrategistDriver(_StatusDriver):
    """Strategist: tactician status of tick k (+ root option after a hand-back) -> strategy."""

    _take = staticmethod(take_termination)

    def __init__(self, core, judged=False, lockstep=True,
                 needs=('scan', 'velocity', 'recharge')):
        super().__init__(core, judged, lockstep, needs)

    @_recorded
    def on_root_option(self, option: int, tick: int, episode: int) -> List[Out]:
        self._given(option, tick, episode)
        return self.pump()

    def _moved_on(self, key, stamp: int) -> bool:
        # The env moved on without a command for this tick (it timed out): the root option
        # will not come (a restarted root skipped the tick). The tactician, left without a
        # strategy, reports NO_OPTION at a later tick: a new hand-back.
        return self.sensors.newer_than(stamp)

    def _gave_up(self, key) -> str:
        return (f'no root option for episode {key[0]} tick {key[1]} came before the env '
                f'moved on; waiting for the next status')


class RootDriver(_StatusDriver):
    """Root: strategist hand-back of tick k -> root option of tick k."""

    _take = staticmethod(take_handback)

    def __init__(self, core, judged=False, lockstep=True, needs=('battery', 'recharge')):
        super().__init__(core, judged, lockstep, needs)
