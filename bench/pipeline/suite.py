"""``make bench``: the suite run, every job and every study into one results folder.

:func:`run_suite` checks its arguments (all before any run), takes the folder's lock
(:class:`~bench.pipeline.lock.FolderLock`; a second process is refused at once), removes the
temporary files a killed writer left and the summaries of the previous run
(:mod:`bench.pipeline.folder`), then runs the benchmark's jobs
(:func:`~bench.pipeline.jobs.all_jobs`, :func:`~bench.pipeline.pool.run_jobs`), the studies
(:func:`run_all_studies`, which give their runs to the same runner), the robustness study of
the claims, and writes the summaries, figures, claims and report
(:func:`~bench.pipeline.outputs.write_outputs`) from the verified runs. With ``--jobs`` > 1
every phase runs on one warm pool (:class:`~bench.pipeline.workers.Workers`), and the studies
and the robustness study run side by side, so that the workers do not wait for one study's
next call (docs/architecture.md, "Where `make bench` spends its time"). The suite run owns
the :class:`~bench.pipeline.pool.Tally` of the runs it finished: Ctrl-C stops at once and says
how many runs are stored; the same command resumes.

Progress goes to stderr through :mod:`bench.progress` (a bar on a terminal, a line every few
seconds in a log): the runs, the studies' runs, the robustness study, the figures, and one
line at the start and end of the claims and the report.
"""

from __future__ import annotations

import contextlib
import functools
import queue
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from bench.errors import ConfigError, OutOfRangeError
from bench.paths import output_dir
from bench.pipeline.folder import ROBUSTNESS, clear_summaries, remove_temporaries
from bench.pipeline.jobs import all_jobs, check_jobs
from bench.pipeline.lock import FolderLock
from bench.pipeline.outputs import write_outputs
from bench.pipeline.pool import Tally, run_jobs
from bench.pipeline.workers import Workers
from bench.progress import progress
from bench.results.key import versions
from bench.results.tables import write_metrics, write_versions
from bench.studies.registry import STUDIES, Job

#: exit status after Ctrl-C (128 + SIGINT, as a shell reports it)
INTERRUPTED = 130
#: at most this many runs of one scenario and controller stepped together by the batched
#: loop (:func:`~bench.pipeline.pool.run_jobs`; the same stored runs as one at a time)
BATCH = 16


def run_all_studies(folder: Path, n_jobs: int = 1, quiet: bool = False,
                    only: list[str] | None = None, *, lock: FolderLock | None = None,
                    tally: Tally | None = None, workers: Workers | None = None,
                    also: Callable[[], Any] | None = None) -> tuple[dict[str, Any], Any]:
    """Run the registered studies of the chapters ``only`` (all when empty), as
    :func:`bench.studies.registry.run_studies` does, with one progress bar over all their
    runs (a study decides its runs as it goes, so the bar counts them, and names the study
    and how many are done) instead of a bar per batch of runs; and ``also()`` (the
    robustness study) after them, or beside them.

    With ``workers`` (the suite's shared pool) the studies run side by side, each in a thread
    of this process giving its runs to the shared pool (:func:`_side_by_side`): a study is a
    function of its own runs, so the studies do not wait for each other, and the workers
    never wait for one study's next call while others have runs to make. A run two studies
    ask for is computed once (:meth:`~bench.pipeline.workers.Workers.submit_runs`). The
    results are those of one study after the other (in registry order).

    Args:
        folder: the results folder.
        n_jobs: worker processes.
        quiet: no progress bar.
        only: chapters; None or empty: all.
        lock: the folder's lock, when the caller holds it (see
            :func:`~bench.pipeline.pool.run_jobs`).
        tally: counts the studies' finished runs.
        workers: the suite's shared pool (None: a pool per call of the runner, or this
            process for one job).
        also: run after the studies (one at a time) or beside them (``workers``).

    Returns:
        The studies' results by name (registry order) and what ``also()`` returned (None
        without it).
    """
    todo = [(name, st) for name, st in STUDIES.items() if not only or st.chapter in only]
    out: dict[str, Any] = {}
    with progress(None, "studies", unit="run", quiet=quiet) as bar:
        def runner(jobs: Sequence[Job], /) -> list[dict[str, Any]]:
            rows = run_jobs(jobs, folder, n_jobs, quiet=True, lock=lock, tally=tally,
                            batch=BATCH, workers=workers)
            bar.update(len(jobs))
            return rows

        if workers is None:
            for i, (name, st) in enumerate(todo):
                bar.set_description_str(f"studies {i}/{len(todo)} ({name})", refresh=False)
                out[name] = st.fn(folder, runner)
            bar.set_description_str(f"studies {len(todo)}/{len(todo)}", refresh=False)
            return out, (also() if also is not None else None)
        calls: dict[str, Callable[[], Any]] = {
            name: functools.partial(st.fn, folder, runner) for name, st in todo}
        if also is not None:
            calls[_ALSO] = also

        def finished(n: int) -> None:
            bar.set_description_str(f"studies {n}/{len(calls)}", refresh=False)

        res = _side_by_side(calls, workers, finished)
    return {name: res[name] for name, _ in todo}, res.get(_ALSO)


