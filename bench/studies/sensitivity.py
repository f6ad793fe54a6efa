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
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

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


def ensemble_offsets(n_axes: int, k: int = K_MEMBERS) -> list[list[float]]:
    """The members' ``q0_offset`` [m or rad]: δ times a fixed seeded table in [−1, 1]."""
    z = np.random.default_rng(BOOT_SEED).uniform(-1.0, 1.0, (k, n_axes))
    return (DELTA * z).tolist()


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
    of |θ_i|): what a 1-nm change of the start does to one run's number."""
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
    return res


def _register(chapter: str) -> None:
    @study(f"N{chapter}-convergence", chapter)
    def _study(folder: Path, runner: Runner) -> dict[str, Any]:
        return with_sensitivity(chapter, runner, convergence(chapter, runner))

    _study.__doc__ = f"Numerical convergence of chapter {chapter}'s physics."


for _ch in CHAPTERS:
    _register(_ch)
del _ch
