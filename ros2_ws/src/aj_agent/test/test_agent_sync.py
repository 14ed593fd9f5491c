"""The node drivers (aj_agent.sync) against the batch protocol (aj_agent.hierarchy).

A small in-process message bus plays the node graph: the env core publishes the sensors of
every tick (and readings between ticks) and the step event, judges follow the judge node's rule
(decide a proposal of tick k once the step events up to k are in), and every (topic,
subscriber) pair is a FIFO whose deliveries are interleaved at random -- DDS keeps the order
within a topic, not between topics. Whatever the interleaving, the commands must be the batch
runner's, step for step.
"""

import collections

import numpy as np
import pytest

from agent_fakes import Obs, Step
from aj_agent.configs import FlatConfig, HierarchyConfig
from aj_agent.flat_agent import FlatAgent
from aj_agent.hierarchy import FlatController, HierarchicalAgent, RandomController
from aj_agent.options import REASON_EPISODE_END
from aj_agent.random_agent import RandomAgent
from aj_agent.root import Root
from aj_agent.strategist import Strategist
from aj_agent.sync import (TICK_MARKER, ObservationAssembler, PrimitiveDriver, RootDriver,
                           StrategistDriver, TacticianDriver)
from aj_agent.tactician import Tactician
from aj_judge.judge import JudgeConfig
from aj_judge.level import LevelJudge
from aj_sim.config import SimConfig
from aj_sim.env import UavEnv
from aj_sim.world import World
from aj_vocab.seeding import component_rng

WORLD = World.from_dict({
    'name': 'two_rooms', 'size': [8.0, 6.0], 'walls': [[3.9, 0.0, 4.1, 3.5]],
    'start': [1.5, 1.5], 'goal': [6.0, 0.5, 7.5, 2.0],
    'recharge': {'position': [4.0, 5.0], 'radius': 0.8}})


def make_env(battery, max_steps=120):
    return UavEnv(WORLD, SimConfig(max_steps=max_steps, battery=battery, drain_rate=4.0,
                                   recharge_rate=20.0))


def judges_for(seed, levels):
    return {level: LevelJudge.for_level(level, JudgeConfig(), seed) for level in levels}


def batch_commands(controller, env, episodes):
    """(episode, tick, command) of every decision, as the batch runner drives them."""
    out = []
    for _ in range(episodes):
        obs, info = env.reset(seed=0)
        step = info['step']
        while True:
            if step.done:
                controller.end_episode(step.tick, step.episode, obs, step)
                break
            command, _ = controller.act(step.tick, step.episode, obs, step)
            out.append((step.episode, step.tick, command))
            obs, _, _, _, info = env.step(command)
            step = info['step']
    return out


class Bus:
    """FIFO per (topic, subscriber); deliveries interleaved by a seeded generator."""

    def __init__(self, rng):
        self.rng = rng
        self.subs = collections.defaultdict(list)   # topic -> [(name, callback)]
        self.queues = collections.OrderedDict()     # (topic, name) -> deque

    def subscribe(self, topic, name, callback):
        self.subs[topic].append((name, callback))
        self.queues[(topic, name)] = collections.deque()

    def publish(self, topic, *payload):
        for name, callback in self.subs[topic]:
            self.queues[(topic, name)].append((callback, payload))

    def deliver_one(self) -> bool:
        ready = [q for q in self.queues.values() if q]
        if not ready:
            return False
        callback, payload = ready[int(self.rng.integers(len(ready)))].popleft()
        callback(*payload)
        return True


