"""The leaderboard's second gain policy: every law tuned with the same budget.

Per robot and law, one seeded Optuna study of :mod:`bench.studies.optimize` (the search space
of :mod:`bench.studies.optimize_space`: one factor per tunable gain, trial 0 = the default
gains) on the robot's nominal cell, minimising the leaderboard's error (``rms_error_after_1s``,
whose root-sum-square over the axes is :math:`\\sqrt n` times the cell metric
``rms_error_after_1s_total``: the same order). The budget is the same for every law and robot:

- ``trials`` trials (``make bench``: :data:`BENCH_TRIALS`, ``make bench-mc``: :data:`MC_TRIALS`),
- :data:`EPISODES_PER_TRIAL` episode per trial: the plant of **tuning episode 0**, drawn like
  the cells' episodes (the robot's draw, e.g. each mass ±10 %) but from the tuning seed
  :func:`tuning_seed` (``seed + 1``), so it is none of the evaluation episodes
  (``SeedSequence([seed, i])``, i < N): the laws are not tuned on the episodes that rank them.

The best trial's gains (never worse than the defaults on the tuning episode, trial 0 being
the defaults) are then fixed in every cell of that robot (:func:`cell_overrides`), but for a
gain given per model parameter (an adaptation gain ``gamma_inv``) in a cell whose model has
another parameter count (friction or motor parameters added or removed): there the tuned
factor scales the cell's own default (the one thing the tuning episode says about a vector it
never ran), and the cell lists the gain under ``scaled``. A law that declares no tunable gain
keeps its defaults (``tuned: false`` in the record).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.errors import ConfigError, OutOfRangeError

#: the objective of the studies (per axis; its root-sum-square ranks like the cell metric)
TUNING_METRIC = "rms_error_after_1s"
#: trials per law and robot at ``make bench`` size (all random start-up trials: see below)
BENCH_TRIALS = 4
#: trials per law and robot of ``make bench-mc`` (the fair-tuning budget of ``make bench``)
MC_TRIALS = 16
#: episodes per trial (one drawn plant: the tuning episode)
EPISODES_PER_TRIAL = 1


def tuning_seed(seed: int) -> int:
    """The seed of the tuning episode's draw and of the sampler (the evaluation's + 1)."""
    return int(seed) + 1


def problem(robot: Any, law: str, seed: int, trials: int,
            overrides: dict[str, Any] | None = None) -> Any:
    """The study of ``law`` on ``robot``'s nominal cell and tuning episode, or None when the
    law declares no gain this run uses (it keeps its defaults).

    Raises:
        OutOfRangeError: a budget outside [1, MAX_TRIALS].
    """
    from bench.mc.study import episode_specs
    from bench.studies.optimize_space import MAX_TRIALS, Problem, search_space

    if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= MAX_TRIALS:
        raise OutOfRangeError("--tune-trials", trials, f"an integer in [1, {MAX_TRIALS}]")
    base = {**robot.overrides, **(overrides or {})}
    spec = episode_specs(robot.scenario, [law], [0], tuning_seed(seed), list(robot.perturb),
                         base)[0]
    prob = Problem(robot.scenario, law, TUNING_METRIC, tuning_seed(seed), trials,
                   spec["overrides"])
    try:
        search_space(prob)
    except ConfigError as e:
        if "declares no tunable gain" in str(e):
            return None
        raise
    return prob


def problems(robots: list[Any], laws: list[str], seed: int, trials: int,
             overrides: dict[str, Any] | None = None) -> dict[tuple[str, str], Any]:
    """Per (robot, law) its study (:func:`problem`; None: the law keeps its defaults)."""
    return {(r.name, law): problem(r, law, seed, trials, overrides)
            for r in robots for law in laws}


def records(probs: dict[tuple[str, str], Any],
            results: dict[tuple[str, str], Any]) -> dict[tuple[str, str], Any]:
    """Per (robot, law) the :func:`record` of its study's result."""
    return {k: record(k[1], p, results.get(k)) for k, p in probs.items()}