#: the key of ``also`` among the calls of :func:`_side_by_side`
_ALSO = "\0also"


def _side_by_side(calls: dict[str, Callable[[], Any]], workers: Workers,
                  finished: Callable[[int], None]) -> dict[str, Any]:
    """``calls`` each in a thread of this process (daemon: Ctrl-C never waits for one), their
    results by key; ``finished(n)`` after each. This thread waits in steps of half a second,
    so Ctrl-C stops it at once. The first call to fail stops the workers (the other calls
    then fail at their next run) and its error is raised; KeyboardInterrupt propagates (the
    caller abandons the workers)."""
    done: queue.Queue[tuple[str, Any, BaseException | None]] = queue.Queue()

    def call(key: str, fn: Callable[[], Any]) -> None:
        try:
            done.put((key, fn(), None))
        except BaseException as exc:  # reported by the waiting thread, not by threading
            done.put((key, None, exc))

    for key, fn in calls.items():
        threading.Thread(target=call, args=(key, fn), name=f"study {key}", daemon=True).start()
    out: dict[str, Any] = {}
    try:
        while len(out) < len(calls):
            try:
                key, res, exc = done.get(timeout=0.5)
            except queue.Empty:
                continue
            if exc is not None:
                raise exc
            out[key] = res
            finished(len(out))
    except BaseException:
        # stopped: the other calls fail at their next run; a few seconds for them to end,
        # so that the robustness study's checkpoint of its finished episodes is written
        workers.abandon()
        left, end = len(calls) - len(out) - 1, time.monotonic() + 5.0
        while left > 0 and time.monotonic() < end:
            with contextlib.suppress(queue.Empty):
                done.get(timeout=max(end - time.monotonic(), 0.01))
                left -= 1
        raise
    return out


def _interrupted(folder: Path, ids: list[str], tally: Tally, phase: str) -> str:
    """The line after Ctrl-C in ``phase``: what is stored, and how to resume."""
    n = tally.stored(folder, ids)
    extra = tally.others(ids)
    where = f"{folder / 'runs'}"
    if phase == "runs":
        what = f"{n} of {len(ids)} runs are stored in {where}"
    else:
        what = (f"all {len(ids)} runs{f' and {extra} study runs' if extra else ''} are "
                f"stored in {where}, the summaries and the report are not written")
        if phase == "robustness":
            what += (f"; the robustness study keeps its finished episodes in "
                     f"{folder / ROBUSTNESS / 'runs.parquet'}")
    return f"interrupted: {what}; rerun the same command to resume\n"