class GraphSim:
    """Env + drivers + judge shims on a Bus (lockstep)."""

    def __init__(self, kind, seed, judged=(), battery=False, shuffle_seed=0,
                 judge_factory=None):
        self.bus = Bus(np.random.default_rng(shuffle_seed))
        self.judge_factory = judge_factory or (
            lambda level: LevelJudge.for_level(level, JudgeConfig(), seed))
        self.env = make_env(battery)
        self.commands = []
        self.waiting_for = None
        b = self.bus
        if kind == 'random':
            drivers = {'tactician': PrimitiveDriver(RandomAgent(component_rng(seed, 'random')),
                                                    'tactician' in judged,
                                                    needs=TICK_MARKER)}
        elif kind == 'flat':
            drivers = {'tactician': PrimitiveDriver(
                FlatAgent(FlatConfig(), component_rng(seed, 'flat')), 'tactician' in judged)}
        else:
            ref = HierarchicalAgent(HierarchyConfig(), seed=seed, battery=battery)
            drivers = {
                'tactician': TacticianDriver(
                    Tactician(ref.tactician.config, component_rng(seed, 'tactician'),
                              report_gamma=ref.tactician.report_gamma),
                    'tactician' in judged),
                'strategist': StrategistDriver(
                    Strategist(ref.strategist.config, component_rng(seed, 'strategist'),
                               battery=battery), 'strategist' in judged),
                'root': RootDriver(Root(ref.root.config, component_rng(seed, 'root'),
                                        battery=battery), 'root' in judged)}
        self.drivers = drivers
        consumer = {'tactician': 'cmd', 'strategist': 'strategy', 'root': 'root_option'}
        for level, driver in drivers.items():
            name = level
            for kind_ in ('scan', 'velocity', 'recharge'):
                b.subscribe(kind_, name, lambda stamp, value, d=driver, k=kind_:
                            self._emit(d, level_of(d), d.on_sensor(k, stamp, value)))
            if level == 'tactician':
                b.subscribe('step', name, lambda stamp, step, d=driver:
                            self._emit(d, 'tactician', d.on_step(stamp, step)))
            else:
                b.subscribe('step', name, lambda stamp, step, d=driver:
                            self._emit(d, level_of(d), d.on_sensor('battery', stamp,
                                                                    float(step.battery))))
            b.subscribe(f'{level}/verdict', name,
                        lambda v, d=driver: self._emit(d, level_of(d), d.on_verdict(v)))
            out_topic = f'{level}/proposed' if level in judged else consumer[level]
            driver.out_topic = out_topic
            driver.level = level
            if level in judged:
                self._judge_shim(level, seed, consumer[level])
        if 'strategist' in drivers:
            t, s, r = drivers['tactician'], drivers['strategist'], drivers['root']
            b.subscribe('tactician/status', 'strategist',
                        lambda stamp, term: self._emit(s, 'strategist', s.on_status(stamp, term)))
            b.subscribe('strategist/status', 'root',
                        lambda stamp, term: self._emit(r, 'root', r.on_status(stamp, term)))
            b.subscribe('strategy', 'tactician',
                        lambda p: self._emit(t, 'tactician',
                                             t.on_strategy(p.action, p.tick, p.episode)))
            b.subscribe('root_option', 'strategist',
                        lambda p: self._emit(s, 'strategist',
                                             s.on_root_option(p.action, p.tick, p.episode)))
        b.subscribe('cmd', 'env', self._on_cmd)

    def _judge_shim(self, level, seed, output):
        judge = self.judge_factory(level)
        pending, stepped = [], [None]

        def release():
            while pending and stepped[0] is not None and \
                    stepped[0] >= (pending[0].episode, pending[0].tick):
                p = pending.pop(0)
                verdict = judge.decide(p)
                self.bus.publish(f'{level}/verdict', verdict)
                self.bus.publish(output, type(p)(verdict.judged, p.state_key, p.option,
                                                 p.tick, p.episode))

        def on_step(stamp, step):
            judge.on_step(step)
            stepped[0] = (step.episode, step.tick)
            release()

        def on_proposal(p):
            pending.append(p)
            release()
        self.bus.subscribe('step', f'judge_{level}', on_step)
        self.bus.subscribe(f'{level}/proposed', f'judge_{level}', on_proposal)

    def _emit(self, driver, level, outs):
        for out in outs:
            if out.kind == 'proposed':
                self.bus.publish(driver.out_topic, out.payload)
            else:
                self.bus.publish(f'{level}/status', out.stamp, out.payload)

    def _publish_tick(self, obs, step):
        ns = self.env.sim_time_ns
        self.bus.publish('scan', ns, obs.ranges)
        self.bus.publish('velocity', ns, obs.velocity)
        self.bus.publish('recharge', ns, obs.recharge)
        self.bus.publish('step', ns, step)
        self.waiting_for = None if step.done else (step.episode, step.tick)

    def _on_cmd(self, p):
        assert (p.episode, p.tick) == self.waiting_for, 'a command for another tick'
        self.commands.append((p.episode, p.tick, p.action))
        env = self.env
        env.begin_interval(p.action)
        while env.advance(25):  # readings between ticks: never part of a decision
            o = env.sense()
            ns = env.sim_time_ns
            self.bus.publish('scan', ns, tuple(r + 0.5 for r in o.ranges))
            self.bus.publish('velocity', ns, o.velocity)
            self.bus.publish('recharge', ns, o.recharge)
        obs, _, _, _, info = env.end_interval()
        self.pending_tick = (obs, info['step'])

    def run(self, episodes):
        for _ in range(episodes):
            obs, info = self.env.reset(seed=0)
            self._publish_tick(obs, info['step'])
            while True:
                self.pending_tick = None
                while self.pending_tick is None:
                    if not self.bus.deliver_one():
                        if self.waiting_for is None:
                            break
                        raise AssertionError(f'deadlock waiting for {self.waiting_for}')
                if self.pending_tick is None:
                    break  # episode over, everything delivered
                self._publish_tick(*self.pending_tick)
        while self.bus.deliver_one():
            pass
        return self.commands


