"""Sensitive runs of the convergence study: the twin and the ensemble criterion (not from the
sources).

A closed loop is *sensitive* when a change far below any physical meaning moves a claim metric
by :math:`\\Delta \\ge` 1 % (:func:`sensitive`: the run's *twin*, its plant started
:data:`DELTA` = 1 nm or 1 nrad off the reference on every axis, the key ``q0_offset``). One run's
metric is then not a function of the physics step at the 1 % level, and
:mod:`bench.studies.convergence` compares *ensembles* instead (:func:`ensemble_change`):
:data:`K_MEMBERS` members started δ·z_j off (:func:`ensemble_offsets`, the same at both steps),
at Δt and Δt/2. With :math:`s = \\max(|\\mathrm{med}(\\Delta t/2)|, m_0)`,

.. math::

    r = \\frac{\\mathrm{med}(\\Delta t/2) - \\mathrm{med}(\\Delta t)}{s}

and its 95 % percentile bootstrap interval [lo, hi] over paired resamples of the members, a
metric is converged when :math:`|r| <` 1 % or :math:`0 \\in [lo, hi] \\subset`
(−10 %, 10 %). The rule was declared in docs/convergence.md ("Sensitive runs") before its
results.

The second rule, *indistinguishable starts* (:func:`count_ensemble`; declared after the first
failed on chapter 5, before its own results): the same statistic on :data:`K_COUNT` members of
every headline run, started :math:`c_i u_{ji}` off on axis i, with :math:`c_i` the axis's
encoder count in position units (:func:`count_quanta`) and :math:`u_{ji}` uniform in
[−½, ½) (:func:`count_offsets`): starts the encoders cannot tell apart.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bench.errors import ConfigError
from bench.experiments.runid import RunId
from bench.experiments.scenarios import get_scenario
from bench.studies.convergence import (
    CHAPTERS,
    FLOORS,
    TOL,
    _jobs,
    _vector,
    change,
    convergence,
    default_setting,
    family,
    metrics_read,
    steps,
)
from bench.studies.registry import Job, Runner, study

#: the twin's and the members' initial position offset scale δ [m or rad] (1 nm: ~4e-5 count)
DELTA = 1e-9
#: members of a sensitive run's ensemble, bootstrap resamples, the bootstrap's fixed seed
K_MEMBERS, BOOTSTRAP, BOOT_SEED = 16, 2000, 20240
#: a metric whose median difference is within the sampling uncertainty: its 95 % interval
#: contains 0 and lies inside ±ENSEMBLE_RESOLUTION (relative, like Δ)
ENSEMBLE_RESOLUTION = 0.10
#: the second rule's members and the seed of its table u_j in [−½, ½)
K_COUNT, COUNT_SEED = 32, 20250


def ensemble_offsets(n_axes: int, k: int = K_MEMBERS) -> list[list[float]]:
    """The members' ``q0_offset`` [m or rad]: δ times a fixed seeded table in [−1, 1]."""
    z = np.random.default_rng(BOOT_SEED).uniform(-1.0, 1.0, (k, n_axes))
    return (DELTA * z).tolist()


def count_quanta(scenario: str, controller: str, overrides: Mapping[str, Any]) -> list[float]:
    """Per axis, one encoder count in position units, :math:`c_i = s_i 2\\pi / N` [m or rad]
    (N the run's ``encoder_counts``, :math:`s_i` its axis's encoder scale), read from the run's
    encoder configuration; a run without quantised encoders has no count (``ConfigError``)."""
    spec = get_scenario(scenario).effective(dict(overrides), controller)
    enc, robot = spec.sensing.encoder, spec.robot.built
    if enc is None or not enc.counts:
        raise ConfigError(f"{scenario}/{controller}: encoder_counts must be >= 1 for an "
                          f"ensemble over one count (got {None if enc is None else enc.counts})")
    scales = robot.encoder_scales()
    n = robot.model().n
    return [float(s) * 2.0 * math.pi / enc.counts
            for s in (scales if scales is not None else np.ones(n))]


def count_offsets(quanta: Sequence[float], k: int = K_COUNT) -> list[list[float]]:
    """The second rule's members' ``q0_offset`` [m or rad]: :math:`c_i u_{ji}`, with
    :math:`u_{ji}` a fixed seeded table uniform in [−½, ½) (the same at every step)."""
    u = np.random.default_rng(COUNT_SEED).uniform(-0.5, 0.5, (k, len(quanta)))
    return (u * np.asarray(quanta, dtype=float)).tolist()


def sensitive(base: Mapping[str, Any], twin: Mapping[str, Any]) -> bool:
    r"""Whether a run is sensitive: its twin (``q0_offset`` = δ on every axis) moves a claim
    metric by :math:`\Delta \ge` :data:`TOL`."""
    return max(change(base, twin).values()) >= TOL


