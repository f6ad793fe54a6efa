"""Independent closed loop of the RT robot under adaptive inverse dynamics (AID, ``aid``).

A reference for :mod:`controllers.aid` that shares no code with it: the RT robot's closed-form
dynamics of :mod:`tests.oracles.rt_robot` (report 91.044 eqs. 3.1–3.2 with errata E1,
θ = (15, 5, 25/3)), and the adaptive inverse dynamics law of Craig, Hsu & Sastry (1987)
written here from the equations of ``controllers/aid.py``'s docstring (Tar §4.4), with the
Lyapunov matrix in closed form (not :func:`controllers.lyapunov.solve_P`).

The law (``controllers/aid.py`` docstring; Craig, Hsu, Sastry, "Adaptive control of mechanical
manipulators", Int. J. Robotics Research 6(2), 1987, eqs. 10–22 in their notation
:math:`\\tilde\\phi = \\phi - \\hat\\phi`). With :math:`e = q_N - q`, :math:`x = [e; \\dot e]`,
:math:`\\tilde p = \\hat p - p`, :math:`\\Phi(q, \\dot q, \\ddot q)\\,p = H(q)\\ddot q + h(q, \\dot q)`:

.. math::

    \\tau &= \\hat H(q)(\\ddot q_N + K_D\\dot e + K_P e) + \\hat h(q, \\dot q)
        \\qquad\\text{(A1, computed-torque with the estimates)}\\\\
    \\ddot e + K_D\\dot e + K_P e &= -\\hat H^{-1}\\Phi(q, \\dot q, \\ddot q)\\,\\tilde p
        \\qquad\\text{(A2, plant } H\\ddot q + h = \\tau)\\\\
    \\dot x &= A x - B\\hat H^{-1}\\Phi\\tilde p, \\quad
        A = \\begin{bmatrix}0 & I\\\\ -K_P & -K_D\\end{bmatrix},\\;
        B = \\begin{bmatrix}0\\\\ I\\end{bmatrix},\\quad A^T P + P A = -Q
        \\qquad\\text{(A3)}\\\\
    V &= x^T P x + \\tilde p^T \\Gamma \\tilde p \\qquad\\text{(A4)}\\\\
    \\dot{\\hat p} &= \\Gamma^{-1}\\Phi^T \\hat H^{-1} B^T P x
        \\;\\Rightarrow\\; \\dot V = -x^T Q x \\le 0 \\qquad\\text{(A5)}

(A5) holds for the *exact* :math:`\\ddot q` of the applied τ and in continuous time. In AID,
τ (A1) does not contain :math:`\\ddot q` — only the tuning rule's :math:`\\Phi` does — so there
is no algebraic loop: τ follows from the state, :math:`\\ddot q = H^{-1}(\\tau - C\\dot q)` from τ,
and :math:`\\Phi(q, \\dot q, \\ddot q)` from that :math:`\\ddot q`.

Lyapunov matrix (per axis, diagonal gains, :math:`Q = q_Q I`): with
:math:`P_i = [[a, b], [b, c]]` on :math:`(e_i, \\dot e_i)`, (A3) gives
:math:`b = q_Q/(2k_P)`, :math:`c = (q_Q + 2b)/(2k_D)`, :math:`a = k_P c + k_D b`.

Trajectories: :func:`pick_place_continued` is the project's ``rt_pick_place`` (report §3.2 on
[0, 3] s, the third segment continued beyond 3 s, so r_d ramps to 6.25 m at 10 s), written
again here from §3.2; :func:`pick_place_periodic` (= :func:`tests.oracles.rt_robot.reference`)
repeats the down/up strokes beyond 3 s (r_d stays in [0.25, 1] m).

Two loops:

* :func:`continuous` — plant and law in continuous time, ``solve_ivp`` (DOP853) on
  :math:`z = (q, \\dot q, \\hat p)`, exact :math:`\\ddot q`; also returns V(t) and
  :math:`\\int_0^t x^T Q x\\,ds` (as an extra ODE state), so that (A5) can be checked as
  :math:`V(t) - V(0) = -\\int_0^t x^T Q x`.
* :func:`sampled` — the harness's scheme at period ``dt``: τ_k held over [t_k, t_{k+1}),
  :math:`\\hat p_{k+1} = \\hat p_k + dt\\,\\dot{\\hat p}_k` (forward Euler), the plant integrated
  by MuJoCo's semi-implicit Euler (``plant="euler"``: :math:`\\dot q_{k+1} = \\dot q_k + dt\\,\\ddot q_k`,
  :math:`q_{k+1} = q_k + dt\\,\\dot q_{k+1}`) or exactly under the held τ (``plant="exact"``,
  four RK4 substeps per period); the q̈ of the rule is the exact one of the state of sample k
  under the input held over the period that just ended, τ_{k−1} (``acc="sample"``, the
  default: what the harness reads, MuJoCo's ``qacc`` after ``mj_forward`` at the sample, the left
  limit for which H(q_k) q̈ + h = τ_{k−1} holds), that of sample k under the new τ_k
  (``acc="current"``), or that of sample k − 1 under τ_{k−1} (``acc="previous"``: the
  ``qacc`` of the last physics step, which the harness read before it called ``mj_forward`` at
  the sample). At k = 0 the held input is ctrl = 0 and the robot is at rest, so the first two
  give q̈ = 0 (no gravity in the RT robot's plane).

Nothing here imports ``controllers`` or ``bench``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from tests.oracles.rt_robot import THETA, forward_dynamics
from tests.oracles.rt_robot import H as H_of
from tests.oracles.rt_robot import reference as pick_place_periodic
from tests.oracles.rt_robot import regressor as Y_of

Array = NDArray[np.float64]
Reference = Callable[[float], tuple[Array, Array, Array]]

__all__ = ["THETA", "VARIANTS", "Gains", "continuous", "gramian", "law", "lyapunov_P",
           "pick_place_continued", "pick_place_periodic", "rms", "sampled", "variant_row"]


# --- trajectories ---------------------------------------------------------------------------
def pick_place_continued(t: float) -> tuple[Array, Array, Array]:
    """Report §3.2 as the project runs it: out (0–1 s), back (1–2 s), out (2–3 s) and the third
    segment continued beyond 3 s (r_d = ¾(t − 2) − 3/(8π) sin 2πt + ¼, a ramp of ¾ m/s on
    average); φ_d = π/2 t − ¼ sin 2πt. Returns ``(q_d, q̇_d, q̈_d)``, q = (r, φ)."""
    w = 2.0 * np.pi
    s, c = np.sin(w * t), np.cos(w * t)
    sg, t0 = (-1.0, 2.0) if 1.0 <= t < 2.0 else (1.0, 0.0 if t < 1.0 else 2.0)
    r = sg * (0.75 * (t - t0) - 3.0 / (8.0 * np.pi) * s) + 0.25
    rd = sg * 0.75 * (1.0 - c)
    rdd = sg * 1.5 * np.pi * s
    phi, phid, phidd = np.pi / 2 * t - 0.25 * s, np.pi / 2 * (1.0 - c), np.pi**2 * s
    return np.array([r, phi]), np.array([rd, phid]), np.array([rdd, phidd])


def _breaks(ref: Reference, t_end: float) -> list[float]:
    """Times where the reference's jerk jumps (restart the integrator there)."""
    if ref is pick_place_continued:
        cand = [1.0, 2.0]
    else:  # periodic: every stroke reversal
        cand = [float(k) for k in range(1, int(np.ceil(t_end)) + 1)]
    return [b for b in cand if 0.0 < b < t_end]


