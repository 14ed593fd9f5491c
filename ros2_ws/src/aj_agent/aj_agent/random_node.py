"""The random actor as a node (paper Section V.A): a uniform primitive action every tick.

Thin wrapper: :class:`aj_agent.agents.RandomAgent` driven by :class:`aj_agent.sync.
PrimitiveDriver`; plumbing and parameters in :mod:`aj_agent.node_common`. Publishes
``tactician/proposed`` (the runner remaps it to ``cmd`` when unjudged).
"""

from aj_agent.agents import RandomAgent
from aj_agent.node_common import AgentNode, run
from aj_agent.sync import PrimitiveDriver
from aj_sim.seeding import component_rng


class RandomNode(AgentNode):
    """Random primitive actions; generator component_rng(seed, 'random')."""

    def __init__(self, **kwargs):
        super().__init__('random', **kwargs)

    def configure(self):
        # The random action ignores the readings, but the driver waits for the velocity of each
        # tick all the same: a restarted node then knows the latched step events from before
        # its start by their missing readings and skips them, as the learners do (aj_agent.sync).
        return PrimitiveDriver(RandomAgent(component_rng(self.seed, 'random')), self.judged,
                               self.mode == 'lockstep', needs=('velocity',))


def main(args=None):
    run(RandomNode, args)


if __name__ == '__main__':
    main()
