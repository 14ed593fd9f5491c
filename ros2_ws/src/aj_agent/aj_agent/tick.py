"""Algorithm 2 in one place: each level's step of a tick, as plain functions on its core.

The hierarchy's per-tick protocol (the paper's Algorithm 2, with the judge feedback of Section
III.A) is coded here and only here. At tick k every level, from the tactician up, runs its step
in this order:

1. the verdict of its previous decision, when the level is judged (:func:`give_verdict`);
2. it takes the input of tick k from below: the tactician (or a flat / random actor) the env's
   step event k (:func:`take_step`), the strategist the tactician's termination
   (:func:`take_termination`), the root the strategist's hand-back (:func:`take_handback`).
   The result, a :class:`Taken`, is the level's status for the level above (a termination, a
   hand-back), whether the episode ended there (the level is reset, no decision follows) and
   whether its decision waits for the choice of the level above;
3. it chooses its next option or primitive action (:func:`choose`), having first started the
   choice of the level above when it waited for one. The proposal goes to the level's judge,
   whose judged action is what the level below (or the env) receives.

:class:`aj_agent.hierarchy.HierarchicalAgent` composes these steps in-process across the three
levels and asks the judges in-process; each node driver of :mod:`aj_agent.sync` calls the same
functions with the inputs it has buffered. So the two cannot differ in order or in draws. No
rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from aj_agent.options import REASON_EPISODE_END, Termination
from aj_vocab.records import Proposal


@dataclass(frozen=True)
class Taken:
    """What a level's step 2 gives: its status for the level above (or None), whether the
    episode ended (the level was reset; no decision follows), whether its decision waits for
    the choice of the level above (then :func:`choose` with ``given``)."""

    status: Optional[Termination]
    ending: bool
    waits: bool


def ends_episode(status: Termination) -> bool:
    """Whether a termination or hand-back from below closes the episode (no decision follows,
    so the level needs no readings for it)."""
    return int(status.reason) == REASON_EPISODE_END


def give_verdict(core, verdict) -> None:
    """Step 1: the judge's verdict on the level's previous decision (Section III.A: the
    executed and the proposed action are updated at the next learning step)."""
    core.on_verdict(verdict)


def _taken(core, status: Optional[Termination], ending: bool) -> Taken:
    if ending:
        core.end_episode()
    return Taken(status, ending, status is not None and not ending)


def take_step(core, obs, step) -> Taken:
    """Step 2 at the primitive level (tactician, flat, random): learn from the env step event
    of tick k and report the end of the strategy, if it ended (tick 0: "none active"); a
    ``done`` step ends the episode."""
    status = core.observe(int(step.tick), int(step.episode), obs, step)
    return _taken(core, status, bool(step.done))


def take_termination(strategist, termination: Termination) -> Taken:
    """Step 2 at the strategist: a strategy ended (the tactician's status of tick k); hand back
    to the root when due (Algorithm 2, lines 10-12: the SMDP update waits for the next
    decision)."""
    handback = strategist.on_strategy_end(termination)
    return _taken(strategist, handback, ends_episode(termination))


def take_handback(root, handback: Termination) -> Taken:
    """Step 2 at the root: the strategist handed back (Algorithm 2, lines 14-16); the root is
    the top level, so it reports nothing and never waits."""
    root.on_option_end(handback)
    return _taken(root, None, ends_episode(handback))


def choose(core, obs, tick: int, episode: int, given: Optional[int] = None,
           value: Optional[float] = None) -> Proposal:
    """Step 3: the level's proposal of tick ``tick``. ``given``: the choice of the level above
    that the decision waited for (:attr:`Taken.waits`), started first at this tick: the
    tactician enacts the strategy (with ``value``, the strategist's proposal's), the
    strategist runs the root option."""
    if given is not None:
        if core.level == 'tactician':
            core.start(int(given), int(tick), value)
        else:
            core.start_option(int(given), int(tick))
    return core.propose(obs, int(tick), int(episode))