# --- the law --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Gains:
    """AID gains (the project's defaults for ``rt-equivalent``, README §3.3): K_P = 100,
    K_D = 20 per axis, Γ⁻¹ = 100 per parameter, Q = q_Q I with q_Q = 1."""

    kp: Array = field(default_factory=lambda: np.full(2, 100.0))
    kd: Array = field(default_factory=lambda: np.full(2, 20.0))
    gamma_inv: Array = field(default_factory=lambda: np.full(3, 100.0))
    q_weight: float = 1.0


def lyapunov_P(kp: Array, kd: Array, q_weight: float) -> Array:
    """P of (A3) in closed form, ordered like x = [e_1 … e_n, ė_1 … ė_n]."""
    b = q_weight / (2.0 * np.asarray(kp, float))
    c = (q_weight + 2.0 * b) / (2.0 * np.asarray(kd, float))
    a = kp * c + kd * b
    return np.block([[np.diag(a), np.diag(b)], [np.diag(b), np.diag(c)]])


def law(t: float, q: Array, qd: Array, qdd: Array | None, p_hat: Array, ref: Reference,
        g: Gains, P: Array) -> tuple[Array, Array | None]:
    """(A1) and (A5): ``(τ, ṗ̂)``; ṗ̂ is None without ``qdd``.

    τ = Ĥ u + Ĉ q̇ with u = q̈_N + K_D ė + K_P e (h = C q̇: no gravity, no friction); the
    rule ṗ̂ = Γ⁻¹ Φᵀ Ĥ⁻¹ Bᵀ P x with Φ = Y(q, q̇, q̇, q̈) and Bᵀ P x the lower half of P x.
    """
    qN, qNd, qNdd = ref(t)
    e, ed = qN - q, qNd - qd
    u = qNdd + g.kd * ed + g.kp * e
    tau = Y_of(q, qd, qd, u) @ p_hat  # Ĥ(q) u + Ĉ(q, q̇) q̇  (Y linear in θ)
    if qdd is None:
        return tau, None
    n = len(q)
    BtPx = (P @ np.concatenate([e, ed]))[n:]
    Phi = Y_of(q, qd, qd, qdd)  # Φ(q, q̇, q̈): Φ p = H q̈ + C q̇
    w = np.linalg.solve(H_of(q, p_hat), BtPx)  # Ĥ⁻¹ Bᵀ P x
    return tau, g.gamma_inv * (Phi.T @ w)


