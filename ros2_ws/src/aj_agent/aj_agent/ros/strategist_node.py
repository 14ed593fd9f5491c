"""The strategist as a node (HAM strategist, paper Fig. 9b): chooses strategies.

Thin wrapper: :class:`aj_agent.strategist.Strategist` driven by
:class:`aj_agent.sync.StrategistDriver`; plumbing and parameters in
:mod:`aj_agent.ros.node_common` (the StrategistConfig fields and ``battery``).
``subgoal_range`` and ``stationary_speed`` must be the tactician's (its first range threshold
and its stationary speed): the parameter file gives both nodes the same values. Subscribes
``scan``, ``velocity``, ``recharge``, ``step``, ``tactician/status``, ``root_option`` (and
``strategist/verdict`` when judged); publishes ``strategist/proposed`` (remapped to
``strategy`` when unjudged) and ``strategist/status`` (hand-backs to the root).
"""

import dataclasses

from aj_agent.configs import StrategistConfig, TacticianConfig
from aj_agent.ros.node_common import AgentNode, declare, declare_config, run
from aj_agent.strategist import Strategist
from aj_agent.sync import StrategistDriver
from aj_vocab.seeding import component_rng

#: The defaults of the mask's subgoal test are the tactician's defaults.
DEFAULTS = dataclasses.replace(StrategistConfig(),
                               subgoal_range=TacticianConfig().range_thresholds[0],
                               stationary_speed=TacticianConfig().stationary_speed,
                               stationary_along=TacticianConfig().stationary_along)


class StrategistNode(AgentNode):
    """The strategist; generator component_rng(seed, 'strategist')."""

    topic_level = 'strategist'
    proposal_kind = 'option'
    option_level = 'strategist'
    has_status = True
    timer_driven = False

    def __init__(self, **kwargs):
        super().__init__('strategist', **kwargs)

    def configure(self):
        self.battery = declare(self, 'battery', False, 'battery model on: hand back to the '
                               'root after max_strategies strategies [-]')
        self.config = declare_config(self, StrategistConfig, DEFAULTS)
        core = Strategist(self.config, component_rng(self.seed, 'strategist'), self.battery)
        return StrategistDriver(core, self.judged, self.mode == 'lockstep')

    def subscribe_inputs(self, option_type) -> None:
        def on_root_option(msg):
            if not msg.terminated:
                self._emit(self.driver.on_root_option(int(msg.option), int(msg.tick),
                                                      int(msg.episode)))
        self.subscribe(option_type, 'tactician/status', self._on_lower_status)
        self.subscribe(option_type, 'root_option', on_root_option)

    def describe(self) -> str:
        c = self.config
        return f', battery {self.battery}, alpha {c.sarsa.alpha} gamma {c.sarsa.gamma}'


def main(args=None):
    run(StrategistNode, args)


if __name__ == '__main__':
    main()
