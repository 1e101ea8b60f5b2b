"""One executor for every batch of independent work: serial, local processes or Dask.

Multi-start (``solve``, ``identify``), parameter studies (``mountopt study``), Pareto points and
tolerance Monte Carlo hand their tasks to :func:`run_tasks`, which applies one picklable
top-level function to each task and returns the results **in task order** (an ordered
reduction), whatever the executor and the number of workers. A task carries everything it
needs, its seed included, as plain data (CasADi objects do not pickle: a worker builds its NLP
from the task and caches it per process), so the results are the same bit for bit on every
executor. Documented in ``docs/studies.md``.

* ``serial``: a loop in this process.
* ``processes``: :class:`concurrent.futures.ProcessPoolExecutor` (``spawn`` context: a worker
  inherits no state of the parent, on every platform); the pool is kept for the life of the
  process, so a second batch pays no start-up. The tasks travel in guided chunks (large first,
  single tasks last: :data:`CHUNKS_PER_WORKER`), each task's error judged on its own.
* ``dask``: a :class:`distributed.Client` on an existing scheduler (``scheduler="tcp://…"``) or
  on a :class:`distributed.LocalCluster` of ``workers`` processes started for this process
  (the ``dask`` extra, ``pip install "mountopt[dask]"``, imported only here and only then).
* ``auto`` (the default): local processes when more than one core is free (the cores this
  process may run on, minus the 1-minute load average), there is more than one task, and the
  work repays starting the workers (:data:`AUTO_MIN_WORK_S`: without a warm pool the first
  task runs here and times the batch); serial otherwise.

A task that raises is retried ``retries`` times, then reported by name
(:class:`TaskFailed`). A worker killed under a task (a crash, the out-of-memory killer, a lost
Dask worker) does not lose it: the task is re-run (on a fresh pool for ``processes``; Dask's
scheduler re-runs it elsewhere), and its result is kept once, by its position. For
``processes``, a worker's death fails every unfinished task of its pool, so a task whose
retries end that way runs once more alone, in a worker of its own: only a task that dies there
is reported, so the name is the one of the task that kills its workers, never of one that
merely shared its pool. A task that ``serial`` or ``auto`` runs in this process ends with its
process, as any code does.
"""

from __future__ import annotations

import atexit
import os
import uuid
from dataclasses import dataclass

from .errors import MountoptError

__all__ = ["KINDS", "ExecutorSettings", "TaskFailed", "run_tasks", "free_cores",
           "shutdown"]

KINDS = ("auto", "serial", "processes", "dask")
"""The executors :class:`ExecutorSettings` accepts."""


class TaskFailed(MountoptError, RuntimeError):
    """A task failed on every attempt; ``name`` names it, ``cause`` is its last error.

    Not bad input: the command line reports it in one line with exit status 1 (a bad input
    is status 2). A :class:`MountoptError` raised by a task (a problem file's error, found
    inside the task) is not wrapped in it: it is raised as it is, without a retry, since the
    same input fails the same way again.
    """

    def __init__(self, name: str, attempts: int, cause: BaseException, alone: bool = False):
        self.name = name
        self.attempts = attempts
        self.cause = cause
        detail = " ".join(f"{type(cause).__name__}: {cause}".split())
        where = " (the last alone in a worker of its own)" if alone else ""
        super().__init__(f"task {name!r} failed after {attempts} attempt"
                         f"{'s' if attempts != 1 else ''}{where}: {detail[:300]}")


