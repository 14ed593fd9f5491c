"""Proposal / Verdict <-> aj_msgs messages (beside the node; the core never imports messages).

Field mapping:

* ``PrimitiveCommand`` (tactician level): ``direction`` <-> ``Proposal.action``, ``option`` <->
  ``Proposal.option`` (the active strategy), plus ``tick``, ``episode``, ``state_key``.
* ``OptionChoice`` (strategist and root levels): ``option`` <-> ``Proposal.action``;
  ``Proposal.option`` is NO_OPTION (the message names no parent option).
* ``JudgeVerdict`` <-> ``Verdict``; ``level`` as the message's TACTICIAN / STRATEGIST / ROOT.
"""

from __future__ import annotations

import math

from aj_msgs.msg import JudgeVerdict, OptionChoice, PrimitiveCommand
from aj_vocab.directions import NO_OPTION
from aj_vocab.records import Proposal, Verdict

FRAME_ID = 'map'

LEVEL_CODES = {
    'tactician': JudgeVerdict.TACTICIAN,
    'strategist': JudgeVerdict.STRATEGIST,
    'root': JudgeVerdict.ROOT,
}
LEVEL_NAMES = {code: name for name, code in LEVEL_CODES.items()}

#: OptionChoice.level of the actor whose choices a judge at each level receives.
CHOOSER_CODES = {'strategist': OptionChoice.STRATEGIST, 'root': OptionChoice.ROOT}


def message_type(level: str):
    """The proposal / output message type of a level."""
    if level not in LEVEL_CODES:
        raise ValueError(f'level: must be one of {tuple(LEVEL_CODES)}, got {level!r}')
    return PrimitiveCommand if level == 'tactician' else OptionChoice


def proposal_from_command(msg: PrimitiveCommand) -> Proposal:
    """A tactician-level proposal from a PrimitiveCommand."""
    return Proposal(action=int(msg.direction), state_key=str(msg.state_key),
                    option=int(msg.option), tick=int(msg.tick), episode=int(msg.episode))


def proposal_from_option(msg: OptionChoice) -> Proposal:
    """A strategist- or root-level proposal from an OptionChoice (a new choice)."""
    return Proposal(action=int(msg.option), state_key=str(msg.state_key), option=NO_OPTION,
                    tick=int(msg.tick), episode=int(msg.episode))


def proposal_from_msg(msg) -> Proposal:
    """A proposal from either proposal message type."""
    if isinstance(msg, PrimitiveCommand):
        return proposal_from_command(msg)
    if isinstance(msg, OptionChoice):
        return proposal_from_option(msg)
    raise TypeError(f'not a proposal message: {type(msg).__name__}')


def command_from_proposal(proposal: Proposal, stamp=None) -> PrimitiveCommand:
    """The PrimitiveCommand an actor publishes for a proposal."""
    msg = PrimitiveCommand(direction=int(proposal.action), tick=int(proposal.tick),
                           episode=int(proposal.episode), option=int(proposal.option),
                           state_key=str(proposal.state_key))
    msg.header.frame_id = FRAME_ID
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def option_from_proposal(proposal: Proposal, level: str, stamp=None) -> OptionChoice:
    """The OptionChoice a root or strategist publishes for a proposal (a new choice)."""
    msg = OptionChoice(level=CHOOSER_CODES[level], option=int(proposal.action),
                       tick=int(proposal.tick), episode=int(proposal.episode),
                       state_key=str(proposal.state_key), terminated=False)
    msg.header.frame_id = FRAME_ID
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def judged_output(msg, verdict: Verdict):
    """A copy of the proposal message with the judged action in place of the proposed one."""
    out = type(msg)()
    for name in msg.get_fields_and_field_types():
        setattr(out, name, getattr(msg, name))
    if isinstance(out, PrimitiveCommand):
        out.direction = int(verdict.judged)
    else:
        out.option = int(verdict.judged)
    return out


def verdict_to_msg(verdict: Verdict, stamp=None) -> JudgeVerdict:
    """A JudgeVerdict message for a verdict."""
    msg = JudgeVerdict(level=LEVEL_CODES[verdict.level], tick=int(verdict.tick),
                       episode=int(verdict.episode), proposed=int(verdict.proposed),
                       judged=int(verdict.judged), overruled=bool(verdict.overruled),
                       enabled=bool(verdict.enabled), probability=float(verdict.probability),
                       state_key=str(verdict.state_key),
                       interjections=int(verdict.interjections))
    msg.header.frame_id = FRAME_ID
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def verdict_from_msg(msg: JudgeVerdict) -> Verdict:
    """A Verdict from a JudgeVerdict message (probability is float32 on the wire)."""
    probability = float(msg.probability)
    if not math.isfinite(probability):
        raise ValueError(f'probability {probability!r} is not finite')
    return Verdict(proposed=int(msg.proposed), judged=int(msg.judged),
                   overruled=bool(msg.overruled), probability=probability,
                   state_key=str(msg.state_key), enabled=bool(msg.enabled),
                   interjections=int(msg.interjections), tick=int(msg.tick),
                   episode=int(msg.episode), level=LEVEL_NAMES.get(int(msg.level), ''))