def ensemble_change(coarse: Sequence[Mapping[str, Any]], fine: Sequence[Mapping[str, Any]]
                    ) -> dict[str, dict[str, Any]]:
    """Per metric, the ensemble rule on paired members' rows at Δt (``coarse``) and Δt/2.

    For each coordinate, d/s = (median(Δt/2) − median(Δt)) / max(|median(Δt/2)|, m0) and its
    95 % percentile bootstrap interval over :data:`BOOTSTRAP` paired resamples; converged when
    |d/s| < :data:`TOL`, or the interval contains 0 and lies inside
    ±:data:`ENSEMBLE_RESOLUTION`. Returns, per metric, the worst coordinate's ``rel`` (d/s),
    ``ci`` and ``converged``; a diverged member, or values that exist in some members only, is
    not converged (``rel`` = ∞).
    """
    rng = np.random.default_rng(BOOT_SEED)
    k = len(coarse)
    idx = rng.integers(0, k, (BOOTSTRAP, k))
    bad = any(r.get("diverged") for r in (*coarse, *fine))
    out: dict[str, dict[str, Any]] = {}
    for m in metrics_read():
        worst: dict[str, Any] = {"rel": 0.0, "ci": (0.0, 0.0), "converged": True}
        a = [_vector(r, m) for r in coarse]
        b = [_vector(r, m) for r in fine]
        for i in range(len(a[0]) if a and a[0] else 0):
            xa = np.array([np.nan if v[i] is None else v[i] for v in a], dtype=float)
            xb = np.array([np.nan if v[i] is None else v[i] for v in b], dtype=float)
            if np.isnan(xa).all() and np.isnan(xb).all():
                continue
            if bad or not (np.isfinite(xa).all() and np.isfinite(xb).all()):
                if bad or not np.array_equal(xa, xb, equal_nan=True):
                    worst = {"rel": math.inf, "ci": (-math.inf, math.inf), "converged": False}
                continue
            s = max(abs(float(np.median(xb))), FLOORS[family(m)])
            rel = float(np.median(xb) - np.median(xa)) / s
            boot = (np.median(xb[idx], axis=1) - np.median(xa[idx], axis=1)) / s
            lo, hi = (float(v) for v in np.percentile(boot, (2.5, 97.5)))
            ok = abs(rel) < TOL or (lo <= 0.0 <= hi and -ENSEMBLE_RESOLUTION < lo
                                    and hi < ENSEMBLE_RESOLUTION)
            if (not ok, abs(rel)) > (not worst["converged"], abs(worst["rel"])):
                worst = {"rel": rel, "ci": (lo, hi), "converged": ok}
        out[m] = worst
    return out


def spread(rows: Sequence[Mapping[str, Any]], metric: str) -> list[tuple[float, float, float]]:
    """Per coordinate, the members' (min, median, max) of ``metric`` (estimates as a share
    of |θ_i|): what the members' change of the start (1 nm, or within one count) does to
    one run's number."""
    vals = [_vector(r, metric) for r in rows]
    out = []
    for i in range(len(vals[0]) if vals and vals[0] else 0):
        x = np.array([np.nan if v[i] is None else v[i] for v in vals], dtype=float)
        out.append((math.nan,) * 3 if np.isnan(x).all() else
                   (float(np.nanmin(x)), float(np.nanmedian(x)), float(np.nanmax(x))))
    return out


def _ensemble_jobs(job: Job, dt: float, tag: str, offsets: Sequence[Any]) -> list[Job]:
    """One run's members (``offsets``) at the physics step ``dt``."""
    out = []
    for off in offsets:
        over = {**job.overrides, "physics_dt": dt, "q0_offset": list(off)}
        point = tuple((k, tuple(v) if isinstance(v, list) else v) for k, v in over.items())
        out.append(Job(RunId(job.run.scenario, job.run.controller, tag, point), over,
                       chapter=job.chapter))
    return out


