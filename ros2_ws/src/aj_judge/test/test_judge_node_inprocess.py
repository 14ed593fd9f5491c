"""The judge node in-process (private Context, no DDS traffic): buffering against reordering
between the `step` and `proposed` topics, and verdict-before-output publishing order."""

import math

import numpy as np
import pytest

import rclpy  # noqa: E402  (missing rclpy or aj_msgs fails the module, never skips it)
import aj_msgs.msg as msgs  # noqa: E402

from aj_judge.ros.judge_node import ConfigError, JudgeNode  # noqa: E402
from aj_judge.level import LevelJudge  # noqa: E402
from aj_judge.presets import TABLE3  # noqa: E402
from aj_vocab.records import Proposal  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

SEED = 5


@pytest.fixture
def context(monkeypatch):
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


def make_node(context, **params):
    overrides = [Parameter(name, value=value) for name, value in params.items()]
    node = JudgeNode(context=context, parameter_overrides=overrides)
    sent = []
    node._verdict_pub.publish = lambda msg: sent.append(('verdict', msg))
    node._output_pub.publish = lambda msg: sent.append(('output', msg))
    return node, sent


def scenario(n_episodes=2, length=15, seed=0):
    """Two streams, each in its own order: step events and proposals (no proposal at done)."""
    world = np.random.default_rng(seed)
    steps, proposals = [], []
    for episode in range(n_episodes):
        for tick in range(length + 1):
            done = tick == length
            steps.append(msgs.StepEvent(tick=tick, episode=episode, done=done,
                                        collision=bool(world.random() < 0.3),
                                        impact_speed=math.nan))
            if not done:
                proposals.append(msgs.PrimitiveCommand(
                    direction=int(world.integers(4)), option=int(world.integers(4)),
                    tick=tick, episode=episode, state_key=f's{world.integers(6)}'))
    return steps, proposals


def reference(steps, proposals):
    ref = LevelJudge.for_level('tactician', TABLE3[1], SEED)
    queue = list(proposals)
    out = []
    for step in steps:  # the protocol order: step k, then the decision of tick k
        ref.on_step(step)
        while queue and (queue[0].episode, queue[0].tick) == (step.episode, step.tick):
            p = queue.pop(0)
            out.append(ref.decide(Proposal(p.direction, p.state_key, p.option, p.tick,
                                           p.episode)))
    return out


def feed(node, steps, proposals, order):
    """Deliver the streams merged as `order` says (True: next step, False: next proposal)."""
    si = pi = 0
    for take_step in order:
        if take_step:
            node._on_step(steps[si])
            si += 1
        else:
            node._on_proposal(proposals[pi])
            pi += 1


def test_any_interleaving_gives_the_core_verdicts(context):
    steps, proposals = scenario()
    expected = reference(steps, proposals)
    assert sum(v.overruled for v in expected) > 0
    # In lockstep the env publishes step k+1 only after the judged command of tick k, so
    # the topics can swap only within a tick: proposal k before or after step k. Also fed:
    # every proposal before any step (the buffer holds them all).
    rng = np.random.default_rng(99)
    orders = [[False] * len(proposals) + [True] * len(steps)]
    for _ in range(8):
        order, pi = [], 0
        for step in steps:
            has_proposal = pi < len(proposals) and (proposals[pi].episode, proposals[pi].tick) \
                == (step.episode, step.tick)
            pair = [True, False] if has_proposal else [True]
            if has_proposal and rng.random() < 0.5:
                pair.reverse()
            order += pair
            pi += has_proposal
        orders.append(order)
    for order in orders:
        node, sent = make_node(context, level='tactician', seed=SEED)
        feed(node, steps, proposals, order)
        verdicts = [m for kind, m in sent if kind == 'verdict']
        outputs = [m for kind, m in sent if kind == 'output']
        assert len(verdicts) == len(outputs) == len(expected)
        for msg, out, ref in zip(verdicts, outputs, expected):
            assert (msg.episode, msg.tick, msg.judged, msg.overruled, msg.interjections) == (
                ref.episode, ref.tick, ref.judged, ref.overruled, ref.interjections)
            assert msg.probability == pytest.approx(ref.probability, rel=1e-6)
            assert (out.direction, out.tick, out.episode) == (ref.judged, ref.tick, ref.episode)
        # Verdict first, then output, tick by tick.
        assert [kind for kind, _ in sent] == ['verdict', 'output'] * len(expected)
        assert node.rejected == 0
        node.destroy_node()


