"""The work a Monte Carlo study hands to a scheduler: episode specs grouped into tasks, and
the pure functions that turn a task into rows of ``episodes.parquet``.

A spec (:func:`bench.mc.study.episode_specs`) is one episode of one controller: its scenario,
controller, episode index and seed, the run's overrides and the draw. :func:`make_tasks`
groups specs into tasks (episodes of one controller, in episode order); :func:`run_task`
(picklable, what :mod:`bench.mc.schedulers` maps) steps a task's episodes together
(:func:`bench.sim.batch.simulate_batch`) where the batched loop supports them, else one by one
(:func:`run_one`): the rows are the same either way. A row is the spec's identity, the draw as
columns and the flattened metrics (:func:`flatten_metrics`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from bench.errors import ConfigError
from bench.mc.columns import SKIP


def _flat_draw(draw: dict[str, Any], choice: Sequence[str] = ()) -> dict[str, Any]:
    """Drawn values as columns: lists entry-wise ``key[j]``, a choice as its JSON text."""
    out: dict[str, Any] = {}
    for k, v in draw.items():
        if k in choice:
            out[k] = json.dumps(v)
        elif isinstance(v, list):
            for j, x in enumerate(v):
                out[f"{k}[{j}]"] = x
        else:
            out[k] = v
    return out


def flatten_metrics(met: dict[str, Any]) -> dict[str, Any]:
    """Scalar metrics as they are; a list as one column per entry, named by the rule of
    :func:`~bench.evaluation.metric_fields.column_names` (``rms_error[r]``, ``rms_effort[u1]``,
    ``hf_theta[theta1]``); a mapping as one column per key (``rank_condition[rank]``). No
    column sums over coordinates (metres and radians on the RT robot)."""
    from bench.evaluation.metric_fields import column_names

    coords = met["coords"]
    out: dict[str, Any] = {}
    for k, v in met.items():
        if k in SKIP:
            continue
        if k == "rms_error_until_divergence" and v is None:
            v = [None] * len(coords)
        if isinstance(v, list):
            for n, x in zip(column_names(k, met, len(v)), v, strict=True):
                out[n] = x
        elif isinstance(v, dict):  # named entries (rank_condition): one column each
            for n, x in v.items():
                out[f"{k}[{n}]"] = x
        else:
            out[k] = v
    return out


def run_one(spec: dict[str, Any]) -> dict[str, Any]:
    """One episode of one controller (a pure function of ``spec``; picklable).

    ``spec``: ``scenario``, ``controller``, ``episode``, ``episode_seed``, ``overrides`` (the
    run's: fixed keys + the draw keys this controller reads), ``draw`` (every drawn value).
    Returns the row of ``episodes.parquet``.
    """
    from bench.evaluation.metrics import compute
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario

    c = spec["controller"]
    cfg = get_scenario(spec["scenario"]).effective(spec["overrides"], c)
    met = compute(run_episode(cfg, c), spec["scenario"]).to_dict()
    row = {"episode": spec["episode"], "controller": c, "episode_seed": spec["episode_seed"]}
    row.update(_flat_draw(spec["draw"], spec.get("choice", ())))
    row.update(flatten_metrics(met))
    return row


def make_tasks(specs: Sequence[dict[str, Any]], batch: int) -> list[list[dict[str, Any]]]:
    """Group specs into tasks of at most ``batch`` episodes of one controller (in episode
    order): a task is the unit a scheduler runs, and a batch of one configuration can be
    stepped together (:func:`run_task`)."""
    if int(batch) < 1:
        raise ConfigError(f"batch must be >= 1, got {batch}")
    by: dict[str, list[dict[str, Any]]] = {}
    for s in specs:
        by.setdefault(s["controller"], []).append(s)
    tasks = []
    for group in by.values():
        group.sort(key=lambda s: s["episode"])
        tasks += [group[j:j + batch] for j in range(0, len(group), batch)]
    return tasks


def run_task(task: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows of a task (a pure function of it; picklable).

    Episodes of one scenario and one of the package's controllers are stepped together
    (:func:`bench.sim.batch.simulate_batch`) when the batched loop supports their
    configurations (:func:`bench.sim.batch.why_not`), else one by one (:func:`run_one`); the
    rows are the same either way.
    """
    if len(task) > 1:
        rows = _batched_rows(task)
        if rows is not None:
            return rows
    return [run_one(s) for s in task]


def _batched_rows(task: list[dict[str, Any]]) -> list[dict[str, Any]] | None:
    """The rows of a task run as one batch, or ``None`` when it cannot run as one."""
    from bench.evaluation.metrics import compute
    from bench.experiments.episode import episode_setup
    from bench.experiments.scenarios import get_scenario
    from bench.sim.batch import simulate_batch, why_not
    from controllers.registry import get as get_controller
    from controllers.registry import origin

    scenario, c = task[0]["scenario"], task[0]["controller"]
    if any(s["scenario"] != scenario or s["controller"] != c for s in task) or \
            origin(get_controller(c).name) is not None:  # an external law runs alone
        return None
    sc = get_scenario(scenario)
    setups = [episode_setup(sc.effective(s["overrides"], c), c) for s in task]
    if why_not(setups) is not None:
        return None
    episodes = simulate_batch(setups)
    return [_row(s, compute(ep, scenario).to_dict())
            for s, ep in zip(task, episodes, strict=True)]


def _row(spec: dict[str, Any], met: dict[str, Any]) -> dict[str, Any]:
    """The row of ``episodes.parquet`` of a spec and its metrics (as :func:`run_one`)."""
    row = {"episode": spec["episode"], "controller": spec["controller"],
           "episode_seed": spec["episode_seed"]}
    row.update(_flat_draw(spec["draw"], spec.get("choice", ())))
    row.update(flatten_metrics(met))
    return row