def level_of(driver):
    return driver.level


@pytest.mark.parametrize('shuffle_seed', [0, 1, 2])
def test_hierarchy_graph_equals_batch_under_any_interleaving(shuffle_seed):
    seed, judged = 5, ('tactician', 'root')
    batch = batch_commands(HierarchicalAgent(HierarchyConfig(), seed=seed,
                                             judges=judges_for(seed, judged), battery=True),
                           make_env(True), 3)
    graph = GraphSim('hrl', seed, judged, battery=True, shuffle_seed=shuffle_seed).run(3)
    assert len(batch) > 100
    assert graph == batch


def test_unjudged_hierarchy_and_judged_strategist():
    seed = 6
    batch = batch_commands(HierarchicalAgent(HierarchyConfig(), seed=seed), make_env(False), 2)
    assert GraphSim('hrl', seed, (), shuffle_seed=4).run(2) == batch
    judged = ('tactician',)
    batch = batch_commands(HierarchicalAgent(HierarchyConfig(), seed=seed,
                                             judges=judges_for(seed, judged)), make_env(False), 2)
    assert GraphSim('hrl', seed, judged, shuffle_seed=5).run(2) == batch


@pytest.mark.parametrize('kind', ['flat', 'random'])
def test_primitive_actors_graph_equals_batch(kind):
    seed = 7
    controller = FlatController(seed=seed) if kind == 'flat' else RandomController(seed=seed)
    batch = batch_commands(controller, make_env(False), 3)
    assert GraphSim(kind, seed, (), shuffle_seed=3).run(3) == batch

    def judge(level):
        return LevelJudge.for_level(level, JudgeConfig(), seed, backup='constant',
                                    backup_action=2)
    controller = FlatController(seed=seed, judge=judge('tactician')) if kind == 'flat' else \
        RandomController(seed=seed, judge=judge('tactician'))
    batch = batch_commands(controller, make_env(False), 2)
    assert GraphSim(kind, seed, ('tactician',), shuffle_seed=8,
                    judge_factory=judge).run(2) == batch


