"""Throughput of a Monte Carlo study on each scheduler, measured side by side in one run.

The same study (fresh folder each time, so nothing is resumed) runs on ``processes`` with one
job (in this process, as ``--jobs 1`` does), on ``processes`` and on ``threads`` with 1 and
``jobs`` workers, on a cold ``dask-local`` cluster of ``jobs`` workers (started for the study
and closed after it) and on a warm one (:func:`bench.mc.schedulers.warm_cluster`, as the
second study of a command finds it). The wall time of a scheduler is that of the whole
study: pool or cluster start-up (Dask's workers are fresh interpreters that import the
project; the pool's are forked) and shutdown, the episodes, the parquet and summary. One
untimed episode first warms this process (imports, compiled models), so the one-job run is
in its steady state; the warm cluster runs one untimed study first. ``rounds`` > 1 repeats
the whole sequence (the schedulers interleaved, so a burst of load on the machine hits them
alike) and keeps each scheduler's median. With episodes/s r (one episode = one controller on
one draw),

.. math::

    \\text{speedup} = r_{S\\times J} / r_{S\\times 1}, \\qquad
    \\text{dask overhead} = 100\\,(t_{\\text{dask-local}\\times J} /
    t_{\\text{processes}\\times J} - 1)\\ \\%.

Targets (on an idle machine with ``jobs`` cores): speedup ≥ :data:`SPEEDUP_TARGET` for 2
jobs, overhead ≤ :data:`OVERHEAD_TARGET` %. Start-up is a fixed cost, so the study must be long
for the ratio to measure the schedulers; that fixed cost of Dask (a cluster that starts,
imports the project on its workers and closes) is measured on its own as well
(:func:`dask_fixed_cost`).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bench.errors import OutOfRangeError

#: speedup of ``processes`` 2 jobs over 1 job the schedulers should reach on 2 idle cores
SPEEDUP_TARGET = 1.7
#: largest wall-time overhead of ``dask-local`` over ``processes`` at the same workers [%]
OVERHEAD_TARGET = 10.0


@dataclass(frozen=True)
class Throughput:
    """Wall times of one study on each scheduler.

    Args:
        runs: episodes × controllers of the study (rows of ``episodes.parquet``).
        jobs: workers of the parallel schedulers.
        wall_s: scheduler label -> wall time of the whole study [s]; the labels are
            ``processes ×1``, ``processes ×J``, ``threads ×1``, ``threads ×J``,
            ``dask-local ×J`` (cold) and ``dask-local ×J warm``; a label not measured is
            absent, and so is what is computed from it.
        dask_fixed_s: wall time of a ``dask-local`` cluster that only starts, has each
            worker import the project, and closes [s] (the fixed part of its overhead).
    """

    runs: int
    jobs: int
    wall_s: dict[str, float] = field(default_factory=dict)
    dask_fixed_s: float | None = None

    def __post_init__(self) -> None:
        if self.runs < 1:
            raise OutOfRangeError("runs", self.runs, ">= 1")
        if self.jobs < 2:
            raise OutOfRangeError("jobs", self.jobs, ">= 2")
        for k, v in self.wall_s.items():
            if not v > 0:
                raise OutOfRangeError(f"wall_s[{k}]", v, "> 0 s")
        if self.dask_fixed_s is not None and not self.dask_fixed_s > 0:
            raise OutOfRangeError("dask_fixed_s", self.dask_fixed_s, "> 0 s")

    @property
    def rate(self) -> dict[str, float]:
        """Episodes per second of each scheduler [1/s]."""
        return {k: self.runs / v for k, v in self.wall_s.items()}

    def _ratio(self, a: str, b: str) -> float | None:
        w = self.wall_s
        return w[a] / w[b] if a in w and b in w else None

    @property
    def speedup(self) -> float:
        """Episodes/s of ``processes`` with ``jobs`` workers over one job."""
        return self._ratio("processes ×1", f"processes ×{self.jobs}")  # type: ignore[return-value]

    @property
    def speedup_threads(self) -> float | None:
        """Episodes/s of ``threads`` with ``jobs`` threads over one thread (``threads ×1``, or
        else ``processes ×1``: the same function in this process; None: not run)."""
        one = "threads ×1" if "threads ×1" in self.wall_s else "processes ×1"
        return self._ratio(one, f"threads ×{self.jobs}")

    @property
    def dask_overhead_pct(self) -> float | None:
        """Extra wall time of a cold ``dask-local`` over ``processes`` at ``jobs`` workers [%]
        (None: not run)."""
        r = self._ratio(f"dask-local ×{self.jobs}", f"processes ×{self.jobs}")
        return None if r is None else 100.0 * (r - 1.0)

    @property
    def dask_warm_overhead_pct(self) -> float | None:
        """The same for a warm ``dask-local`` cluster [%] (None: not run)."""
        r = self._ratio(f"dask-local ×{self.jobs} warm", f"processes ×{self.jobs}")
        return None if r is None else 100.0 * (r - 1.0)

    def to_dict(self) -> dict[str, Any]:
        """Everything as plain numbers (for ``make perf``'s output)."""
        return {"runs": self.runs, "jobs": self.jobs, "wall_s": dict(self.wall_s),
                "episodes_per_s": self.rate, "speedup": self.speedup,
                "speedup_threads": self.speedup_threads, "speedup_target": SPEEDUP_TARGET,
                "dask_overhead_pct": self.dask_overhead_pct,
                "dask_warm_overhead_pct": self.dask_warm_overhead_pct,
                "dask_overhead_target_pct": OVERHEAD_TARGET, "dask_fixed_s": self.dask_fixed_s}


def _import_project(_: Any) -> bool:
    """A task that only imports what an episode needs (a fresh worker's first cost)."""
    import bench.mc.study  # noqa: F401

    return True


def dask_fixed_cost(jobs: int) -> float:
    """Wall time of a ``dask-local`` cluster of ``jobs`` workers that starts, imports the
    project on its workers (one task each, about) and closes [s]."""
    t0 = time.perf_counter()
    from bench.mc.schedulers import Dask

    sched = Dask(None, jobs, warm=False)
    try:
        for _ in sched.map_unordered(_import_project, [None] * int(jobs)):
            pass
    finally:
        sched.close()
    return time.perf_counter() - t0


#: the study of ``make perf``: 1280 episodes × 2 controllers = 2560 runs of 1.2-s episodes at
#: 8 ms (the size of the Dask target, :data:`bench.perf.DASK_RUNS`)
EPISODES, OVERRIDES = 1280, {"duration": 1.2, "control_period": 0.008, "physics_dt": 0.001}


def measure_throughput(scenario: str = "rt-motor",
                       controllers: Sequence[str] = ("kelly", "slotine_li"),
                       episodes: int = EPISODES, jobs: int = 2,
                       perturbations: Sequence[str] = ("theta0_fraction=abs-uniform:0.5:1.0",),
                       overrides: dict[str, Any] | None = None, seed: int = 0,
                       fixed_cost: bool = True, rounds: int = 1,
                       schedulers: Sequence[str] = ("processes", "threads", "dask-local",
                                                    "dask-local warm")) -> Throughput:
    """Run the same study on each scheduler (module docstring; each in a fresh temporary
    folder, ``rounds`` times interleaved) and time each.

    Args:
        scenario: registered scenario.
        controllers: controllers of the study.
        episodes: episodes of the study (each runs every controller).
        jobs: workers of the parallel schedulers (≥ 2).
        perturbations: ``KEY=DIST`` specs (:mod:`bench.mc.perturb`).
        overrides: fixed run keys of every episode (None: :data:`OVERRIDES`).
        seed: study seed.
        fixed_cost: measure :func:`dask_fixed_cost` too (last).
        rounds: repetitions of the sequence (≥ 1); each wall time is the median.
        schedulers: which to run: ``processes`` (×1 and ×``jobs``), ``threads`` (×``jobs``;
            its one-worker run is ``processes ×1``, the tasks in this process),
            ``threads ×1`` (one thread of a pool, to check that the pool costs nothing),
            ``dask-local`` (cold), ``dask-local warm``.

    Returns:
        The wall times (:class:`Throughput`).

    Raises:
        ConfigError: a bad scenario, controller, perturbation or size.
        OutOfRangeError: ``jobs`` < 2, ``rounds`` < 1, an unknown scheduler.
    """
    from bench.mc.schedulers import (
        Dask,
        Processes,
        Serial,
        Threads,
        close_warm,
        has_warm_cluster,
        warm_cluster,
    )
    from bench.mc.study import episode_specs, run_study
    from bench.mc.tasks import run_one

    if int(jobs) < 2:
        raise OutOfRangeError("jobs", jobs, ">= 2")
    if int(rounds) < 1:
        raise OutOfRangeError("rounds", rounds, ">= 1")
    known = ("processes", "threads", "threads ×1", "dask-local", "dask-local warm")
    if any(s not in known for s in schedulers):
        raise OutOfRangeError("schedulers", list(schedulers), f"some of {', '.join(known)}")
    jobs, controllers = int(jobs), list(controllers)
    overrides = dict(OVERRIDES) if overrides is None else overrides
    warm = episode_specs(scenario, controllers, [0], seed, perturbations, overrides)
    for w in warm:  # imports and compiled models of this process, off the clock
        run_one(w)
    runs: list[tuple[str, Any]] = []
    if "processes" in schedulers:
        runs += [("processes ×1", Serial), (f"processes ×{jobs}", lambda: Processes(jobs))]
    if "threads ×1" in schedulers:
        runs.append(("threads ×1", lambda: Threads(1)))
    if "threads" in schedulers:
        runs.append((f"threads ×{jobs}", lambda: Threads(jobs)))
    if "dask-local" in schedulers:  # started and closed on the clock
        runs.append((f"dask-local ×{jobs}", lambda: Dask(None, jobs, warm=False)))
    if "dask-local warm" in schedulers:
        runs.append((f"dask-local ×{jobs} warm", lambda: Dask(None, jobs)))
    times: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="mc-throughput-") as tmp:
        def study(label: str, sched: Any, n: int) -> float:
            t0 = time.perf_counter()
            run_study(scenario, controllers, n, seed, perturbations,
                      Path(tmp) / f"{label}-{len(times.get(label, ()))}-{n}", jobs=jobs,
                      scheduler=sched, overrides=overrides, n_resamples=100)
            return time.perf_counter() - t0

        was_warm = has_warm_cluster(jobs)  # a cluster of the caller's stays
        if "dask-local warm" in schedulers:  # the first study of a command, off the clock
            warm_cluster(jobs)
            sched = Dask(None, jobs)
            try:
                study("warm-up", sched, max(8, 4 * jobs))
            finally:
                sched.close()
        try:
            for _ in range(int(rounds)):
                for label, make in runs:
                    t0 = time.perf_counter()
                    sched = make()  # pool / cold cluster start-up counts
                    try:
                        study(label, sched, episodes)
                    finally:
                        sched.close()
                    times.setdefault(label, []).append(time.perf_counter() - t0)
        finally:
            if not was_warm:
                close_warm(jobs)
    wall = {k: float(np.median(v)) for k, v in times.items()}
    return Throughput(runs=episodes * len(controllers), jobs=jobs, wall_s=wall,
                      dask_fixed_s=dask_fixed_cost(jobs) if fixed_cost else None)


if __name__ == "__main__":  # python -m bench.mc.throughput: measure and print
    import json

    print(json.dumps(measure_throughput().to_dict(), indent=1))
