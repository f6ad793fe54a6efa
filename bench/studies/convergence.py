"""Numerical convergence of every chapter's physics (not from the sources).

A result is the model's only when it does not move with the physics step. Per chapter, the
chapter's headline scenarios × controllers (:data:`CHAPTERS`) run at every physics setting
of :data:`LADDER`: MuJoCo's integrators (``euler``, the semi-implicit Euler of the RT robot's
and the arms' scene files; ``implicitfast``, the XY table's; ``rk4``) at
``physics_dt`` = 1, 1/2, 1/4, 1/8 ms (scaled down by a power of two where a chapter
samples faster: :func:`ladder`), the control period unchanged. For every metric a claim
reads (:data:`ERROR_METRICS`, :data:`SHARE_METRICS`, :data:`ESTIMATE_METRICS`, ``J_e``) the
change on the next refinement (the same integrator at half the step) is

.. math::

    \\Delta = \\max \\frac{|m(\\Delta t/2) - m(\\Delta t)|}{\\max(|m(\\Delta t/2)|, m_0)}

over the runs of the chapter and the metric's coordinates (or parameters), with the floor
:math:`m_0` of the metric's family (:data:`FLOORS`: the resolution of the claims, below which
two values are never compared). An estimate :math:`\\hat\\theta_i` (and its fluctuation
:math:`F_i`) is taken as a share of :math:`|\\theta_i|`, so that its floor is 0.1 % of the
true value (many of an arm's base parameters are near 0). A setting is *converged* when
:math:`\\Delta <` :data:`TOL` = 1 %; the chapter's default should be the cheapest converged
setting, cost counted as physics evaluations per run (:func:`cost`: steps × the integrator's
stages, deterministic; the measured wall time is reported beside it). The choice and the
table are in docs/convergence.md; tests/test_studies_convergence.py fails when a chapter's
declared default is not converged.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

from bench.experiments.runid import RunId
from bench.experiments.scenarios import get_scenario
from bench.studies.registry import Job, Runner

#: converged: every metric changes by less than this share on the next refinement
TOL = 0.01
#: the physics steps of the ladder [s] (each divides every chapter's control period)
STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
#: the integrators tried (keys of bench.sim.models.INTEGRATORS)
INTEGRATORS = ("euler", "implicitfast", "rk4")
#: every (integrator, physics_dt) of the study, coarsest first per integrator
LADDER = tuple((i, dt) for i in INTEGRATORS for dt in STEPS)


def steps(integrator: str) -> tuple[float, ...]:
    """The ladder's physics steps of one integrator, coarsest first."""
    return tuple(dt for i, dt in LADDER if i == integrator)


#: MuJoCo's force evaluations per physics step (RK4: four stages)
STAGES = {"euler": 1, "implicitfast": 1, "implicit": 1, "rk4": 4}

#: chapter -> (scenario, controllers, overrides) of its headline runs
CHAPTERS: dict[str, tuple[tuple[str, tuple[str, ...], dict[str, Any]], ...]] = {
    "3": (("rt-equivalent", ("kelly", "slotine_li"), {}),
          ("rt-motor", ("kelly", "slotine_li"), {}),
          ("rt-motor-friction", ("kelly", "slotine_li"), {})),
    "4": (("xy-sim", ("kelly", "slotine_li"), {}),
          ("xy-sim-circle", ("kelly", "slotine_li"), {})),
    "5": (("xy-exp-rigid-diagonal", ("kelly", "slotine_li"), {}),
          ("xy-exp-flex-diagonal", ("kelly", "slotine_li"), {})),
    "tar": (("rt-equivalent", ("slotine_li_svd", "aid", "aid_svd"), {"theta0_fraction": 0.5}),
            ("rt-disturbance", ("kelly", "slotine_li"), {})),
    "arms": (("puma-nominal", ("kelly", "slotine_li"), {}),
             ("panda-nominal", ("kelly", "slotine_li"), {})),
}

#: per-coordinate error metrics the claims read (m or rad, N or N m for the efforts)
ERROR_METRICS = ("rms_error", "rms_error_after_1s", "rms_error_first_0p5s",
                 "rms_error_after_0p5s", "rms_error_first_1s", "rms_error_last_1s",
                 "rms_error_0p15_0p35s", "rms_error_0p25_0p5s", "rms_error_0p5_0p75s",
                 "rms_sliding_first_1s", "rms_sliding_last_1s", "rms_velocity_estimate_error",
                 "max_error", "rms_error_0p2_0p3s", "rms_error_0_0p35s", "hf_measure_amp")
#: input metrics (N, N m)
EFFORT_METRICS = ("rms_effort", "rms_effort_0p15_0p35s")
#: shares of power in [0, 1] and relative drifts
SHARE_METRICS = ("chatter", "hf_theta", "hf_measure", "theta_drift", "hf_theta_amp",
                 "theta_tv", "theta_overshoot")
