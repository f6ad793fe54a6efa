"""Studies for Tar's claims T1–T4 (Tar ch. 4, §4.5–4.6), run by ``make bench``.

- T1: time to convergence of the estimates, SVD ("non-orthodox") tuning vs the orthodox
  Lyapunov rule, on ``rt-equivalent`` from 50 % initial estimates (AID needs an invertible
  Ĥ from the start). *Converged* at the first time after which max_i |θ̂_i − θ_i|/θ_i stays
  below 5 % to the end of the run.
- T2: along closed-loop runs at the scenario's sampling (0.25 ms), d/dt(½ rᵀHr) (finite
  differences) against −rᵀK_D r − rᵀYp̃ (eq. 4.5.10); reported as the RMS residual relative to the RMS of the
  right-hand side.
- T9, T10 (along T2's runs): V23 of docs/claims_inventory.md §1.2, "kept at bay": V(t) =
  ½ rᵀHr (S for the integrating laws) never exceeds max(V(0), ½ λ_max(H) (sup|Yp̃| /
  λ_min(K_D))²), on T2's runs and on the integrating laws' rt-disturbance runs (with the
  disturbance force in the linear term).
- T3: mean |e| over the last second of ``rt-disturbance`` with and without integrating
  feedback.
- T4: RMS error ratio ``rt-motor-friction`` / ``rt-equivalent`` per controller, and the RMS
  motor errors on the experiment scenarios (from the main runs).
- T7: T1's convergence time on the runs of the sweeps ``T-svd-gamma`` and ``T-svd-threshold``,
  its max and min per sweep and SVD controller.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bench.experiments.runid import RunId
from bench.experiments.scenarios import SWEEPS, get_scenario
from bench.results.npz import load_run
from bench.studies.registry import Job, Runner, study

#: the chapter of Tar's studies
CHAPTER = "tar"
#: the base scenario of T1 and T2, and the keys set on it (50 % initial estimates: AID needs
#: an invertible Ĥ from the start)
BASE = "rt-equivalent"
BASE_OVERRIDES: dict[str, Any] = {"theta0_fraction": 0.5}
CONV_TOL = 0.05
T1_PAIRS = (("slotine_li", "slotine_li_svd"), ("aid", "aid_svd"))


def convergence_time(t: np.ndarray, theta: np.ndarray, theta_true: np.ndarray,
                     tol: float = CONV_TOL) -> float | None:
    """First time after which max_i |θ̂_i − θ_i|/|θ_i| stays below ``tol`` (None: never)."""
    err = np.max(np.abs(theta - theta_true) / np.abs(theta_true), axis=1)
    bad = np.nonzero(err >= tol)[0]
    if len(bad) == 0:
        return float(t[0])
    if bad[-1] == len(t) - 1:
        return None
    return float(t[bad[-1] + 1])


def _jobs(name: str, ctrls: list[str] | tuple[str, ...]) -> list[Job]:
    """The runs of study ``name`` (``T1``, ``T2``) on :data:`BASE`, one per controller."""
    return [Job(RunId(BASE, c, name), dict(BASE_OVERRIDES), chapter=CHAPTER) for c in ctrls]


@study("T1-convergence", CHAPTER)
def t1_study(folder: Path, runner: Runner) -> dict[str, Any]:
    """Convergence times of the estimates, orthodox vs SVD tuning."""
    ctrls = [c for pair in T1_PAIRS for c in pair]
    js = _jobs("T1", ctrls)
    rows = runner(js)
    out: dict[str, Any] = {}
    lines = [f"T1: time to |θ̂ − θ|/θ < {CONV_TOL:g} for good ({BASE}, 50 % start)"]
    for j, r in zip(js, rows, strict=True):
        c = j.controller
        d = load_run(folder / "runs" / f"{j.run_id}.npz")
        tc = None if r["diverged"] else convergence_time(d["t"], d["theta"], d["theta_true"])
        out[c] = {"t_conv": tc, "diverged": r["diverged"], "rms_error": r["rms_error"]}
        lines.append(f"  {c:18s} t_conv = {tc if tc is not None else 'never'}"
                     f"{' (diverged)' if r['diverged'] else ''}")
    out["table"] = "\n".join(lines)
    out["runs"] = [j.run_id for j in js]  # for the report's figures (T.3, T.4)
    return out


#: T7's sweeps (bench/robots/rt_robot.py): the SVD tunings' γ and truncation threshold
T7_SWEEPS = ("T-svd-gamma", "T-svd-threshold")


def spread(times: list[float | None]) -> tuple[float | None, float | None]:
    """``(max, min)`` of convergence times, None for never: the max is None when any run never
    converged (an infinite time), the min when none converged."""
    done = [x for x in times if x is not None]
    return (max(done) if done and len(done) == len(times) else None,
            min(done) if done else None)


@study("T7-svd-sweeps", CHAPTER)
def t7_study(folder: Path, runner: Runner) -> dict[str, Any]:
    """Tar §4.5.1 (claim T7): T1's convergence time at every point of the sweeps T-svd-gamma
    and T-svd-threshold, and its max and min per sweep and SVD controller (—: never converged).

    The runs are the sweeps' own (the same jobs as the benchmark's, so taken from its cache);
    a diverged run never converges. Results ``[sweep][controller]``: ``points`` (value,
    t_conv [s], diverged), ``t_conv_max``, ``t_conv_min`` (:func:`spread`).
    """
    out: dict[str, Any] = {}
    lines = [f"T7: time to |θ̂ − θ|/θ < {CONV_TOL:g} for good along the SVD sweeps"]
    for name in T7_SWEEPS:
        sw = SWEEPS[name]
        out[name] = {}
        for c in sw.controllers:
            js = [Job(sw.run_id(v, c), {**sw.extra, sw.key: v}, chapter=sw.chapter)
                  for v in sw.values]
            points = []
            for v, j, r in zip(sw.values, js, runner(js), strict=True):
                tc = None
                if not r["diverged"]:
                    d = load_run(folder / "runs" / f"{j.run_id}.npz")
                    tc = convergence_time(d["t"], d["theta"], d["theta_true"])
                points.append({"value": v, "t_conv": tc, "diverged": r["diverged"]})
            hi, lo = spread([p["t_conv"] for p in points])
            out[name][c] = {"points": points, "t_conv_max": hi, "t_conv_min": lo}
            lines.append(f"  {name:16s} {c:15s} " + ", ".join(
                f"{sw.key}={p['value']:g}: {'never' if p['t_conv'] is None else p['t_conv']}"
                for p in points))
    out["table"] = "\n".join(lines)
    return out


def bay_bound(V: np.ndarray, h_max: float, w_norm: np.ndarray, kd_min: float) -> float:
    """The bound of V23 (docs/claims_inventory.md §1.2, from eq. 4.5.10) [J].

    From dV/dt = −rᵀK_D r − rᵀw (w = Yp̃, plus a disturbance force where there is one), V =
    ½ rᵀHr can grow only while |r| < |w| / λ_min(K_D), so it never exceeds

        max(V(0), ½ λ_max(H) · (sup_t |w| / λ_min(K_D))²).

    Args:
        V: the metric ½ rᵀHr along the run [J] (first sample: V(0)).
        h_max: λ_max(H), the largest eigenvalue of H(q, p) along the run [kg, kg m²].
        w_norm: |w(t)| along the run [N, N m] (mixed units, as |Yp̃| in the seed).
        kd_min: λ_min(K_D), the smallest (diagonal) feedback gain.
    """
    return float(max(V[0], 0.5 * h_max * (float(np.max(w_norm)) / kd_min) ** 2))


def bay_ratio(V: np.ndarray, bound: float) -> float:
    """max_t V(t) / bound: V23 holds when it is ≤ 1 (V ≡ 0 under a zero bound: 0; V > 0
    under a zero bound: ∞)."""
    top = float(np.max(V))
    if bound > 0.0:
        return top / bound
    return 0.0 if top <= 0.0 else float("inf")


def _along(folder: Path, job: Job, scenario: str) -> dict[str, Any]:
    """Evaluate along a stored run of a T2 controller: at every sample W = ½ rᵀHr, the right-hand
    side of (4.5.10), |w| with w = Yp̃ + d (d the plant's constant disturbance force, zero
    when there is none) and λ_max(H); then T2's residual, the residual of the identity with d
    (dW/dt = −rᵀK_D r − rᵀw) and V23's bound (:func:`bay_bound`).

    The integrating laws use S and v̆ (controllers/slotine_li_int.py); the controller state at
    every sample is the one the law used, as the run recorded it (``state``: θ̂ and the law's
    extra states), so no law is re-simulated here.
    """
    from bench.experiments.episode import make_controller
    from controllers.diagnostics import t2_residual, t2_sides

    c = job.controller
    d = load_run(folder / "runs" / f"{job.run_id}.npz")
    cfg = get_scenario(scenario).effective(job.overrides, c)
    ctrl: Any = make_controller(c, cfg)  # a T2 law: kd, Lam or metric (S, v̆, dv̆/dt)
    robot = cfg.robot.built
    rq, rqd, rqdd = robot.reference(d["t"])
    th_true = robot.theta_true()
    dist = robot.disturbance()
    force = np.zeros(ctrl.n) if dist is None else np.asarray(dist, dtype=float)
    states = d["state"]
    N = len(d["t"])
    W, rhs, rhs_d, fb, w_norm, h_max = (np.zeros(N) for _ in range(6))
    for k in range(N):
        q, qd, x = d["q"][k], d["qd"][k], states[k]
        W[k], rhs[k] = t2_sides(ctrl, th_true, q, qd, rq[k], rqd[k], rqdd[k], x)
        if getattr(ctrl, "integrating", False):
            r, v, vd = ctrl.metric(q, qd, rq[k], rqd[k], rqdd[k], x)  # (S, v̆, dv̆/dt)
        else:
            v, vd = rqd[k] + ctrl.Lam * (rq[k] - q), rqdd[k] + ctrl.Lam * (rqd[k] - qd)
            r = v - qd
        w = ctrl.model.Y(q, qd, v, vd) @ (ctrl.theta_hat(x) - th_true) + force
        w_norm[k] = float(np.linalg.norm(w))
        rhs_d[k] = rhs[k] - float(r @ force)
        fb[k] = float(r @ (ctrl.kd * r))
        h_max[k] = float(np.linalg.eigvalsh(ctrl.model.H(q, th_true))[-1])
    sl = slice(5, -5)

    def rel(res: np.ndarray, ref: np.ndarray) -> float | None:
        """RMS(res) / RMS(ref) inside the run (None: ref ≡ 0)."""
        den = float(np.sqrt(np.mean(ref[sl] ** 2)))
        return float(np.sqrt(np.mean(res[sl] ** 2))) / den if den > 0.0 else None

    _, res = t2_residual(d["t"], W, rhs)
    _, res_d = t2_residual(d["t"], W, rhs_d)
    kd_min = float(np.min(ctrl.kd))
    bound = bay_bound(W, float(np.max(h_max)), w_norm, kd_min)
    ratio = bay_ratio(W, bound)
    return {"rel_residual": rel(res, rhs), "rel_residual_d": rel(res_d, rhs_d),
            "residual_d_vs_feedback": rel(res_d, fb),
            "V0": float(W[0]), "V_max": float(np.max(W)), "sup_w": float(np.max(w_norm)),
            "lam_max_H": float(np.max(h_max)), "kd_min": kd_min, "bound": bound,
            "bay_ratio": ratio if np.isfinite(ratio) else None}


def _g(x: float | None) -> str:
    """A value of the study's text, to 3 significant digits (None: —)."""
    return "—" if x is None else format(x, ".3g")


