"""The root as a node (HAM root, paper Fig. 9a): explore or recharge.

Thin wrapper: :class:`aj_agent.root.Root` driven by :class:`aj_agent.sync.RootDriver`;
plumbing and parameters in :mod:`aj_agent.ros.node_common` (the RootConfig fields and
``battery``). Subscribes ``recharge``, ``step`` (battery level), ``strategist/status`` (and
``root/verdict`` when judged); publishes ``root/proposed`` (remapped to ``root_option`` when
unjudged). Without the battery model it proposes EXPLORE at the start of every episode.
"""

from aj_agent.configs import RootConfig
from aj_agent.ros.node_common import AgentNode, declare, declare_config, run
from aj_agent.root import Root
from aj_agent.sync import RootDriver
from aj_vocab.seeding import component_rng


class RootNode(AgentNode):
    """The root; generator component_rng(seed, 'root')."""

    topic_level = 'root'
    proposal_kind = 'option'
    option_level = 'root'
    timer_driven = False

    def __init__(self, **kwargs):
        super().__init__('root', **kwargs)

    def configure(self):
        self.battery = declare(self, 'battery', False, 'battery model on: choose between '
                               'exploring and recharging (else always explore) [-]')
        self.config = declare_config(self, RootConfig)
        core = Root(self.config, component_rng(self.seed, 'root'), self.battery)
        return RootDriver(core, self.judged, self.mode == 'lockstep')

    def subscribe_inputs(self, option_type) -> None:
        self.subscribe(option_type, 'strategist/status', self._on_lower_status)

    def describe(self) -> str:
        return f', battery {self.battery}'


def main(args=None):
    run(RootNode, args)


if __name__ == '__main__':
    main()
