"""Issue 16 on real processes: a `dask scheduler` and two `dask worker`s on 127.0.0.1 (free
ports, no dashboard), started and stopped here. A sweep on them gives the local pool's table
and run folders; a worker killed mid-sweep costs nothing; a killed client resumes."""

import filecmp
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aj_bringup.sweep import run_sweep
from aj_analysis.sweep_report import TABLE_CSV

ROOT = Path(__file__).resolve().parents[1]
SPEC = """name: cluster
preset: shrl
world: {world}
episodes: 2
max_steps: {steps}
seed: 2
seeds: 2
axes:
  judge.tactician.phi: [0.3, 0.95]
  judge.tactician.rho: [1.5, 4.0]
"""
FILES = ('episodes.csv', 'collisions.csv', 'judge.csv')


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def start(args, log):
    return subprocess.Popen([sys.executable, '-m', 'dask', *args], stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


def stop(proc, sig=signal.SIGTERM):
    if proc.poll() is None:
        os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=20)


class Cluster:
    def __init__(self, folder: Path):
        self.folder = folder
        self.port = free_port()
        self.address = f'tcp://127.0.0.1:{self.port}'
        self.log = open(folder / 'dask.log', 'w')
        self.scheduler = start(['scheduler', '--host', '127.0.0.1', '--port', str(self.port),
                                '--no-dashboard'], self.log)
        self.workers = [self.add_worker(f'w{i}') for i in range(2)]
        self.wait_for(2)

    def add_worker(self, name):
        return start(['worker', self.address, '--name', name, '--host', '127.0.0.1',
                      '--nthreads', '1',
                      '--nworkers', '1', '--no-dashboard', '--death-timeout', '60'], self.log)

    def wait_for(self, n: int) -> None:
        from distributed import Client
        with Client(self.address, timeout=60, set_as_default=False) as client:
            client.wait_for_workers(n, timeout=60)

    def close(self):
        for proc in self.workers + [self.scheduler]:
            stop(proc)
        self.log.close()


@pytest.fixture(scope='module')
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp('dask'))
    yield c
    c.close()


def spec_file(folder: Path, steps: int) -> str:
    path = folder / f'spec_{steps}.yaml'
    # 200 steps on the hall: fractions of a second a trial; 2000 on the building: about a
    # second, long enough to kill a worker in the middle of one
    path.write_text(SPEC.format(steps=steps, world='hall' if steps < 1000 else 'building'))
    return str(path)


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    """The local pool's sweeps (one worker, in this process), by step cap."""
    folder = tmp_path_factory.mktemp('local')
    out = {}
    for steps in (200, 2000):
        assert run_sweep(spec_file(folder, steps), out=str(folder / str(steps)), workers=1,
                         quiet=True) == 0
        out[steps] = folder / str(steps)
    return out


def same_runs(a: Path, b: Path) -> None:
    """Same table and, trial by trial, the same files (all but timing.json)."""
    assert (a / TABLE_CSV).read_bytes() == (b / TABLE_CSV).read_bytes()
    runs_a = sorted(p.parent.relative_to(a) for p in a.rglob('run.json'))
    assert runs_a == sorted(p.parent.relative_to(b) for p in b.rglob('run.json'))
    assert len(runs_a) == 8
    for rel in runs_a:
        for name in FILES:
            assert filecmp.cmp(a / rel / name, b / rel / name, shallow=False), rel / name
        assert (a / rel / 'run.json').read_bytes() == (b / rel / 'run.json').read_bytes(), rel
        assert json.loads((b / rel / 'timing.json').read_text())['wall_seconds'] > 0
    assert not list(b.rglob('*partial'))


def aj_sweep(spec, out, cluster):
    return [sys.executable, '-m', 'aj_bringup.cli', 'sweep', spec, '--out', str(out),
            '--cluster', cluster]


def test_cluster_equals_local_pool(cluster, reference, tmp_path):
    out = tmp_path / 'dask'
    result = subprocess.run(aj_sweep(spec_file(tmp_path, 200), out, cluster.address),
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert f'Dask scheduler {cluster.address} (2 worker threads)' in result.stderr
    assert 'sweep cluster: 8/8 trials done, 0 failed' in result.stderr
    same_runs(reference[200], out)


def wait_done(out: Path, n: int, proc, timeout=240) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        done = len(list((out / 'runs').glob('*/trial_*/run.json'))) if out.exists() else 0
        if done >= n:
            return done
        time.sleep(0.05)
    raise AssertionError(f'{n} trials not done in time (exit {proc.poll()})')


def test_killed_client_resumes_without_redoing(cluster, reference, tmp_path):
    out = tmp_path / 'resumed'
    spec = spec_file(tmp_path, 2000)
    client = subprocess.Popen(aj_sweep(spec, out, cluster.address), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    wait_done(out, 2, client)
    os.killpg(client.pid, signal.SIGKILL)
    client.wait(timeout=20)
    kept = {p: p.stat().st_mtime_ns for p in (out / 'runs').glob('*/trial_*/run.json')}
    assert 2 <= len(kept) < 8
    again = subprocess.run(aj_sweep(spec, out, cluster.address), capture_output=True,
                           text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert 'already done)' in again.stderr
    for path, stamp in kept.items():  # finished trials were not redone
        assert path.stat().st_mtime_ns == stamp, path
    same_runs(reference[2000], out)


def test_experiment_on_the_cluster_equals_local(cluster, tmp_path):
    """`aj experiment --cluster` goes through the same backend: the same trial files."""
    from aj_bringup.experiment import run_experiment
    common = dict(episodes=2, trials=2, seed=5, max_steps=200, world=str(
        Path(__file__).resolve().parents[1] / 'ros2_ws/src/aj_sim/config/worlds/hall.yaml'),
        report=False, quiet=True)
    assert run_experiment('shrl', workers=1, out=str(tmp_path / 'local'), **common) == 0
    assert run_experiment('shrl', cluster=cluster.address, out=str(tmp_path / 'dask'),
                          **common) == 0
    for k in (1, 2):
        for name in FILES:
            assert filecmp.cmp(tmp_path / 'local' / f'trial_{k}' / name,
                               tmp_path / 'dask' / f'trial_{k}' / name, shallow=False)


def test_worker_killed_mid_sweep(cluster, reference, tmp_path):
    """Run last: it kills a worker (and starts a new one for the module's teardown)."""
    out = tmp_path / 'killed'
    client = subprocess.Popen(aj_sweep(spec_file(tmp_path, 2000), out, cluster.address),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    from distributed import Client
    wait_done(out, 1, client)
    with Client(cluster.address, timeout=30, set_as_default=False) as watcher:
        deadline = time.monotonic() + 60
        busy = []
        while not busy and time.monotonic() < deadline:
            info = watcher.scheduler_info(n_workers=-1)['workers']
            busy = sorted(info[addr]['name'] for addr, keys in watcher.processing().items()
                          if keys and addr in info)
        assert busy, 'no worker was running a trial'
        victim = int(busy[0][1:])
        stop(cluster.workers[victim], signal.SIGKILL)  # nanny and worker: mid-trial
    _, err = client.communicate(timeout=300)
    assert client.returncode == 0, err
    assert 'sweep cluster: 8/8 trials done, 0 failed' in err
    same_runs(reference[2000], out)
    cluster.workers[victim] = cluster.add_worker(f'w{victim}')
    assert 'Remove worker' in (cluster.folder / 'dask.log').read_text()
