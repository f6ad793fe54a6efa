"""Independent continuous-time closed loops of Kelly and Slotine-Li on the RT robot, and the
error ratios of claim C1 (report 91.044 §3.4.1: "Kelly has larger errors in the first ~0.5 s
and smaller ones afterwards"), see docs/crossover.md.

Plant: the RT robot's closed-form dynamics of :mod:`tests.oracles.rt_robot` (eqs. 3.1–3.2
with errata E1, θ = (15, 5, 25/3)), the same the AID oracle
(:mod:`tests.oracles.aid_closed_loop`) uses. Laws: written again here from the source's equations
quoted in the docstrings of ``controllers/kelly.py`` and ``controllers/slotine_li.py``; nothing
here imports ``controllers`` or ``bench``. With :math:`q_e = q_d - q`,
:math:`Y(q, \\dot q, \\dot q_r, \\ddot q_r)\\theta = H\\ddot q_r + C(q, \\dot q)\\dot q_r`:

Kelly (§2.1, eqs. 2.2–2.5), state :math:`(q, \\dot q, \\hat\\theta, v)`:

.. math::

    a &= \\ddot q_d + K_v\\dot q_e + K_p q_e, \\qquad
    \\tau = Y(q, \\dot q, \\dot q - v, a)\\,\\hat\\theta \\quad (2.2, 2.4)\\\\
    \\dot v &= -\\lambda v - (\\ddot q_e + K_v\\dot q_e + K_p q_e), \\quad v(0) = 0 \\quad (2.3)\\\\
    \\dot{\\hat\\theta} &= -\\Gamma^{-1}\\Phi^T v \\quad (2.5)

The filter (2.3) is integrated as printed, with the exact :math:`\\ddot q = H^{-1}(\\tau -
C\\dot q)` of the applied τ (τ does not contain v̇, so there is no algebraic loop) — not in the
acceleration-free form :math:`w = v + \\dot q_e` of errata E8 that the project samples; in
continuous time the two are the same ODE.

Slotine-Li (§2.2, eqs. 2.6–2.8), state :math:`(q, \\dot q, \\hat\\theta)`:

.. math::

    \\dot q_r = \\dot q_d + \\Lambda q_e, \\quad \\ddot q_r = \\ddot q_d + \\Lambda\\dot q_e, \\quad
    s = \\dot q - \\dot q_r, \\quad \\tau = Y(q, \\dot q, \\dot q_r, \\ddot q_r)\\hat\\theta - K_d s,
    \\quad \\dot{\\hat\\theta} = -\\Gamma^{-1} Y^T s

Gains: those of scenario ``rt-equivalent`` (§3.3, README): Kelly K_v = 20, K_p = 100, λ = 25;
Slotine-Li K_d = diag(150, 200/3), Λ = 10; Γ⁻¹ = 100 I for both; θ̂(0) = 0 (0 % estimates);
the robot starts at rest on the §3.2 path (:func:`tests.oracles.rt_robot.reference`, which on
[0, 3] s is the project's ``rt_pick_place``).

:func:`sampled` runs the same laws in the harness's sampled scheme (to show that the project's
1-ms numbers are that scheme's, and how far it is from continuous time).

Ratios (:func:`window_ratio`, :func:`running_ratio`, :func:`crossover`): RMS error of Kelly over
RMS error of Slotine-Li per coordinate, over [a, b) windows of the 1-ms sample grid the project
records, so the numbers compare one to one with the project's ``rms_error_*`` metrics.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from tests.oracles.rt_robot import KE, KT, LA, RA, REFERENCE_BREAKS, THETA, forward_dynamics, reference
from tests.oracles.rt_robot import regressor as Y_of

Array = NDArray[np.float64]
Reference = Callable[[float], tuple[Array, Array, Array]]

__all__ = ["WINDOWS", "KellyGains", "SlotineLiGains", "crossover", "first_below", "kelly",
           "running_ratio", "sampled", "slotine_li", "window_ratio"]

#: the windows of docs/crossover.md [s]: the source's "first ~0.5 s", the next half second, the rest
WINDOWS: tuple[tuple[float, float], ...] = ((0.0, 0.5), (0.5, 1.0), (1.0, 3.0))


@dataclass(frozen=True)
class KellyGains:
    """Kelly's gains of ``rt-equivalent``: K_v [1/s], K_p [1/s²], λ [1/s], Γ⁻¹ per parameter."""

    kv: float = 20.0
    kp: float = 100.0
    lam: float = 25.0
    gamma_inv: Array = field(default_factory=lambda: np.full(3, 100.0))


