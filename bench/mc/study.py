"""A Monte Carlo study: ``n_episodes`` perturbed episodes of a scenario for each controller.

Episode i draws its overrides from ``numpy.random.default_rng(SeedSequence([seed, i]))``
(from the study seed and its index alone) and every controller runs that same draw (paired).
The run-level ``seed`` (encoder noise) of episode i is drawn from the same generator after
the perturbations, and given to the runs where it acts (encoder noise on in the episode's
configuration, :func:`bench.experiments.applies.seed_acts`). The study groups the episode
specs into tasks (:func:`~bench.mc.tasks.make_tasks`, episodes of one controller) and maps the
pure :func:`~bench.mc.tasks.run_task` over them with a scheduler (:mod:`bench.mc.schedulers`),
then writes

- ``episodes.parquet``: one row per (episode, controller), the study key in its metadata;
- ``summary.json``: the study, its metric columns (``metrics``, one coordinate each, with
  their ``units``: :func:`metric_columns`; ``column_units``: every metric column's),
  :func:`bench.mc.stats.summarize` of the rows over them and the versions it was computed
  with (:func:`bench.results.key.versions`).

Rows of an existing ``episodes.parquet`` with the same study key are kept, not recomputed,
once verified (:mod:`bench.mc.store`: schema and per-row digest; damaged rows are recomputed
with one line on stderr). Rows of episodes beyond ``n_episodes`` stay in the file (shrinking
a study and growing it again recomputes nothing); the summary uses episodes 0 … n−1 only.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bench.errors import ConfigError, OutOfRangeError
from bench.experiments.applies import seed_acts
from bench.mc import perturb, stats
from bench.mc.columns import DEFAULT_METRICS, column_units, metric_columns
from bench.mc.schedulers import Scheduler, get_scheduler
from bench.mc.store import read_rows, to_table, write_table
from bench.mc.tasks import make_tasks, run_task

#: columns with a fixed type (every other metric column is float64)
FIXED = {"episode": "int64", "controller": "string", "episode_seed": "int64",
         "complete": "bool_", "diverged": "bool_", "diverged_reason": "string"}
#: columns every stored row has (never null), and their types (:func:`bench.mc.store.read_rows`)
KEYS = {"episode": "int64", "controller": "string", "episode_seed": "int64"}
#: bytes a study holds per (episode, controller) while it runs: its spec, row and table
#: entry (measured about 4.4 kB on rt-equivalent-8ms with 81 columns; twice that, for
#: larger robots)
ROW_BYTES = 8 << 10
#: the study seed: what :class:`numpy.random.SeedSequence` takes, as a JSON-safe integer
SEED_RANGE = (0, 2**63 - 1)


def check_size(n_episodes: int, n_controllers: int, seed: int) -> None:
    """Refuse a study seed out of :data:`SEED_RANGE`, or a study whose rows would not fit in
    memory (:func:`bench.sim.divergence.memory_budget`), before anything runs.

    Raises:
        OutOfRangeError: naming ``seed`` or ``episodes`` and the range allowed.
    """
    from bench.sim.divergence import memory_budget

    lo, hi = SEED_RANGE
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not lo <= seed <= hi:
        raise OutOfRangeError("seed", seed, f"an integer in [{lo}, 2**63 - 1]")
    budget, total = memory_budget()
    most = int(budget // (ROW_BYTES * max(1, n_controllers)))
    if not 1 <= n_episodes <= most:
        raise OutOfRangeError("episodes", n_episodes,
                              f"an integer in [1, {most:,}] ({n_controllers} controller(s) at "
                              f"about {ROW_BYTES >> 10} kB a row fit in half of this "
                              f"machine's {total / 2**30:.1f} GiB)")


def check_statistic(scenario: str, controllers: Sequence[str],
                    overrides: dict[str, Any]) -> None:
    r"""Refuse a study whose statistic (``rms_error_after_1s``, the RMS error over t ≥ 1 s
    per coordinate) is undefined in every episode: a run without a sample at t ≥ 1 s (the grid
    :math:`t_k = k\,T_s`, :math:`k < \operatorname{round}(T/T_s)`, as the loop steps it).

    Raises:
        ConfigError: naming ``duration`` and the shortest that gives the statistic.
    """
    from bench.experiments.scenarios import get_scenario

    sc = get_scenario(scenario)
    for c in controllers:
        cfg = sc.effective(overrides, c)
        ts, dur = float(cfg["control_period"]), float(cfg["duration"])
        t = np.arange(max(1, round(dur / ts))) * ts
        if not (t >= 1.0).any():
            k = math.ceil(1.0 / ts)  # the first sample at t >= 1 s, and the duration holding it
            while k * ts < 1.0:
                k += 1
            raise ConfigError(
                f"duration={dur:g} s: the study's statistic rms_error_after_1s (RMS "
                f"error over t >= 1 s, per coordinate) is undefined in every episode of {c} "
                f"(last sample at t = {t[-1]:g} s); give duration >= {(k + 1) * ts:g}")


def study_key(scenario: str, controllers: Sequence[str], seed: int,
              perturbations: Sequence[str], overrides: dict[str, Any]) -> str:
    """Identity of a study (not of its size: a larger ``n_episodes`` extends it)."""
    from bench.results.key import code_version
    from controllers.registry import identity

    # a controller from outside the package: its module, class and source digest, so that
    # editing the user's file recomputes the study (None for the package's own laws)
    external = {c: identity(c) for c in controllers}
    blob = json.dumps({"scenario": scenario, "controllers": list(controllers), "seed": seed,
                       "perturbations": list(perturbations), "overrides": overrides,
                       "code": code_version(),
                       **({"external": external} if any(external.values()) else {})},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def episode_specs(scenario: str, controllers: Sequence[str], episodes: Iterable[int],
                  seed: int, perturbations: Sequence[str],
                  overrides: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The specs of the given episodes, controllers of one episode together (same draw)."""
    from bench.experiments.scenarios import get_scenario

    sc = get_scenario(scenario)
    base = dict(overrides or {})
    specs = [perturb.parse(p) for p in perturbations]
    readers = perturb.check(specs, sc, list(controllers), base)
    nominal: dict[str, Any] = {}
    for p in specs:
        cfg = sc.effective(base, readers[p.key][0])
        name = perturb.canonical(p.key, cfg)
        nominal[p.key] = cfg[name] if name is not None else None
    # the run-level seed only where it can act (encoder noise on, seed_acts) in the
    # episode's own configuration: a perturbation can turn the noise on
    free = "seed" not in base
    noms, names = {}, {}
    for c in controllers:
        cfg = sc.effective(base, c)
        noms[c] = dict(cfg)
        names[c] = {p.key: perturb.canonical(p.key, cfg) or p.key for p in specs}
    choice = [p.key for p in specs if p.kind == "choice"]
    out = []
    for i in episodes:
        rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
        d = perturb.draw(specs, nominal, rng)
        eseed = int(rng.integers(2**31 - 1))
        for c in controllers:
            mine = {k: v for k, v in d.items() if c in readers[k]}
            seeded = free and seed_acts({**noms[c], **{names[c][k]: v for k, v in mine.items()}})
            ov = {**base, **({"seed": eseed} if seeded else {}), **mine}
            out.append({"scenario": scenario, "controller": c, "episode": i,
                        "episode_seed": eseed, "overrides": ov, "draw": d,
                        "choice": choice})
    return out


