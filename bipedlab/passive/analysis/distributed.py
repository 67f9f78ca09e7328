"""Scale-out: basins' tiles and slope sweeps on this machine's cores (a process pool), or on Dask's
local schedulers or a cluster.

The ``scheduler`` argument of :func:`run_tasks`, :func:`map_slopes` and
:func:`bipedlab.passive.analysis.basins.basin`:

* ``None`` — on this machine: with ``workers > 1``, one process per worker
  (:func:`process_pool`: a pool kept for the session, its processes forked from a server that has
  imported bipedlab and heyoka, each loading the compiled integrator from the disk cache once and
  keeping it); with one worker (the default), in this process. Processes, not threads: the batch
  walker's Python between heyoka's calls holds the GIL, so a second thread halves the throughput
  of each. A script that asks for workers needs the ``if __name__ == "__main__":`` guard (the
  workers import the main module, as with any multiprocessing start but ``fork``);
* ``"threads"``, ``"processes"``, ``"synchronous"`` — Dask's local schedulers (``processes`` pickles
  the tasks to worker processes; each loads the compiled integrator from the disk cache);
* ``"tcp://HOST:PORT"`` (or ``tls://``, ``inproc://``...) or a ``distributed.Client`` — a
  dask.distributed cluster (:func:`client` connects once per address and keeps the client).

Dask is an optional extra (``pip install 'bipedlab[dask]'``), imported only when a Dask scheduler
is asked for. Results never depend on where a task ran: each basin point and each slope is computed
by the same code from the same inputs, so every scheduler gives the same bits as the serial path.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import re
import threading
from typing import Any, Callable, Iterable, Sequence

from bipedlab.errors import OptionalDependencyError, ParameterError

LOCAL_SCHEDULERS = ("threads", "processes", "synchronous")
_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://\S+$")
_CLIENTS: dict[str, Any] = {}
_LOCK = threading.Lock()


def dask_available() -> bool:
    """Whether ``dask`` can be imported.

    Returns
    -------
    bool
    """
    try:
        import dask  # noqa: F401
    except ImportError:
        return False
    return True


def parse_scheduler(scheduler: Any) -> Any:
    """Check where tasks should run.

    Parameters
    ----------
    scheduler : None, str or distributed.Client
        None, ``""`` or ``"local"`` (this process), one of :data:`LOCAL_SCHEDULERS` (Dask's local
        schedulers), a cluster address ``"tcp://HOST:PORT"`` (also ``tls``, ``inproc``, ``ucx``,
        ``ws``, ``wss``), or a connected ``distributed.Client``.

    Returns
    -------
    None, str or distributed.Client
        None for this process, else the stripped name or address, or the client itself.

    Raises
    ------
    ParameterError
        Anything else (naming ``--scheduler``).
    OptionalDependencyError
        Dask (or dask.distributed, for an address) asked for but not installed.
    """
    if scheduler is None or (isinstance(scheduler, str) and scheduler.strip() in ("", "local")):
        return None
    if isinstance(scheduler, str):
        s = scheduler.strip()
        if s not in LOCAL_SCHEDULERS and not _ADDRESS.match(s):
            raise ParameterError(
                "scheduler",
                scheduler,
                "tcp://HOST:PORT (a dask.distributed "
                f"scheduler) or one of {', '.join(LOCAL_SCHEDULERS)}",
            )
        _require("dask", "running on a Dask scheduler")
        if _ADDRESS.match(s):
            _require("distributed", "running on a dask.distributed cluster")
        return s
    if type(scheduler).__name__ == "Client":  # a distributed.Client already connected
        return scheduler
    raise ParameterError("scheduler", scheduler, "an address string or a distributed.Client")


def _require(package: str, purpose: str) -> None:
    try:
        __import__(package)
    except ImportError:
        raise OptionalDependencyError(package, "dask", purpose) from None


def client(address: str) -> Any:
    """A ``distributed.Client`` connected to ``address`` (one per address, kept for reuse).

    Parameters
    ----------
    address : str
        ``"tcp://HOST:PORT"`` of a running dask.distributed scheduler.

    Returns
    -------
    distributed.Client

    Raises
    ------
    ParameterError
        Nothing listens there (naming ``--scheduler``).
    OptionalDependencyError
        dask.distributed is not installed.
    """
    _require("distributed", "running on a dask.distributed cluster")
    from distributed import Client

    with _LOCK:
        c = _CLIENTS.get(address)
        if c is None or c.status not in ("running", "connecting"):
            try:
                c = Client(address, set_as_default=False)
            except OSError as exc:  # nothing listens there, or it timed out
                raise ParameterError(
                    "scheduler",
                    address,
                    "the address of a running dask.distributed scheduler",
                    str(exc).splitlines()[0],
                ) from None
            _CLIENTS[address] = c
        return c


def cores() -> int:
    """The cores this process may run on.

    Returns
    -------
    int
        ``len(os.sched_getaffinity(0))`` where the platform has it, else ``os.cpu_count()``.
    """
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def check_workers(workers: Any) -> int:
    """Check a number of worker processes.

    Parameters
    ----------
    workers : int
        >= 1.

    Returns
    -------
    int

    Raises
    ------
    ParameterError
        Anything else (naming ``--workers``).
    """
    try:
        n = int(workers)
    except (TypeError, ValueError):
        raise ParameterError("workers", workers, "an integer >= 1") from None
    if n != workers or n < 1:
        raise ParameterError("workers", workers, "an integer >= 1")
    return n


_POOLS: dict[int, Any] = {}
#: what the pool's processes import before they start (in the fork server: once)
POOL_PRELOAD = ("bipedlab.passive.analysis.basins",)


def process_pool(workers: int):
    """A pool of ``workers`` processes on this machine, made once per size and kept.

    Its processes are forked from a server that has imported :data:`POOL_PRELOAD` (``forkserver``,
    where the platform has it; else ``spawn``), so a new worker starts in milliseconds and holds no
    copy of this process's threads or locks. A task's compiled integrator is loaded from the disk
    cache by the first task that needs it in each worker and kept there.

    Parameters
    ----------
    workers : int
        Processes.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    from concurrent.futures import ProcessPoolExecutor

    with _LOCK:
        pool = _POOLS.get(workers)
        if pool is None:
            methods = multiprocessing.get_all_start_methods()
            ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
            if ctx.get_start_method() == "forkserver":
                ctx.set_forkserver_preload(list(POOL_PRELOAD))
            pool = _POOLS[workers] = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
        return pool


