"""Where chunked work runs: the executor contract of the planner and the Monte Carlo campaigns.

An executor is any object with ``map(fn, items, shared, *, keep=False)`` that yields
``fn(shared, item)`` for every item, in the order of ``items``; ``fn`` is a module-level, pure
function, so where and how often a task runs never changes its numbers.  With ``keep`` it yields
``(result, handle)`` pairs, a handle being usable as an item of a later ``map`` (whose ``fn``
then gets the result).  Three implement it:

- :class:`SerialExecutor`: here, one task after the other (the default);
- :class:`ProcessExecutor`: worker processes of this machine (``spawn``, one numba thread each,
  ``shared`` sent once to each worker);
- :class:`airdrop.cluster.DaskExecutor`: tasks of a Dask cluster.

:func:`airdrop.planner.plan` and :func:`airdrop.montecarlo.run_campaign` take any of them.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

from .errors import InputError


class SerialExecutor:
    """Run the tasks here, one after the other (each on all numba threads)."""

    def map(self, fn, items, shared=None, *, keep: bool = False):
        """``fn(shared, item)`` for every item, in order (see the module docstring)."""
        for item in items:
            result = fn(shared, item)
            yield (result, result) if keep else result


def ignore_interrupts():
    """Initializer of pool workers: Ctrl-C reaches the whole process group, and the parent
    stops the pool (:func:`stop_pool`); a worker taking it too would print its own traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def stop_pool(pool) -> None:
    """Cancel a process pool's queued tasks and end its workers now (on Ctrl-C or an error),
    instead of letting ``with ProcessPoolExecutor`` wait for every queued task."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # shutdown drops them
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()


def default_workers() -> int:
    """Worker processes used by default: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


#: What a worker process of :class:`ProcessExecutor` keeps for all its tasks: ``(fn, shared)``.
_WORKER_JOB: tuple = ()


def _worker_init(fn, shared):
    global _WORKER_JOB
    ignore_interrupts()
    _WORKER_JOB = (fn, shared)
    try:
        import numba

        numba.set_num_threads(1)  # one process per core: no oversubscription
    except Exception:  # noqa: BLE001 - only a performance setting
        pass


def _worker_task(item):
    fn, shared = _WORKER_JOB
    return fn(shared, item)


class ProcessExecutor:
    """Run the tasks in ``workers`` spawned processes of this machine, one numba thread each.

    Each ``map`` starts its pool, sends ``shared`` once to each worker (the pool's initializer)
    and stops the pool when it ends; Ctrl-C or an error in a task stops the pool at once
    (:func:`stop_pool`) and is raised here.
    """

    def __init__(self, workers: int | None = None):
        workers = default_workers() if workers is None else workers
        if isinstance(workers, bool) or int(workers) < 1:
            raise InputError("montecarlo.workers", workers,
                             "must be >= 1 (or omitted: all cores)")
        self.workers = int(workers)

    def map(self, fn, items, shared=None, *, keep: bool = False):
        """``fn(shared, item)`` for every item, in order (see the module docstring)."""
        items = list(items)
        if not items:
            return
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(min(self.workers, len(items)), mp_context=ctx,
                                 initializer=_worker_init, initargs=(fn, shared)) as pool:
            try:
                for future in [pool.submit(_worker_task, item) for item in items]:
                    result = future.result()
                    yield (result, result) if keep else result
            except BaseException:
                stop_pool(pool)
                raise


def local_executor(workers: int | None = 1, tasks: int = 2):
    """The executor of this machine for ``workers`` processes (``None``: every core) and
    ``tasks`` tasks: :class:`SerialExecutor` for one worker or one task."""
    pool = ProcessExecutor(workers)
    return SerialExecutor() if pool.workers == 1 or tasks <= 1 else pool
