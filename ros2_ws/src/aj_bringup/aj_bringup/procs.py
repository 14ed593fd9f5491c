"""Start, watch and stop the node processes of a graph (what a launch file does), no rclpy.

Each node is a real executable found where `ros2 run` looks (`<prefix>/lib/<package>/<name>`,
through the ament index), started with `--ros-args` (namespace, node name, parameter file,
remaps) and its output sent to `<log_dir>/<name>.log`.

Each node runs in a session of its own (a Ctrl-C at the terminal reaches only the runner, which
stops the nodes in order, the recorder last) and, on Linux, is sent SIGTERM by the kernel when
the process that started it dies (prctl PR_SET_PDEATHSIG): a runner killed with SIGKILL, or a
test that times out, leaves no orphaned graph behind, and the recorder closes its bag. (The
kernel watches the *thread* that started the node: start a group from a thread that lives as
long as the group, as the runner's main thread does.)
"""

import collections
import ctypes
import dataclasses
import functools
import os
import signal
import subprocess
import time
from typing import Optional


#: prctl(2) option: the signal a child gets when its parent dies (linux/prctl.h).
PR_SET_PDEATHSIG = 1
#: The signal a node gets when the runner dies: a clean shutdown (the recorder closes the bag).
PARENT_DEATH_SIGNAL = signal.SIGTERM


def _load_prctl():
    """libc's prctl, resolved once in the parent (nothing is looked up after fork)."""
    if not os.uname().sysname == 'Linux':
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong,
                      ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    return prctl


_PRCTL = _load_prctl()


def die_with_parent(parent: int) -> None:
    """Ask the kernel for PARENT_DEATH_SIGNAL when the parent dies (Linux; elsewhere nothing);
    exit at once if `parent` died already. Only async-signal-safe work: it runs after fork
    (a preexec_fn) and as the pool workers' initializer (aj_bringup.backends)."""
    if _PRCTL is not None:
        _PRCTL(PR_SET_PDEATHSIG, int(PARENT_DEATH_SIGNAL), 0, 0, 0)
    if os.getppid() != parent:
        os._exit(1)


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


def cpu_seconds(pid: Optional[int]) -> Optional[float]:
    """CPU time (user + system) of process `pid` [s] from /proc/<pid>/stat; None if unknown."""
    if pid is None:
        return None
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS
    except (OSError, IndexError, ValueError):
        return None


_CLOCK_TICKS = os.sysconf('SC_CLK_TCK') if hasattr(os, 'sysconf') else 100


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
            preexec = None if _PRCTL is None else functools.partial(die_with_parent, os.getpid())
            self.process = subprocess.Popen(self.spec.command(), stdout=log,
                                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                            env=self.env, start_new_session=True,
                                            preexec_fn=preexec)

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

    def cpu_seconds(self) -> Optional[float]:
        """CPU time (user + system) the running process has used [s]; None when it is not
        running or the system has no /proc."""
        return cpu_seconds(self.pid) if self.poll() is None else None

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
