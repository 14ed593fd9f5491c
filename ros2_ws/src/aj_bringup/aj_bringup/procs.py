"""Start, watch and stop the node processes of a graph (what a launch file does), no rclpy.

Each node is a real executable found where `ros2 run` looks (`<prefix>/lib/<package>/<name>`,
through the ament index), started with `--ros-args` (namespace, node name, parameter file,
remaps) and its output sent to `<log_dir>/<name>.log`.
"""

import collections
import dataclasses
import os
import signal
import subprocess
import time
from typing import Optional


def executable(package: str, name: str) -> str:
    """Path of a node executable, as `ros2 run package name` finds it."""
    from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise FileNotFoundError(f'package {package!r} not found on the ament index '
                                f'(source ros2_ws/activate.sh)') from None
    path = os.path.join(prefix, 'lib', package, name)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'no executable {name!r} in package {package!r}: {path}')
    return path


@dataclasses.dataclass
class NodeSpec:
    """One node of the graph."""

    #: Node name (also the log file name).
    name: str
    package: str
    executable: str
    #: Namespace, e.g. '/aj'.
    namespace: str = '/aj'
    #: Parameter file (YAML, ros__parameters) passed with --params-file.
    params_file: Optional[str] = None
    #: Extra `-p name:=value` parameters.
    params: dict = dataclasses.field(default_factory=dict)
    #: Topic remaps {'from': 'to'}.
    remaps: dict = dataclasses.field(default_factory=dict)
    #: Start this node again when it dies (the runner's --respawn).
    respawn: bool = False

    def command(self) -> list:
        cmd = [executable(self.package, self.executable), '--ros-args',
               '-r', f'__ns:={self.namespace}', '-r', f'__node:={self.name}']
        if self.params_file:
            cmd += ['--params-file', self.params_file]
        for key, value in self.params.items():
            cmd += ['-p', f'{key}:={_param_text(value)}']
        for src, dst in self.remaps.items():
            cmd += ['-r', f'{src}:={dst}']
        return cmd


def _param_text(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


class NodeProcess:
    """A running node: its process, its log, its exit code."""

    def __init__(self, spec: NodeSpec, log_dir: str, env: Optional[dict] = None):
        self.spec = spec
        self.log_path = os.path.join(log_dir, f'{spec.name}.log')
        self.env = env
        self.restarts = 0
        self.process: Optional[subprocess.Popen] = None

    def start(self) -> None:
        with open(self.log_path, 'ab') as log:
            self.process = subprocess.Popen(self.spec.command(), stdout=log,
                                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                            env=self.env, start_new_session=True)

    @property
    def pid(self) -> Optional[int]:
        return None if self.process is None else self.process.pid

    def poll(self) -> Optional[int]:
        return None if self.process is None else self.process.poll()

    def signal(self, signum) -> None:
        if self.process is not None and self.process.poll() is None:
            try:
                self.process.send_signal(signum)
            except ProcessLookupError:
                pass

    def tail(self, lines: int = 10) -> list:
        """Last lines of the node's log."""
        try:
            with open(self.log_path, 'rb') as f:
                return [line.decode(errors='replace').rstrip('\n')
                        for line in collections.deque(f, maxlen=lines)]
        except OSError:
            return []


class NodeGroup:
    """The processes of one graph: started in order, stopped together."""

    def __init__(self, specs: list, log_dir: str, env: Optional[dict] = None):
        os.makedirs(log_dir, exist_ok=True)
        self.nodes = [NodeProcess(spec, log_dir, env) for spec in specs]

    def __getitem__(self, name: str) -> NodeProcess:
        for node in self.nodes:
            if node.spec.name == name:
                return node
        raise KeyError(name)

    def start(self) -> None:
        for node in self.nodes:
            node.start()

    def dead(self) -> list:
        """Nodes that have exited, as (node, exit code)."""
        return [(node, code) for node in self.nodes if (code := node.poll()) is not None]

    def stop(self, timeout: float = 10.0, last: tuple = ()) -> dict:
        """SIGINT every node (those named in `last` after the others have exited), then
        SIGTERM and SIGKILL what is still running. Return {name: exit code}."""
        first = [n for n in self.nodes if n.spec.name not in last]
        second = [n for n in self.nodes if n.spec.name in last]
        for group in (first, second):
            for node in group:
                node.signal(signal.SIGINT)
            _wait(group, timeout)
            for node in group:
                node.signal(signal.SIGTERM)
            _wait(group, 3.0)
            for node in group:
                node.signal(signal.SIGKILL)
            _wait(group, 3.0)
        return {node.spec.name: node.poll() for node in self.nodes}


def _wait(nodes: list, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(n.poll() is None for n in nodes):
        time.sleep(0.05)
