"""One warm pool of worker processes for a whole suite run, shared by every phase.

A suite run (:func:`bench.pipeline.suite.run_suite`) used to start a process pool per call of
the runner: the benchmark's jobs, each of the 120 calls the studies make, the robustness study
and the figures each started ``--jobs`` fresh workers (which import the package and compile
their models again) and let them idle while the calls with one to three runs finished.
:class:`Workers` is started once and given to every phase instead:

- :meth:`Workers.submit` queues a task with a priority (lower first, then in order of
  submission) and keeps at most ``n_jobs + 1`` tasks in the process pool at once, so that a
  study's next call, submitted while the robustness study's episodes fill the pool, starts as
  soon as a worker is free instead of after every episode already queued (:data:`STUDY` before
  :data:`FILLER`);
- :meth:`Workers.submit_runs` lets the threads that run the studies side by side share one run id:
  a task whose run is in progress in another thread's task waits for it and then finds it in
  the verified cache, so two studies asking for the same run never simulate or write it twice;
- :meth:`Workers.scheduler` is a :class:`bench.mc.schedulers.Scheduler` of the pool for the
  robustness study (:func:`bench.mc.claims.study.run_robustness`);
- :meth:`Workers.abandon` stops everything at once (Ctrl-C): the queued tasks are cancelled,
  the workers terminated (every file is written atomically), and every thread waiting for a
  task gets :class:`~concurrent.futures.CancelledError`.

Where a task runs and in which order never changes what it computes (a task is a pure function
of its jobs and the verified cache, :mod:`bench.pipeline.execute`), so the stored runs are the
same as with a pool per call, or with one process.
"""

from __future__ import annotations

import contextlib
import heapq
import itertools
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import CancelledError, Future, ProcessPoolExecutor, wait
from typing import Any

from bench.blas import one_blas_thread
from bench.pipeline.lock import FolderLock


