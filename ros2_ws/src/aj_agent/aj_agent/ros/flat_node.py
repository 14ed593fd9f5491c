"""The flat SARSA actor as a node (paper Section V.B, Eq. 3).

Thin wrapper: :class:`aj_agent.flat_agent.FlatAgent` driven by :class:`aj_agent.sync.
PrimitiveDriver`; plumbing and parameters in :mod:`aj_agent.ros.node_common` (the FlatConfig
fields: alpha, gamma, epsilon, range_thresholds, velocity_magnitudes). Subscribes ``scan``,
``velocity``, ``step`` (and ``tactician/verdict`` when judged); publishes
``tactician/proposed``.
"""

from aj_agent.configs import FlatConfig
from aj_agent.flat_agent import FlatAgent
from aj_agent.ros.node_common import AgentNode, declare_config, run
from aj_agent.sync import PrimitiveDriver
from aj_vocab.seeding import component_rng


class FlatNode(AgentNode):
    """Flat SARSA; generator component_rng(seed, 'flat')."""

    def __init__(self, **kwargs):
        super().__init__('flat', **kwargs)

    def configure(self):
        self.config = declare_config(self, FlatConfig)
        return PrimitiveDriver(FlatAgent(self.config, component_rng(self.seed, 'flat')),
                               self.judged, self.mode == 'lockstep')

    def describe(self) -> str:
        c = self.config.sarsa
        return f', alpha {c.alpha} gamma {c.gamma} epsilon {c.epsilon}'


def main(args=None):
    run(FlatNode, args)


if __name__ == '__main__':
    main()
