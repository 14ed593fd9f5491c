"""The executor of the recorder and the runner node: rclpy's EventsExecutor where it exists.

Measured on the shrl lockstep graph (README, Benchmarks): the single-threaded executor rebuilds
its wait set in Python for every message it takes, which cost the recorder about 1.7 ms of CPU
time per tick (a dozen messages) and the runner 0.8 ms (two); the EventsExecutor takes them in
C++ for about half of that. `AJ_EXECUTOR=single` forces the single-threaded executor.

Spin it with `spin_once()` in a loop, as the env node does: this rclpy's
`EventsExecutor.spin()` busy-loops without running callbacks, while `spin_once()` works.
"""

import os

#: Environment variable: 'single' forces rclpy's SingleThreadedExecutor.
EXECUTOR_ENV = 'AJ_EXECUTOR'


def make_executor(context=None):
    """An EventsExecutor on `context` (None: the default context), else, where this rclpy has
    none or $AJ_EXECUTOR is 'single', a SingleThreadedExecutor."""
    if os.environ.get(EXECUTOR_ENV, 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(context=context)
        except (ImportError, AttributeError, RuntimeError):
            pass
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor(context=context)
