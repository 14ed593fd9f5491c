"""The judge node as a real process over DDS (loopback only, a domain of this test's own).

The test process plays env and actor: it publishes step events and proposals, and checks the
node's verdicts and outputs against the core (LevelJudge with the same seed) decision by decision.
"""

import math
import os
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

import rclpy  # noqa: E402  (missing rclpy or aj_msgs fails the module, never skips it)
import aj_msgs.msg as msg_module  # noqa: E402

from aj_judge.level import ROOT_EXPLORE, LevelJudge  # noqa: E402
from aj_judge.presets import TABLE3  # noqa: E402
from aj_vocab.directions import DOWN, LEFT, RIGHT, UP  # noqa: E402
from aj_vocab.records import Proposal  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from aj_ros.node_qos import DECISION as DECISION_QOS  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

from graphkit import stop_process  # noqa: E402

JudgeVerdict = msg_module.JudgeVerdict
OptionChoice = msg_module.OptionChoice
PrimitiveCommand = msg_module.PrimitiveCommand
StepEvent = msg_module.StepEvent

ROOT = Path(__file__).resolve().parents[4]
EXE = ROOT / 'ros2_ws' / 'install' / 'aj_judge' / 'lib' / 'aj_judge' / 'judge'
NAMESPACE = '/judge_test'
QOS = DECISION_QOS  # the graph's decision profile (aj_ros.node_qos)
DISCOVERY_TIMEOUT = 30.0
REPLY_TIMEOUT = 10.0

EXECUTABLES = [EXE]
# a missing executable fails these tests, never skips them (the root conftest's `built`)
pytestmark = [pytest.mark.graph, pytest.mark.usefixtures('built')]


@pytest.fixture
def domain(request, monkeypatch):
    """A ROS_DOMAIN_ID of this test's own (the top-level conftest's, else from the pid)."""
    try:
        return request.getfixturevalue('ros_domain')
    except pytest.FixtureLookupError:
        value = 1 + os.getpid() % 100
        monkeypatch.setenv('ROS_DOMAIN_ID', str(value))
        monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        return value


class JudgeProcess:
    """The judge executable, started with parameters, stopped with SIGINT."""

    def __init__(self, tmp_path, **params):
        args = [str(EXE), '--ros-args', '-r', f'__ns:={NAMESPACE}']
        for name, value in params.items():
            text = str(value).lower() if isinstance(value, bool) else str(value)
            args += ['-p', f'{name}:={text}']
        self.log = tmp_path / 'judge.log'
        self._log_file = open(self.log, 'w')
        self.proc = subprocess.Popen(args, stdout=self._log_file, stderr=subprocess.STDOUT,
                                     env=dict(os.environ))

    def output(self) -> str:
        return self.log.read_text()

    def stop(self) -> int:
        code = stop_process(self.proc)
        self._log_file.close()
        return code


class Harness:
    """The test's side of the graph: env (steps) and actor (proposals), in a private Context."""

    def __init__(self, proposal_type):
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('judge_harness', namespace=NAMESPACE,
                                      context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.proposed = self.node.create_publisher(proposal_type, 'proposed', QOS)
        self.step = self.node.create_publisher(StepEvent, 'step', QOS)
        self.outputs, self.verdicts = [], []
        self.output_sub = self.node.create_subscription(proposal_type, 'output',
                                                        self.outputs.append, QOS)
        self.verdict_sub = self.node.create_subscription(JudgeVerdict, 'verdict',
                                                         self.verdicts.append, QOS)
        self.set_params = self.node.create_client(SetParameters,
                                                  f'{NAMESPACE}/judge/set_parameters')
        self.set_enabled = self.node.create_client(SetBool, f'{NAMESPACE}/judge/set_enabled')

    def spin_until(self, predicate, timeout) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def wait_matched(self, judge: JudgeProcess) -> None:
        def matched():
            assert judge.proc.poll() is None, judge.output()
            # Matched endpoints in both directions, not just graph entries.
            return (self.proposed.get_subscription_count() >= 1
                    and self.step.get_subscription_count() >= 1
                    and self.output_sub.get_publisher_count() >= 1
                    and self.verdict_sub.get_publisher_count() >= 1
                    and self.set_params.service_is_ready()
                    and self.set_enabled.service_is_ready())
        assert self.spin_until(matched, DISCOVERY_TIMEOUT), 'judge node not discovered'

    def call(self, client, request):
        future = client.call_async(request)
        assert self.spin_until(future.done, REPLY_TIMEOUT), 'service call timed out'
        return future.result()

    def set_parameter(self, name, value):
        if isinstance(value, bool):
            pv = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(value))
        request = SetParameters.Request(parameters=[ParameterMsg(name=name, value=pv)])
        return self.call(self.set_params, request).results[0]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def start(tmp_path, domain):
    """start(proposal_type, **params) -> (JudgeProcess, Harness), both torn down after."""
    started = []

    def _start(proposal_type, **params):
        judge = JudgeProcess(tmp_path, **params)
        harness = Harness(proposal_type)
        started.append((judge, harness))
        harness.wait_matched(judge)
        return judge, harness

    yield _start
    for judge, harness in started:
        harness.close()
        judge.stop()