@atexit.register
def _shutdown_pools() -> None:
    # before the interpreter tears down the modules the pools' threads still use
    for n in list(_POOLS):
        _drop_pool(n)


def _drop_pool(workers: int) -> None:
    with _LOCK:
        pool = _POOLS.pop(workers, None)
    if pool is not None:
        pool.shutdown(wait=False, cancel_futures=True)


def run_tasks(
    fn: Callable,
    args: Sequence[tuple],
    *,
    scheduler: Any = None,
    workers: int = 1,
    on_result: Callable[[int, Any], None] | None = None,
) -> list:
    """``[fn(*a) for a in args]`` on ``scheduler``, each call an independent task.

    Parameters
    ----------
    fn : callable
        Must be picklable (a module-level function) for processes and clusters, and so must
        the arguments.
    args : sequence of tuple
        One tuple of positional arguments per task.
    scheduler : optional
        As :func:`parse_scheduler` (default: this machine).
    workers : int
        Without a scheduler: processes on this machine (:func:`process_pool`); 1: a loop in this
        thread.
    on_result : callable(i, result), optional
        Called in this thread as each task finishes (in completion order), e.g. to save it.

    Returns
    -------
    list
        The results, in the order of ``args``.

    Raises
    ------
    ParameterError, OptionalDependencyError
        As :func:`parse_scheduler`. An interrupted cluster run cancels its queued tasks first.
    """
    sched = parse_scheduler(scheduler)
    results: list = [None] * len(args)

    def done(i: int, r: Any) -> None:
        results[i] = r
        if on_result is not None:
            on_result(i, r)

    if not args:
        return results
    if sched is None and check_workers(workers) > 1 and len(args) > 1:
        _run_pool(fn, args, min(workers, len(args)), done)
    elif sched is None:
        for i, a in enumerate(args):
            done(i, fn(*a))
    elif isinstance(sched, str) and sched in LOCAL_SCHEDULERS:
        _run_dask_local(fn, args, sched, done)
    else:
        _run_distributed(fn, args, sched, done)
    return results


def _run_pool(fn, args, workers: int, done) -> None:
    from concurrent.futures import as_completed

    pool = process_pool(workers)
    futures = {pool.submit(fn, *a): i for i, a in enumerate(args)}
    try:
        for fut in as_completed(futures):
            done(futures[fut], fut.result())
    except BaseException:  # interrupted, or a worker died: drop the queued tasks and the pool
        for fut in futures:
            fut.cancel()
        _drop_pool(workers)
        raise


def _run_dask_local(fn, args, sched: str, done) -> None:
    import dask
    from dask.callbacks import Callback

    keys = {f"bipedlab-task-{i}": i for i in range(len(args))}
    tasks = [dask.delayed(fn, pure=False)(*a, dask_key_name=k) for k, a in zip(keys, args)]

    def posttask(key, result, dsk, state, worker_id):  # runs in this (the scheduling) thread
        if key in keys:
            done(keys[key], result)

    with Callback(posttask=posttask):
        dask.compute(*tasks, scheduler=sched)


def _run_distributed(fn, args, sched, done) -> None:
    from distributed import as_completed

    c = client(sched) if isinstance(sched, str) else sched
    futures = [c.submit(fn, *a, pure=False) for a in args]
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for fut in as_completed(futures, loop=c.loop):
            done(index[fut.key], fut.result())
    except BaseException:  # interrupted: drop what is still queued on the cluster
        c.cancel(futures)
        raise


def map_slopes(
    fn: Callable[[float], Any],
    slopes: Iterable[float],
    *,
    scheduler: Any = "auto",
    workers: int = 1,
    on_result: Callable[[int, Any], None] | None = None,
) -> list:
    """``[fn(s) for s in slopes]``, in order, each slope an independent task.

    Parameters
    ----------
    fn : callable(float)
        Called with a slope in rad; picklable (a module-level function or a ``functools.partial``
        of one) for processes and clusters.
    slopes : iterable of float
        rad.
    scheduler : optional
        ``"auto"`` (default): this machine (``workers``); otherwise as :func:`run_tasks`.
    workers : int
        Processes on this machine (default 1: a loop in this thread; :func:`cores` gives one per
        core).
    on_result : callable(i, result), optional
        As :func:`run_tasks`.

    Returns
    -------
    list
        ``fn``'s results, in the order of ``slopes``.
    """
    slopes = [float(s) for s in slopes]
    if scheduler == "auto":
        scheduler = None
    return run_tasks(
        fn, [(s,) for s in slopes], scheduler=scheduler, workers=workers, on_result=on_result
    )


__all__ = [
    "cores",
    "check_workers",
    "process_pool",
    "dask_available",
    "parse_scheduler",
    "client",
    "run_tasks",
    "map_slopes",
    "LOCAL_SCHEDULERS",
]
