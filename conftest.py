"""Shared pytest fixtures: DDS isolation for every test that starts ROS processes.

Each test gets a ROS_DOMAIN_ID of its own (derived from the run's base domain and a counter), so
graph tests of one run cannot hear each other or a second run on the same machine. Discovery is
limited to loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST plus the Fast DDS profile that
ros2_ws/activate.sh selects).
"""

import importlib.util
import itertools
import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
ROOT = os.path.dirname(os.path.abspath(__file__))
os.environ.setdefault('AJ_ROOT', ROOT)
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE',
                      os.path.join(ROOT, 'config', 'fastdds_localhost.xml'))

# Domains 1..232 are valid for Fast DDS; a run uses a window of 40 starting at its base.
_BASE = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
_counter = itertools.count()


def next_domain_id() -> int:
    """Return a fresh domain id for one test, inside this run's window."""
    return 1 + (_BASE + next(_counter) * 7) % 200


@pytest.fixture
def ros_domain(monkeypatch):
    """Give the test (and every process it starts) its own ROS_DOMAIN_ID."""
    domain = next_domain_id()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return domain


@pytest.fixture
def built(request):
    """Fail (never skip) a node test whose executables are not built or whose workspace is not
    activated. The test module lists its executables in EXECUTABLES (paths)."""
    missing = [str(path) for path in request.module.EXECUTABLES if not os.access(path, os.X_OK)]
    if missing:
        pytest.fail(f'not built: {", ".join(missing)}: run `make build`', pytrace=False)
    install = os.path.join(ROOT, 'ros2_ws', 'install')
    if importlib.util.find_spec('rclpy') is None or \
            install not in os.environ.get('AMENT_PREFIX_PATH', ''):
        pytest.fail('the workspace is not activated (rclpy, AMENT_PREFIX_PATH): run '
                    '`. ros2_ws/activate.sh`', pytrace=False)