#: times [s]: Tar's convergence time (claim T1)
TIME_METRICS = ("theta_conv_time",)
#: estimates, measured relative to |θ_i| (θ̄, θ̂(T), θ̂(1 s), F_i)
ESTIMATE_METRICS = ("theta_mean_last", "theta_hat_final", "theta_at_1s",
                    "theta_fluct_detrended")
#: the floor m0 of each family: 1 µm / 1 µrad (the simulations' resolution, claims.toml's
#: floor; also taken for the sliding variable and the velocity estimate, per s), 1 mN,
#: 0.1 % of the power or of the estimate, 1 % of the least-squares error J_e's scale, 1 ms of a
#: time (one control period at 1 ms)
FLOORS = {"error": 1e-6, "effort": 1e-3, "share": 1e-3, "estimate": 1e-3, "J_e": 1e-8,
          "time": 1e-3}


def family(metric: str) -> str:
    """The family of a metric (a key of :data:`FLOORS`)."""
    for fam, names in (("error", ERROR_METRICS), ("effort", EFFORT_METRICS),
                       ("share", SHARE_METRICS), ("estimate", ESTIMATE_METRICS),
                       ("time", TIME_METRICS)):
        if metric in names:
            return fam
    if metric == "J_e":
        return "J_e"
    raise KeyError(metric)


def metrics_read() -> tuple[str, ...]:
    """Every metric the study compares."""
    return (*ERROR_METRICS, *EFFORT_METRICS, *SHARE_METRICS, *ESTIMATE_METRICS, *TIME_METRICS,
            "J_e")


def _vector(row: Mapping[str, Any], metric: str) -> list[float | None]:
    v = row.get(metric)
    if v is None:
        return []
    vals = list(v) if isinstance(v, list | tuple) else [v]
    if family(metric) == "estimate":  # relative to the true value: the change of ε_i
        true = row["theta_true"]
        vals = [None if x is None or t is None or t == 0 else x / abs(t)
                for x, t in zip(vals, true, strict=True)]
    return vals


def change(coarse: Mapping[str, Any], fine: Mapping[str, Any]) -> dict[str, float]:
    """Per metric, the largest relative change from a run's ``coarse`` metrics row to the
    same run's ``fine`` one (see the module docstring); ``inf`` where one of the two runs
    diverged or a value exists in only one of them."""
    if coarse.get("diverged") or fine.get("diverged"):
        return {m: math.inf for m in metrics_read()}
    out: dict[str, float] = {}
    for m in metrics_read():
        a, b = _vector(coarse, m), _vector(fine, m)
        worst = 0.0
        for x, y in zip(a, b, strict=True):
            if x is None and y is None:
                continue
            if x is None or y is None:
                worst = math.inf
                continue
            if x == y:  # equal (both ∞ too: a time that never comes in either run)
                continue
            worst = max(worst, abs(x - y) / max(abs(y), FLOORS[family(m)]))
        out[m] = worst
    return out


def cost(integrator: str, physics_dt: float, duration: float) -> int:
    """Physics force evaluations of one run: steps × the integrator's stages."""
    return round(duration / physics_dt) * STAGES[integrator]


def ladder(chapter: str) -> tuple[tuple[str, float], ...]:
    """The chapter's (integrator, physics_dt) rungs, coarsest first per integrator.

    :data:`LADDER`, with its steps scaled by the power of two that makes the first rung divide
    the shortest control period of the chapter's headline runs (a physics step cannot exceed
    the control period). Chapter 3 and Tar's RT-robot runs sample at 0.25 ms (the
    control-sampling study, docs/convergence.md), so their rungs are 0.25 … 1/32 ms; the other
    chapters' are :data:`STEPS`.
    """
    ts = min(get_scenario(sc).effective(extra, c).timing.control_period
             for sc, ctrls, extra in CHAPTERS[chapter] for c in ctrls)
    scale = 2.0 ** -max(0, math.ceil(math.log2(STEPS[0] / ts) - 1e-9))
    return tuple((i, dt * scale) for i, dt in LADDER)


def _jobs(chapter: str, integrator: str, dt: float) -> list[Job]:
    """The chapter's headline runs at one physics setting."""
    out = []
    for sc, ctrls, extra in CHAPTERS[chapter]:
        over = {**extra, "integrator": integrator, "physics_dt": dt}
        for c in ctrls:
            out.append(Job(RunId(sc, c, f"N{chapter}", tuple(over.items())), dict(over),
                           chapter=chapter))
    return out