@dataclass(frozen=True)
class ExecutorSettings:
    """Where a batch of tasks runs.

    Parameters
    ----------
    kind : {"auto", "serial", "processes", "dask"}
        ``auto``: processes when more than one core is free and there is more than one task.
    workers : int, optional
        Worker processes (``processes``: default the cores this process may use; ``dask``
        without ``scheduler``: the size of the local cluster, default the same).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); implies ``kind="dask"``.
    """

    kind: str = "auto"
    workers: int | None = None
    scheduler: str | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"executor kind: got {self.kind!r}; expected one of "
                             f"{', '.join(KINDS)}")
        if self.workers is not None and (isinstance(self.workers, bool)
                                         or not isinstance(self.workers, int)
                                         or self.workers < 1):
            raise ValueError(f"executor workers: got {self.workers!r}; expected an integer ≥ 1")
        if self.scheduler is not None:
            if not isinstance(self.scheduler, str) or not self.scheduler.strip():
                raise ValueError(f"executor scheduler: got {self.scheduler!r}; expected a Dask "
                                 "scheduler address such as tcp://host:8786")
            if self.kind not in ("auto", "dask"):
                raise ValueError(f"executor scheduler {self.scheduler!r} given with kind "
                                 f"{self.kind!r}; a scheduler address needs kind 'dask'")

    def resolve(self, tasks: int) -> tuple:
        """``(kind, workers)`` for a batch of ``tasks`` tasks (``auto`` decided here)."""
        if self.scheduler is not None:
            return "dask", self.workers
        kind = self.kind
        if kind == "auto":
            free = free_cores()
            kind = "processes" if free > 1 and tasks > 1 else "serial"
            workers = self.workers or min(free, tasks)
            return kind, workers
        if kind == "serial":
            return "serial", 1
        return kind, self.workers or _cores()

    def describe(self, tasks: int) -> str:
        """One line: ``"processes (2 workers)"``, ``"serial"``, ``"dask (tcp://…)"``."""
        kind, workers = self.resolve(tasks)
        if kind == "serial":
            return "serial"
        if kind == "dask" and self.scheduler:
            return f"dask ({self.scheduler})"
        return f"{kind} ({workers} worker{'s' if workers != 1 else ''})"


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def free_cores() -> int:
    """Cores this process may use minus the 1-minute load average, rounded down (≥ 1)."""
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):  # no load average on this platform
        load = 0.0
    return max(1, int(_cores() - load))


# --- serial -----------------------------------------------------------------------------------

def _serial(function, tasks, names, progress, retries):
    results = []
    for i, task in enumerate(tasks):
        for attempt in range(1, retries + 2):
            try:
                result = function(task)
                break
            except (KeyboardInterrupt, SystemExit, MountoptError):
                raise  # a MountoptError is the input's: the same again on a retry
            except Exception as exc:  # noqa: BLE001 - any other task error is retried, then named
                if attempt > retries:
                    raise TaskFailed(names[i], attempt, exc) from exc
        results.append(result)
        if progress is not None:
            progress(i + 1, len(tasks), i, result)
    return results


# --- local processes --------------------------------------------------------------------------

_POOLS: dict = {}


def _pool(workers: int):
    from concurrent.futures import ProcessPoolExecutor
    import multiprocessing

    pool = _POOLS.get(workers)
    if pool is None:
        pool = ProcessPoolExecutor(max_workers=workers,
                                   mp_context=multiprocessing.get_context("spawn"))
        _POOLS[workers] = pool
    return pool


def _drop_pool(workers: int, pool=None, wait: bool = False, broken: bool = False) -> None:
    """Forget the pool of ``workers`` (only if it is ``pool``, when given) and shut it down;
    a ``broken`` one with :func:`_end_broken`."""
    if pool is None or _POOLS.get(workers) is pool:
        pool = _POOLS.pop(workers, None)
    else:
        wait = False  # not the kept pool: a broken one, already replaced
    if pool is None:
        return
    if broken:
        _end_broken(pool)
    else:
        pool.shutdown(wait=wait, cancel_futures=True)


