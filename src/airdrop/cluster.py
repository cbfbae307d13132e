"""Scale-out on Dask (``dask.distributed``): the planner's sample chunks and the Monte Carlo
chunks of runs as tasks on a cluster.

:class:`DaskExecutor` is the executor that :func:`airdrop.planner.plan` and
:func:`airdrop.montecarlo.run_campaign` accept: ``map(fn, items, shared)`` returns
``fn(shared, item)`` for every item, in the order of ``items``.  ``shared`` (the wind, the
vehicle, the sample design or the policies: what every task needs) is sent once, as a task of
its own that the workers copy from each other; each item becomes one task.  The tasks are pure functions of their inputs (a chunk's
random draws derive from the seed and the chunk's indices), so a task that Dask runs again after
its worker died returns the same numbers, and results are combined by the caller in item order:
the same seed gives the same slices and the same campaign metrics, bit for bit, in this process,
in local worker processes and on any cluster.

Connect to a running scheduler with :meth:`DaskExecutor.connect` (``--scheduler ADDRESS``) or
start a :class:`~distributed.LocalCluster` of worker processes on this machine with
:meth:`DaskExecutor.local` (``--workers N``).  See docs/cluster.md for multi-node clusters.
"""

from __future__ import annotations

import uuid
from contextlib import contextmanager

from .errors import InputError

#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT_S = 10.0


def _task(item, *, fn, shared, numba_threads):
    """One task on a worker: ``fn(shared, item)`` on ``numba_threads`` numba threads.

    The numba kernels hold the GIL, so a worker's threads would run them one at a time: each
    task uses ``numba_threads`` (default 1; one worker process per core, ``--nthreads 1``).
    """
    if numba_threads:
        import numba

        numba.set_num_threads(max(1, min(int(numba_threads), numba.config.NUMBA_NUM_THREADS)))
    return fn(shared, item)


def _identity(x):
    return x


class _Handle:
    """A result kept on the cluster (``map(..., keep=True)``): its future and the shared data
    of the map that made it."""

    __slots__ = ("future", "shared")

    def __init__(self, future, shared):
        self.future, self.shared = future, shared


