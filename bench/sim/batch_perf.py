"""The batched loop's speed against the single loop and the floor, measured side by side.

The floor of an episode is ``make perf``'s (``bench/perf.py``): the episode's recorded inputs
replayed open loop through the same ``mj_step`` calls, with the same number of Pinocchio
regressor calls per step, in a bare Python loop. This module measures in one run, interleaved
(so that a burst of load on the machine hits every side alike) and best of ``repeat``:

- the floor of one episode,
- the single loop (:func:`~bench.sim.loop.simulate`) on that episode,
- the batched loop (:func:`~bench.sim.batch.simulate_batch`) on B copies of it, per episode,
  for each B of ``sizes`` and each thread count of ``threads`` (``None``: the batch's
  ``MjData`` stepped one by one from Python, :mod:`bench.sim.pooled`);

and reports each as time per episode and as a ratio to the floor. Wall time is the measure
on an idle machine; on a loaded one ``clock=time.process_time`` (this process's CPU time) is
steadier. It builds nothing itself (this is the simulation layer): the caller passes a
factory of the episode's :class:`~bench.sim.setup.Setup` and one of its floor.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from bench.errors import OutOfRangeError
from bench.sim.batch import simulate_batch, why_not
from bench.sim.episode import Episode
from bench.sim.loop import simulate
from bench.sim.pooled import THREADS
from bench.sim.setup import Setup

#: the batch sizes measured by default
SIZES = (1, 8, 16, 32)


def measure_batch(make_setup: Callable[[], Setup],
                  make_floor: Callable[[Episode], Callable[[], object]],
                  sizes: Sequence[int] = SIZES, repeat: int = 3,
                  clock: Callable[[], float] = time.perf_counter,
                  threads: Sequence[int | None] = (THREADS,)) -> dict[str, Any]:
    """Time per episode of the floor, the single loop and the batched loop.

    Args:
        make_setup: a fresh setup of the episode on each call (a setup runs once).
        make_floor: given the recorded single episode, the floor's replay (timed here
            around the call): ``lambda ep: Floor(cfg, name, ep, calls).run`` with
            ``bench.perf.Floor``.
        sizes: the batch sizes B.
        repeat: rounds; each side's best round counts.
        clock: the clock [s].
        threads: the batch's thread counts (:func:`~bench.sim.batch.simulate_batch`).

    Returns:
        ``floor_s``, ``single_s`` [s per episode], ``single_ratio`` (single / floor),
        ``batched_s`` and ``batched_ratio`` (dicts by B, of the first thread count),
        ``threads_s`` and ``threads_ratio`` (dicts by ``(B, threads)``), ``n_samples``,
        ``diverged`` (whether the single episode diverged: then the floor replays a shorter
        run).

    Raises:
        OutOfRangeError: ``repeat`` < 1 or a size < 1.
        NotStackable: the episode cannot be batched (:func:`~bench.sim.batch.why_not`).
    """
    if repeat < 1:
        raise OutOfRangeError("repeat", repeat, ">= 1")
    if any(b < 1 for b in sizes):
        raise OutOfRangeError("sizes", list(sizes), "batch sizes >= 1")
    if not threads:
        raise OutOfRangeError("threads", list(threads), "at least one thread count")
    episode = simulate(make_setup())  # also the warm-up
    floor = make_floor(episode)
    floor()
    why = why_not([make_setup(), make_setup()])
    if why is not None:
        from benchcore.stacked import NotStackable

        raise NotStackable(why)
    for th in threads:  # warm-up (and MjData pool)
        simulate_batch([make_setup() for _ in range(max(sizes))], th)
    fs: list[float] = []
    ss: list[float] = []
    bs: dict[tuple[int, int | None], list[float]] = {(b, th): [] for b in sizes
                                                     for th in threads}
    for _ in range(repeat):
        t0 = clock()
        floor()
        fs.append(clock() - t0)
        s = make_setup()
        t0 = clock()
        simulate(s)
        ss.append(clock() - t0)
        for b, th in bs:
            setups = [make_setup() for _ in range(b)]
            t0 = clock()
            simulate_batch(setups, th)
            bs[b, th].append((clock() - t0) / b)
    tf, ts = min(fs), min(ss)
    tt = {key: min(v) for key, v in bs.items()}
    tb = {b: tt[b, threads[0]] for b in sizes}
    return {"floor_s": tf, "single_s": ts, "single_ratio": ts / tf, "batched_s": tb,
            "batched_ratio": {b: t / tf for b, t in tb.items()}, "threads_s": tt,
            "threads_ratio": {key: t / tf for key, t in tt.items()},
            "n_samples": len(episode.t), "diverged": episode.diverged is not None}


def _threads(th: int | None) -> str:
    return "loop" if th is None else f"{th}T"


def format_row(label: str, r: dict[str, Any]) -> str:
    """One line of :func:`measure_batch`'s result: floor, single and batched ratios (by B, and
    by thread count when several were measured: ``loop``, ``1T``, ``2T``)."""
    several = len({th for _, th in r["threads_s"]}) > 1
    per_b = "  ".join(
        f"B={b}{' ' + _threads(th) if several else ''}: {1e3 * t:6.2f} ms "
        f"({r['threads_ratio'][b, th]:4.2f})" for (b, th), t in r["threads_s"].items())
    return (f"{label:40s} floor {1e3 * r['floor_s']:7.2f} ms  single "
            f"{1e3 * r['single_s']:7.2f} ms ({r['single_ratio']:4.2f})  {per_b}")