def _batch_size(n_specs: int, workers: int) -> int:
    """Episodes per task: about 4 tasks per worker (load balance), at most 16."""
    return max(1, min(16, math.ceil(n_specs / (4 * max(1, workers)))))


def run_study(scenario: str, controllers: Sequence[str], n_episodes: int, seed: int,
              perturbations: Sequence[str], out_dir: str | Path, jobs: int = 1,
              scheduler: Scheduler | None = None, *, overrides: dict[str, Any] | None = None,
              n_resamples: int = 2000, batch: int | None = None, progress: bool = False,
              checkpoint_s: float = 10.0, metrics: Sequence[str] = DEFAULT_METRICS) -> Path:
    """Run (or resume) a study; returns ``out_dir``.

    Finished rows are written to ``episodes.parquet`` every ``checkpoint_s`` seconds and when
    the study is interrupted, so a rerun computes only the missing episodes.

    Args:
        scenario: registered scenario name.
        controllers: controllers run on every episode (paired).
        n_episodes: episodes 0 … n−1.
        seed: study seed.
        perturbations: ``KEY=DIST`` specs (:mod:`bench.mc.perturb`).
        out_dir: where ``episodes.parquet`` and ``summary.json`` go.
        jobs: worker processes when ``scheduler`` is None (results do not depend on it).
        scheduler: where the tasks run (:mod:`bench.mc.schedulers`); closed by the caller.
        overrides: fixed keys of every episode (e.g. ``{"duration": 1.2}``).
        n_resamples: bootstrap resamples of the summary.
        batch: episodes per task (None: chosen from the size; results do not depend on it).
        progress: show a progress bar over episodes.
        checkpoint_s: seconds between checkpoints of ``episodes.parquet``.
        metrics: the metrics (or columns) ``summary.json`` summarises, per coordinate
            (:func:`metric_columns`).

    Raises:
        ConfigError: a bad perturbation, controller list, size or metric.
    """
    from bench.results.key import versions
    from benchcore.jsonio import write_json

    controllers = list(controllers)
    if not controllers or len(set(controllers)) != len(controllers):
        raise ConfigError(f"controllers must be distinct and non-empty, got {controllers}")
    if int(n_episodes) < 1 or int(jobs) < 1:
        raise ConfigError(f"n_episodes and jobs must be >= 1, got {n_episodes}, {jobs}")
    check_size(int(n_episodes), len(controllers), seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = dict(overrides or {})
    key = study_key(scenario, controllers, seed, perturbations, base)
    units: dict[str, str] = {}
    for c in controllers:  # before any episode runs: a bad metric is refused at once
        units = {**column_units(scenario, c, base), **units}
    columns = metric_columns(list(metrics), units)
    path = out / "episodes.parquet"
    stored = read_rows(path, key, KEYS)
    if stored.note:
        print(stored.note, file=sys.stderr, flush=True)
    # every verified row is kept in the file: shrinking a study keeps its later episodes
    kept = {(r["episode"], r["controller"]): r for r in stored.rows
            if r["episode"] >= 0 and r["controller"] in controllers}
    old = {k: r for k, r in kept.items() if k[0] < n_episodes}
    todo = sorted({i for i in range(n_episodes) for c in controllers if (i, c) not in old})
    specs = [s for s in episode_specs(scenario, controllers, todo, seed, perturbations, base)
             if (s["episode"], s["controller"]) not in old]
    own = scheduler is None
    sched: Scheduler = get_scheduler(None, jobs) if own else scheduler  # type: ignore[assignment]
    if specs and hasattr(sched, "prepare"):  # Dask: the outside controllers' files
        sched.prepare(controllers)
    tasks = make_tasks(specs, batch or _batch_size(len(specs), jobs))
    rows = dict(kept)
    rank = {c: j for j, c in enumerate(controllers)}

    def checkpoint() -> None:
        order = sorted(rows, key=lambda k: (k[0], rank[k[1]]))
        write_table(path, to_table([rows[k] for k in order], key, FIXED))

    t0 = time.perf_counter()
    bar = _progress(progress, len(specs), f"{scenario} ({sched.description})")
    drain(sched, run_task, tasks, rows, lambda r: (r["episode"], r["controller"]), checkpoint,
          bar, checkpoint_s, close=own)
    wall = time.perf_counter() - t0
    checkpoint()
    order = [rows[(i, c)] for i in range(n_episodes) for c in controllers]
    summary = {
        "study_key": key, "scenario": scenario, "controllers": controllers,
        "n_episodes": n_episodes, "seed": seed, "perturbations": list(perturbations),
        "overrides": base, "computed": len(specs), "reused": len(old),
        "damaged": stored.damaged, "stored_beyond": len(kept) - len(old), "wall_time_s": wall,
        "metrics": columns, "units": {c: units[c] for c in columns}, "column_units": units,
        "stats": stats.summarize(order, controllers, columns, seed=seed,
                                 n_resamples=n_resamples),
        "versions": versions(),
    }
    write_json(out / "summary.json", summary)
    return out


def drain(sched: Scheduler, fn: Any, tasks: Sequence[Any], rows: dict[Any, dict[str, Any]],
          key: Any, checkpoint: Any, bar: Any, checkpoint_s: float, close: bool) -> None:
    """Run ``fn`` over ``tasks`` on ``sched`` and file each returned row in ``rows`` under
    ``key(row)``; call ``checkpoint()`` every ``checkpoint_s`` seconds and, when the run is
    interrupted or fails, once more if rows came in (what finished is kept), then re-raise.
    ``bar`` (tqdm) counts rows; ``close`` closes the scheduler at the end."""
    before, last = len(rows), time.perf_counter()
    try:
        for _, result in sched.map_unordered(fn, tasks):
            for r in result:
                rows[key(r)] = r
            bar.update(len(result))
            if time.perf_counter() - last > checkpoint_s:
                checkpoint()
                last = time.perf_counter()
    except BaseException:
        if len(rows) > before:
            checkpoint()  # keep what finished (interrupt, a lost scheduler, a failed run)
        raise
    finally:
        bar.close()
        if close:
            sched.close()


def _progress(show: bool, total: int, desc: str) -> Any:
    """A bar over episodes (:func:`bench.progress.progress`: off a terminal a line every few
    seconds; nothing unless ``show``)."""
    from bench.progress import progress

    return progress(total, desc, unit="episode", quiet=not show, leave=False)