def run_suite(out: str = "results", jobs: int = 1, quiet: bool = False,
              only: list[str] | None = None, *, scenarios: list[str] | None = None,
              controllers: list[str] | None = None, mc: int | None = None) -> int:
    """Run the benchmark, write metrics, figures, claims and the report; print a summary
    (:func:`bench.reporting.summary.format_summary`: per chapter the runs, the diverged ones
    by controller and scenario, the claims' verdicts; the robustness per claim; the totals
    and the paths of ``report.html`` and ``metrics.csv``, where the full tables are).

    After the studies, the robustness study of the headline claims runs into
    ``out/robustness`` (:mod:`bench.mc.claims`, plan ``bench/data/robustness.toml``; not with
    ``scenarios``/``controllers``; with ``only``, the claims whose runs lie in the chapters).

    Args:
        out: the results folder (``--out``).
        jobs: worker processes (``--jobs``, >= 1).
        quiet: no progress, and of the summary only the totals and the paths.
        only: chapters (as declared, see :func:`bench.pipeline.jobs.chapters`).
        scenarios: scenario or sweep names to run (see :func:`bench.pipeline.jobs.all_jobs`);
            with this or ``controllers`` the studies (which need their own runs) are skipped.
        controllers: controller names to run.
        mc: episodes of the robustness study (``--mc N``, >= 2; None: the plan's).

    Returns:
        The exit status: 0, or :data:`INTERRUPTED` (130) after Ctrl-C, which prints one line
        saying how many runs are stored.

    Raises:
        ConfigError: bad ``--out``, ``--jobs``, chapter, scenario or controller, a selection
            of no run, or the folder is in use by another bench process (all before any run).
    """
    from bench.mc.claims.plan import load_plan
    from bench.mc.claims.study import run_robustness
    from bench.reporting.summary import format_summary

    check_jobs(jobs)
    if mc is not None and (isinstance(mc, bool) or not isinstance(mc, int) or mc < 2):
        raise OutOfRangeError("--mc", mc, "an integer >= 2")
    if mc is not None and (scenarios or controllers):
        raise ConfigError("--mc runs the robustness study of the claims, which needs the "
                          "whole benchmark: not with --scenario or --controller")
    plan = load_plan().with_episodes(mc)  # a bad plan is refused before any run
    js = all_jobs(only, scenarios=scenarios, controllers=controllers)
    folder = output_dir(out, "--out")
    ids = [j.run_id for j in js]
    with FolderLock(folder) as lock:
        remove_temporaries(folder)
        tally = Tally()
        phase = "runs"
        # one warm pool for every phase (bench.pipeline.workers); one job: this process
        workers = Workers(jobs, lock) if jobs > 1 else None
        try:
            clear_summaries(folder)
            rows = run_jobs(js, folder, jobs, quiet, lock=lock, tally=tally, batch=BATCH,
                            workers=workers)
            phase = "studies"
            n_cached = sum(r.pop("cached", False) for r in rows)

            def robust() -> dict[str, Any]:
                nonlocal phase
                phase = "robustness"
                return run_robustness(folder / ROBUSTNESS, plan, jobs=jobs, quiet=quiet,
                                      chapters=only,
                                      scheduler=None if workers is None else workers.scheduler())

            studies: dict[str, Any]
            robustness: dict[str, Any]
            if scenarios or controllers:
                studies, robustness = {}, {}
            else:
                studies, robustness = run_all_studies(folder, jobs, quiet, only, lock=lock,
                                                      tally=tally, workers=workers,
                                                      also=robust)
            phase = "outputs"
            write_metrics(folder, rows)
            write_versions(folder, rows)
            claims, figs = write_outputs(folder, rows, studies, quiet, robustness,
                                          jobs=jobs, lock=lock, workers=workers)
        except KeyboardInterrupt:
            if workers is not None:
                workers.abandon()
            sys.stderr.write(_interrupted(folder, ids, tally, phase))
            sys.stderr.flush()
            return INTERRUPTED
        except BaseException:
            if workers is not None:
                workers.abandon()
            raise
        if workers is not None:
            workers.close()
    print(format_summary(rows, claims, folder, cached=n_cached, figures=len(figs),
                         robustness=robustness, versions=versions(), quiet=quiet))
    return 0