#: T10's runs under the disturbance: the integrating laws on rt-disturbance (their own runs)
BAY_DISTURBED = ("slotine_li_int", "slotine_li_int_svd")


@study("T2-identity", CHAPTER)
def t2_study(folder: Path, runner: Runner) -> dict[str, Any]:
    """The identity (4.5.10) along runs of the Slotine-Li family, and the bound V23 on
    V = ½ rᵀHr (S for the integrating laws) that "kept at bay" promises (claims T2, T9, T10).

    Per controller on rt-equivalent (50 % start): ``rel_residual`` (T2: RMS(dW/dt − rhs) /
    RMS(rhs)), ``V0``, ``V_max`` [J], ``sup_w`` (sup |Yp̃|), ``lam_max_H``, ``kd_min``,
    ``bound`` [J] and ``bay_ratio`` = V_max / bound (V23: ≤ 1; None: the run diverged).
    ``rt-disturbance``: the same for the integrating laws' own rt-disturbance runs, with the
    disturbance force d in w = Yp̃ + d ("the disturbance is only its linear function",
    Tar §4.5.2), ``rel_residual_d``, the residual of the identity with d relative to its
    right-hand side, and ``residual_d_vs_feedback``, the same residual relative to RMS(SᵀK_D S)
    (under a constant d the two terms of the right-hand side nearly cancel).
    """
    import controllers  # noqa: F401
    from controllers.diagnostics import T2_CONTROLLERS

    out: dict[str, Any] = {}
    lines = [f"T2: RMS(dW/dt − rhs) / RMS(rhs) along {BASE} (its 0.25 ms, 50 % start); "
             "V23: max V / max(V(0), ½ λ_max(H) (sup|w| / λ_min(K_D))²)"]
    js = _jobs("T2", T2_CONTROLLERS)
    rows = runner(js)
    for j, r in zip(js, rows, strict=True):
        c = j.controller
        if r["diverged"]:
            out[c] = {"rel_residual": None, "bay_ratio": None}
            continue
        out[c] = _along(folder, j, BASE)
        for k in ("rel_residual_d", "residual_d_vs_feedback"):  # d = 0: T2's own residual
            del out[c][k]
        lines.append(f"  {c:18s} relative residual = {_g(out[c]['rel_residual'])}, "
                     f"max V / bound = {_g(out[c]['bay_ratio'])}")
    sc = get_scenario(T3_SCENARIO)
    djs = [Job(sc.run_id(c), {}, chapter=sc.chapter) for c in BAY_DISTURBED]
    out[T3_SCENARIO] = {}
    lines.append(f"  on {T3_SCENARIO} (w = Yp̃ + d):")
    for j, r in zip(djs, runner(djs), strict=True):
        c = j.controller
        if r["diverged"]:
            out[T3_SCENARIO][c] = {"rel_residual_d": None, "bay_ratio": None}
            continue
        res = _along(folder, j, T3_SCENARIO)
        del res["rel_residual"]  # the identity without d does not apply under a disturbance
        out[T3_SCENARIO][c] = res
        lines.append(f"  {c:18s} residual with d = {_g(res['rel_residual_d'])} of the rhs, "
                     f"{_g(res['residual_d_vs_feedback'])} of SᵀK_D S, "
                     f"max V / bound = {_g(res['bay_ratio'])}")
    out["table"] = "\n".join(lines)
    return out