def tune(folder: Path, robots: list[Any], laws: list[str], seed: int, trials: int,
         runner: Any, overrides: dict[str, Any] | None = None) -> dict[tuple[str, str], Any]:
    """Run (or resume) every study into ``folder`` (``tuning/``, ``runs/``) through ``runner``
    (a :class:`~bench.studies.registry.Runner` running into ``folder``, holding its lock: the
    caller's, e.g. ``bench.pipeline.pool.job_runner``), one trial of every study per round
    (:func:`~bench.studies.optimize.optimize_many`); returns per (robot, law) the record
    :func:`record` makes. :mod:`bench.leaderboard.build` runs each study whole as a task
    instead (:func:`study_task`), when the runner runs in the calling process: a study's
    trials depend on its seed and its own earlier values only, so the records are the same."""
    from bench.studies.optimize import optimize_many

    probs = problems(robots, laws, seed, trials, overrides)
    todo = [(k, p) for k, p in probs.items() if p is not None]
    res = optimize_many([p for _, p in todo], folder, runner)
    return records(probs, dict(zip([k for k, _ in todo], res, strict=True)))


def study_task(task: tuple[Any, Path, Any]) -> dict[str, Any]:
    """One study run whole (``(problem, folder, runner)``, the runner picklable and running
    its jobs where it is called: a scheduler's task)."""
    from bench.studies.optimize import optimize

    prob, folder, runner = task
    return optimize(prob, folder, runner)


def drawn(scenario: str, perturb: Sequence[str], laws: Sequence[str],
          overrides: dict[str, Any]) -> dict[str, list[str]]:
    """Per law, the cell's draws it reads (a tuned study runs one law, and a draw no law of a
    study reads is refused, :func:`bench.mc.perturb.check`): the panda_real cell draws θ̂(0),
    which a law without estimates never reads; its episodes are one plant, drawn or not.

    Raises:
        ConfigError: a law that reads none of the draws in a cell where the run-level seed
            acts (its encoder noise would not be the default cell's).
    """
    from bench.experiments.applies import seed_acts
    from bench.experiments.scenarios import get_scenario
    from bench.mc import perturb as pert

    sc = get_scenario(scenario)
    specs = [pert.parse(p) for p in perturb]
    readers = pert.check(specs, sc, list(laws), dict(overrides))
    out = {}
    for law in laws:
        out[law] = [t for t, p in zip(perturb, specs, strict=True) if law in readers[p.key]]
        if len(out[law]) < len(specs) and seed_acts(sc.effective(overrides, law)):
            raise ConfigError(f"leaderboard: {law} reads no draw of {list(perturb)} on "
                              f"{scenario}, whose encoder noise the episode seed sets")
    return out


def record(law: str, prob: Any, res: dict[str, Any] | None) -> dict[str, Any]:
    """What a cell needs (``overrides``: the tuned gains and the keys every trial shared) and
    what the report states (budget, default and best value, counts)."""
    if prob is None or res is None or res["best"] is None:
        return {"law": law, "tuned": False, "overrides": {},
                "why": "no tunable gain" if prob is None else "no complete trial"}
    from bench.studies.optimize_space import search_space

    _, fixed = search_space(prob)
    shared = {k: v for k, v in fixed.items() if k not in prob.extra}  # not the draw's keys
    gains = {f"{law}.{k}": v for k, v in res["best"]["gains"].items()}
    return {"law": law, "tuned": True, "overrides": {**shared, **gains},
            "factors": {f"{law}.{k}": v for k, v in res["best"]["factors"].items()},
            "trials": prob.n_trials, "sampler_seed": prob.seed, "scenario": prob.scenario,
            "default_value": res["printed"]["value"], "best_value": res["best"]["value"],
            "best_trial": res["best"]["number"], "counts": res["counts"]}


def cell_overrides(rec: dict[str, Any], scenario: str,
                   overrides: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
    """The tuned policy's keys of a cell (scenario ``scenario`` with the cell's
    ``overrides``) from a :func:`record`, and the gains scaled rather than copied: a
    per-parameter gain whose tuned list does not fit the cell's parameter count is the tuned
    factor times the cell's own default (the product :class:`~bench.studies.optimize_space.Gain`
    takes), every other gain the tuned value itself."""
    from bench.experiments.scenarios import get_scenario

    out = dict(rec["overrides"])
    if not rec["tuned"]:
        return out, []
    cfg = get_scenario(scenario).effective(overrides, rec["law"])
    scaled = []
    for k, f in rec["factors"].items():
        v, d = out[k], cfg[k]
        if isinstance(v, list) and not (isinstance(d, list) and len(d) == len(v)):
            out[k] = [x * f for x in d] if isinstance(d, list) else d * f
            scaled.append(k)
    return out, scaled