def _V(e: Array, ed: Array, p_hat: Array, P: Array, g: Gains, theta: Array) -> Array:
    """(A4) along a solution (rows = samples)."""
    x = np.hstack([e, ed])
    pt = p_hat - theta
    return np.einsum("ki,ij,kj->k", x, P, x) + np.sum(pt**2 / g.gamma_inv, 1)


# --- continuous time ------------------------------------------------------------------------
def continuous(t_end: float, theta0: Array, *, g: Gains = Gains(), ref: Reference =
               pick_place_continued, t_eval: Array | None = None, theta: Array = THETA,
               rtol: float = 1e-10, atol: float = 1e-12) -> dict[str, Array]:
    """The continuous-time AID loop from rest on the trajectory, exact q̈.

    Returns ``t, q, qd, p_hat, e, ed, V, intQ`` (∫ xᵀQx) on ``t_eval`` (default: 1-ms grid
    ``0, dt, …, t_end − dt``, the samples the project records).
    """
    P = lyapunov_P(g.kp, g.kd, g.q_weight)
    n = 2
    if t_eval is None:
        t_eval = np.arange(round(t_end / 1e-3)) * 1e-3
    t_eval = np.asarray(t_eval, float)

    def f(t: float, z: Array) -> Array:
        q, qd, ph = z[:n], z[n:2 * n], z[2 * n:-1]
        tau, _ = law(t, q, qd, None, ph, ref, g, P)
        qdd = forward_dynamics(q, qd, tau, theta)  # exact q̈ of the applied τ
        _, phd = law(t, q, qd, qdd, ph, ref, g, P)
        qN, qNd, _ = ref(t)
        x = np.concatenate([qN - q, qNd - qd])
        return np.concatenate([qd, qdd, phd, [g.q_weight * x @ x]])

    q0, qd0, _ = ref(0.0)
    z = np.concatenate([q0, qd0, np.asarray(theta0, float), [0.0]])
    edges = [0.0, *_breaks(ref, t_end), t_end]
    Z = np.empty((len(t_eval), len(z)))
    for a, b in itertools.pairwise(edges):
        sel = (t_eval >= a) & ((t_eval <= b) if b == edges[-1] else (t_eval < b))
        sol = solve_ivp(f, (a, b), z, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        assert sol.success, sol.message
        Z[sel] = sol.sol(t_eval[sel]).T
        z = sol.y[:, -1]
    R = np.array([np.concatenate(ref(t)[:2]) for t in t_eval])
    e, ed = R[:, :n] - Z[:, :n], R[:, n:] - Z[:, n:2 * n]
    ph = Z[:, 2 * n:-1]
    return {"t": t_eval, "q": Z[:, :n], "qd": Z[:, n:2 * n], "p_hat": ph, "e": e, "ed": ed,
            "V": _V(e, ed, ph, P, g, theta), "intQ": Z[:, -1]}


# --- sampled (the harness's scheme) ---------------------------------------------------------
def sampled(t_end: float, theta0: Array, *, dt: float = 1e-3, g: Gains = Gains(),
            ref: Reference = pick_place_continued, acc: str = "sample",
            plant: str = "euler", theta: Array = THETA) -> dict[str, Array]:
    """The sampled AID loop (see the module docstring): ``acc`` ∈ {"sample", "current",
    "previous"},
    ``plant`` ∈ {"euler", "exact"}. Returns ``t, q, qd, p_hat, e, ed, V, tau`` at the samples
    ``k dt``, k = 0 … N − 1 (``p_hat[k]`` the estimate used at sample k, as the project records
    θ̂)."""
    if acc not in ("sample", "current", "previous") or plant not in ("euler", "exact"):
        raise ValueError(f"acc={acc!r}, plant={plant!r}")
    P = lyapunov_P(g.kp, g.kd, g.q_weight)
    N = round(t_end / dt)
    q0, qd0, _ = ref(0.0)
    q, qd, ph = q0.copy(), qd0.copy(), np.asarray(theta0, float).copy()
    last = np.zeros(2)  # MuJoCo's qacc after mj_forward at rest with ctrl = 0
    held = np.zeros(2)  # the input held over the period before sample k (ctrl = 0 at k = 0)
    out = {k: np.empty((N, m)) for k, m in (("q", 2), ("qd", 2), ("p_hat", 3), ("tau", 2))}
    for k in range(N):
        t = k * dt
        tau, _ = law(t, q, qd, None, ph, ref, g, P)
        qdd = forward_dynamics(q, qd, tau, theta)
        seen = {"current": qdd, "previous": last}.get(acc)
        if seen is None:  # "sample": the state of sample k under τ_{k−1}
            seen = forward_dynamics(q, qd, held, theta)
        _, phd = law(t, q, qd, seen, ph, ref, g, P)
        for key, val in (("q", q), ("qd", qd), ("p_hat", ph), ("tau", tau)):
            out[key][k] = val
        if plant == "euler":
            qd = qd + dt * qdd
            q = q + dt * qd
        else:  # τ held over the period: 4 RK4 substeps (exact to rounding at 1 ms)
            y, h = np.concatenate([q, qd]), dt / 4.0
            for _ in range(4):
                k1 = _fp(y, tau, theta)
                k2 = _fp(y + h / 2 * k1, tau, theta)
                k3 = _fp(y + h / 2 * k2, tau, theta)
                k4 = _fp(y + h * k3, tau, theta)
                y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            q, qd = y[:2], y[2:]
        last, held = qdd, tau
        ph = ph + dt * phd
    tt = np.arange(N) * dt
    R = np.array([np.concatenate(ref(s)[:2]) for s in tt])
    e, ed = R[:, :2] - out["q"], R[:, 2:] - out["qd"]
    return {"t": tt, **out, "e": e, "ed": ed, "V": _V(e, ed, out["p_hat"], P, g, theta)}


def _fp(y: Array, tau: Array, theta: Array) -> Array:
    return np.concatenate([y[2:], forward_dynamics(y[:2], y[2:], tau, theta)])


def rms(a: Array, t: Array | None = None, t_end: float | None = None) -> Array:
    """Per-column RMS (over rows with ``t < t_end`` if given), as the project's ``rms_error``."""
    if t is not None and t_end is not None:
        a = a[t < t_end - 1e-12]
    return np.sqrt(np.mean(a**2, 0))


# --- excitation ---------------------------------------------------------------------------------
def gramian(ref: Reference, t0: float, t1: float, dt: float = 1e-3,
            theta: Array = THETA) -> Array:
    """Excitation of the rule along the desired motion: :math:`W = \\int_{t_0}^{t_1}
    M^T M\\,dt` with :math:`M = H^{-1}\\Phi(q_d, \\dot q_d, \\ddot q_d)` (the matrix that maps
    :math:`\\tilde p` into the error equation (A2), at exact estimates and exact tracking).
    A small eigenvalue marks a parameter direction the trajectory hardly excites."""
    W = np.zeros((3, 3))
    for t in np.arange(t0, t1, dt):
        q, qd, qdd = ref(t)
        M = np.linalg.solve(H_of(q, theta), Y_of(q, qd, qd, qdd))
        W += dt * M.T @ M
    return W


# --- the table of docs/aid_investigation.md ---------------------------------------------------
#: (label, loop, keyword arguments): one thing varied at a time from the continuous loop
VARIANTS: tuple[tuple[str, str, dict], ...] = (
    ("continuous, exact q̈", "continuous", {}),
    ("sampled 1 ms, MuJoCo Euler plant, q̈ at the sample under τ_{k−1} (the harness)",
     "sampled", {"acc": "sample", "plant": "euler"}),
    ("sampled 1 ms, MuJoCo Euler plant, q̈ one step old (the harness before mj_forward)",
     "sampled", {"acc": "previous", "plant": "euler"}),
    ("sampled 1 ms, MuJoCo Euler plant, q̈ under the new τ_k", "sampled",
     {"acc": "current", "plant": "euler"}),
    ("sampled 1 ms, exact plant, q̈ under the new τ_k", "sampled",
     {"acc": "current", "plant": "exact"}),
    ("sampled 1 ms, exact plant, q̈ one step old", "sampled",
     {"acc": "previous", "plant": "exact"}),
    ("continuous, Q = 0.1 I", "continuous", {"g": Gains(q_weight=0.1)}),
    ("continuous, Q = 10 I", "continuous", {"g": Gains(q_weight=10.0)}),
    ("continuous, Q = 100 I", "continuous", {"g": Gains(q_weight=100.0)}),
    ("continuous, Γ⁻¹ = 50", "continuous", {"g": Gains(gamma_inv=np.full(3, 50.0))}),
    ("continuous, Γ⁻¹ = 200", "continuous", {"g": Gains(gamma_inv=np.full(3, 200.0))}),
    ("continuous, Γ⁻¹ = 1000", "continuous", {"g": Gains(gamma_inv=np.full(3, 1000.0))}),
    ("continuous, periodic §3.2 strokes", "continuous", {"ref": pick_place_periodic}),
    ("continuous, periodic strokes, Q = 100 I", "continuous",
     {"ref": pick_place_periodic, "g": Gains(q_weight=100.0)}),
)


def variant_row(label: str, loop: str, kw: dict, t_end: float = 10.0,
                fraction: float = 0.5) -> dict:
    """θ̂ and the RMS error (over [0, 3 s) and [0, t_end)) of one variant; θ̂(T) is the
    estimate of the last sample before T, as the project's ``theta_hat_final``."""
    fn = continuous if loop == "continuous" else sampled
    out = fn(t_end, fraction * THETA, **kw)
    t, p, e = out["t"], out["p_hat"], out["e"]
    i3 = int(np.searchsorted(t, 3.0 - 1e-9)) - 1
    return {"label": label, "theta3": p[i3], "theta_end": p[-1], "rms3": rms(e, t, 3.0),
            "rms_end": rms(e), "V": (out["V"][0], out["V"][i3], out["V"][-1]),
            "max_dV": float(np.max(np.diff(out["V"])))}


def _row(a: tuple[str, str, dict]) -> dict:
    return variant_row(*a)


def main() -> None:  # pragma: no cover - documentation helper
    """Print the variant table (``python -m tests.oracles.aid_closed_loop``, about a minute on
    two cores)."""
    from concurrent.futures import ProcessPoolExecutor

    print("| variant | θ̂2(3 s) | θ̂2(10 s) | RMS e_r 3 s [mm] | RMS e_r 10 s [mm] | "
          "RMS e_φ 3 s [mrad] | RMS e_φ 10 s [mrad] | θ̂(10 s) | V(0), V(3), V(10) | max ΔV |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(2) as ex:
        for r in ex.map(_row, VARIANTS):
            th = ", ".join(f"{v:.2f}" for v in r["theta_end"])
            v = ", ".join(f"{x:.3f}" for x in r["V"])
            print(f"| {r['label']} | {r['theta3'][1]:.3f} | {r['theta_end'][1]:.3f} | "
                  f"{1e3 * r['rms3'][0]:.1f} | {1e3 * r['rms_end'][0]:.1f} | "
                  f"{1e3 * r['rms3'][1]:.1f} | {1e3 * r['rms_end'][1]:.1f} | ({th}) | {v} | "
                  f"{r['max_dV']:.1e} |", flush=True)


if __name__ == "__main__":  # pragma: no cover
    main()
