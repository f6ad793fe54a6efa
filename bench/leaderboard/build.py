"""Build the leaderboard: run every cell's paired Monte Carlo study and write its outputs.

Each cell (:func:`bench.leaderboard.conditions.cells`) is one :func:`bench.mc.study.run_study`
in ``OUT/cells/<robot>__<condition>/`` (``episodes.parquet``, ``summary.json``; a rerun reuses
finished episodes), every law on the same episodes: episode ``i`` draws from
``(seed, i)`` alone, so a user's law entered later runs the built-in laws' draws. The runs go
through :func:`bench.experiments.episode.run_episode` like every run of the benchmark. Then

- ``leaderboard.csv``: one row per (cell, law, coordinate), tidy, with the coordinate's unit
  (:func:`bench.leaderboard.score.cell_table`);
- ``scores.csv``: one row per law, ranked (:func:`bench.leaderboard.score.scores`);
- ``leaderboard.json``: both, the cells, the cells left out and why, seeds, sizes, policy;
- ``leaderboard.md`` (the report's chapter) and ``index.html`` (:mod:`bench.leaderboard.page`),
  with ``scores.png`` (:mod:`bench.leaderboard.figure`).

Gain policies: ``default`` (every law's documented defaults and the scenario's gains) and,
with ``tune_trials``, ``tuned`` (:mod:`bench.leaderboard.tuned`: each law tuned per robot with
the same budget on a tuning episode none of the cells runs, then its gains fixed in every cell
of that robot; each law its own study in ``OUT/cells-tuned/<cell>/<law>/``, the same episodes
and draws as the default cells). Every table has a ``policy`` column; each policy is scored
against its own reference (computed torque under that policy).
"""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bench.errors import ConfigError, OutOfRangeError
from bench.leaderboard.conditions import Cell, cells
from bench.leaderboard.score import METRIC, REFERENCE, cell_table, scores

#: the gain policies
POLICIES = ("default", "tuned")


def builtin_laws() -> list[str]:
    """Every registered law of the package (sorted)."""
    from controllers.registry import CONTROLLERS, origin

    return sorted(n for n in CONTROLLERS if origin(n) is None)


def peak_torque(cell: Cell) -> list[float]:
    """Peak |u| per input of computed torque (nominal model) on the cell's scenario, without
    the cell's torque limit (the torque-limit condition's reference) [N m | N]."""
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario

    cfg = get_scenario(cell.scenario).effective({**cell.overrides, "torque_limits": "none"},
                                                REFERENCE)
    return [float(x) for x in np.max(np.abs(run_episode(cfg, REFERENCE).u), axis=0)]


def _episode_rows(folder: Path, cell: Cell, policy: str = "default") -> list[dict[str, Any]]:
    """The cell's episode table under gain policy ``policy``: one row per (episode, law,
    coordinate), the value ``rms_error_after_1s[<coordinate>]`` in the coordinate's unit (the
    study's ``column_units``)."""
    import json

    import pyarrow.parquet as pq

    units = json.loads((folder / "summary.json").read_text())["column_units"]
    cols = [c for c in units if c.startswith(f"{METRIC}[")]
    out = []
    for r in pq.read_table(folder / "episodes.parquet").to_pylist():
        for col in cols:
            v = r.get(col)
            out.append({"policy": policy, "cell": cell.name, "robot": cell.robot,
                        "condition": cell.condition,
                        "controller": r["controller"], "episode": int(r["episode"]),
                        "episode_seed": int(r["episode_seed"]),
                        "coordinate": col[len(METRIC) + 1:-1], "unit": units[col],
                        "value": None if v is None or not np.isfinite(v) else float(v),
                        "diverged": bool(r["diverged"]), "saturated": bool(r.get("saturated"))})
    return out


def _default_studies(todo: list[Cell], laws: list[str], folder: Path,
                     peaks: dict[str, list[float]]) -> tuple[list[tuple[Any, ...]],
                                                             list[dict[str, Any]]]:
    """The default policy's studies, one per cell, as ``(cell, policy, laws, folder,
    overrides, perturbations)``, and the cells' records of ``leaderboard.json``."""
    studies: list[tuple[Any, ...]] = []
    info = []
    for cell in todo:
        ov = dict(cell.overrides)
        if cell.torque_fraction is not None:
            ov["torque_limits"] = [round(cell.torque_fraction * p, 6) for p in peaks[cell.name]]
        studies.append((cell, "default", laws, folder / "cells" / cell.name, ov,
                        list(cell.perturb)))
        info.append({"cell": cell.name, "robot": cell.robot, "condition": cell.condition,
                     "scenario": cell.scenario, "overrides": ov, "perturb": list(cell.perturb),
                     "summary": f"cells/{cell.name}/summary.json"})
    return studies, info


