"""The executor of the recorder and the runner node: rclpy's EventsExecutor where it exists.

Measured on the shrl lockstep graph (docs/benchmarks.md): the single-threaded executor rebuilds
its wait set in Python for every message it takes, which cost the recorder about 1.7 ms of CPU
time per tick (a dozen messages) and the runner 0.8 ms (two); the EventsExecutor takes them in
C++ for about half of that. `AJ_EXECUTOR=single` forces the single-threaded executor.

The choice itself is `aj_ros.node_main.make_executor`, shared with the env, agent and judge
nodes. Spin it with `spin_once()` in a loop, as the nodes do: this rclpy's
`EventsExecutor.spin()` busy-loops without running callbacks, while `spin_once()` works.
"""

from aj_ros import node_main
from aj_ros.node_main import EXECUTOR_ENV  # noqa: F401 - re-exported

__all__ = ['EXECUTOR_ENV', 'make_executor']


def make_executor(context=None):
    """An EventsExecutor on `context` (None: the default context), else, where this rclpy has
    none or $AJ_EXECUTOR is 'single', a SingleThreadedExecutor."""
    return node_main.make_executor('events', context)