def sensitivity(chapter: str, runner: Runner,
                setting: tuple[str, float] | None = None) -> list[dict[str, Any]]:
    """At the chapter's declared setting (or at ``setting`` = (integrator, physics_dt [s]),
    e.g. a finer one, docs/convergence.md), each headline run's twin; for a sensitive run its
    ensemble at Δt and Δt/2 (:func:`ensemble_change`) and its spread (see the docs)."""
    integ, dt = default_setting(chapter) if setting is None else setting
    out = []
    base = _jobs(chapter, integ, dt)
    rows = runner(base)
    for job, row in zip(base, rows, strict=True):
        spec = get_scenario(job.run.scenario).effective(dict(job.overrides), job.run.controller)
        n = spec.robot.built.model().n
        (twin,) = runner(_ensemble_jobs(job, dt, f"N{chapter}-twin", [[DELTA] * n]))
        entry: dict[str, Any] = {"run": f"{job.run.scenario}/{job.run.controller}",
                                 "twin_change": max(change(row, twin).values()),
                                 "sensitive": sensitive(row, twin)}
        if entry["sensitive"]:
            offs = ensemble_offsets(n)
            coarse = runner(_ensemble_jobs(job, dt, f"N{chapter}-ens", offs))
            fine = runner(_ensemble_jobs(job, dt / 2, f"N{chapter}-ens", offs))
            ens = ensemble_change(coarse, fine)
            entry["ensemble"] = ens
            entry["converged"] = all(v["converged"] for v in ens.values())
            entry["spread"] = {m: spread(coarse, m) for m in metrics_read()}
        out.append(entry)
    return out


def count_ensemble(chapter: str, runner: Runner,
                   setting: tuple[str, float] | None = None) -> list[dict[str, Any]]:
    """The second rule (indistinguishable starts) at the chapter's declared setting or at
    ``setting`` = (integrator, physics_dt [s]): every headline run's :data:`K_COUNT` members
    (:func:`count_offsets` of its :func:`count_quanta`) at Δt and Δt/2, the rule of
    :func:`ensemble_change` and the members' spread at Δt. All members go to ``runner`` at
    once."""
    integ, dt = default_setting(chapter) if setting is None else setting
    base = _jobs(chapter, integ, dt)
    members = []
    for job in base:
        offs = count_offsets(count_quanta(job.run.scenario, job.run.controller, job.overrides))
        members.append((_ensemble_jobs(job, dt, f"N{chapter}-cnt", offs),
                        _ensemble_jobs(job, dt / 2, f"N{chapter}-cnt", offs)))
    rows = runner([j for pair in members for jobs in pair for j in jobs])
    out, at = [], 0
    for job, (coarse_jobs, fine_jobs) in zip(base, members, strict=True):
        coarse = rows[at:at + len(coarse_jobs)]
        fine = rows[at + len(coarse_jobs):at + len(coarse_jobs) + len(fine_jobs)]
        at += len(coarse_jobs) + len(fine_jobs)
        ens = ensemble_change(coarse, fine)
        out.append({"run": f"{job.run.scenario}/{job.run.controller}", "ensemble": ens,
                    "converged": all(v["converged"] for v in ens.values()),
                    "spread": {m: spread(coarse, m) for m in metrics_read()}})
    return out


def with_sensitivity(chapter: str, runner: Runner, res: dict[str, Any]) -> dict[str, Any]:
    """Add the chapter's :func:`sensitivity` to its convergence table ``res``, and the
    declared setting's verdict under both rules (``default.converged_with_ensembles``): the
    ordinary one for the insensitive runs, the ensemble one for the sensitive runs."""
    res["sensitivity"] = sens = sensitivity(chapter, runner)
    integ, dt = default_setting(chapter)
    fine = [s for s in steps(integ) if s < dt * (1 - 1e-9)]
    ok = bool(fine)
    if fine:
        pairs = zip(runner(_jobs(chapter, integ, dt)), runner(_jobs(chapter, integ, fine[0])),
                    sens, strict=True)
        ok = all(e["converged"] if e["sensitive"] else max(change(a, b).values()) < TOL
                 for a, b, e in pairs)
    res["default"]["converged_with_ensembles"] = ok
    res["table"] += "\n" + "\n".join(
        f"  {e['run']}: twin {e['twin_change']:.2e}, "
        + (f"sensitive, ensemble {'converged' if e['converged'] else 'NOT converged'}"
           if e["sensitive"] else "not sensitive") for e in sens)
    if chapter == "5":  # the second rule: declared for chapter 5's encoders (docs)
        res["count_ensemble"] = cnt = count_ensemble(chapter, runner)
        res["default"]["converged_with_count_ensembles"] = all(e["converged"] for e in cnt)
        res["table"] += "\n" + "\n".join(
            f"  {e['run']}: over one count, ensemble "
            f"{'converged' if e['converged'] else 'NOT converged'}" for e in cnt)
    return res


def _register(chapter: str) -> None:
    @study(f"N{chapter}-convergence", chapter)
    def _study(folder: Path, runner: Runner) -> dict[str, Any]:
        return with_sensitivity(chapter, runner, convergence(chapter, runner))

    _study.__doc__ = f"Numerical convergence of chapter {chapter}'s physics."


for _ch in CHAPTERS:
    _register(_ch)
del _ch