def _tuned_studies(default: list[tuple[Any, ...]], info: list[dict[str, Any]],
                   folder: Path, tuning: dict[tuple[str, str], Any]) -> list[tuple[Any, ...]]:
    """The tuned policy's studies, one per cell and law, the cell's keys and the law's tuned
    gains; each cell's record gets the gains ``scaled`` to its parameter count and the laws
    ``undrawn`` (reading none of its draws, :func:`bench.leaderboard.tuned.drawn`)."""
    from bench.leaderboard.tuned import cell_overrides, drawn

    studies: list[tuple[Any, ...]] = []
    for (cell, _, laws, _, ov, _), rec in zip(default, info, strict=True):
        scaled, draws = {}, drawn(cell.scenario, cell.perturb, laws, ov)
        for law in laws:
            tov, sc = cell_overrides(tuning[(cell.robot, law)], cell.scenario, ov)
            scaled.update({law: sc} if sc else {})
            studies.append((cell, "tuned", [law], folder / "cells-tuned" / cell.name / law,
                            {**ov, **tov}, draws[law]))
        undrawn = [law for law, d in draws.items() if len(d) < len(cell.perturb)]
        rec.update({**({"scaled": scaled} if scaled else {}),
                    **({"undrawn": undrawn} if undrawn else {})})
    return studies


