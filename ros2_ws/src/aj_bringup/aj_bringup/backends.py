"""Where trials run: the local process pool or a Dask cluster, behind one interface.

A backend maps a picklable function over trial tasks and yields the results as they finish
(`map_unordered`); `aj experiment` and `aj sweep` use it the same way, so a trial's folder does
not depend on the backend. `make_backend(cluster, workers)`:

* `None`: the local pool of spawned processes (`run_unordered`);
* `'local:N'`: a Dask LocalCluster of N single-threaded worker processes on 127.0.0.1, no
  dashboard;
* `'tcp://HOST:PORT'` (or `tls://`): an existing Dask scheduler; its workers must import this
  workspace and see the output folder at the same path. With `tls://`, the security settings
  come from Dask's own configuration (docs/experiments.md, "Sweeps").

Dask runs a task again on another worker when its worker dies, and fails it after Dask's
`distributed.scheduler.allowed-failures` deaths.
"""

import multiprocessing
import os
import re

from aj_bringup.procs import die_with_parent

_LOCAL = re.compile(r'local:(\d+)')
_REMOTE = re.compile(r'(tcp|tls)://[^\s/:]+:\d+')


def check_cluster(text: str) -> str:
    """`text` if it names a backend (local:N, tcp://HOST:PORT, tls://HOST:PORT), else
    ValueError."""
    match = _LOCAL.fullmatch(text)
    if match and int(match.group(1)) >= 1:
        return text
    if _REMOTE.fullmatch(text):
        return text
    raise ValueError(f'--cluster: expected local:N (N >= 1), tcp://HOST:PORT or '
                     f'tls://HOST:PORT, got {text!r}')


def run_unordered(fn, items: list, workers: int):
    """Yield fn(item) for every item, in the order they finish: in this process for one
    worker, else in a pool of `workers` spawned processes (fn and items must pickle) that
    die with this one."""
    if workers <= 1:
        for item in items:
            yield fn(item)
        return
    ctx = multiprocessing.get_context('spawn')
    with ctx.Pool(workers, initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
        yield from pool.imap_unordered(fn, items)


class PoolBackend:
    """The embedded backend: `workers` spawned processes on this machine (one: in-process)."""

    def __init__(self, workers: int):
        self.workers = workers
        self.name = f'{workers} local workers'

    def map_unordered(self, fn, items: list):
        yield from run_unordered(fn, items, min(self.workers, max(len(items), 1)))

    def close(self) -> None:
        pass


class DaskBackend:
    """A Dask client: of a LocalCluster it starts (`local:N`) or of a running scheduler."""

    def __init__(self, cluster: str, timeout: float = 30.0):
        from distributed import Client, LocalCluster
        check_cluster(cluster)
        self.cluster = None
        match = _LOCAL.fullmatch(cluster)
        if match:
            self.cluster = LocalCluster(n_workers=int(match.group(1)), threads_per_worker=1,
                                        processes=True, host='127.0.0.1',
                                        dashboard_address=None, worker_dashboard_address=None,
                                        scheduler_kwargs={'dashboard': False})
            address = self.cluster.scheduler_address
        else:
            address = cluster
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            self._close_cluster()
            raise ValueError(f'--cluster: cannot reach the Dask scheduler at {address}: '
                             f'{exc}') from None
        self.workers = max(sum(self.client.nthreads().values()), 1)
        self.name = f'Dask scheduler {address} ({self.workers} worker threads)'

    def map_unordered(self, fn, items: list):
        from distributed import as_completed
        if not items:
            return
        futures = self.client.map(fn, items, pure=False)
        try:
            for future in as_completed(futures, loop=self.client.loop):
                yield future.result()
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def _close_cluster(self) -> None:
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None

    def close(self) -> None:
        self.client.close()
        self._close_cluster()


def make_backend(cluster: str | None, workers: int | None):
    """The backend of `--cluster` (None: the local pool of `workers`, default one per core)."""
    if cluster is None:
        return PoolBackend(max(1, workers or os.cpu_count() or 1))
    return DaskBackend(cluster)