def test_assembler_matches_exact_stamps_only():
    a = ObservationAssembler(('scan', 'velocity', 'battery'))
    a.add('scan', 10, (1.0, 2.0, 3.0, 4.0))
    a.add('velocity', 10, (0.5, 0.0))
    assert a.get(10) is None  # battery missing
    a.add('battery', 10, 42.0)
    a.add('scan', 11, (9.0, 9.0, 9.0, 9.0))
    obs = a.get(10)
    assert obs.ranges == (1.0, 2.0, 3.0, 4.0) and obs.battery == 42.0
    assert obs.recharge == (0.0, 0.0)  # not needed: neutral
    assert a.newest().ranges == (9.0, 9.0, 9.0, 9.0)
    a.prune(11)
    assert a.get(10) is None


def test_repeated_step_event_says_the_last_outputs_again_and_verdict_is_awaited():
    """The env publishes a tick again when its command does not come (a message lost before
    its reader matched): the driver says again what it said for its newest tick, the same
    records (no new draw), and decides nothing twice."""
    judge_level = LevelJudge.for_level('tactician', JudgeConfig(), 1, backup='constant',
                                       backup_action=2)
    agent = FlatAgent(FlatConfig(), np.random.default_rng(0))
    d = PrimitiveDriver(agent, judged=True, needs=('scan',))
    assert d.on_step(100, Step(0, battery=100.0)) == []
    out = d.on_sensor('scan', 100, (5.0, 5.0, 5.0, 5.0))
    assert [o.kind for o in out] == ['proposed'] and out[0].payload.tick == 0
    again = d.on_step(100, Step(0))   # republished tick 0: already taken, said again
    assert len(again) == 1 and again[0] is out[0] and d.decisions == 1
    d.on_sensor('scan', 200, (4.0, 5.0, 5.0, 5.0))
    assert d.on_step(200, Step(1, reward=-1.0)) == []  # waits for the verdict of tick 0
    # the verdict was lost: tick 1 comes again, the proposal of tick 0 is said again (so the
    # judge says its verdict again)
    again = d.on_step(200, Step(1, reward=-1.0))
    assert len(again) == 1 and again[0] is out[0] and d.decisions == 1
    judge_level.on_step(Step(0))
    verdict = judge_level.decide(out[0].payload)
    out = d.on_verdict(verdict)
    assert [o.payload.tick for o in out] == [1]
    assert agent.last_verdict is verdict


def test_episode_end_status_needs_no_readings():
    s = Strategist(HierarchyConfig().strategist, np.random.default_rng(0))
    d = StrategistDriver(s)
    from aj_agent.options import LEVEL_TACTICIAN, Termination
    out = d.on_status(5, Termination(LEVEL_TACTICIAN, 0, 7, 0, '', True, REASON_EPISODE_END,
                                     3, -3.0))
    assert [o.kind for o in out] == ['status'] and out[0].payload.reason == REASON_EPISODE_END


def test_realtime_primitive_driver_uses_newest_inputs_and_never_skips_done():
    agent = RandomAgent(np.random.default_rng(0))
    d = PrimitiveDriver(agent, lockstep=False, needs=('scan',))
    d.on_sensor('scan', 1, (5.0, 5.0, 5.0, 5.0))
    d.on_step(1, Step(0))
    d.on_step(2, Step(1, reward=-1))
    out = d.on_timer()
    assert [o.payload.tick for o in out] == [1]  # tick 0 dropped: newer one held
    d.on_step(3, Step(2, reward=0.0, done=True))
    d.on_step(4, Step(0, episode=1))
    out = d.on_timer()
    assert [(o.payload.episode, o.payload.tick) for o in out] == [(1, 0)]
    assert d.on_timer() == []  # nothing new: the env holds the last command
    assert Obs  # fakes in use


def test_a_lockstep_driver_without_sensor_kinds_is_refused():
    """With no readings to miss, a restarted node would answer the latched history."""
    agent = RandomAgent(component_rng(1, 'random'))
    with pytest.raises(ValueError, match='TICK_MARKER'):
        PrimitiveDriver(agent, False, True, needs=())
    PrimitiveDriver(agent, False, False, needs=())  # realtime takes the newest step: allowed
