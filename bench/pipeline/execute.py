"""One job, executed: reused from the verified cache, remetered, or simulated and stored.

Each run is cached under ``results/runs/<run_id>.{npz,json}``; the JSON sidecar holds the
cache key (the hash of the run's own inputs: configuration, controller, episode code, library
versions; see :mod:`bench.results.key`), the sha256 of the ``.npz`` and a digest of itself.
A run is reused only after :func:`bench.results.cache.read_run` has verified all of that; a
damaged, swapped, edited or unreadable run is removed and recomputed (the caller reports it).
When only the metrics code changed, the metrics are recomputed from the stored time series,
without simulating; when only a run's declaration changed (its chapter, its group), its row
is updated.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.experiments.scenarios import get_scenario
from bench.paths import PathError
from bench.results.cache import CachedRun, read_run, remove_run, rewrite_metrics, write_run
from bench.results.key import (
    PROJECT_KEY,
    code_version,
    config_hash,
    library_versions,
    metrics_version,
    project_version,
)
from bench.studies.registry import Job


def stamp() -> dict[str, Any]:
    """What the current code and libraries are, for the cache keys and the sidecars:
    ``version`` (episode code), ``libraries`` (in the key), ``versions`` (libraries and this
    project, recorded) and ``metrics_version``."""
    libs = library_versions()
    return {"version": code_version(), "libraries": libs,
            "versions": {**libs, PROJECT_KEY: project_version()},
            "metrics_version": metrics_version()}


def _row_meta(job: Job) -> dict[str, Any]:
    """The fields of a run's metrics row that come from its declaration, not from its data."""
    return {"scenario": job.scenario, "label": job.label, "run_id": job.run_id,
            "group": job.group, "chapter": job.chapter or get_scenario(job.scenario).chapter}


def _metrics(job: Job, ep: Any, versions: dict[str, str]) -> dict[str, Any]:
    from bench.evaluation.metrics import compute

    met = compute(ep, job.scenario, job.label).to_dict()
    met.update(_row_meta(job), versions=versions)
    return met


def _lookup(job: Job, folder: str, st: dict[str, Any]) -> tuple[dict[str, Any] | None, Any]:
    """The row of ``job`` from the verified cache, or ``(None, todo)``: what simulating it
    needs (its resolved configuration, cache key and the damage found, if any)."""
    from bench.results.npz import load_episode

    runs = Path(folder) / "runs"
    sc = get_scenario(job.scenario)
    cfg = sc.effective(job.overrides, job.controller)
    h = config_hash(cfg.record(), job.controller, st["version"], st["libraries"])
    found = read_run(runs, job.run_id, key=h, controller=job.controller,
                     metrics_version=st["metrics_version"])
    if found.status == "remeter":
        try:
            ep = load_episode(runs / f"{job.run_id}.npz")
        except Exception as exc:  # its hash verified: only an npz of another layout
            found = CachedRun("damaged", reason=f"npz unreadable ({type(exc).__name__}: {exc})")
        else:
            fresh = _metrics(job, ep, found.versions or st["versions"])
            row = rewrite_metrics(runs, job.run_id, fresh, st["metrics_version"])
            return {**row, "cached": True, "remetered": True}, None
    if found.status == "ok" and found.metrics is not None:
        meta = _row_meta(job)
        if any(found.metrics.get(k) != v for k, v in meta.items()):  # a declaration changed
            row = rewrite_metrics(runs, job.run_id, {**found.metrics, **meta},
                                  st["metrics_version"])
            return {**row, "cached": True}, None
        return {**found.metrics, "cached": True}, None
    if found.status == "damaged":
        try:
            remove_run(runs, job.run_id)
        except OSError as exc:
            raise PathError(f"{runs / job.run_id}: cached result damaged ({found.reason}) and "
                            f"cannot be removed ({exc.strerror or exc}); remove it") from None
    return None, (cfg, h, found)


