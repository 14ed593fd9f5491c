"""Controllers for the batch runner: the executable specification of the graph protocol.

:class:`HierarchicalAgent` composes root, strategist and tactician (and optional judges, one per
level) exactly as the node graph does; :class:`FlatController` and :class:`RandomController`
offer the same ``act`` so that the batch runner treats every actor alike. No rclpy.

The per-tick protocol (docs/ARCHITECTURE.md, "Level handlers")
==============================================================
Each level's step of a tick is a function of :mod:`aj_agent.tick` (Algorithm 2 lives there,
and the node drivers call the same functions); ``HierarchicalAgent.act`` composes them
in-process. The env is stepped with cmd_{k-1} and returns obs_k and the step event k (tick k
reports the transition k-1 -> k; tick 0 opens an episode with reward 0).
``act(k, episode, obs_k, step_k)`` then runs, in this order:

0. Every judge gets the step event: ``LevelJudge.on_step(step_k)`` (topic ``step`` -> judge
   nodes), BEFORE any decision of tick k, so each judge knows whether the transitions since
   its level's previous decision were unsafe.
1. tactician ``take_step`` (``observe``) -> a termination or None (``tactician/status``; at
   tick 0 a termination with option NO_OPTION, "none active"). A judged level got the verdict
   of its previous decision (``give_verdict``) as soon as its judge gave it.
2. On a termination: strategist ``take_termination`` (``on_strategy_end``) -> hand-back or
   None (``strategist/status``); on a hand-back: root ``take_handback`` (``on_option_end``).
   A level whose input closes the episode (step k ``done``, reason REASON_EPISODE_END) ends
   its episode (``end_episode``) and decides nothing; then there is no command. (The judges
   closed the episode in step 0.)
3. Else, after a hand-back: root ``choose`` (``propose(obs_k)``) -> ``root/proposed`` ->
   [root judge ``decide`` -> ``root/verdict`` -> root ``on_verdict``] -> ``root_option``;
   after a termination: strategist ``choose`` (``start_option(option, k)`` if the root chose,
   ``propose(obs_k)``) -> ``strategist/proposed`` -> [strategist judge] -> ``strategy``.
4. tactician ``choose`` (``start(strategy, k)`` after a termination, ``propose(obs_k)``) ->
   ``tactician/proposed`` -> [tactician judge] -> ``cmd`` = cmd_k, returned with the verdicts
   of this tick (root, strategist, tactician order).

A level that is unjudged passes its proposal's action on unchanged (the runner remaps
``<level>/proposed`` straight to the consumer). Each level is driven only by these inputs and its
own generator ``component_rng(seed, '<level>')``; the judges by theirs
(``'judge/<level>'``), so the batch runner and the node graph make the same draws.

Without the battery model the root proposes EXPLORE at tick 0 of every episode (no draw) and
never gets control back before the episode ends.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Dict, List, Optional, Tuple, Union

from aj_agent.configs import FlatConfig, HierarchyConfig
from aj_agent.flat_agent import FlatAgent
from aj_agent.persistence import save_path
from aj_agent.random_agent import RandomAgent
from aj_agent.root import Root
from aj_agent.strategist import Strategist
from aj_agent.tactician import Tactician
from aj_agent.tick import choose, give_verdict, take_handback, take_step, take_termination
from aj_vocab.directions import LEVELS
from aj_vocab.seeding import component_rng



def _check_judges(judges, allowed) -> Dict[str, object]:
    judges = dict(judges or {})
    unknown = sorted(set(judges) - set(allowed))
    if unknown:
        raise ValueError(f'judges: unknown level(s) {unknown}; allowed: {list(allowed)}')
    for level, judge in judges.items():
        if judge is None:
            continue
        if getattr(judge, 'level', level) != level:
            raise ValueError(f'judges[{level!r}] is the judge of level {judge.level!r}')
    return {level: j for level, j in judges.items() if j is not None}


def _decide(judge, learner, proposal, verdicts: list) -> int:
    """[judge] -> the action passed on; the learner gets the verdict at once (Section III.A)."""
    if judge is None:
        return int(proposal.action)
    verdict = judge.decide(proposal)
    give_verdict(learner, verdict)
    verdicts.append(verdict)
    return int(verdict.judged)


class HierarchicalAgent:
    """Root -> strategist -> tactician (HAM, Fig. 5) with optional judges per level.

    ``judges`` maps 'tactician' / 'strategist' / 'root' to an ``aj_judge.level.LevelJudge``
    (or None). ``battery``: the battery model is on (root learns, strategist hands back after
    ``max_strategies`` strategies).
    """

    def __init__(self, configs: Optional[HierarchyConfig] = None, seed: int = 0,
                 judges: Optional[Dict[str, object]] = None, battery: bool = False):
        self.configs = (configs or HierarchyConfig()).validate()
        self.seed = int(seed)
        self.battery = bool(battery)
        c = self.configs
        self.tactician = Tactician(c.tactician, component_rng(seed, 'tactician'),
                                   report_gamma=c.strategist.sarsa.gamma)
        # The strategist's mask uses the tactician's subgoal test (one source of truth).
        strategist_config = dataclasses.replace(
            c.strategist, subgoal_range=c.tactician.range_thresholds[0],
            stationary_speed=c.tactician.stationary_speed,
            stationary_along=c.tactician.stationary_along)
        self.strategist = Strategist(strategist_config, component_rng(seed, 'strategist'),
                                     battery=self.battery)
        root_config = dataclasses.replace(c.root, full_battery=c.tactician.full_battery)
        self.root = Root(root_config, component_rng(seed, 'root'), battery=self.battery)
        self.judges = _check_judges(judges, LEVELS)
        self._judge_list = [self.judges[level] for level in LEVELS if level in self.judges]
        #: Terminations / hand-backs of the last tick (for recorders and tests).
        self.last_termination = None
        self.last_handback = None
        #: The tactician's proposal of the last tick (its `tactician/proposed`: tick, episode,
        #: the strategy it serves as `option`), None when the tick decided nothing.
        self.last_proposal = None
        self._closed = None  # episode whose done step was taken

    @property
    def learners(self) -> Dict[str, object]:
        return {'tactician': self.tactician, 'strategist': self.strategist, 'root': self.root}

    def act(self, tick: int, episode: int, obs, step) -> Tuple[Optional[int], List[object]]:
        """One tick of the protocol (module docstring); returns (cmd_k or None, verdicts)."""
        if step.done and self._closed == int(step.episode):
            return None, []  # the done step was already taken (end_episode)
        for judge in self._judge_list:  # 0. step events before any decision of tick k
            judge.on_step(step)
        verdicts: List[object] = []
        taken = take_step(self.tactician, obs, step)  # 1.
        self.last_termination = taken.status
        self.last_handback = None
        self.last_proposal = None
        option = strategy = value = None
        if taken.status is not None:  # 2.
            handback = take_termination(self.strategist, taken.status)
            self.last_handback = handback.status
            if handback.status is not None:
                top = take_handback(self.root, handback.status)
                if not top.ending:  # 3.
                    option = _decide(self.judges.get('root'), self.root,
                                     choose(self.root, obs, tick, episode), verdicts)
            if not handback.ending:
                given = option if handback.waits else None
                chosen = choose(self.strategist, obs, tick, episode, given)
                strategy = _decide(self.judges.get('strategist'), self.strategist, chosen,
                                   verdicts)
                value = chosen.value
        if taken.ending:
            self._closed = int(step.episode)
            return None, verdicts
        self.last_proposal = choose(self.tactician, obs, tick, episode, strategy, value)  # 4.
        command = _decide(self.judges.get('tactician'), self.tactician, self.last_proposal,
                          verdicts)
        return command, verdicts

    def end_episode(self, tick=None, episode=None, obs=None, step=None) -> None:
        """Close the episode.

        Given the episode's ``done`` step (the batch runner's call), this is ``act`` on it (the
        final updates and the judges' episode end), unless ``act`` already took it. Without
        it (an aborted episode) it only resets the per-episode state of every level. Tables and
        judge tables persist.
        """
        if step is not None and step.done:
            self.act(int(step.tick), int(step.episode), obs, step)
            return
        self._reset_levels()

    def _reset_levels(self) -> None:
        self.tactician.end_episode()
        self.strategist.end_episode()
        self.root.end_episode()

    def set_greedy(self, flag: bool) -> None:
        """Greedy evaluation: epsilon 0 and no learning at every level."""
        for learner in self.learners.values():
            learner.set_greedy(flag)

    def save(self, directory: Union[str, Path]) -> None:
        """Write ``q_tactician.npz``, ``q_strategist.npz``, ``q_root.npz`` into directory."""
        Path(directory).mkdir(parents=True, exist_ok=True)
        for level, learner in self.learners.items():
            learner.save(save_path(directory, level))

    def load(self, directory: Union[str, Path]) -> None:
        for level, learner in self.learners.items():
            learner.load(save_path(directory, level))


class _PrimitiveController:
    """Shared act() of the one-level actors (flat, random) with an optional tactician judge."""

    def __init__(self, agent, judge=None):
        self.agent = agent
        self.judges = _check_judges({'tactician': judge}, ('tactician',))
        self.judge = self.judges.get('tactician')
        #: The proposal of the last tick (as HierarchicalAgent.last_proposal; option NO_OPTION).
        self.last_proposal = None
        self._closed = None

    def act(self, tick: int, episode: int, obs, step) -> Tuple[Optional[int], List[object]]:
        if step.done and self._closed == int(step.episode):
            return None, []
        if self.judge is not None:
            self.judge.on_step(step)
        verdicts: List[object] = []
        self.last_proposal = None
        if take_step(self.agent, obs, step).ending:  # aj_agent.tick, the one level
            self._closed = int(step.episode)
            return None, verdicts
        self.last_proposal = choose(self.agent, obs, tick, episode)
        command = _decide(self.judge, self.agent, self.last_proposal, verdicts)
        return command, verdicts

    def end_episode(self, tick=None, episode=None, obs=None, step=None) -> None:
        """Close the episode: ``act`` on its done step (once), else just reset."""
        if step is not None and step.done:
            self.act(int(step.tick), int(step.episode), obs, step)
            return
        self.agent.end_episode()


class FlatController(_PrimitiveController):
    """Flat SARSA (Section V.B) with the controller interface; generator 'flat'."""

    def __init__(self, config: Optional[FlatConfig] = None, seed: int = 0, judge=None):
        super().__init__(FlatAgent(config or FlatConfig(), component_rng(seed, 'flat')), judge)

    def set_greedy(self, flag: bool) -> None:
        self.agent.set_greedy(flag)

    def save(self, directory) -> None:
        Path(directory).mkdir(parents=True, exist_ok=True)
        self.agent.save(save_path(directory, 'flat'))

    def load(self, directory) -> None:
        self.agent.load(save_path(directory, 'flat'))


class RandomController(_PrimitiveController):
    """Uniform random primitive actions (Section V.A); generator 'random'."""

    def __init__(self, seed: int = 0, judge=None):
        super().__init__(RandomAgent(component_rng(seed, 'random')), judge)

    def set_greedy(self, flag: bool) -> None:
        pass