def default_setting(chapter: str) -> tuple[str, float]:
    """The chapter's declared physics (its first headline scenario's integrator and step);
    the scene file's integrator where the scenario sets none."""
    sc, ctrls, extra = CHAPTERS[chapter][0]
    spec = get_scenario(sc).effective(extra, ctrls[0])
    integ = spec.timing.integrator
    if integ is None:
        m = spec.robot.built.plant().model
        from bench.sim.models import INTEGRATORS as MJ

        integ = next(k for k, v in MJ.items() if v == m.opt.integrator)
    return integ, spec.timing.physics_dt


def evaluate(chapter: str, rows: Mapping[tuple[str, float], Sequence[Mapping[str, Any]]],
             durations: Sequence[float]) -> dict[str, Any]:
    """The chapter's table from its metrics rows per setting (rows in :func:`_jobs` order).

    Returns ``settings`` (one entry per setting but the finest of each integrator:
    integrator, physics_dt, max_change, its largest per family of :data:`FLOORS`
    (``by_family``), worst metric and run, converged, cost, wall_s), the
    ``chosen`` cheapest converged setting (None: none converged), the declared ``default``
    and whether it is converged.
    """
    settings: list[dict[str, Any]] = []
    rungs = ladder(chapter)
    for integ in INTEGRATORS:
        for dt, fine_dt in itertools.pairwise([d for i, d in rungs if i == integ]):
            coarse, fine = rows[(integ, dt)], rows[(integ, fine_dt)]
            worst, where_ = 0.0, ""
            fam = dict.fromkeys(FLOORS, 0.0)
            for a, b in zip(coarse, fine, strict=True):
                for m, v in change(a, b).items():
                    fam[family(m)] = max(fam[family(m)], v)
                    if v > worst or not where_:
                        worst, where_ = v, f"{a['run_id']}: {m}"
            settings.append({
                "integrator": integ, "physics_dt": dt, "max_change": worst,
                "by_family": fam, "worst": where_, "converged": worst < TOL,
                "cost": sum(cost(integ, dt, d) for d in durations),
                "wall_s": float(sum(r.get("wall_time_s") or 0.0 for r in coarse))})
    ok = [s for s in settings if s["converged"]]
    chosen = min(ok, key=lambda s: (s["cost"], s["integrator"])) if ok else None
    integ, dt = default_setting(chapter)
    match = [s for s in settings if s["integrator"] == integ
             and math.isclose(s["physics_dt"], dt)]
    return {"settings": settings, "chosen": chosen,
            "default": {"integrator": integ, "physics_dt": dt,
                        "converged": bool(match and match[0]["converged"]),
                        "max_change": match[0]["max_change"] if match else None}}


def _table(chapter: str, res: Mapping[str, Any]) -> str:
    lines = [f"N{chapter}: change of every claim metric on halving physics_dt (< {TOL:.0%}: "
             f"converged; max, then per family: {', '.join(FLOORS)}); cost = physics "
             f"evaluations of the chapter's runs, and their wall time"]
    for s in res["settings"]:
        fam = " ".join(f"{v:8.1e}" for v in s["by_family"].values())
        lines.append(f"  {s['integrator']:12s} {s['physics_dt'] * 1e3:7.4f} ms  "
                     f"{s['max_change']:9.2e}  [{fam}]  {'yes' if s['converged'] else 'no ':3s}  "
                     f"{s['cost']:9d}  {s['wall_s']:6.2f} s  ({s['worst']})")
    ch, d = res["chosen"], res["default"]
    lines.append("  chosen: " + ("none converged" if ch is None else
                                 f"{ch['integrator']} at {ch['physics_dt'] * 1e3:g} ms"))
    lines.append(f"  default: {d['integrator']} at {d['physics_dt'] * 1e3:g} ms, "
                 f"{'converged' if d['converged'] else 'NOT converged'}")
    return "\n".join(lines)


def convergence(chapter: str, runner: Runner) -> dict[str, Any]:
    """Run one chapter's ladder and return its table (:func:`evaluate`) and its text."""
    # every rung in one call of the runner: one pool, its workers busy to the last run
    # (a call per rung waited for each rung's slowest run with a worker idle)
    rungs = ladder(chapter)
    jobs = {(integ, dt): _jobs(chapter, integ, dt) for integ, dt in rungs}
    got = iter(runner([j for js in jobs.values() for j in js]))
    rows: dict[tuple[str, float], list[dict[str, Any]]] = {
        k: [next(got) for _ in js] for k, js in jobs.items()}
    durations = [get_scenario(sc).effective(extra, c).timing.duration
                 for sc, ctrls, extra in CHAPTERS[chapter] for c in ctrls]
    res = evaluate(chapter, rows, durations)
    res["table"] = _table(chapter, res)
    res["runs"] = [j.run_id for integ, dt in rungs for j in _jobs(chapter, integ, dt)]
    return res