class DaskExecutor:
    """Run chunk tasks on a Dask cluster (see the module docstring).

    Parameters
    ----------
    client : distributed.Client
        A connected client.
    numba_threads : int
        numba threads each task uses on its worker (1: one task per core; raise it for workers
        with one thread and several cores each).
    cluster : optional
        A cluster this executor started and closes with the client.
    """

    def __init__(self, client, *, numba_threads: int = 1, cluster=None):
        if int(numba_threads) < 1:
            raise InputError("numba_threads", numba_threads, "must be >= 1")
        self.client = client
        self.numba_threads = int(numba_threads)
        self._cluster = cluster

    @classmethod
    def connect(cls, address: str, *, numba_threads: int = 1,
                timeout_s: float = CONNECT_TIMEOUT_S) -> "DaskExecutor":
        """Connect to the running scheduler at ``address`` (e.g. ``tcp://10.0.0.5:8786``)."""
        from distributed import Client

        if not isinstance(address, str) or not address.strip():
            raise InputError("--scheduler", address, "must be a scheduler address such as "
                             "tcp://HOST:8786")
        try:
            client = Client(address.strip(), timeout=timeout_s, set_as_default=False)
        except (OSError, ValueError) as exc:
            raise InputError("--scheduler", address, f"no Dask scheduler answered there within "
                             f"{timeout_s:g} s ({type(exc).__name__})") from None
        return cls(client, numba_threads=numba_threads)

    @classmethod
    def local(cls, workers: int, *, numba_threads: int = 1, **cluster_kw) -> "DaskExecutor":
        """Start a :class:`~distributed.LocalCluster` of ``workers`` worker processes (one
        thread each) on the loopback interface, without a dashboard, and connect to it
        (``cluster_kw``: further :class:`~distributed.LocalCluster` arguments)."""
        from distributed import Client, LocalCluster

        if isinstance(workers, bool) or int(workers) < 1:
            raise InputError("--workers", workers, "must be an integer >= 1")
        # no dashboard; the scheduler's small HTTP server (health, metrics) on a free loopback
        # port, so that two clusters on one machine do not compete for 8787
        # preload: the workers run dask_setup below (they leave Ctrl-C to this process)
        kw = dict(n_workers=int(workers), threads_per_worker=1, processes=True,
                  host="127.0.0.1", dashboard_address=None, preload=["airdrop.cluster"],
                  scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
        kw.update(cluster_kw)
        cluster = LocalCluster(**kw)
        try:
            client = Client(cluster, set_as_default=False)
        except BaseException:
            cluster.close()
            raise
        return cls(client, numba_threads=numba_threads, cluster=cluster)

    def map(self, fn, items, shared=None, *, keep: bool = False):
        """``fn(shared, item)`` for every item, as an iterator in the order of ``items``.

        ``fn`` must be importable on the workers (a module-level function of ``airdrop``) and
        pure: Dask runs a task again when its worker dies, and the caller combines the results
        in item order.  The tasks are submitted when iteration starts; results are gathered one
        at a time (later tasks keep running meanwhile).  An error in a task is raised here.

        With ``keep``, the iterator gives ``(result, handle)`` pairs: the handle (the task's
        future) keeps the result on its worker and can be an item of a later ``map``, whose task
        then gets the result itself without it passing through this process (and Dask
        recomputes it from its task if that worker dies).  Without ``keep`` results are
        released once returned.
        """
        items = list(items)
        if not items:
            return
        # results kept from an earlier map: their futures, and that map's shared data, which
        # Dask needs again if it has to recompute one of them
        held = [it.shared for it in items if isinstance(it, _Handle)]
        items = [it.future if isinstance(it, _Handle) else it for it in items]
        token = uuid.uuid4().hex
        data = self._ship(shared, f"shared-{fn.__name__}-{token}")
        futures = self.client.map(_task, items, fn=fn, shared=data,
                                  numba_threads=self.numba_threads, pure=False,
                                  key=[f"{fn.__name__}-{token}-{i}" for i in range(len(items))])
        try:
            for i in range(len(futures)):
                result = futures[i].result()
                if keep:
                    yield result, _Handle(futures[i], data)
                else:
                    futures[i].release()
                    yield result
        finally:
            self.client.cancel([f for f in futures if f.status == "pending"])
            del held

    def _ship(self, shared, key):
        """``shared`` as a task of its own, so that the scheduler can make it again if every
        worker holding it dies (scattered data cannot be remade, and Dask's memory manager
        trims broadcast copies to one)."""
        import dask

        # sent once per map on purpose: no "large graph" advice for it
        with dask.config.set({"distributed.admin.large-graph-warning-threshold": "64GiB"}):
            return self.client.submit(_identity, shared, key=key, pure=False)

    @property
    def workers(self) -> int:
        """Workers connected now."""
        return len(self.client.scheduler_info(n_workers=-1)["workers"])

    def close(self):
        """Close the client and the cluster this executor started (if any)."""
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        where = "local cluster" if self._cluster is not None else self.client.scheduler.address
        return f"DaskExecutor({where}, numba_threads={self.numba_threads})"


def dask_setup(worker) -> None:
    """Preload of the local cluster's worker processes: ignore Ctrl-C.

    A terminal sends SIGINT to every process of the command; the ``airdrop`` process closes the
    cluster (``executor_from_options`` on exit) and prints ``interrupted``, while workers that
    took it too would each print a traceback of their own.
    """
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def executor_from_options(scheduler: str | None = None, workers: int | None = None,
                          numba_threads: int = 1):
    """The executor the ``--scheduler`` / ``--workers`` options ask for, closed on exit:
    ``None`` (the single-machine path) when neither is given."""
    if scheduler is not None and workers is not None:
        raise InputError("--workers", workers, "cannot be combined with --scheduler (the "
                         "cluster at the scheduler has its own workers)")
    if scheduler is None and workers is None:
        yield None
        return
    ex = (DaskExecutor.connect(scheduler, numba_threads=numba_threads) if scheduler is not None
          else DaskExecutor.local(workers, numba_threads=numba_threads))
    try:
        yield ex
    finally:
        ex.close()
