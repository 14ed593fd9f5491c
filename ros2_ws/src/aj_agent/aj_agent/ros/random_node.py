"""The random actor as a node (paper Section V.A): a uniform primitive action every tick.

Thin wrapper: :class:`aj_agent.random_agent.RandomAgent` driven by :class:`aj_agent.sync.
PrimitiveDriver`; plumbing and parameters in :mod:`aj_agent.ros.node_common`. Publishes
``tactician/proposed`` (the runner remaps it to ``cmd`` when unjudged).
"""

from aj_agent.ros.node_common import AgentNode, run
from aj_agent.random_agent import RandomAgent
from aj_agent.sync import TICK_MARKER, PrimitiveDriver
from aj_vocab.seeding import component_rng


class RandomNode(AgentNode):
    """Random primitive actions; generator component_rng(seed, 'random')."""

    learns = False

    def __init__(self, **kwargs):
        super().__init__('random', **kwargs)

    def configure(self):
        # The random action ignores the readings; the driver waits for one per tick all the
        # same, so that a restart skips the latched history as the learners do.
        return PrimitiveDriver(RandomAgent(component_rng(self.seed, 'random')), self.judged,
                               self.mode == 'lockstep', needs=TICK_MARKER)


def main(args=None):
    run(RandomNode, args)


if __name__ == '__main__':
    main()