def _end_broken(pool) -> None:
    """Shut down a pool that a worker's death broke, and terminate every worker it still has.

    CPython's own clean-up of a broken pool terminates the workers it knows of when it notices
    the death, then joins them all; a worker that a ``submit`` racing with it starts on demand
    (``spawn`` context) is joined without being terminated, and that join never returns: the
    interpreter then hangs at exit (seen once in CI, after the killed-worker tests). Every
    ``submit`` here runs in this thread, so by now every worker of the pool is known."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()


CHUNKS_PER_WORKER = 2
"""``c``: local processes send the tasks in guided chunks, each of ``ceil(r / (c w))`` of the
``r`` tasks not yet sent (``w`` workers), at most :data:`MAX_CHUNK`, so the first chunks are
large and at least the last ``min(n, c w - 1)`` of a batch of ``n`` are single tasks, which even
out the workers' ends. Each message costs the parent about half a millisecond of CPU (its
threads' pickling, pipes and wake-ups), taken from the workers' cores: on 2 workers, the 8
IPOPT starts of 11 ms and the baseline's verification of ``solve_layout`` go as chunks of 3,
2, 1, 1, 1 and 1 instead of 9 messages (measured in docs/studies.md)."""

MAX_CHUNK = 4
"""The most tasks in one chunk. A chunk reports its tasks' progress when it ends, and a worker
killed under it loses the chunk's finished tasks too (they are re-run), so long batches (a
study's hundreds of blocks) are cut no coarser than this."""


