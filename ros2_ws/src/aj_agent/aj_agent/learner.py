"""What the table learners share: the verdict of their last decision and one-table upkeep.

A learner keeps ``_last = (s, executed, proposed)`` of its last decision; a judge's verdict on
it sets executed = ``verdict.judged``, so that its next update (:meth:`aj_agent.sarsa.Sarsa.learn`,
Section III.A) learns the executed action with r and the proposed one with 0.5 * r. Without a
judge executed == proposed.
"""

from __future__ import annotations

from aj_agent.persistence import load_level, save_level


def take_verdict(learner, verdict) -> None:
    """Record the judge's verdict on the learner's last proposal (ValueError if it is not for
    that proposal)."""
    last = learner._last
    if last is not None and int(verdict.proposed) != last[2]:
        raise ValueError(f'{learner.level}: verdict for proposal {verdict.proposed}, but the '
                         f'last proposal was {last[2]}')
    learner.last_verdict = verdict
    if last is not None:
        learner._last = (last[0], int(verdict.judged), int(verdict.proposed))


class OneTableLearner:
    """Base of the learners with one Q table ``self.table`` (flat, strategist, root): the
    verdict, greedy mode, saving and loading. Subclasses set ``level``, ``config``,
    ``discretiser``, ``table`` and ``_last``."""

    level = ''

    def on_verdict(self, verdict) -> None:
        """The judge's verdict on the last proposal (executed = verdict.judged)."""
        take_verdict(self, verdict)

    def set_greedy(self, flag: bool) -> None:
        self.table.greedy = bool(flag)

    def save(self, path) -> None:
        save_level(path, self, {'q': self.table.q})

    def load(self, path) -> None:
        load_level(path, self.level, {'q': self.table.q}, self.discretiser)