def _worker_init(lock: FolderLock | None) -> None:
    """In a pool worker: Ctrl-C is the parent's business (it terminates the workers), and
    the lock file descriptor inherited by fork is closed (the lock stays the parent's)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if lock is not None:
        lock.forget_inherited()
    one_blas_thread()  # a spawned worker too (bench/blas.py)


def _abandon(pool: ProcessPoolExecutor, futs: dict[Future, Any]) -> None:
    """Stop a pool at once: cancel what has not started, terminate the workers (a run in
    progress is lost; its files are written atomically, so nothing half-written remains
    but a temporary file, removed at the next start)."""
    for f in futs:
        f.cancel()
    procs = list((getattr(pool, "_processes", None) or {}).values())
    thread = getattr(pool, "_executor_manager_thread", None)  # shutdown forgets it
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=5)
    # the pool's manager thread closes its wake-up pipe when it ends; Python's exit hook
    # (concurrent.futures.process._python_exit, 3.11) writes to that pipe without the
    # pool's lock, so an exit while the thread is still closing it printed "OSError: Bad
    # file descriptor" with a traceback after the "interrupted" line (1 exit in ~10 under
    # load). Once the thread has ended, the hook skips the closed pipe.
    if thread is not None:
        with contextlib.suppress(Exception):
            thread.join(timeout=5)


#: priority of the studies' tasks and of the benchmark's own jobs
STUDY = 0
#: priority of the robustness study's episodes: they fill the workers the studies leave idle
FILLER = 1


class Workers:
    """A pool of ``n_jobs`` worker processes (started at the first task) with a priority queue
    in front of it; thread-safe.

    Args:
        n_jobs: worker processes (>= 2; one job runs in the calling process, without this).
        lock: the results folder's lock, held by the caller (the workers close their inherited
            descriptor of it, :func:`_worker_init`).

    Attributes:
        n_jobs: worker processes.
    """

    def __init__(self, n_jobs: int, lock: FolderLock | None = None) -> None:
        if n_jobs < 2:
            raise ValueError(f"Workers needs n_jobs >= 2, got {n_jobs}")
        self.n_jobs = n_jobs
        self._lock_file = lock
        self._pool: ProcessPoolExecutor | None = None
        self._cv = threading.Condition()
        self._queue: list[tuple[int, int, Future, Callable[..., Any], tuple[Any, ...]]] = []
        self._order = itertools.count()
        self._running: dict[Future, Future] = {}  # the pool's future -> the caller's
        self._claims: dict[str, Future] = {}  # run id -> the future of the task computing it
        self._stopped = False

    # --- the queue ------------------------------------------------------------------------
    def submit(self, fn: Callable[..., Any], *args: Any, priority: int = STUDY) -> Future:
        """Queue ``fn(*args)`` (picklable) for a worker; its future.

        Raises:
            CancelledError: the pool was abandoned (Ctrl-C).
        """
        fut: Future = Future()
        with self._cv:
            if self._stopped:
                raise CancelledError("the workers were stopped")
            heapq.heappush(self._queue, (priority, next(self._order), fut, fn, args))
            self._pump()
        return fut

    def _pump(self) -> None:
        """Move queued tasks into the pool while fewer than ``n_jobs + 1`` are there (one
        more than the workers, so a worker that finishes finds its next task waiting); the
        condition is held."""
        while self._queue and len(self._running) <= self.n_jobs and not self._stopped:
            _, _, fut, fn, args = heapq.heappop(self._queue)
            if not fut.set_running_or_notify_cancel():
                continue
            if self._pool is None:
                self._pool = ProcessPoolExecutor(max_workers=self.n_jobs,
                                                 initializer=_worker_init,
                                                 initargs=(self._lock_file,))
            try:
                inner = self._pool.submit(fn, *args)
            except Exception as exc:  # a broken pool (a worker killed): the caller's error
                fut.set_exception(exc)
                continue
            self._running[inner] = fut
            inner.add_done_callback(self._done)

    def _done(self, inner: Future) -> None:
        """A task of the pool ended: hand its result over, queue the next."""
        with self._cv:
            fut = self._running.pop(inner, None)
            self._pump()
        if fut is None or fut.done():
            return
        with contextlib.suppress(Exception):  # abandoned meanwhile: already cancelled
            if inner.cancelled():
                fut.set_exception(CancelledError("the workers were stopped"))
            elif inner.exception() is not None:
                fut.set_exception(inner.exception())
            else:
                fut.set_result(inner.result())

    # --- run ids shared by threads ----------------------------------------------------------
    def submit_runs(self, run_ids: Sequence[str], fn: Callable[..., Any], *args: Any,
                    priority: int = STUDY) -> tuple[Future | None, list[Future]]:
        """Queue ``fn(*args)``, a task computing the runs ``run_ids``, unless a task of
        another thread computes one of them now: then ``(None, their futures)``, and the
        caller submits it again once they are done (it then finds those runs in the verified
        cache). Else ``(its future, [])``; until it is done, it is what a task of the same
        runs waits for.

        Raises:
            CancelledError: the pool was abandoned (Ctrl-C).
        """
        with self._cv:
            busy = list({id(f): f for r in run_ids
                         if (f := self._claims.get(r)) is not None and not f.done()}.values())
            if busy:
                return None, busy
            fut = self.submit(fn, *args, priority=priority)
            for r in run_ids:
                self._claims[r] = fut
        fut.add_done_callback(self._release)
        return fut, []

    def _release(self, fut: Future) -> None:
        with self._cv:
            for r in [r for r, g in self._claims.items() if g is fut]:
                del self._claims[r]

    # --- the robustness study -------------------------------------------------------------
    def scheduler(self, priority: int = FILLER) -> _Scheduler:
        """A :class:`bench.mc.schedulers.Scheduler` submitting to this pool."""
        return _Scheduler(self, priority)

    # --- the end --------------------------------------------------------------------------
    def abandon(self) -> None:
        """Stop at once: cancel what has not started, terminate the workers (a task in
        progress is lost; its files are written atomically), fail every waiting future."""
        with self._cv:
            self._stopped = True
            queued = [q[2] for q in self._queue]
            self._queue.clear()
            running = dict(self._running)
            self._running.clear()
        for f in queued:
            f.cancel()
        if self._pool is not None:
            _abandon(self._pool, dict.fromkeys(running))
        for f in running.values():
            with contextlib.suppress(Exception):
                if not f.done():
                    f.set_exception(CancelledError("the workers were stopped"))

    def close(self) -> None:
        """Wait for the pool's tasks and stop its workers (idempotent)."""
        with self._cv:
            self._stopped = True
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown()

    def __enter__(self) -> Workers:
        return self

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abandon()


class _Scheduler:
    """:meth:`Workers.scheduler`: the robustness study's tasks on a shared pool (closing it
    is the suite's business, so :meth:`close` does nothing)."""

    def __init__(self, workers: Workers, priority: int) -> None:
        self._workers = workers
        self._priority = priority
        self.workers = workers.n_jobs
        self.description = f"processes ×{workers.n_jobs}, shared"

    def map_unordered(self, fn: Callable[[Any], Any],
                      tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        futs = {self._workers.submit(fn, t, priority=self._priority): i
                for i, t in enumerate(tasks)}
        pending = set(futs)
        try:
            while pending:
                done, pending = wait(pending, timeout=0.5, return_when="FIRST_COMPLETED")
                for f in done:
                    yield futs[f], f.result()
        finally:
            for f in pending:
                f.cancel()

    def close(self) -> None:
        return None
