"""The tactician as a node (HAM tactician, paper Fig. 9c): enacts the active strategy.

Thin wrapper: :class:`aj_agent.tactician.Tactician` driven by
:class:`aj_agent.sync.TacticianDriver`; plumbing and parameters in
:mod:`aj_agent.ros.node_common` (the TacticianConfig fields, plus ``report_gamma``: the
strategist's gamma, with which the reward of a strategy is discounted in its status).
Subscribes ``scan``, ``velocity``, ``recharge``, ``step``, ``strategy`` (and
``tactician/verdict`` when judged); publishes ``tactician/proposed`` and ``tactician/status``
(the end of a strategy, or "none active" at tick 0).
"""

import math

from aj_agent.configs import StrategistConfig, TacticianConfig
from aj_agent.ros.node_common import AgentNode, declare, declare_config, run
from aj_agent.sync import TacticianDriver
from aj_agent.tactician import Tactician
from aj_vocab.seeding import component_rng


class TacticianNode(AgentNode):
    """The tactician; generator component_rng(seed, 'tactician')."""

    has_status = True

    def __init__(self, **kwargs):
        super().__init__('tactician', **kwargs)

    def configure(self):
        self.config = declare_config(self, TacticianConfig)
        report_gamma = declare(self, 'report_gamma', StrategistConfig().sarsa.gamma,
                               "the strategist's gamma: discount of the reward reported at "
                               'the end of a strategy [-]')
        core = Tactician(self.config, component_rng(self.seed, 'tactician'), report_gamma)
        return TacticianDriver(core, self.judged, self.mode == 'lockstep')

    def subscribe_inputs(self, option_type) -> None:
        self.subscribe(option_type, 'strategy', self._on_strategy)

    def _on_strategy(self, msg) -> None:
        if msg.terminated:
            return  # not a choice
        value = None if math.isnan(msg.value) else float(msg.value)
        self._emit(self.driver.on_strategy(int(msg.option), int(msg.tick), int(msg.episode),
                                           value))

    def describe(self) -> str:
        c = self.config
        return (f', alpha {c.sarsa.alpha} gamma {c.sarsa.gamma} step cap {c.step_cap}, '
                f'ranges {list(c.range_thresholds)} m')


def main(args=None):
    run(TacticianNode, args)


if __name__ == '__main__':
    main()