def build(out: str | Path, *, n: int, seed: int = 0, jobs: int = 1,
          controllers: Sequence[str] | None = None, extra: Sequence[str] = (),
          robots: list[str] | None = None, conditions: list[str] | None = None,
          overrides: dict[str, Any] | None = None, n_resamples: int = 2000,
          progress: bool = False, tune_trials: int | None = None,
          runner: Any = None, gather: bool = True) -> dict[str, Any]:
    """Run (or resume) the leaderboard into ``out``; returns ``leaderboard.json``'s content.

    Args:
        out: the folder.
        n: episodes per cell (>= 2 for a CI).
        seed: the study seed of every cell.
        jobs: worker processes (the tables do not depend on it).
        controllers: the built-in laws (None: all registered); the reference is always run.
        extra: laws from outside the package (registered names), ranked with the others.
        robots, conditions: subsets (None: all declared).
        overrides: keys set in every cell after the robots' (e.g. ``{"duration": 1.5}``).
        n_resamples: bootstrap resamples of the CIs.
        progress: progress bars.
        tune_trials: the tuned policy's budget per law and robot (trials of one episode;
            None: the default policy only).
        runner: the tuning trials' :class:`~bench.studies.registry.Runner` into ``out``
            (needed with ``tune_trials``; the CLI passes ``bench.pipeline.pool.job_runner``).
        gather: every cell's studies in one map over the workers
            (:func:`bench.leaderboard.gather.run_plans`); False: one study after the other
            (:func:`bench.mc.study.run_study`). The tables do not depend on it.

    Raises:
        ConfigError: a bad size, law list, robot, condition, key or budget.
    """
    from bench.leaderboard.gather import run_all, study_args, study_task
    from bench.mc.schedulers import get_scheduler
    from bench.mc.study import run_study
    from bench.results.key import versions
    from benchcore.jsonio import write_json

    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise OutOfRangeError("--episodes", n, "an integer >= 1")
    laws = list(controllers) if controllers else builtin_laws()
    laws = ([REFERENCE] if REFERENCE not in laws else []) + laws + list(extra)
    if len(set(laws)) != len(laws):
        raise ConfigError(f"leaderboard: a law given twice in {laws}")
    todo, skipped = cells(robots, conditions, overrides)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tuning: dict[tuple[str, str], Any] = {}
    if tune_trials is not None and runner is None:
        raise ConfigError("leaderboard: the tuned policy needs a runner of the tuning "
                          "trials (python -m bench leaderboard --tune-trials passes one)")
    t_tune = None  # the tuning's own wall time, when it runs apart from the cells
    sched = get_scheduler(None, jobs)  # one pool for the peaks, the tuning and the cells
    try:
        limited = [c for c in todo if c.torque_fraction is not None]  # in parallel
        peaks = {limited[i].name: p for i, p in sched.map_unordered(peak_torque, limited)}
        default, cell_info = _default_studies(todo, laws, folder, peaks)
        t_peak = time.perf_counter() - t0
        # the tuning studies and the default cells in one map (neither needs the other),
        # then the tuned cells in a second; each study a task (:mod:`bench.leaderboard.gather`)
        tasks: list[tuple[Any, Any]] = [(study_task, study_args(
            c.scenario, ls, n, seed, pt, d, ov, jobs)) for c, _, ls, d, ov, pt in default]
        if tune_trials is not None:
            from bench.leaderboard import tuned as tu
            from bench.leaderboard.conditions import ROBOTS

            used = [r for r in ROBOTS if r.name in {c.robot for c in todo}]
            if gather and getattr(runner, "in_process", False):
                probs = tu.problems(used, laws, seed, tune_trials, overrides)
                keys = [k for k, p in probs.items() if p is not None]
                tasks += [(tu.study_task, (probs[k], folder, runner)) for k in keys]
            else:  # rounds of one trial per study through the runner
                t_tune = time.perf_counter()
                tuning = tu.tune(folder, used, laws, seed, tune_trials, runner, overrides)
                t_tune = time.perf_counter() - t_tune
        studies = list(default)
        if gather:
            done = run_all(sched, tasks)
            if tune_trials is not None and not tuning:
                tuning = tu.records(probs, dict(zip(keys, done[len(default):], strict=True)))
        else:  # one study after the other, each its own map (the same tables, slower)
            for c, _, ls, d, ov, pt in default:
                run_study(c.scenario, ls, n, seed, pt, d, jobs, sched, overrides=ov,
                          n_resamples=200, progress=progress)
        t_first = time.perf_counter() - t0 - t_peak
        if tuning:
            more = _tuned_studies(default, cell_info, folder, tuning)
            studies += more
            if gather:
                run_all(sched, [(study_task, study_args(c.scenario, ls, n, seed, pt, d, ov, jobs))
                                for c, _, ls, d, ov, pt in more])
            else:
                for c, _, ls, d, ov, pt in more:
                    run_study(c.scenario, ls, n, seed, pt, d, jobs, sched, overrides=ov,
                              n_resamples=200, progress=progress)
    finally:
        sched.close()
    rows: list[dict[str, Any]] = []
    for cell, pol, _, d, _, _ in studies:
        rows += _episode_rows(d, cell, pol)
    t_tuned = time.perf_counter() - t0 - t_peak - t_first
    built = [p for p in POLICIES if p == "default" or tuning]
    table, ranked = [], []
    for pol in built:
        sub = [r for r in rows if r["policy"] == pol]
        table += [{"policy": pol, **r} for r in cell_table(sub, seed=seed,
                                                          n_resamples=n_resamples)]
        ranked += [{"policy": pol, **r} for r in scores(sub, seed=seed,
                                                       n_resamples=n_resamples)]
    from bench.leaderboard.tuned import EPISODES_PER_TRIAL, TUNING_METRIC, tuning_seed

    res = {"policy": "default", "policies_built": built, "metric": METRIC,
           "reference": REFERENCE, "n_episodes": n, "seed": seed, "laws": laws,
           "external": list(extra), "cells": cell_info,
           "skipped": [{"robot": r, "condition": c, "reason": why} for r, c, why in skipped],
           "scores": ranked, "table": table, "wall_time_s": time.perf_counter() - t0,
           "phases_s": {"peak_torque": t_peak, "tuning_and_default_cells": t_first,
                        "tuned_cells": t_tuned},
           "tuning": None if not tuning else {
               "trials": tune_trials, "episodes_per_trial": EPISODES_PER_TRIAL,
               "metric": TUNING_METRIC, "seed": tuning_seed(seed), "wall_time_s": t_tune,
               "studies": [{"robot": r, **v} for (r, _), v in tuning.items()]},
           "versions": versions()}
    from bench.leaderboard.figure import score_figure
    from bench.leaderboard.page import chapter, html_page

    res["figure"] = score_figure(res, folder / "scores.png").name
    write_json(folder / "leaderboard.json", res)
    (folder / "leaderboard.csv").write_text(_csv(table, cell_info))
    (folder / "scores.csv").write_text(_csv_rows(ranked))
    (folder / "leaderboard.md").write_text(chapter(res))
    (folder / "index.html").write_text(html_page(res))
    return res


def _csv_rows(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows([{k: "" if v is None else v for k, v in r.items()} for r in rows])
    return buf.getvalue()


def _csv(table: list[dict[str, Any]], info: list[dict[str, Any]]) -> str:
    """The tidy table: robot, condition and policy beside each (cell, law) row."""
    by = {i["cell"]: i for i in info}
    rows = [{"policy": r["policy"], "robot": by[r["cell"]]["robot"],
             "condition": by[r["cell"]]["condition"], **r} for r in table]
    return _csv_rows(rows)
