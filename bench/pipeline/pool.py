"""Running jobs: serially or in a pool of worker processes, with a progress bar.

:func:`run_jobs` executes jobs (:func:`bench.pipeline.execute.execute`: cached, verified)
into a results folder, holding its lock (:class:`~bench.pipeline.lock.FolderLock`; given one
when its caller holds the folder already); a damaged cached run is reported in one line on
stderr, and one line counts the runs whose metrics were recomputed from their stored time
series. Ctrl-C stops at once: the workers are terminated (every file is written atomically,
so a run in progress leaves at most a temporary file, removed at the next start). A suite run
counts the runs finished so far in a :class:`Tally`, for the line Ctrl-C prints.
:func:`job_runner` makes the :class:`~bench.studies.registry.Runner` the studies are given.
"""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, as_completed, wait
from pathlib import Path
from typing import Any

from bench.pipeline.execute import batch_key, execute_batch, stamp
from bench.pipeline.folder import remove_temporaries, runs_folder
from bench.pipeline.jobs import check_jobs
from bench.pipeline.lock import FolderLock
from bench.pipeline.workers import Workers, _abandon, _worker_init
from bench.progress import note, progress
from bench.studies.registry import Job, Runner


class Tally:
    """The run ids finished (computed or verified) during one suite run, the studies' runs
    included: what the line after Ctrl-C counts.

    Attributes:
        ids: the finished run ids.
    """

    def __init__(self) -> None:
        self.ids: set[str] = set()

    def add(self, run_id: str) -> None:
        """Count a finished run."""
        self.ids.add(run_id)

    def stored(self, folder: Path, ids: Iterable[str]) -> int:
        """How many of ``ids`` are stored in ``folder/runs``: finished now, or both files there
        from before."""
        runs = folder / "runs"
        return sum(rid in self.ids or ((runs / f"{rid}.json").is_file()
                                       and (runs / f"{rid}.npz").is_file()) for rid in ids)

    def others(self, ids: Iterable[str]) -> int:
        """How many finished runs are not among ``ids`` (the studies' own runs)."""
        return len(self.ids - set(ids))


def tasks(jobs: Sequence[Job], batch: int = 1, n_jobs: int = 1) -> list[list[Job]]:
    """The tasks of :func:`run_jobs`: the jobs of one scenario and one of the package's
    controllers (:func:`~bench.pipeline.execute.batch_key`) grouped, in order of their first
    job, each group cut into nearly equal tasks of at most ``batch`` jobs (and into at least
    its share of the ``n_jobs`` workers, so that a study of one group keeps every worker
    busy); a job of an outside controller is a task alone. ``batch`` = 1: one task per job,
    in job order."""
    if batch <= 1:
        return [[j] for j in jobs]
    groups: dict[Any, list[Job]] = {}
    for i, j in enumerate(jobs):
        k = batch_key(j)
        groups.setdefault(i if k is None else k, []).append(j)
    out: list[list[Job]] = []
    for g in groups.values():
        m = max(math.ceil(len(g) / batch), min(len(g), math.ceil(n_jobs * len(g) / len(jobs))))
        q, r = divmod(len(g), m)
        cuts = [0]
        for i in range(m):
            cuts.append(cuts[-1] + q + (i < r))
        out += [g[a:b] for a, b in itertools.pairwise(cuts)]
    return out


def run_jobs(jobs: Sequence[Job], out: Path, n_jobs: int = 1, quiet: bool = False, *,
             lock: FolderLock | None = None, tally: Tally | None = None,
             batch: int = 1, workers: Workers | None = None) -> list[dict]:
    """Run jobs (cached, in ``n_jobs`` processes) with a progress bar; rows in job order.

    A damaged cached run is reported in one line on stderr and recomputed; runs whose metrics
    were recomputed from their stored time series (the metrics code changed) are counted in
    one line. KeyboardInterrupt propagates (workers terminated).

    Args:
        jobs: the runs.
        out: the results folder.
        n_jobs: worker processes (>= 1; 1: in this process).
        quiet: no progress bar.
        lock: the lock of ``out``, held by the caller; None: taken here for the duration
            (and the temporary files a killed writer left are removed,
            :func:`~bench.pipeline.folder.remove_temporaries`).
        tally: counts the finished runs (a suite run's, for its Ctrl-C line).
        batch: at most this many runs of one scenario and controller stepped together by
            the batched loop (:func:`tasks`, :func:`~bench.pipeline.execute.execute_batch`;
            the same stored runs and rows as 1, faster; Ctrl-C loses the batches in
            progress). 1: one run at a time, in job order.
        workers: a suite run's shared pool (:class:`~bench.pipeline.workers.Workers`, of
            ``n_jobs`` processes) to run on instead of a pool of this call's own; other
            threads may run jobs on it at the same time (a run one of them is computing is
            waited for, then taken from the cache).

    Raises:
        OutOfRangeError: ``n_jobs`` < 1.
        ConfigError: another process holds the folder.
    """
    check_jobs(n_jobs)
    out = Path(out)
    with contextlib.ExitStack() as stack:
        if lock is None:
            lock = stack.enter_context(FolderLock(out))
            remove_temporaries(out)
        return _run(jobs, out, n_jobs, quiet, lock, tally, batch, workers)


