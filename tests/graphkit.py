"""Helpers for the tests that start processes (every test may import it: pytest.ini puts tests/
on the path): start `aj run` or a NodeGroup, find and break its node processes, stop a child
process, read what they left behind (the reliability tests of issue 8 first).

Node processes are found through /proc by their command line (`__node:=<name>` plus the run's
own parameter file, so two runs on one machine never mix). Only `probe_node` imports rclpy, when
it is called.
"""

import csv
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import threading
import time

ROOT = Path(__file__).resolve().parents[1]
EPISODE_SUMMARY = re.compile(r'(\d+) episodes done \((\d+) step events\).*commands: (\d+) stale '
                             r'dropped, (\d+) rejected, (\d+) ticks held after a timeout')


def aj(*args, timeout=180, env=None) -> subprocess.CompletedProcess:
    """Run the `aj` command line to its end."""
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, env=env)


def graph_equals_batch(tmp_path: Path, flag: str, path: str, compared: str) -> None:
    """A lockstep shrl graph run with the settings file `path` (`flag` is --agent-config or
    --sim-config) writes the same run files as its in-process twin, and `compared` differs from
    a run without the file (so the settings really reach the run)."""
    import filecmp
    common = ['--episodes', '2', '--seed', '4', '--max-steps', '300', flag, path]
    run = aj('run', 'shrl', *common, '--out', tmp_path / 'graph', '--no-record', timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    batch = aj('experiment', 'shrl', *common, '--trials', '1', '--workers', '1',
               '--out', tmp_path / 'batch', timeout=600)
    assert batch.returncode == 0, batch.stdout + batch.stderr
    for name in ('episodes.csv', 'collisions.csv', 'judge.csv'):
        a, b = tmp_path / 'graph' / name, tmp_path / 'batch' / 'trial_1' / name
        assert filecmp.cmp(a, b, shallow=False), f'{name} differs'
    default = aj('experiment', 'shrl', *common[:-2], '--trials', '1', '--workers', '1',
                 '--out', tmp_path / 'default', timeout=600)
    assert default.returncode == 0, default.stdout + default.stderr
    assert (tmp_path / 'default' / 'trial_1' / compared).read_text() != \
        (tmp_path / 'graph' / compared).read_text()


def refuses_settings_file(tmp_path: Path, command: str, flag: str, text: str,
                          needle: str) -> str:
    """`aj COMMAND shrl FLAG FILE` with a file holding `text` exits 2 with one `error:` line
    that names the file and contains `needle`; returns that line."""
    bad = tmp_path / 'settings.yaml'
    bad.write_text(text)
    out = aj(command, 'shrl', flag, bad, '--episodes', '1')
    assert out.returncode == 2, out.stdout + out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: '), out.stderr
    assert str(bad) in lines[0] and needle in lines[0], lines[0]
    return lines[0]


def child_env(**extra) -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    env.update({k: str(v) for k, v in extra.items()})
    return env


def stop_process(proc: subprocess.Popen, timeout: float = 10.0) -> int:
    """Stop a child process as Ctrl-C would: SIGINT, and SIGKILL if it still runs `timeout` s
    later (a process that has exited already is left alone). Return its exit code."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


class AjRun:
    """`aj run ...` as a subprocess; its output (stdout + stderr) collected line by line."""

    def __init__(self, *args, out: Path, env=None):
        self.out = Path(out)
        self.params_file = str((self.out / 'params.yaml').resolve())
        self.lines: list[str] = []
        self.started = time.monotonic()
        self.proc = subprocess.Popen([sys.executable, '-m', 'aj_bringup.cli', 'run',
                                      *map(str, args), '--out', str(self.out)], cwd=ROOT,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, env=env or child_env())
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip('\n'))

    @property
    def output(self) -> str:
        return '\n'.join(self.lines)

    def wait_for(self, pattern: str, timeout: float) -> re.Match:
        """Wait until a line of output matches `pattern` (regex); fail on exit or timeout."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        seen = 0
        while time.monotonic() < deadline:
            lines = list(self.lines)
            for line in lines[seen:]:
                if m := regex.search(line):
                    return m
            seen = len(lines)
            if self.proc.poll() is not None and len(self.lines) == seen:
                self._reader.join(1.0)
                if len(self.lines) == seen:
                    raise AssertionError(f'aj run exited ({self.proc.returncode}) before '
                                         f'{pattern!r}:\n{self.output}')
            time.sleep(0.02)
        raise AssertionError(f'no {pattern!r} after {timeout} s:\n{self.output}')

    def wait(self, timeout: float) -> int:
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(10)
            raise AssertionError(f'aj run still running after {timeout} s:\n{self.output}')
        self._reader.join(5.0)
        return code

    def pids(self) -> dict:
        return node_pids(self.params_file)

    def kill(self, name: str, sig=signal.SIGKILL, timeout: float = 20.0) -> int:
        """Send `sig` to node `name` (waits until its process exists); return its pid."""
        deadline = time.monotonic() + timeout
        while (pid := self.pids().get(name)) is None:
            assert time.monotonic() < deadline, f'no process of node {name!r}:\n{self.output}'
            time.sleep(0.05)
        os.kill(pid, sig)
        return pid

    def log(self, name: str) -> str:
        path = self.out / 'logs' / f'{name}.log'
        return path.read_text(errors='replace') if path.exists() else ''

    def close(self) -> None:
        """Kill what is left (a failed test must not leave processes behind)."""
        stop_process(self.proc, 20)
        kill_nodes(self.params_file)


def _cmdline(pid: str) -> list:
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as f:
            return f.read().decode(errors='replace').split('\0')
    except OSError:
        return []


def node_pids(params_file: str) -> dict:
    """{node name: pid} of the live node processes started with this parameter file."""
    found = {}
    for pid in filter(str.isdigit, os.listdir('/proc')):
        args = _cmdline(pid)
        if params_file not in args:
            continue
        for arg in args:
            if arg.startswith('__node:='):
                if _state(pid) not in ('Z', 'X', None):
                    found[arg.split(':=', 1)[1]] = int(pid)
    return found


def _state(pid) -> str | None:
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().rsplit(')', 1)[1].split()[0]
    except (OSError, IndexError):
        return None


def kill_nodes(params_file: str) -> None:
    for pid in node_pids(params_file).values():
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def rss_kb(pid: int) -> int | None:
    """Resident set size of a process [kB] (VmRSS), None once it is gone."""
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of a process so far [s]."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def episodes(path: Path) -> list:
    """Rows of an episodes.csv as dicts."""
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def env_summary(log: str) -> dict | None:
    """The env node's final line: episodes, step events, stale, rejected, held."""
    m = EPISODE_SUMMARY.search(log)
    if m is None:
        return None
    keys = ('episodes', 'step_events', 'stale', 'rejected', 'held')
    return dict(zip(keys, map(int, m.groups())))


def probe_node(name: str):
    """A test's own rclpy node in namespace /aj, on a context and executor of its own:
    (node, executor, close). The caller adds its publishers and subscriptions."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    context = Context()
    rclpy.init(context=context, args=['--ros-args', '-r', '__ns:=/aj'])
    node = rclpy.create_node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def close():
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return node, executor, close


def wait_until(predicate, timeout: float, period: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return bool(predicate())


class MemoryLog:
    """Resident size of processes sampled over a run: {name: [(t, kB), ...]}."""

    def __init__(self, pids: dict):
        self.pids = dict(pids)
        self.samples = {name: [] for name in pids}
        self.t0 = time.monotonic()

    def sample(self) -> None:
        t = time.monotonic() - self.t0
        for name, pid in self.pids.items():
            kb = rss_kb(pid)
            if kb is not None:
                self.samples[name].append((t, kb))

    def growth(self, name: str) -> tuple:
        """(first-third median, last-third median, growth) of a process [MB], and growth [%]."""
        import statistics
        values = [kb / 1024.0 for _, kb in self.samples[name]]
        third = max(1, len(values) // 3)
        first = statistics.median(values[:third])
        last = statistics.median(values[-third:])
        return first, last, last - first, 100.0 * (last - first) / first

    def report(self) -> str:
        parts = []
        for name in self.samples:
            first, last, mb, pct = self.growth(name)
            parts.append(f'{name} {first:.1f} -> {last:.1f} MB ({mb:+.1f} MB, {pct:+.1f} %, '
                         f'{len(self.samples[name])} samples)')
        return '; '.join(parts)


def figures(line: str) -> None:
    """Print one line of measured figures (shown with `pytest -s` or in -rA output)."""
    print(f'[figures] {line}', flush=True)


class Graph:
    """The node graph of a RunSpec started piece by piece in this process: the parameter file
    of `aj run` (graph.graph_params, optionally edited), the node processes
    (procs.NodeGroup) and the runner node (aj_bringup.ros.runner.Runner) that counts the step
    events."""

    def __init__(self, spec, run_dir: Path, record: bool = True, edit=None, out=None):
        import io
        import yaml
        from aj_bringup import graph
        from aj_bringup.procs import NodeGroup
        from aj_bringup.ros.runner import Runner
        self.spec = spec.validate()
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.bag_dir = self.run_dir / 'bag' if record else None
        self.params_file = str((self.run_dir / 'params.yaml').resolve())
        specs = graph.graph_nodes(self.spec, self.params_file,
                                  None if self.bag_dir is None else str(self.bag_dir))
        self.params = graph.graph_params(self.spec,
                                         None if self.bag_dir is None else str(self.bag_dir),
                                         graph.step_subscriber_count(specs))
        if edit is not None:
            edit({name.rsplit('/', 1)[1]: section['ros__parameters']
                  for name, section in self.params.items()})
        with open(self.params_file, 'w') as f:
            yaml.safe_dump(self.params, f, sort_keys=True)
        self.group = NodeGroup(specs, str(self.run_dir / 'logs'), env=graph._child_env())
        self.out = out if out is not None else io.StringIO()
        self.runner = Runner(self.spec, self.group, graph.NAMESPACE, out=self.out)
        self.codes = None

    @property
    def names(self) -> list:
        return [node.spec.name for node in self.group.nodes]

    def start(self, *names) -> None:
        for name in names or self.names:
            self.group[name].start()

    def spin(self, seconds: float) -> None:
        """Spin the runner for `seconds`, checking only the nodes already started."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.runner.spin(0.02)
            self._check()

    def _check(self) -> None:
        for node in self.group.nodes:
            code = node.poll()
            if code is not None:
                raise AssertionError(f'node {node.spec.name!r} exited with {code}: '
                                     + '\n'.join(node.tail(10)))

    def run(self, timeout: float, every=None, period: float = 1.0, until=None) -> float:
        """Spin until the runner has its episodes (or `until()` is true); call `every()` each
        `period` s. Return the wall time taken [s]."""
        t0 = time.monotonic()
        next_call = t0
        until = until or self.runner.done
        while not until():
            assert time.monotonic() - t0 < timeout, (
                f'run not done after {timeout} s: {self.runner.ticks} step events;\n'
                + self.out.getvalue())
            self.runner.spin(0.02)
            self._check()
            if every is not None and time.monotonic() >= next_call:
                every()
                next_call += period
        return time.monotonic() - t0

    def finish(self) -> list:
        """Let the recorder take the last messages, stop every node (recorder last), write the
        run folder; return the paths written."""
        from aj_bringup import graph
        graph.settle(self.runner, 1.0)
        self.close()
        return self.runner.metrics.write(str(self.run_dir), meta=self.spec.meta())

    def close(self) -> None:
        if self.codes is None:
            self.codes = self.group.stop(last=('recorder',))
            self.runner.close()

    def log(self, name: str) -> str:
        path = self.run_dir / 'logs' / f'{name}.log'
        return path.read_text(errors='replace') if path.exists() else ''

    def pids(self) -> dict:
        return {node.spec.name: node.pid for node in self.group.nodes
                if node.pid is not None and node.poll() is None}


def linear_message_count(mcap_file: Path) -> int:
    """Messages in the complete records of an MCAP file read front to back with the `mcap`
    package (an independent reader; no index, no footer needed): a truncated last chunk ends
    the count."""
    from mcap.exceptions import McapError
    from mcap.records import Message
    from mcap.stream_reader import StreamReader
    count = 0
    with open(mcap_file, 'rb') as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Message):
                    count += 1
        except Exception as exc:  # noqa: BLE001 - any error here is the unfinished end
            assert isinstance(exc, (McapError, EOFError, ValueError, OSError)) or \
                type(exc).__module__ == 'struct', repr(exc)
    return count
