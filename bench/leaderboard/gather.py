"""Every study of a leaderboard in one map over one scheduler.

A leaderboard is many small studies: per cell one study of every law (the default policy) and,
with the tuned policy, one study per law (``cells-tuned/<cell>/<law>/``). Run one after the
other (:func:`bench.mc.study.run_study`), each study's map ends with one worker idle while the
other runs the last task, and a tuned study at N = 2 is a single task (one law, two episodes),
so one of two workers idles through every one of them. Here every study is planned first
(:func:`bench.mc.study.plan_study`: its store read and verified, its pending specs listed),
the pending tasks of all of them are mapped on the scheduler in one go (the workers busy until
the last task), each returned row is filed under its own study, and each study is finished as
:func:`~bench.mc.study.run_study` finishes it (:func:`bench.mc.study.finish_study`). The rows
are those of the per-study path (a row is a pure function of its spec), and so are
``episodes.parquet`` and ``summary.json`` but for ``wall_time_s`` (here: the seconds from the
start of the map to the study's last row).

Resume and interrupts as :func:`~bench.mc.study.run_study`: the studies with new rows are
checkpointed every ``checkpoint_s`` seconds and when the map is interrupted or fails (every
file written atomically, so each store stays a valid one and a rerun computes only what is
missing).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: seconds between checkpoints of the studies that got new rows
CHECKPOINT_S = 10.0


def run_plans(plans: Sequence[Any], sched: Any, jobs: int, *, n_resamples: int = 200,
              progress: bool = False, checkpoint_s: float = CHECKPOINT_S) -> list[Path]:
    """Run the pending tasks of every planned study (:class:`bench.mc.study.Plan`) in one map
    over ``sched`` (not closed here), then finish every study; returns their folders.

    Args:
        plans: the studies (distinct folders).
        sched: a :mod:`bench.mc.schedulers` scheduler.
        jobs: its workers (each study's task size as :func:`~bench.mc.study.run_study`'s).
        n_resamples: bootstrap resamples of each ``summary.json``.
        progress: a progress bar over episodes.
        checkpoint_s: seconds between checkpoints.

    Raises:
        ConfigError: two plans with one folder.
    """
    from bench.errors import ConfigError
    from bench.mc.study import finish_study
    from bench.mc.tasks import run_task
    from bench.progress import progress as bar_of

    folders = [p.out.resolve() for p in plans]
    if len(set(folders)) != len(folders):
        raise ConfigError("leaderboard: two studies planned into one folder")
    owner, tasks = [], []
    for j, p in enumerate(plans):
        for t in p.tasks(jobs):
            owner.append(j)
            tasks.append(t)
    if tasks and hasattr(sched, "prepare"):  # Dask: the outside controllers' files
        sched.prepare(sorted({c for p in plans for c in p.controllers}))
    rows = [dict(p.kept) for p in plans]
    done = [0.0] * len(plans)
    dirty: set[int] = set()

    def save() -> None:
        for j in sorted(dirty):
            plans[j].checkpoint(rows[j])
        dirty.clear()

    t0 = last = time.perf_counter()
    bar = bar_of(sum(len(t) for t in tasks), f"{len(plans)} studies ({sched.description})",
                 unit="episode", quiet=not progress, leave=False)
    try:
        for i, result in sched.map_unordered(run_task, tasks):
            j = owner[i]
            for r in result:
                rows[j][(r["episode"], r["controller"])] = r
            dirty.add(j)
            done[j] = time.perf_counter() - t0
            bar.update(len(result))
            if time.perf_counter() - last > checkpoint_s:
                save()
                last = time.perf_counter()
    except BaseException:
        save()  # keep what finished (interrupt, a lost scheduler, a failed run)
        raise
    finally:
        bar.close()
    return [finish_study(p, r, w, n_resamples=n_resamples)
            for p, r, w in zip(plans, rows, done, strict=True)]
