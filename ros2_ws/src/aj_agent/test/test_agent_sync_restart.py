"""A restarted agent node (aj run --respawn) against its drivers (aj_agent.sync), no rclpy.

A node that starts while the run goes on is handed the transient-local history of its decision
topics (step events, statuses, strategies, verdicts) but none of the sensor readings of those
ticks (sensor topics are volatile). Its driver must skip those ticks and resume at the first
tick whose readings it gets, and a level waiting for the choice of a restarted level above must
give that tick up once the env has moved on.
"""

import numpy as np

from agent_fakes import Step
from aj_agent.configs import HierarchyConfig
from aj_agent.options import LEVEL_TACTICIAN, REASON_EPISODE_END, REASON_NONE, Termination
from aj_agent.strategist import Strategist
from aj_agent.sync import ObservationAssembler, StrategistDriver, TacticianDriver
from aj_agent.tactician import Tactician
from aj_vocab.directions import NO_OPTION

S = 1_000_000_000  # one tick of sim time [ns]
RANGES = (5.0, 5.0, 5.0, 5.0)


def readings(driver, stamp, kinds=('scan', 'velocity', 'recharge')):
    out = []
    for kind in kinds:
        value = RANGES if kind == 'scan' else (0.0, 0.0)
        out += driver.on_sensor(kind, stamp, value)
    return out


def tactician():
    return TacticianDriver(Tactician(HierarchyConfig().tactician, np.random.default_rng(0)))


def test_assembler_missed_only_when_a_newer_reading_is_held():
    a = ObservationAssembler(('scan', 'velocity'))
    assert not a.missed(5 * S)           # nothing held: the readings may still come
    a.add('scan', 7 * S, RANGES)
    assert a.missed(5 * S)               # scan is delivered in order: 5 s never comes
    assert not a.missed(7 * S)           # scan of 7 s held; velocity of 7 s may come
    assert not a.missed(8 * S)
    a.add('velocity', 7 * S, (0.0, 0.0))
    assert a.get(7 * S) is not None and not a.missed(7 * S)
    assert a.newer_than(6 * S) and not a.newer_than(7 * S)


def test_restarted_tactician_skips_history_and_resumes_at_the_live_tick():
    d = tactician()
    # history: step events of episode 0 (the last two share their stamp with episode 1,
    # tick 0) and of episode 1, and the strategies chosen then; no readings
    for tick in range(40):
        assert d.on_step(tick * S, Step(tick, 0, battery=90.0, done=tick == 39)) == []
    for tick in range(6):
        assert d.on_step((39 + tick) * S, Step(tick, 1, battery=90.0)) == []
    assert d.on_strategy(1, 0, 0) == [] and d.on_strategy(2, 0, 1) == []
    assert d.decisions == 0 and not d.warnings   # still waiting: readings may come
    # the env timed out on tick 5 (published before the node started) and publishes tick 6
    out = readings(d, 45 * S)
    assert out == [] and d.skipped == 46         # the history can never be completed
    assert not d.warnings                        # said once it resumes
    out = d.on_step(45 * S, Step(6, 1, battery=90.0))
    assert [(o.kind, o.payload.option, o.payload.tick) for o in out] == \
        [('status', NO_OPTION, 6)]                # a fresh tactician: the strategist chooses
    assert len(d.warnings) == 1 and d.warnings[0].startswith(
        'skipped 46 ticks from episode 0 tick 0 on') and \
        d.warnings[0].endswith('resumed at episode 1 tick 6')
    out = d.on_strategy(3, 6, 1)
    assert [(o.kind, o.payload.tick, o.payload.option) for o in out] == [('proposed', 6, 3)]
    # tick 6 published again: what was said for it is said again, nothing is decided anew
    again = d.on_step(45 * S, Step(6, 1, battery=90.0))
    assert [(o.kind, o.payload.tick) for o in again] == [('status', 6), ('proposed', 6)]
    assert d.decisions == 1


def test_tactician_gives_up_a_strategy_once_the_env_moved_on():
    d = tactician()
    readings(d, 0)
    out = d.on_step(0, Step(0, 0))
    assert [o.kind for o in out] == ['status']   # waits for the strategy of tick 0
    readings(d, S)
    d.warnings.clear()
    out = d.on_step(S, Step(1, 0, reward=-1.0))  # the env timed out: the strategist is gone
    assert [(o.kind, o.payload.tick, o.payload.option) for o in out] == \
        [('status', 1, NO_OPTION)]
    assert d.warnings == ['no strategy for episode 0 tick 0 came before the env moved on; '
                          'asking again at the next tick']
    out = d.on_strategy(0, 1, 0)
    assert [(o.kind, o.payload.tick) for o in out] == [('proposed', 1)]


def test_restarted_strategist_skips_history_statuses():
    d = StrategistDriver(Strategist(HierarchyConfig().strategist, np.random.default_rng(0)))
    # history of tactician/status: an episode start, a strategy end, the episode's end
    history = [Termination(LEVEL_TACTICIAN, NO_OPTION, 0, 0, '', True, REASON_NONE, 0, 0.0),
               Termination(LEVEL_TACTICIAN, 1, 9, 0, '', True, REASON_NONE, 9, -9.0),
               Termination(LEVEL_TACTICIAN, 2, 20, 0, '', True, REASON_EPISODE_END, 11, -11.0)]
    for term in history:
        assert d.on_status(term.tick * S, term) == []
    readings(d, 25 * S)
    assert d.skipped == 3 and d.decisions == 0
    live = Termination(LEVEL_TACTICIAN, NO_OPTION, 5, 1, '', True, REASON_NONE, 0, 0.0)
    out = d.on_status(25 * S, live)
    assert [(o.kind, o.payload.reason) for o in out] == [('status', REASON_NONE)]  # hand-back
    assert d.warnings[-1].endswith('resumed at episode 1 tick 5')
    out = d.on_root_option(0, 5, 1)
    assert [(o.kind, o.payload.tick) for o in out] == [('proposed', 5)]


def test_strategist_gives_up_a_root_option_once_the_env_moved_on():
    d = StrategistDriver(Strategist(HierarchyConfig().strategist, np.random.default_rng(0)))
    readings(d, 0)
    start = Termination(LEVEL_TACTICIAN, NO_OPTION, 0, 0, '', True, REASON_NONE, 0, 0.0)
    assert [o.kind for o in d.on_status(0, start)] == ['status']  # hand-back: waits for root
    readings(d, S // 10)   # the env integrates on: it timed out, the root is gone
    assert d.warnings == ['no root option for episode 0 tick 0 came before the env moved on; '
                          'waiting for the next status']
    readings(d, S)
    again = Termination(LEVEL_TACTICIAN, NO_OPTION, 1, 0, '', True, REASON_NONE, 0, 0.0)
    assert [o.kind for o in d.on_status(S, again)] == ['status']
    assert [(o.kind, o.payload.tick) for o in d.on_root_option(0, 1, 0)] == [('proposed', 1)]


def test_an_ending_status_of_a_missed_tick_is_skipped_too():
    d = StrategistDriver(Strategist(HierarchyConfig().strategist, np.random.default_rng(0)))
    readings(d, 30 * S)
    end = Termination(LEVEL_TACTICIAN, 2, 20, 0, '', True, REASON_EPISODE_END, 11, -11.0)
    assert d.on_status(20 * S, end) == [] and d.skipped == 1
