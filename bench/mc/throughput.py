"""Throughput of a Monte Carlo study on each scheduler, measured side by side in one run.

The same small study (fresh folder each time, so nothing is resumed) runs on ``processes``
with one job (in this process, as ``--jobs 1`` does), on ``processes`` with ``jobs`` workers
and on a ``dask-local`` cluster of ``jobs`` workers. The wall time of a scheduler is that of
the whole study: pool or cluster start-up (Dask's workers are fresh interpreters that import
the project; the pool's are forked) and shutdown, the episodes, the parquet and summary. One
untimed episode first warms this process (imports, compiled models), so the one-job run is
in its steady state. With episodes/s r (one episode = one controller on one draw),

.. math::

    \\text{speedup} = r_{\\text{processes}\\times J} / r_{\\text{processes}\\times 1}, \\qquad
    \\text{dask overhead} = 100\\,(t_{\\text{dask-local}\\times J} /
    t_{\\text{processes}\\times J} - 1)\\ \\%.

Targets (on an idle machine with ``jobs`` cores): speedup ≥ :data:`SPEEDUP_TARGET` for 2
jobs, overhead ≤ :data:`OVERHEAD_TARGET` %. Start-up is a fixed cost, so the study must be long
(the default: 320 episodes × 2 controllers, about 15–20 s of CPU in one process) for the ratio
to measure the schedulers; that fixed cost of Dask (a cluster that starts, imports the
project on its workers and closes) is measured on its own as well (:func:`dask_fixed_cost`).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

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
            ``processes ×1``, ``processes ×J``, ``dask-local ×J``.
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

    @property
    def speedup(self) -> float:
        """Episodes/s of ``processes`` with ``jobs`` workers over one job."""
        r = self.rate
        return r[f"processes ×{self.jobs}"] / r["processes ×1"]

    @property
    def dask_overhead_pct(self) -> float:
        """Extra wall time of ``dask-local`` over ``processes`` at ``jobs`` workers [%]."""
        w = self.wall_s
        return 100.0 * (w[f"dask-local ×{self.jobs}"] / w[f"processes ×{self.jobs}"] - 1.0)

    def to_dict(self) -> dict[str, Any]:
        """Everything as plain numbers (for ``make perf``'s output)."""
        return {"runs": self.runs, "jobs": self.jobs, "wall_s": dict(self.wall_s),
                "episodes_per_s": self.rate, "speedup": self.speedup,
                "speedup_target": SPEEDUP_TARGET, "dask_overhead_pct": self.dask_overhead_pct,
                "dask_overhead_target_pct": OVERHEAD_TARGET, "dask_fixed_s": self.dask_fixed_s}


def _import_project(_: Any) -> bool:
    """A task that only imports what an episode needs (a fresh worker's first cost)."""
    import bench.mc.study  # noqa: F401

    return True


def dask_fixed_cost(jobs: int) -> float:
    """Wall time of a ``dask-local`` cluster of ``jobs`` workers that starts, imports the
    project on its workers (one task each, about) and closes [s]."""
    from bench.mc.schedulers import get_scheduler

    t0 = time.perf_counter()
    sched = get_scheduler("dask-local", jobs)
    try:
        for _ in sched.map_unordered(_import_project, [None] * int(jobs)):
            pass
    finally:
        sched.close()
    return time.perf_counter() - t0


def measure_throughput(scenario: str = "rt-motor",
                       controllers: Sequence[str] = ("kelly", "slotine_li"),
                       episodes: int = 320, jobs: int = 2,
                       perturbations: Sequence[str] = ("theta0_fraction=abs-uniform:0.5:1.0",),
                       overrides: dict[str, Any] | None = None, seed: int = 0,
                       fixed_cost: bool = True) -> Throughput:
    """Run the same study on ``processes`` ×1, ``processes`` ×``jobs`` and ``dask-local``
    ×``jobs`` (in that order, each in a fresh temporary folder) and time each.

    Args:
        scenario: registered scenario (default ``rt-motor`` at its 1 ms, ≈ 30 ms of CPU an
            episode when a task's episodes are stepped together).
        controllers: controllers of the study.
        episodes: episodes of the study (each runs every controller).
        jobs: workers of the parallel schedulers (≥ 2).
        perturbations: ``KEY=DIST`` specs (:mod:`bench.mc.perturb`).
        overrides: fixed run keys of every episode.
        seed: study seed.
        fixed_cost: measure :func:`dask_fixed_cost` too (last).

    Returns:
        The wall times (:class:`Throughput`).

    Raises:
        ConfigError: a bad scenario, controller, perturbation or size.
    """
    from bench.mc.schedulers import get_scheduler
    from bench.mc.study import episode_specs, run_study
    from bench.mc.tasks import run_one

    if int(jobs) < 2:
        raise OutOfRangeError("jobs", jobs, ">= 2")
    controllers = list(controllers)
    warm = episode_specs(scenario, controllers, [0], seed, perturbations, overrides)
    for w in warm:  # imports and compiled models of this process, off the clock
        run_one(w)
    wall: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="mc-throughput-") as tmp:
        for name, spec, n in (("processes", "processes", 1), ("processes", "processes", jobs),
                              ("dask-local", "dask-local", jobs)):
            t0 = time.perf_counter()
            sched = get_scheduler(spec, n)  # pool / cluster start-up counts
            try:
                run_study(scenario, controllers, episodes, seed, perturbations,
                          Path(tmp) / f"{name}-{n}", jobs=n, scheduler=sched,
                          overrides=overrides, n_resamples=100)
            finally:
                sched.close()
            wall[f"{name} ×{n}"] = time.perf_counter() - t0
    return Throughput(runs=episodes * len(controllers), jobs=int(jobs), wall_s=wall,
                      dask_fixed_s=dask_fixed_cost(jobs) if fixed_cost else None)


if __name__ == "__main__":  # python -m bench.mc.throughput: measure and print
    import json

    print(json.dumps(measure_throughput().to_dict(), indent=1))
