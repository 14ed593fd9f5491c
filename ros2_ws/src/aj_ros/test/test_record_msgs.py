"""Message conversion (needs the built aj_msgs; no rclpy.init)."""

import math

import pytest

import aj_msgs.msg as msgs  # noqa: E402  (missing aj_msgs fails the module, never skips it)

from aj_ros import record_msgs  # noqa: E402
from aj_vocab.directions import DOWN, NO_OPTION, RECHARGE, RIGHT, UP  # noqa: E402
from aj_vocab.records import Proposal, Verdict  # noqa: E402


def test_command_round_trip():
    proposal = Proposal(action=RIGHT, state_key='C,F,F,X|0,+', option=UP, tick=41, episode=3)
    msg = record_msgs.command_from_proposal(proposal)
    assert isinstance(msg, msgs.PrimitiveCommand) and msg.header.frame_id == 'map'
    assert record_msgs.proposal_from_msg(msg) == proposal


def test_option_round_trip_uses_no_option():
    proposal = Proposal(action=RECHARGE, state_key='s', option=NO_OPTION, tick=7, episode=1)
    msg = record_msgs.option_from_proposal(proposal, 'strategist')
    assert msg.level == msgs.OptionChoice.STRATEGIST and not msg.terminated
    assert record_msgs.proposal_from_msg(msg) == proposal
    assert math.isnan(msg.value)  # no value given travels as NaN


def test_option_round_trip_keeps_the_choosers_value_and_a_judge_passes_it_on():
    proposal = Proposal(action=RIGHT, state_key='s', option=NO_OPTION, tick=7, episode=1,
                        value=-123.25)
    msg = record_msgs.option_from_proposal(proposal, 'strategist')
    assert msg.value == -123.25 and record_msgs.proposal_from_msg(msg) == proposal
    verdict = Verdict(proposed=RIGHT, judged=DOWN, overruled=True, probability=0.5,
                      state_key='s', enabled=True, interjections=1, tick=7, episode=1,
                      level='strategist')
    judged = record_msgs.judged_output(msg, verdict)
    assert (judged.option, judged.value) == (DOWN, -123.25)


@pytest.mark.parametrize('level', ['tactician', 'strategist', 'root'])
def test_verdict_round_trip(level):
    verdict = Verdict(proposed=RIGHT, judged=DOWN, overruled=True, probability=0.5,
                      state_key='k', enabled=True, interjections=4, tick=9, episode=2,
                      level=level)
    msg = record_msgs.verdict_to_msg(verdict)
    assert msg.level == record_msgs.LEVEL_CODES[level]
    assert record_msgs.verdict_from_msg(msg) == verdict


def test_judged_output_keeps_every_other_field():
    msg = msgs.PrimitiveCommand(direction=RIGHT, option=UP, tick=5, episode=2, state_key='x')
    msg.header.stamp.sec = 12
    verdict = Verdict(RIGHT, DOWN, True, 0.95, 'x', True, 1, 5, 2, 'tactician')
    out = record_msgs.judged_output(msg, verdict)
    assert out.direction == DOWN and msg.direction == RIGHT
    assert (out.option, out.tick, out.episode, out.state_key, out.header.stamp.sec) == (
        UP, 5, 2, 'x', 12)
    choice = msgs.OptionChoice(level=msgs.OptionChoice.ROOT, option=0, tick=3, state_key='r')
    out = record_msgs.judged_output(choice, Verdict(0, 1, True, 0.95, 'r', True, 1, 3, 0, 'root'))
    assert (out.option, out.level, out.tick, out.state_key) == (1, msgs.OptionChoice.ROOT, 3,
                                                                 'r')


def test_message_type_per_level():
    assert record_msgs.message_type('tactician') is msgs.PrimitiveCommand
    assert record_msgs.message_type('root') is msgs.OptionChoice
    with pytest.raises(ValueError, match='level'):
        record_msgs.message_type('pilot')


def test_the_step_tables_name_every_field_step_info_and_step_event_share():
    """StepInfo <-> StepEvent goes by STEP_FIELDS and STEP_ARRAYS: a field added to both
    without a row there would be dropped on the way."""
    import dataclasses
    from aj_vocab.records import StepInfo
    shared = {f.name for f in dataclasses.fields(StepInfo)} - {'sim_time'}   # the stamp
    assert set(record_msgs.STEP_FIELDS) | set(record_msgs.STEP_ARRAYS) == shared
    assert set(msgs.StepEvent.get_fields_and_field_types()) - {'header'} == shared