def _store(job: Job, folder: str, st: dict[str, Any], todo: Any, ep: Any) -> dict[str, Any]:
    """Write the simulated episode ``ep`` of ``job`` (``todo`` from :func:`_lookup`) and
    return its row."""
    cfg, h, found = todo
    met = _metrics(job, ep, st["versions"])
    row = write_run(Path(folder) / "runs", job.run, ep, key=h, version=st["version"],
                    versions=st["versions"], metrics_version=st["metrics_version"],
                    controller=job.controller, config=cfg.record(), metrics=met)
    out: dict[str, Any] = {**row, "cached": False}
    if found.status == "damaged":
        out["damaged"] = found.reason
    return out


def execute(job: Job, folder: str, st: dict[str, Any]) -> dict[str, Any]:
    """Run one job (in a worker process) unless a verified cached run exists; return its
    metrics row with ``cached`` (and ``damaged``: the reason, when a damaged run was removed
    and recomputed; ``remetered``: True when its metrics were recomputed from the stored
    time series).

    Args:
        job: the run.
        folder: the results folder (its ``runs/`` exists).
        st: the current code and libraries (:func:`stamp`).

    Raises:
        PathError: a damaged run cannot be removed.
    """
    import controllers  # noqa: F401
    from bench.experiments.episode import run_episode

    row, todo = _lookup(job, folder, st)
    if row is not None:
        return row
    return _store(job, folder, st, todo, run_episode(todo[0], job.controller))


def execute_batch(jobs: Sequence[Job], folder: str, st: dict[str, Any]) -> list[dict[str, Any]]:
    """Run jobs of one scenario and one of the package's controllers (a task of
    :func:`~bench.pipeline.pool.run_jobs`; see :func:`batch_key`): those not in the verified
    cache are stepped together by the batched loop where it can stack them
    (:func:`bench.experiments.episode.run_episodes`), else one by one as :func:`execute`
    runs them; jobs of one cache key (one configuration and controller under two run ids)
    are simulated once and stored under each id. The batched loop gives every episode
    exactly the record of the single loop
    (tests/test_sim_batch.py), so the stored runs and rows are the same either way (the wall
    time aside: a batch records its wall time shared equally by its episodes). Rows in job
    order.

    Raises:
        PathError: a damaged run cannot be removed.
    """
    import controllers  # noqa: F401
    from bench.experiments.episode import run_episode, run_episodes

    rows: list[dict[str, Any] | None] = []
    todo: list[tuple[int, Job, Any]] = []
    for i, job in enumerate(jobs):
        row, t = _lookup(job, folder, st)
        rows.append(row)
        if row is None:
            todo.append((i, job, t))
    # jobs of one cache key (the same configuration under two names, e.g. a sweep's point
    # at the scenario's own value) are simulated once: the episode is a function of the key
    first: dict[tuple[str, str], int] = {}
    for k, (_, job, t) in enumerate(todo):
        first.setdefault((t[1], job.controller), k)
    once = sorted(set(first.values()))
    if len(once) > 1 and batch_key(todo[0][1]) is not None \
            and len({batch_key(todo[k][1]) for k in once}) == 1:
        eps = run_episodes([todo[k][2][0] for k in once], todo[0][1].controller)
    else:
        eps = [run_episode(todo[k][2][0], todo[k][1].controller) for k in once]
    ep_of = dict(zip(once, eps, strict=True))
    for i, job, t in todo:
        rows[i] = _store(job, folder, st, t, ep_of[first[(t[1], job.controller)]])
    return [r for r in rows if r is not None]


def batch_key(job: Job) -> tuple[str, str] | None:
    """What jobs must share to be tried as one batch: their scenario and controller (one
    model, one law); ``None`` for a controller from outside the package (it runs alone,
    guarded: :func:`bench.experiments.episode.make_controller`)."""
    from controllers.registry import get as get_controller
    from controllers.registry import origin

    try:
        if origin(get_controller(job.controller).name) is not None:
            return None
    except Exception:  # an unknown name: the single run raises its own error
        return None
    return (job.scenario, job.controller)