@dataclass(frozen=True)
class SlotineLiGains:
    """Slotine-Li's gains of ``rt-equivalent``: K_d per axis [N s/m, N m s], Λ [1/s], Γ⁻¹."""

    kd: Array = field(default_factory=lambda: np.array([150.0, 200.0 / 3.0]))
    lam: float = 10.0
    gamma_inv: Array = field(default_factory=lambda: np.full(3, 100.0))


def _grid(t_end: float, dt: float) -> Array:
    """The project's sample times ``0, dt, …, t_end − dt`` [s]."""
    return np.arange(round(t_end / dt), dtype=np.float64) * dt


def _solve(f: Callable[[float, Array], Array], z0: Array, t_eval: Array, t_end: float,
           rtol: float, atol: float) -> Array:
    """DOP853 on ``t_eval``, restarted where the reference's jerk jumps (1 s, 2 s)."""
    edges = [0.0, *[b for b in REFERENCE_BREAKS if 0.0 < b < t_end], t_end]
    Z = np.empty((len(t_eval), len(z0)))
    z = np.asarray(z0, float)
    for a, b in itertools.pairwise(edges):
        sel = (t_eval >= a) & ((t_eval <= b) if b == edges[-1] else (t_eval < b))
        sol = solve_ivp(f, (a, b), z, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        if not sol.success:  # pragma: no cover - a reference that fails is a broken test
            raise RuntimeError(sol.message)
        Z[sel] = sol.sol(t_eval[sel]).T
        z = sol.y[:, -1]
    return Z


def _pack(t: Array, Z: Array, ref: Reference) -> dict[str, Array]:
    R = np.array([np.concatenate(ref(s)[:2]) for s in t])
    q, qd, p = Z[:, :2], Z[:, 2:4], Z[:, 4:7]
    return {"t": t, "q": q, "qd": qd, "theta": p, "e": R[:, :2] - q, "ed": R[:, 2:] - qd,
            "extra": Z[:, 7:]}


def _applied(u: Array, te: Array, qd: Array, motor: bool) -> tuple[Array, Array]:
    """The generalised force on the plant and the motor states' derivative.

    Without the motor the law's output ``u`` is the force (F, M). With it (§3.4.2) ``u`` is
    the voltage u_r of eq. 3.15 on each joint and the force is the motor torque T_e:

    .. math::

        \\dot T_e = -\\frac{r_a}{l_a} T_e - \\frac{k_e k_t}{l_a}\\,\\omega
        + \\frac{k_t}{l_a} u_r \\quad (3.15)

    with ω the joint velocity q̇ (gear 1), r_a = 25, l_a = k_e = k_t = 1, T_e(0) = 0.
    """
    if not motor:
        return u, np.zeros(0)
    return te, -(RA / LA) * te - (KE * KT / LA) * qd + (KT / LA) * u


def kelly(t_end: float = 3.0, *, g: KellyGains = KellyGains(), theta0: Array | None = None,
          ref: Reference = reference, dt: float = 1e-3, theta: Array = THETA,
          motor: bool = False, rtol: float = 1e-10, atol: float = 1e-12) -> dict[str, Array]:
    """Kelly's continuous closed loop from rest on the path (eqs. 2.2–2.5 as printed).

    ``motor``: the law drives the DC motors of eq. 3.15 (:func:`_applied`; scenario
    ``rt-motor``) instead of the joints.

    Returns ``t, q, qd, theta, e, ed`` and ``extra`` (= v, then T_e with the motor) on the
    grid ``k dt`` [s, m/rad].
    """
    p0 = np.zeros(3) if theta0 is None else np.asarray(theta0, float)

    def f(t: float, z: Array) -> Array:
        q, qd, ph, v, te = z[:2], z[2:4], z[4:7], z[7:9], z[9:]
        qN, qNd, qNdd = ref(t)
        qe, qde = qN - q, qNd - qd
        fb = g.kv * qde + g.kp * qe
        Phi = Y_of(q, qd, qd - v, qNdd + fb)  # Φθ = H a + C(q, q̇)(q̇ − v)   (2.4)
        force, ted = _applied(Phi @ ph, te, qd, motor)  # (2.2)
        qdd = forward_dynamics(q, qd, force, theta)  # exact q̈ of the applied force
        vd = -g.lam * v - ((qNdd - qdd) + fb)  # (2.3)
        phd = -g.gamma_inv * (Phi.T @ v)  # (2.5)
        return np.concatenate([qd, qdd, phd, vd, ted])

    q0, qd0, _ = ref(0.0)
    t = _grid(t_end, dt)
    z0 = np.concatenate([q0, qd0, p0, np.zeros(4 if motor else 2)])
    Z = _solve(f, z0, t, t_end, rtol, atol)
    return _pack(t, Z, ref)


def slotine_li(t_end: float = 3.0, *, g: SlotineLiGains = SlotineLiGains(),
               theta0: Array | None = None, ref: Reference = reference, dt: float = 1e-3,
               theta: Array = THETA, motor: bool = False, rtol: float = 1e-10,
               atol: float = 1e-12) -> dict[str, Array]:
    """Slotine-Li's continuous closed loop from rest on the path (eqs. 2.6–2.8).

    ``motor``: as in :func:`kelly`. Returns ``t, q, qd, theta, e, ed`` on the grid ``k dt``
    (``extra``: T_e with the motor, else empty).
    """
    p0 = np.zeros(3) if theta0 is None else np.asarray(theta0, float)

    def f(t: float, z: Array) -> Array:
        q, qd, ph, te = z[:2], z[2:4], z[4:7], z[7:]
        qN, qNd, qNdd = ref(t)
        qe, qde = qN - q, qNd - qd
        qdr, qddr = qNd + g.lam * qe, qNdd + g.lam * qde
        s = qd - qdr
        Y = Y_of(q, qd, qdr, qddr)
        force, ted = _applied(Y @ ph - g.kd * s, te, qd, motor)  # (2.6, 2.7)
        qdd = forward_dynamics(q, qd, force, theta)
        phd = -g.gamma_inv * (Y.T @ s)  # (2.8)
        return np.concatenate([qd, qdd, phd, ted])

    q0, qd0, _ = ref(0.0)
    t = _grid(t_end, dt)
    Z = _solve(f, np.concatenate([q0, qd0, p0, np.zeros(2 if motor else 0)]), t, t_end,
               rtol, atol)
    return _pack(t, Z, ref)


# --- the sampled loop (the harness's scheme) -------------------------------------------------
def sampled(controller: str, t_end: float = 3.0, dt: float = 1e-3, *,
            kg: KellyGains = KellyGains(), sg: SlotineLiGains = SlotineLiGains(),
            ref: Reference = reference, theta: Array = THETA,
            plant: str = "euler") -> dict[str, Array]:
    """The same laws sampled at ``dt`` as the project runs them: τ_k from the state at sample
    k, held; the controller state by forward Euler. Kelly's filter in the acceleration-free
    form of errata E8 (ẇ = −λv − K_v q̇e − K_p qe, v = w − q̇e, w(0) = q̇e(0)), since a sampled
    law has no exact q̈. ``controller`` ∈ {"kelly", "slotine_li"}.

    The plant over a period: ``plant="euler"`` MuJoCo's semi-implicit Euler with the step
    ``dt`` (q̇_{k+1} = q̇_k + dt q̈_k, q_{k+1} = q_k + dt q̇_{k+1}), the scene file's scheme;
    ``plant="exact"`` the plant's ODE under the held τ_k by ``solve_ivp`` (DOP853, rtol 1e-11):
    the sampled-data loop with converged physics (docs/convergence.md).

    Returns ``t, q, theta, e`` at the samples ``k dt`` (θ̂ the one used at sample k).
    """
    if controller not in ("kelly", "slotine_li"):
        raise ValueError(f"controller={controller!r}")
    if plant not in ("euler", "exact"):
        raise ValueError(f"plant={plant!r}")
    N = round(t_end / dt)
    q0, qd0, _ = ref(0.0)
    q, qd, ph, w = q0.copy(), qd0.copy(), np.zeros(3), np.zeros(2)
    out = {"q": np.empty((N, 2)), "theta": np.empty((N, 3)), "e": np.empty((N, 2))}
    for k in range(N):
        qN, qNd, qNdd = ref(k * dt)
        qe, qde = qN - q, qNd - qd
        if controller == "kelly":
            fb = kg.kv * qde + kg.kp * qe
            v = w - qde
            Phi = Y_of(q, qd, qd - v, qNdd + fb)
            tau, phd, wd = Phi @ ph, -kg.gamma_inv * (Phi.T @ v), -kg.lam * v - fb
        else:
            qdr, qddr = qNd + sg.lam * qe, qNdd + sg.lam * qde
            s = qd - qdr
            Y = Y_of(q, qd, qdr, qddr)
            tau, phd, wd = Y @ ph - sg.kd * s, -sg.gamma_inv * (Y.T @ s), np.zeros(2)
        out["q"][k], out["theta"][k], out["e"][k] = q, ph, qe
        if plant == "euler":
            qdd = forward_dynamics(q, qd, tau, theta)
            qd = qd + dt * qdd
            q = q + dt * qd
        else:
            q, qd = _held(q, qd, tau, dt, theta)
        ph, w = ph + dt * phd, w + dt * wd
    return {"t": np.arange(N, dtype=np.float64) * dt, **out}


def _held(q: Array, qd: Array, tau: Array, dt: float, theta: Array) -> tuple[Array, Array]:
    """The plant's state after ``dt`` under the constant input ``tau`` (DOP853)."""
    def f(_t: float, z: Array) -> Array:
        return np.concatenate([z[2:], forward_dynamics(z[:2], z[2:], tau, theta)])

    sol = solve_ivp(f, (0.0, dt), np.concatenate([q, qd]), method="DOP853", rtol=1e-11,
                    atol=1e-13)
    if not sol.success:  # pragma: no cover - a reference that fails is a broken test
        raise RuntimeError(sol.message)
    z = sol.y[:, -1]
    return z[:2].copy(), z[2:].copy()


# --- the ratios ------------------------------------------------------------------------------
def window_ratio(t: Array, e_a: Array, e_b: Array, lo: float, hi: float) -> Array:
    """RMS(e_a)/RMS(e_b) per column over the samples with ``lo ≤ t < hi`` (``hi`` at or past
    the last sample takes all of the rest)."""
    m = (t >= lo - 1e-12) & (t < hi - 1e-12) if hi <= t[-1] else t >= lo - 1e-12
    return np.sqrt(np.mean(e_a[m] ** 2, 0) / np.mean(e_b[m] ** 2, 0))


def running_ratio(t: Array, e_a: Array, e_b: Array, width: float = 0.25
                  ) -> tuple[Array, Array]:
    """RMS ratio over a centred running window of ``width`` seconds.

    Returns ``(centres, ratio)``: centres from ``width/2`` to ``t_end − width/2`` on the
    sample grid, ``ratio`` (len(centres) × columns).
    """
    dt = float(t[1] - t[0])
    n = round(width / dt)
    ca = np.concatenate([np.zeros((1, e_a.shape[1])), np.cumsum(e_a**2, 0)])
    cb = np.concatenate([np.zeros((1, e_b.shape[1])), np.cumsum(e_b**2, 0)])
    ratio = np.sqrt((ca[n:] - ca[:-n]) / (cb[n:] - cb[:-n]))  # window [k, k + n)
    centres = t[: len(ratio)] + n * dt / 2.0
    return centres, ratio


def crossover(centres: Array, ratio: Array, after: float = 0.0) -> float | None:
    """The first centre ≥ ``after`` from which ``ratio`` stays below 1 to the end [s]; None if
    the last value is not below 1 (it never settles below)."""
    m = centres >= after - 1e-12
    c, r = centres[m], ratio[m]
    above = np.nonzero(r >= 1.0)[0]
    if len(above) == 0:
        return float(c[0])
    if above[-1] == len(r) - 1:
        return None
    return float(c[above[-1] + 1])


def first_below(centres: Array, ratio: Array, after: float = 0.0) -> float | None:
    """The first centre ≥ ``after`` where ``ratio`` is below 1 [s] (None: never)."""
    m = centres >= after - 1e-12
    idx = np.nonzero(ratio[m] < 1.0)[0]
    return float(centres[m][idx[0]]) if len(idx) else None


def main() -> None:  # pragma: no cover - documentation helper
    """Print the oracle's window ratios and crossings (``python -m tests.oracles.rt_crossover``)."""
    k, s = kelly(), slotine_li()
    t = k["t"]
    for lo, hi in WINDOWS:
        close = "]" if hi >= 3.0 else ")"
        print(f"[{lo}, {hi}{close} s: Kelly/Slotine-Li (r, φ) =",
              window_ratio(t, k["e"], s["e"], lo, hi))
    c, r = running_ratio(t, k["e"], s["e"])
    for j, name in enumerate(("r", "φ")):
        print(name, "first below 1 after 0.5 s:", first_below(c, r[:, j], 0.5),
              "stays below 1 from:", crossover(c, r[:, j], 0.5))


if __name__ == "__main__":  # pragma: no cover
    main()