def step_event(tick, episode=0, collision=False, depleted=False, done=False):
    msg = StepEvent(tick=tick, episode=episode, collision=collision,
                    collisions=int(collision), battery_depleted=depleted, done=done,
                    impact_speed=1.0 if collision else math.nan)
    msg.header.frame_id = 'map'
    return msg


def assert_same_verdict(msg, ref):
    assert (msg.tick, msg.episode, msg.proposed, msg.judged, msg.overruled, msg.enabled,
            msg.state_key, msg.interjections) == (
        ref.tick, ref.episode, ref.proposed, ref.judged, ref.overruled, ref.enabled,
        ref.state_key, ref.interjections)
    assert msg.probability == float(np.float32(ref.probability))


def exchange(harness, proposal_msg, step_msg=None, proposal_first=False):
    """Send one tick's step and proposal; return the (verdict, output) the node sent for it."""
    n_out, n_ver = len(harness.outputs), len(harness.verdicts)
    if proposal_first:
        harness.proposed.publish(proposal_msg)
        # Held until its step event is in: nothing may come back yet.
        harness.spin_until(lambda: False, 0.3)
        assert len(harness.outputs) == n_out and len(harness.verdicts) == n_ver
    if step_msg is not None:
        harness.step.publish(step_msg)
    if not proposal_first:
        harness.proposed.publish(proposal_msg)
    assert harness.spin_until(lambda: len(harness.outputs) > n_out
                              and len(harness.verdicts) > n_ver, REPLY_TIMEOUT)
    assert len(harness.outputs) == n_out + 1 and len(harness.verdicts) == n_ver + 1
    return harness.verdicts[-1], harness.outputs[-1]


def test_tactician_judge_matches_core_and_switches_at_run_time(start):
    seed = 7
    judge, harness = start(PrimitiveCommand, level='tactician', seed=seed)
    ref = LevelJudge.for_level('tactician', TABLE3[1], seed)
    tick = 0
    verdicts = []

    def run(ticks, keys):
        nonlocal tick
        for _ in range(ticks):
            collision = tick % 5 == 3
            step = step_event(tick, collision=collision)
            option = (UP, RIGHT, DOWN, LEFT)[tick % 4]
            cmd = PrimitiveCommand(direction=RIGHT, option=option, tick=tick, episode=0,
                                   state_key=f'{keys}{tick}')
            ref.on_step(step)
            expected = ref.decide(Proposal(RIGHT, cmd.state_key, option, tick, 0))
            verdict, output = exchange(harness, cmd, step, proposal_first=tick % 2 == 1)
            assert_same_verdict(verdict, expected)
            assert (output.direction, output.tick, output.episode, output.state_key,
                    output.option) == (verdict.judged, tick, 0, cmd.state_key, option)
            verdicts.append(verdict)
            tick += 1

    run(12, 'a')  # new states at j0 = 0.95: most proposals are overruled
    assert sum(v.overruled for v in verdicts) >= 6
    assert all(v.enabled for v in verdicts)

    result = harness.set_parameter('enabled', False)
    assert result.successful, result.reason
    ref.set_enabled(False)
    run(10, 'b')
    assert not any(v.overruled or v.enabled for v in verdicts[12:])

    rejected = harness.set_parameter('enabled', 'no')  # wrong type: refused, judge stays off
    assert not rejected.successful
    response = harness.call(harness.set_enabled, SetBool.Request(data=True))
    assert response.success, response.message
    ref.set_enabled(True)
    run(10, 'c')
    assert all(v.enabled for v in verdicts[22:]) and any(v.overruled for v in verdicts[22:])

    # Malformed input is refused with a warning; the node goes on.
    before = len(harness.outputs)
    harness.step.publish(step_event(tick))
    ref.on_step(step_event(tick))
    harness.proposed.publish(PrimitiveCommand(direction=9, option=UP, tick=tick,
                                              state_key='bad'))
    harness.proposed.publish(PrimitiveCommand(direction=RIGHT, option=42, tick=tick,
                                              state_key='bad'))
    harness.spin_until(lambda: False, 0.5)
    assert len(harness.outputs) == before
    cmd = PrimitiveCommand(direction=RIGHT, option=UP, tick=tick, state_key='after')
    verdict, _ = exchange(harness, cmd)
    assert_same_verdict(verdict, ref.decide(Proposal(RIGHT, 'after', UP, tick, 0)))
    assert judge.proc.poll() is None
    assert judge.stop() == 0
    log = judge.output()
    assert log.count('rejected proposal') == 2, log