def test_proposal_waits_for_its_step(context):
    node, sent = make_node(context, level='tactician', seed=SEED)
    node._on_step(msgs.StepEvent(tick=0, episode=0, impact_speed=math.nan))
    node._on_proposal(msgs.PrimitiveCommand(direction=1, option=0, tick=1, state_key='a'))
    assert sent == []
    node._on_step(msgs.StepEvent(tick=1, episode=0, impact_speed=math.nan))
    assert [kind for kind, _ in sent] == ['verdict', 'output']
    node.destroy_node()


def test_a_repeated_tick_is_answered_again_from_the_cache(context):
    """The lockstep env publishes a tick again when its command does not come: a repeated
    step event is counted once, a repeated proposal gets the same verdict and output again
    (no new draw), one still waiting is not queued twice."""
    node, sent = make_node(context, level='tactician', seed=SEED)
    collided = msgs.StepEvent(tick=0, episode=0, collision=True, impact_speed=1.0)
    node._on_step(collided)
    first = msgs.PrimitiveCommand(direction=1, option=0, tick=0, state_key='a')
    node._on_proposal(first)
    node._on_step(collided)              # repeated: its collision is not counted twice
    node._on_proposal(first)             # repeated: said again
    assert [kind for kind, _ in sent] == ['verdict', 'output'] * 2
    assert sent[2][1] is sent[0][1] and sent[3][1] is sent[1][1] and node.repeated == 1
    # state 'a' again: a collision counted twice would punish it instead of forgiving it
    later = msgs.PrimitiveCommand(direction=3, option=0, tick=1, state_key='a')
    node._on_proposal(later)
    node._on_proposal(later)             # waits for step 1: queued once
    node._on_step(msgs.StepEvent(tick=1, episode=0, impact_speed=math.nan))
    assert [kind for kind, _ in sent] == ['verdict', 'output'] * 3 and node.decided == 2
    ref = LevelJudge.for_level('tactician', TABLE3[1], SEED)
    ref.on_step(collided)
    ref.decide(Proposal(1, 'a', 0, 0, 0))
    ref.on_step(msgs.StepEvent(tick=1, episode=0, impact_speed=math.nan))
    expected = ref.decide(Proposal(3, 'a', 0, 1, 0))
    assert sent[4][1].probability == pytest.approx(expected.probability, rel=1e-6)
    node.destroy_node()


def test_enabled_parameter_switches_the_judge(context):
    node, sent = make_node(context, level='tactician', seed=SEED, j0=1.0)
    node._on_step(msgs.StepEvent(tick=0, episode=0, impact_speed=math.nan))
    node._on_proposal(msgs.PrimitiveCommand(direction=1, option=0, tick=0, state_key='a'))
    assert sent[0][1].overruled
    assert node.set_parameters([Parameter('enabled', value=False)])[0].successful
    assert not node.set_parameters([Parameter('enabled', value='off')])[0].successful
    assert not node.set_parameters([Parameter('j0', value=0.5)])[0].successful  # read-only
    node._on_step(msgs.StepEvent(tick=1, episode=0, impact_speed=math.nan))
    node._on_proposal(msgs.PrimitiveCommand(direction=1, option=0, tick=1, state_key='b'))
    verdict = sent[2][1]
    assert (verdict.enabled, verdict.overruled, sent[3][1].direction) == (False, False, 1)
    node.destroy_node()


@pytest.mark.parametrize('params', [{'level': 'pilot'}, {'preset': 0}, {'phi': 1.0},
                                    {'level': 'root', 'backup': 'opposite_option'}])
def test_bad_parameters_raise_config_error(context, params):
    with pytest.raises(ConfigError):
        JudgeNode(context=context,
                  parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
