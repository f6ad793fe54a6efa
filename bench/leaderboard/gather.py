"""The leaderboard's work as few maps over one scheduler, each study a task.

A leaderboard is many small studies: per cell one Monte Carlo study of every law (the default
policy) and, with the tuned policy, one per law (``cells-tuned/<cell>/<law>/``, at N = 2 two
episodes), and one Optuna study per robot and law. Run one after the other, each map over the
workers ends with one worker idle (a tuned cell's study is one or two tasks: one worker idles
through all of it), and this process spends as long as the workers on each study's own
bookkeeping (reading and verifying its store, its ``summary.json``'s bootstrap statistics,
writing its files: about 0.5 s of CPU a study, more than its episodes at N = 2). Here a study
is one task (:func:`study_task`: :func:`bench.mc.study.run_study` run whole in a worker, its
episodes one after the other there), and the tasks are mapped in one go (:func:`run_all`), the
largest first: the workers are busy until the last study, and this process only waits.

A study's rows are a pure function of its specs, so its ``episodes.parquet`` and
``summary.json`` are those of :func:`~bench.mc.study.run_study` called here (but the
``wall_time_s``); resume and interrupts are its own: each study checkpoints its rows, a rerun
reuses every verified row and computes only the missing ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any


def call(task: tuple[Any, Any]) -> Any:
    """``fn(arg)`` of a task ``(fn, arg)`` (picklable when ``fn`` is a module's function)."""
    fn, arg = task
    return fn(arg)


def run_all(sched: Any, tasks: Sequence[tuple[Any, Any]]) -> list[Any]:
    """The results of ``(fn, arg)`` tasks mapped in one go over ``sched`` (a
    :mod:`bench.mc.schedulers` scheduler, not closed here), in the tasks' order."""
    out: list[Any] = [None] * len(tasks)
    for i, r in sched.map_unordered(call, list(tasks)):
        out[i] = r
    return out


def study_task(args: dict[str, Any]) -> Path:
    """One study run whole in this process (:func:`bench.mc.study.run_study` on the serial
    scheduler; ``args``: its arguments by name, ``jobs`` the leaderboard's, which sizes the
    study's tasks as in a study of its own)."""
    from bench.mc.schedulers import Serial
    from bench.mc.study import run_study

    return run_study(scheduler=Serial(), **args)


def study_args(scenario: str, laws: list[str], n: int, seed: int, perturb: list[str],
               folder: Path, overrides: dict[str, Any], jobs: int) -> dict[str, Any]:
    """The arguments of :func:`study_task` of a leaderboard study."""
    return {"scenario": scenario, "controllers": laws, "n_episodes": n, "seed": seed,
            "perturbations": perturb, "out_dir": folder, "jobs": jobs,
            "overrides": overrides, "n_resamples": 200}