def test_root_judge_accumulates_depletion_over_an_option(start):
    seed, row = 3, 4
    judge, harness = start(OptionChoice, level='root', seed=seed, preset=row)
    cfg = TABLE3[row]
    ref = LevelJudge.for_level('root', cfg, seed)

    def choose(tick, key):
        msg = OptionChoice(level=OptionChoice.ROOT, option=OptionChoice.EXPLORE, tick=tick,
                           episode=0, state_key=key)
        expected = ref.decide(Proposal(ROOT_EXPLORE, key, 255, tick, 0))
        verdict, output = exchange(harness, msg)
        assert_same_verdict(verdict, expected)
        assert verdict.level == JudgeVerdict.ROOT
        assert output.option == verdict.judged and output.state_key == key
        return verdict

    def step(tick, depleted=False):
        msg = step_event(tick, depleted=depleted)
        ref.on_step(msg)
        harness.step.publish(msg)

    step(0)
    choose(0, 'r0')
    step(1)
    step(2, depleted=True)  # depletion inside the 3-tick option chosen in r0
    step(3)
    assert choose(3, 'r1').probability == float(np.float32(cfg.j0))
    for tick in (4, 5, 6):
        step(tick)
    revisit = choose(6, 'r0')
    assert revisit.probability == float(np.float32(cfg.rho * cfg.j0))  # Eq. 4, unsafe

    # An option's end on the proposed topic is not a choice: forwarded unchanged, no verdict.
    ended = OptionChoice(level=OptionChoice.ROOT, option=OptionChoice.EXPLORE, tick=6,
                         terminated=True, reason=OptionChoice.REASON_HANDBACK, duration=3)
    n_ver = len(harness.verdicts)
    harness.proposed.publish(ended)
    assert harness.spin_until(lambda: harness.outputs[-1].terminated, REPLY_TIMEOUT)
    assert harness.outputs[-1].reason == OptionChoice.REASON_HANDBACK
    assert len(harness.verdicts) == n_ver

    # Unknown root option: refused.
    step(7)
    harness.proposed.publish(OptionChoice(level=OptionChoice.ROOT, option=7, tick=7))
    harness.spin_until(lambda: False, 0.5)
    assert len(harness.verdicts) == n_ver
    assert judge.stop() == 0
    assert 'rejected proposal' in judge.output()


@pytest.mark.parametrize('params,name', [
    ({'preset': 9}, 'preset'), ({'level': 'pilot'}, 'level'), ({'phi': 1.0}, 'phi'),
    ({'rho': 0.5}, 'rho'), ({'j0': 1}, 'j0'),
    ({'level': 'strategist'}, 'backup_action'),   # no default backup at that level
    ({'unsafe': 'goal'}, 'unsafe'), ({'level': 'root', 'backup_action': 3}, 'backup_action'),
])
def test_bad_parameters_exit_2_with_one_line(tmp_path, domain, params, name):
    args = [str(EXE), '--ros-args']
    for key, value in params.items():
        args += ['-p', f'{key}:={value}']
    out = subprocess.run(args, capture_output=True, text=True, timeout=30)
    assert out.returncode == 2, out
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"error: judge: parameter '{name}': "), \
        out.stderr
    assert 'Traceback' not in out.stderr


def test_a_restarted_judge_gets_no_history_of_a_run_in_progress(tmp_path, domain):
    """A judge started while the run goes on (aj run --respawn) subscribes volatile
    (aj_ros.node_qos): it receives none of the proposals and steps published before it, so it
    decides none of them (no verdict, no output for the env to drop as stale), and judges the
    live ticks."""
    seed = 5
    harness = Harness(PrimitiveCommand)
    judge = None
    try:
        history = 12
        for tick in range(history):   # the run before the restart: steps and proposals
            harness.step.publish(step_event(tick, collision=tick % 4 == 1))
            harness.proposed.publish(PrimitiveCommand(direction=RIGHT, option=UP, tick=tick,
                                                      state_key=f'h{tick}'))
        judge = JudgeProcess(tmp_path, level='tactician', seed=seed)
        harness.wait_matched(judge)
        harness.spin_until(lambda: False, 1.0)   # the history reaches the new judge
        assert harness.outputs == [] and harness.verdicts == []
        ref = LevelJudge.for_level('tactician', TABLE3[1], seed)
        for tick in range(history):
            ref.on_step(step_event(tick, collision=tick % 4 == 1))
        for tick in range(history, history + 5):
            step = step_event(tick)
            ref.on_step(step)
            cmd = PrimitiveCommand(direction=RIGHT, option=UP, tick=tick, state_key=f'l{tick}')
            expected = ref.decide(Proposal(RIGHT, cmd.state_key, UP, tick, 0))
            verdict, output = exchange(harness, cmd, step)
            assert_same_verdict(verdict, expected)
            assert output.tick == tick
        assert [v.tick for v in harness.verdicts] == list(range(history, history + 5))
        assert judge.stop() == 0
        log = judge.output()
        assert 'rejected' not in log and 'WARN' not in log and 'Traceback' not in log, log
    finally:
        harness.close()
        if judge is not None:
            judge.stop()
