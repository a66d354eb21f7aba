"""Run independent tasks over all local cores or on a Dask cluster; retry lost workers.

Two standard executors, no home-made task farm:

* locally, :class:`concurrent.futures.ProcessPoolExecutor`. Workers come from a
  ``forkserver`` that has imported :mod:`drill_twin.sweep.worker_boot`, so each forked worker
  starts with the compiled numba core already loaded (no per-worker compile or cache load)
  and ignores Ctrl-C, which only the parent handles: on an interrupt (Ctrl-C, or SIGTERM,
  which the CLI turns into one) or any error it hands over the results that are in, kills
  the workers and shuts the pool down; the forkserver and the resource tracker end with it.
  (Workers keep the default SIGTERM: the pool's own clean-up of a broken pool terminates
  them with it.) When a
  worker dies (segfault, OOM kill, ``kill -9``) the pool breaks; the tasks that had not
  returned are submitted again on a fresh pool. Only a pool that keeps breaking without
  finishing anything (``max_restarts`` times in a row) ends the run, with :class:`WorkerLost`.
* with a scheduler address (``tcp://host:8786``) or a ``distributed.Client``, Dask
  distributed. A task whose worker dies is rescheduled by the Dask scheduler itself, up to its
  ``distributed.scheduler.allowed-failures`` (default 3); past that the task errs with
  ``KilledWorker`` and the run ends with :class:`WorkerLost`.

Either way every task's result reaches ``on_result`` exactly once, or the run raises: no
task is silently dropped. Ordinary exceptions raised by a task are not retried (they would
fail again); they end the run as :class:`TaskFailed`.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Sequence

MAX_RESTARTS = 3


class WorkerLost(RuntimeError):
    """Workers kept dying; the listed tasks have no result."""

    def __init__(self, message: str, missing: Sequence[int]):
        super().__init__(message)
        self.missing = list(missing)


class TaskFailed(RuntimeError):
    """A task raised an exception (reported with the task's index)."""


class SchedulerError(ValueError):
    """The Dask scheduler cannot be reached (a wrong address, or no cluster running)."""


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _ignore_sigint() -> None:
    # Ctrl-C goes to the whole process group; the parent alone decides to stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _mp_context():
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["drill_twin.sweep.worker_boot"])
        return ctx
    return multiprocessing.get_context("spawn")  # pragma: no cover - Windows


def start_local_pool() -> None:
    """Start the local pool's forkserver now (``run_tasks`` would start it at its first
    task): its preload, the compiled core (about 1.5 s), then runs while this process still
    has other work to do, and the pool's first workers fork at once. It ends with this
    process, used or not."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        from multiprocessing import forkserver

        _mp_context()
        forkserver.ensure_running()


def run_tasks(fn: Callable, tasks: Sequence, on_result: Callable[[int, object], None],
              workers: int | None = None, scheduler=None,
              max_restarts: int = MAX_RESTARTS) -> None:
    """Call ``on_result(i, fn(tasks[i]))`` for every task, in completion order.

    ``workers``: local processes (default all cores; 1 runs in this process). ``scheduler``: a
    Dask scheduler address or ``distributed.Client``; when given, ``workers`` is ignored.
    """
    if scheduler is not None:
        _run_dask(fn, tasks, on_result, scheduler)
    elif (workers or default_workers()) <= 1 or len(tasks) <= 1:
        for i, task in enumerate(tasks):
            on_result(i, _call(fn, task, i))
    else:
        _run_local(fn, tasks, on_result, workers or default_workers(), max_restarts)


def _call(fn, task, i):
    try:
        return fn(task)
    except Exception as exc:
        raise TaskFailed(f"task {i} failed: {type(exc).__name__}: {exc}") from exc


def _run_local(fn, tasks, on_result, workers, max_restarts) -> None:
    todo = set(range(len(tasks)))
    breaks_in_a_row = 0
    ctx = _mp_context()
    while todo:
        pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx,
                                   initializer=_ignore_sigint)
        futures = {}
        try:
            futures.update({pool.submit(fn, tasks[i]): i for i in sorted(todo)})
            finished = _drain(futures, todo, on_result)
        except BaseException:
            # Ctrl-C, SIGTERM (the CLI raises KeyboardInterrupt for it) or a failed task:
            # hand over what has finished, then stop the workers now rather than wait for
            # their tasks (those cells run again on --resume)
            try:
                _collect_broken(futures, todo, on_result)
            finally:
                _kill_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        if todo:                      # the pool broke: a worker died
            breaks_in_a_row = 0 if finished else breaks_in_a_row + 1
            if breaks_in_a_row > max_restarts:
                raise WorkerLost(f"worker processes died {breaks_in_a_row} times in a row "
                                 f"without finishing a task; {len(todo)} task(s) have no result",
                                 sorted(todo))


def _drain(futures, todo, on_result) -> int:
    """Hand over results until all are in or the pool breaks; returns how many came in."""
    count, pending = 0, set(futures)
    while pending:
        done, pending = wait(pending, return_when=FIRST_COMPLETED)
        broken = False
        for fut in done:
            exc = fut.exception()
            if isinstance(exc, BrokenProcessPool):
                broken = True
                continue
            i = futures[fut]
            if exc is not None:
                raise TaskFailed(f"task {i} failed: {type(exc).__name__}: {exc}") from exc
            todo.discard(i)
            count += 1
            on_result(i, fut.result())
        if broken:
            return count + _collect_broken(futures, todo, on_result)
    return count


def _kill_workers(pool) -> None:
    """SIGKILL the pool's worker processes and reap them, instead of waiting for their
    tasks. ``_processes`` is the executor's own table of them: the public API can only wait
    for running tasks."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        if proc.is_alive():
            proc.kill()
    for proc in procs:
        proc.join(timeout=10)


def _collect_broken(futures, todo, on_result) -> int:
    """Results that finished before the pool broke are still valid."""
    count = 0
    for fut, i in futures.items():
        if i in todo and fut.done() and not fut.cancelled() and fut.exception() is None:
            todo.discard(i)
            count += 1
            on_result(i, fut.result())
    return count


def connect(address: str, timeout_s: float = 10.0):
    """A ``distributed.Client`` on ``address``; :class:`SchedulerError` if that fails."""
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError("--scheduler needs Dask distributed: pip install .[cluster]") from None
    try:
        return Client(address, timeout=f"{timeout_s:g}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerError(f"cannot connect to the Dask scheduler {address!r}: "
                             f"{type(exc).__name__}: {exc}") from None


def _run_dask(fn, tasks, on_result, scheduler) -> None:
    from distributed import as_completed

    own = not hasattr(scheduler, "submit")
    client = connect(scheduler) if own else scheduler
    try:
        futures = client.map(fn, list(tasks), pure=False, retries=0)
        index = {f.key: i for i, f in enumerate(futures)}
        lost, failed = [], []
        for fut in as_completed(futures):
            i = index[fut.key]
            try:
                # waits: a result held by a worker that died after the task finished goes
                # back to pending and the scheduler computes it again
                result = fut.result()
            except Exception as exc:  # the task's own error, or KilledWorker
                (lost if type(exc).__name__ == "KilledWorker" else failed).append((i, exc))
                continue
            on_result(i, result)
        if failed:
            i, exc = failed[0]
            raise TaskFailed(f"task {i} failed on the cluster: {type(exc).__name__}: {exc}"
                             + (f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""))
        if lost:
            raise WorkerLost(f"{len(lost)} task(s) lost their Dask worker more often than the "
                             f"scheduler's allowed-failures: {lost[0][1]}",
                             sorted(i for i, _ in lost))
    finally:
        if own:
            client.close()
