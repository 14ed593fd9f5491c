"""aj_ros.node_main.run: the executor each node asks for, and a stop signal that only ends the
spin loop (the context is shut down after it, never under a running executor).

Each case runs a tiny node through ``node_main.run`` in a fresh Python process (``run`` installs
signal handlers and uses the default context) with a ROS_DOMAIN_ID of its own.
"""

import os
import subprocess
import sys
import textwrap

import pytest

import rclpy  # noqa: E402,F401  (missing rclpy fails the module: these tests need it)

# every test on a ROS_DOMAIN_ID of its own (the root conftest's `ros_domain`)
pytestmark = pytest.mark.usefixtures('ros_domain')

SCRIPT = textwrap.dedent('''
    import os, signal, sys, time
    import rclpy
    from rclpy.node import Node
    from aj_ros import node_main

    SIGNAL = getattr(signal, sys.argv[1])

    class Probe(Node):
        def __init__(self):
            super().__init__('probe')
            self.calls = 0
            self.create_timer(0.01, self.tick)

        def tick(self):
            self.calls += 1
            if self.calls == 3:
                os.kill(os.getpid(), SIGNAL)
                time.sleep(0.3)  # rclpy's own handler would shut the context down by now
                print('ok after signal:', rclpy.ok(), flush=True)

        def destroy_node(self):
            print('calls:', self.calls, 'ok at destroy:', rclpy.ok(), flush=True)
            super().destroy_node()

    def spun_with(kind):
        real = node_main.make_executor
        def make(k='events', context=None):
            executor = real(k, context)
            print('executor:', type(executor).__name__, flush=True)
            return executor
        node_main.make_executor = make

    spun_with(sys.argv[2])
    node_main.run(Probe, executor=sys.argv[2])
    print('ok after run:', rclpy.ok(), flush=True)
''')


def run_probe(signame, executor, tmp_path, **env_extra):
    script = tmp_path / 'probe.py'
    script.write_text(SCRIPT)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
               **env_extra)
    return subprocess.run([sys.executable, str(script), signame, executor], env=env,
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize('signame', ['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('executor', ['events', 'single'])
def test_a_stop_signal_ends_the_loop_and_then_the_context(signame, executor, tmp_path):
    out = run_probe(signame, executor, tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert 'Traceback' not in out.stderr, out.stderr
    lines = out.stdout.splitlines()
    # The callback that got the signal ran to its end, the context still up: a take cannot
    # fail under the executor because a signal shut rclpy down.
    assert 'ok after signal: True' in lines, out.stdout
    # No callback after the one that got the signal (at most one spin_once finishing), the node
    # destroyed before the context is shut down, and shut down at the end.
    assert any(line.startswith('calls: ') and line.endswith('ok at destroy: True')
               for line in lines), out.stdout
    assert int(lines[-2].split()[1]) <= 4, out.stdout
    assert lines[-1] == 'ok after run: False', out.stdout
    expected = 'EventsExecutor' if executor == 'events' else 'SingleThreadedExecutor'
    assert f'executor: {expected}' in lines, out.stdout


def test_aj_executor_single_switches_every_node_back(tmp_path):
    out = run_probe('SIGINT', 'events', tmp_path, AJ_EXECUTOR='single')
    assert out.returncode == 0, out.stdout + out.stderr
    assert 'executor: SingleThreadedExecutor' in out.stdout.splitlines(), out.stdout


def test_an_unknown_executor_is_refused():
    from aj_ros import node_main
    with pytest.raises(ValueError, match='executor: must be one of events, single'):
        node_main.make_executor('multi')


def test_the_judge_asks_for_the_single_threaded_executor():
    """Its SetBool service crashes this rclpy's EventsExecutor (fixed in rclpy 7.1.11)."""
    import inspect
    import aj_judge  # noqa: F401  (missing: an error, not a skip)
    from aj_judge.ros import judge_node
    assert "executor='single'" in inspect.getsource(judge_node.main)



STUCK = textwrap.dedent('''
    import os, signal, sys, time
    from rclpy.node import Node
    from aj_ros import node_main
    node_main.SHUTDOWN_GRACE = float(sys.argv[1])

    class Stuck(Node):
        def __init__(self):
            super().__init__('stuck')
            self.create_timer(0.05, lambda: os.kill(os.getpid(), signal.SIGTERM))

        def destroy_node(self):
            print('destroying', flush=True)
            time.sleep(3600)  # a shutdown that never finishes

    node_main.run(Stuck, name='stuck')
''')


def test_a_shutdown_that_hangs_ends_after_the_grace_with_an_error_line(tmp_path):
    """A node whose clean shutdown hangs exits SHUTDOWN_GRACE s after the stop signal (status
    1, one error line), so a runner killed with SIGKILL leaves no orphan behind."""
    import time
    script = tmp_path / 'stuck.py'
    script.write_text(STUCK)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, str(script), '1.5'], env=env, capture_output=True,
                         text=True, timeout=60)
    took = time.monotonic() - t0
    assert out.returncode == 1, out.stdout + out.stderr
    assert 'destroying' in out.stdout
    assert ('error: stuck: the clean shutdown did not finish 1.5 s after the stop signal; '
            'exiting') in out.stderr.splitlines(), out.stderr
    assert took < 30, took