def _guided_chunks(indices: list, workers: int) -> list:
    """``indices`` cut into consecutive guided chunks (:data:`CHUNKS_PER_WORKER`,
    :data:`MAX_CHUNK`)."""
    chunks, at = [], 0
    while at < len(indices):
        size = min(MAX_CHUNK, -(-(len(indices) - at) // (CHUNKS_PER_WORKER * workers)))
        chunks.append(indices[at:at + size])
        at += size
    return chunks


def _chunk(function, tasks) -> list:
    """In a worker: ``[(True, result) or (False, exception)]`` of each task of a chunk, so that
    one task's error is judged (retried, named or raised) on its own by the parent."""
    out = []
    for task in tasks:
        try:
            out.append((True, function(task)))
        except Exception as exc:  # noqa: BLE001 - sent back: the parent judges each task's error
            out.append((False, exc))
    return out


def _processes(function, tasks, names, progress, retries, workers):
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    n = len(tasks)
    results = [None] * n
    done = [False] * n
    attempts = [0] * n
    finished = 0
    pending = {}  # future -> (the task indices of its chunk, the pool it was submitted to)

    def submit(chunk):
        for i in chunk:
            attempts[i] += 1
        for _ in range(3):
            pool = _pool(workers)
            try:
                pending[pool.submit(_chunk, function, [tasks[i] for i in chunk])] = (chunk, pool)
                return
            except BrokenProcessPool:  # a worker died while we were submitting
                _drop_pool(workers, pool, broken=True)
        raise TaskFailed(names[chunk[0]], attempts[chunk[0]],
                         BrokenProcessPool("no worker process starts"))

    def keep(i, result):
        nonlocal finished
        if done[i]:  # kept once, by its position (defensive: no path delivers a task twice)
            return
        results[i] = result
        done[i] = True
        finished += 1
        if progress is not None:
            progress(finished, n, i, result)

    def failed(i, exc):
        nonlocal isolation
        if isinstance(exc, MountoptError):
            raise exc  # the input's error, as it is (not retried)
        if attempts[i] <= retries:
            submit([i])
        elif not isinstance(exc, BrokenProcessPool):
            raise TaskFailed(names[i], attempts[i], exc) from exc
        else:
            # Its worker's death may have been another task's: it is told apart by running
            # it alone, where a death can only be its own.
            attempts[i] += 1
            result, isolation = _alone(function, tasks[i], names[i], attempts[i], isolation)
            keep(i, result)

    isolation = None  # the one-worker pool of _alone, while it lasts
    try:
        for chunk in _guided_chunks(list(range(n)), workers):
            submit(chunk)
        while pending:
            completed, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for future in completed:
                chunk, pool = pending.pop(future)
                exc = future.exception()
                if exc is None:
                    for i, (ok, value) in zip(chunk, future.result()):
                        if ok:
                            keep(i, value)
                        else:
                            failed(i, value)
                    continue
                if isinstance(exc, BrokenProcessPool):
                    # A worker died: its pool is unusable and every unfinished future of that
                    # pool fails with it. Each task is re-run on a fresh pool, within its
                    # retries.
                    _drop_pool(workers, pool, broken=True)
                elif len(chunk) > 1:
                    # The chunk as a whole failed (a task or result that does not pickle, or a
                    # task that raised SystemExit or KeyboardInterrupt, which _chunk does not
                    # hold back): its tasks are sent again one by one, uncharged, to be judged
                    # each on its own.
                    for i in chunk:
                        attempts[i] -= 1
                        submit([i])
                    continue
                for i in chunk:
                    failed(i, exc)
    except BaseException as exc:
        for future in pending:
            future.cancel()
        if not isinstance(exc, Exception):  # Ctrl-C, SIGTERM: the workers go with us
            _drop_pool(workers)
        raise
    finally:
        if isolation is not None:
            isolation.shutdown(wait=False, cancel_futures=True)
    return results


def _alone(function, task, name, attempt, pool):
    """``(result, pool)``: ``task`` run in a one-worker pool of its own (``pool``, or a new one),
    after its retries ended in broken pools: a worker death there is the task's own, and is
    reported by its name (:class:`TaskFailed`); a task that merely shared a pool with the one
    that killed it gets its result. The pool is returned for the next such task."""
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool
    import multiprocessing

    if pool is None:
        pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    try:
        return pool.submit(function, task).result(), pool
    except BaseException as exc:
        if isinstance(exc, BrokenProcessPool):
            _end_broken(pool)
            raise TaskFailed(name, attempt, exc, alone=True) from exc
        pool.shutdown(wait=False, cancel_futures=True)
        if isinstance(exc, (MountoptError, KeyboardInterrupt, SystemExit)):
            raise
        if isinstance(exc, Exception):  # as any failed last attempt: named
            raise TaskFailed(name, attempt, exc) from exc
        raise


# --- Dask -------------------------------------------------------------------------------------

CONNECT_TIMEOUT_S = 10.0
"""How long to wait for an existing Dask scheduler (``--scheduler``) before giving up [s]."""

_CLUSTERS: dict = {}
_CLIENTS: dict = {}


def _dask_client(scheduler, workers):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise MountoptError("the dask executor needs the 'dask' extra: "
                            "pip install 'mountopt[dask]'") from None
    if scheduler is not None:
        client = _CLIENTS.get(scheduler)
        if client is None or client.status != "running":
            try:
                client = Client(scheduler, set_as_default=False, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError, ValueError) as exc:
                raise MountoptError(f"cannot reach the Dask scheduler {scheduler!r} within "
                                    f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: "
                                    f"{' '.join(str(exc).split())[:160]})") from None
            _CLIENTS[scheduler] = client
        return client
    workers = workers or _cores()
    key = f"local-{workers}"
    client = _CLIENTS.get(key)
    if client is None or client.status != "running":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        atexit.register(shutdown)  # after distributed's own handlers, so it runs before them
        _CLUSTERS[key] = cluster
        client = _CLIENTS[key] = Client(cluster, set_as_default=False)
    return client


def _dask(function, tasks, names, progress, retries, scheduler, workers):
    from distributed import as_completed

    client = _dask_client(scheduler, workers)
    batch = uuid.uuid4().hex[:12]
    keys = [f"mountopt-{batch}-{i}" for i in range(len(tasks))]
    futures = client.map(function, tasks, key=keys, pure=False, retries=retries)
    index = {f.key: i for i, f in enumerate(futures)}
    results = [None] * len(tasks)
    try:
        finished = 0
        # with_results: the results come back in batches as they complete, not one round
        # trip per task (that costs ~20 ms a task on a loaded machine).
        completed = as_completed(futures, loop=client.loop, with_results=True,
                                 raise_errors=False)
        for future, result in completed:
            i = index[future.key]
            if future.status != "finished":
                exc = future.exception()
                if isinstance(exc, MountoptError):  # the input's error, as it is (Dask has
                    raise exc                       # retried it: its retries are per task)
                raise TaskFailed(names[i], retries + 1, exc) from exc
            results[i] = result
            finished += 1
            if progress is not None:
                progress(finished, len(tasks), i, results[i])
    finally:
        client.cancel([f for f in futures if not f.done()])
        for future in futures:  # the results are ours now: the cluster may forget them
            future.release()
    return results


# --- the one entry point ----------------------------------------------------------------------

def run_tasks(function, tasks, *, settings: ExecutorSettings | None = None, names=None,
              progress=None, retries: int = 1) -> list:
    """Apply ``function`` to every task; the results in task order.

    Parameters
    ----------
    function : callable
        ``function(task) -> result``; a top-level function of an importable module (it is
        pickled by reference for processes and Dask). It must not depend on global random
        state: seeds travel in the task.
    tasks : sequence
        Picklable plain data (arrays, dataclasses of numbers, strings).
    settings : ExecutorSettings, optional
        Default ``ExecutorSettings()`` (``auto``).
    names : sequence of str, optional
        A name per task for error messages (default ``"task 1"``, ``"task 2"``, …).
    progress : callable, optional
        ``progress(done, total, index, result)`` in this process as each task completes
        (``done`` counts completions; ``index`` is the task's position); with local
        processes, for the tasks of a chunk together when the chunk ends
        (:data:`CHUNKS_PER_WORKER`, :data:`MAX_CHUNK`).
    retries : int
        Extra attempts of a task that raises or whose worker dies (≥ 0).

    Returns
    -------
    list
        ``[function(task) for task in tasks]``, whatever the executor.

    Raises
    ------
    TaskFailed
        Naming the first task that failed on every attempt.
    """
    tasks = list(tasks)
    if not tasks:
        return []
    if retries < 0:
        raise ValueError(f"retries: got {retries!r}; expected an integer ≥ 0")
    names = [f"task {i + 1}" for i in range(len(tasks))] if names is None else list(names)
    if len(names) != len(tasks):
        raise ValueError(f"names: got {len(names)} for {len(tasks)} tasks")
    settings = settings or ExecutorSettings()
    kind, workers = settings.resolve(len(tasks))
    if kind == "serial":
        return _serial(function, tasks, names, progress, retries)
    if kind == "processes":
        if settings.kind == "auto" and workers not in _POOLS:
            return _auto_processes(function, tasks, names, progress, retries, workers)
        return _processes(function, tasks, names, progress, retries, workers)
    return _dask(function, tasks, names, progress, retries, settings.scheduler, workers)


AUTO_MIN_WORK_S = 1.0
"""``auto`` starts worker processes only for at least this much estimated work [s].

Starting a worker process costs about half a second to a second of CPU (it imports NumPy,
CasADi and mountopt afresh), so a batch of short tasks — the four starts of a small ``solve``,
12 ms each — is quicker in this process. Without a warm pool, ``auto`` runs the first task here
and sends the rest to local processes only if it took long enough that the remaining tasks,
at the same pace, would take at least this long; otherwise they run here too. The results are
the same either way. As with ``serial``, a task run here is not protected from the death of its
process: a crash under it (not an exception, which is retried) ends the caller; ``processes``
runs every task in a worker."""


def _auto_processes(function, tasks, names, progress, retries, workers):
    """``auto`` without a warm pool: the first task here, then the rest where it pays."""
    import time

    def shifted(offset):  # the progress of a part of the batch, in the batch's numbering
        if progress is None:
            return None
        return lambda done, total, index, result: progress(done + offset, len(tasks),
                                                           index + offset, result)

    began = time.perf_counter()
    first = _serial(function, tasks[:1], names[:1], shifted(0), retries)
    estimate = (time.perf_counter() - began) * (len(tasks) - 1)
    if estimate < AUTO_MIN_WORK_S:
        return first + _serial(function, tasks[1:], names[1:], shifted(1), retries)
    return first + _processes(function, tasks[1:], names[1:], shifted(1), retries, workers)


def shutdown() -> None:
    """Close the process pools, Dask clients and local clusters this process started."""
    for workers in list(_POOLS):
        _drop_pool(workers, wait=True)
    for key in list(_CLIENTS):
        _CLIENTS.pop(key).close()
    for key in list(_CLUSTERS):
        _CLUSTERS.pop(key).close()


atexit.register(shutdown)