def _run(jobs: Sequence[Job], out: Path, n_jobs: int, quiet: bool, lock: FolderLock,
         tally: Tally | None, batch: int = 1, workers: Workers | None = None) -> list[dict]:
    """:func:`run_jobs`, the lock held."""
    runs_folder(out)
    st = stamp()
    rows: dict[str, dict[str, Any]] = {}
    remetered = 0
    # on a terminal a bar, in a log a line every few seconds; --quiet: nothing
    bar = progress(len(jobs), "runs", unit="run", quiet=quiet)

    def take(job: Job, row: dict[str, Any]) -> None:
        nonlocal remetered
        damaged = row.pop("damaged", None)
        remetered += bool(row.pop("remetered", False))
        if damaged:
            note(f"{out / 'runs' / job.run_id}: cached result damaged ({damaged}); "
                 "recomputed")
        rows[job.run_id] = row
        if tally is not None:
            tally.add(job.run_id)
        bar.update()

    try:
        todo = tasks(jobs, batch, n_jobs)
        if n_jobs <= 1:
            for task in todo:
                for j, row in zip(task, execute_batch(task, str(out), st), strict=True):
                    take(j, row)
        elif workers is None:
            pool = ProcessPoolExecutor(max_workers=n_jobs, initializer=_worker_init,
                                       initargs=(lock,))
            futs: dict[Future, list[Job]] = {}
            try:
                futs = {pool.submit(execute_batch, task, str(out), st): task for task in todo}
                for f in as_completed(futs):
                    for j, row in zip(futs[f], f.result(), strict=True):
                        take(j, row)
            except BaseException:
                _abandon(pool, futs)
                raise
            pool.shutdown()
        else:
            _on_shared(workers, todo, str(out), st, take)
    finally:
        bar.close()
        if remetered:
            note(f"{out / 'runs'}: metrics of {remetered} run(s) recomputed from their "
                 "stored time series (metrics code changed; nothing simulated)")
    return [rows[j.run_id] for j in jobs]


def _on_shared(workers: Workers, todo: list[list[Job]], out: str, st: dict[str, Any],
               take: Callable[[Job, dict[str, Any]], None]) -> None:
    """The tasks ``todo`` on the shared pool, each handed to ``take`` as it finishes; a task
    with a run another thread's task computes now waits for that one (and then finds it in
    the cache). Interruptible: waits in steps of half a second."""
    futs: dict[Future, list[Job]] = {}
    blocked: list[tuple[list[Job], list[Future]]] = []
    waiting = list(todo)
    try:
        while waiting or futs or blocked:
            for task in waiting:
                f, busy = workers.submit_runs([j.run_id for j in task], execute_batch, task,
                                              out, st)
                if f is None:
                    blocked.append((task, busy))
                else:
                    futs[f] = task
            waiting = [t for t, busy in blocked if all(b.done() for b in busy)]
            blocked = [(t, busy) for t, busy in blocked if not all(b.done() for b in busy)]
            if waiting:
                continue
            watch = set(futs) | {b for _, busy in blocked for b in busy}
            done, _ = wait(watch, timeout=0.5, return_when=FIRST_COMPLETED)
            for f in done & set(futs):
                for j, row in zip(futs.pop(f), f.result(), strict=True):
                    take(j, row)
    except BaseException:
        for f in futs:
            f.cancel()
        raise


def job_runner(out: Path, n_jobs: int = 1, quiet: bool = False, *,
               lock: FolderLock | None = None, batch: int = 1) -> Runner:
    """A :class:`~bench.studies.registry.Runner` running jobs into ``out`` (:func:`run_jobs`;
    ``lock``: the folder's, when the caller holds it; ``batch``: as there)."""

    def runner(jobs: Sequence[Job], /) -> list[dict[str, Any]]:
        return run_jobs(jobs, out, n_jobs, quiet, lock=lock, batch=batch)

    return runner