def _norm(xs: list[float | None]) -> float | None:
    """Root-sum-square of a per-coordinate metric; None when a coordinate is not measured
    (e.g. RMS over t ≥ 1 s of a run shorter than 1 s)."""
    v = float(np.linalg.norm(np.array(xs, dtype=float)))
    return v if np.isfinite(v) else None


#: T3's scenario; T4's pair (with, without the unmodelled effects) and experiment scenarios
T3_SCENARIO = "rt-disturbance"
T4_PAIR = ("rt-motor-friction", "rt-equivalent")
T4_EXPERIMENTS = ("xy-exp-rigid-diagonal", "xy-exp-flex-circle")


def t3_t4_table(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """T3 and T4 from the main runs (no extra simulation)."""
    ix = {r["run_id"]: r for r in rows}

    def own(scenario: str, r: dict[str, Any]) -> bool:
        """Whether ``r`` is ``scenario``'s own run (of the row's controller)."""
        return r["run_id"] == str(get_scenario(scenario).run_id(r["controller"]))

    def run(scenario: str, c: str) -> dict[str, Any] | None:
        return ix.get(str(get_scenario(scenario).run_id(c)))

    out: dict[str, Any] = {"T3": {}, "T4": {}}
    lines = [f"T3: RMS error over t ≥ 1 s under the constant disturbance ({T3_SCENARIO})"]
    for r in ix.values():
        if own(T3_SCENARIO, r):
            v = None if r["diverged"] else _norm(r["rms_error_after_1s"])
            out["T3"][r["controller"]] = v
            lines.append(f"  {r['controller']:18s} {v}")
    lines.append(f"T4: RMS error ratio {T4_PAIR[0]} / {T4_PAIR[1]}, and experiments")
    for r in ix.values():
        if own(T4_PAIR[1], r):
            c = r["controller"]
            f = run(T4_PAIR[0], c)
            nf = ne = None
            if f is not None and not f["diverged"] and not r["diverged"]:
                nf, ne = _norm(f["rms_error"]), _norm(r["rms_error"])
            ratio = nf / ne if nf is not None and ne else None
            exp = {sc: (None if x["diverged"] else x["rms_error"][:2])
                   for sc in T4_EXPERIMENTS if (x := run(sc, c)) is not None}
            out["T4"][c] = {"ratio": ratio, "experiments": exp}
            lines.append(f"  {c:18s} ratio {ratio if ratio is None else format(ratio, '.3g')}; "
                         + "; ".join(f"{k}: {v}" for k, v in exp.items()))
    out["table"] = "\n".join(lines)
    return out
