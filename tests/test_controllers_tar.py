"""Tests of Tar's controllers (seed 000, §4.4–4.5) on the analytic RT-robot (oracles/rt_robot.py).

Gains of the RT robot (report §3.3): K_v = 20 I, K_p = 100 I, K_d = diag(150, 200/3),
Λ = 10 I, Γ⁻¹ = 100 I. Closed loops: RK4 with dt = 1 ms (continuous controller, exact q̈)
unless marked sampled (τ held, estimates by forward Euler).
"""

from __future__ import annotations

import numpy as np
import pytest

import controllers
from benchcore.errors import ControllerError
from controllers.diagnostics import t2_residual, t2_sides
from controllers.lyapunov import error_system, solve_P
from controllers.svd import pinv_step
from tests.oracles import rt_robot as A
from tests.oracles.gains import AllGains as Gains

NEW = ("aid", "aid_svd", "slotine_li_svd", "slotine_li_int", "slotine_li_int_svd")
SVD = ("aid_svd", "slotine_li_svd", "slotine_li_int_svd")
TH0 = A.THETA * np.array([0.6, 0.8, 1.3])  # wrong estimates with Ĥ > 0 for every r
DT = 1e-3


def gains(**kw) -> Gains:
    g = Gains(kv=np.full(2, 20.0), kp=np.full(2, 100.0), lam=10.0, kd=np.array([150, 200 / 3]),
              Lam=np.full(2, 10.0), gamma_inv=np.full(3, 100.0), H0=np.eye(2))
    for k, v in kw.items():
        setattr(g, k, v)
    return g


def make(name: str, theta0=A.THETA, adapt: bool = True, **kw):
    cls = controllers.get(name)
    return cls(A.RT, gains(**kw).of(cls), np.array(theta0, dtype=float), adapt=adapt)


def ref_of(out, ref=A.reference):
    return np.array([ref(t)[0] for t in out["t"]])


def rich(t: float):
    """Two-sine-per-axis trajectory (persistent excitation), r ∈ [0.2, 1.0] m."""
    w = 2 * np.pi * np.array([[0.7, 1.9], [0.5, 1.3]])
    amp = np.array([[0.3, 0.1], [1.0, 0.5]])
    s, c = np.sin(w * t), np.cos(w * t)
    return np.array([0.6, 0.0]) + (amp * s).sum(1), (amp * w * c).sum(1), -(amp * w * w * s).sum(1)


def test_registered_with_acceleration_flags() -> None:
    for name in NEW:
        assert name in controllers.CONTROLLERS
    needs = {n for n in NEW if controllers.get(n).needs_acceleration}
    assert needs == {"aid", "aid_svd", "slotine_li_svd", "slotine_li_int_svd"}


@pytest.mark.parametrize("name", ("slotine_li", *NEW))
def test_exact_parameters_track_section_3_2(name: str) -> None:
    q0, qd0 = A.reference(0.0)[:2]
    # started on the trajectory: error stays at the integration level (measured ≤ 4e-11)
    out = A.rk4_closed_loop(make(name, adapt=False), A.reference, 3.0, DT, q0, qd0)
    assert np.max(np.abs(ref_of(out) - out["q"])) < 1e-9
    np.testing.assert_array_equal(out["x"][:, :3], np.tile(A.THETA, (len(out["t"]), 1)))
    # started 5 cm / 0.05 rad off: the error decays (measured ≤ 1.2e-7 for t ≥ 2 s)
    out = A.rk4_closed_loop(make(name, adapt=False), A.reference, 3.0, DT, q0 + 0.05, qd0)
    e = ref_of(out) - out["q"]
    assert np.max(np.abs(e[out["t"] >= 2.0])) < 1e-6
    if name.startswith("aid"):  # exact error dynamics ë + 20ė + 100e = 0, double pole −10
        t = out["t"][:, None]
        exact = np.broadcast_to(-0.05 * (1 + 10 * t) * np.exp(-10 * t), e.shape)
        np.testing.assert_allclose(e, exact, atol=1e-9)


@pytest.mark.parametrize("name", ("aid", *SVD))
def test_missing_acceleration_is_an_error(name: str) -> None:
    q, qd, qdd = A.reference(0.3)
    x = make(name).initial_state(q, qd, q, qd)
    with pytest.raises(ControllerError, match="acceleration"):
        make(name).law(0.3, q, qd, None, q, qd, qdd, x)
    tau, xdot = make(name, adapt=False).law(0.3, q, qd, None, q, qd, qdd, x)
    assert np.all(xdot[:3] == 0) and np.all(np.isfinite(tau))


def test_lyapunov_solution() -> None:
    Ae, _ = error_system(np.full(2, 100.0), np.full(2, 20.0))
    Q = 3.0 * np.eye(4)
    P = solve_P(Ae, Q)
    assert np.max(np.abs(Ae.T @ P + P @ Ae + Q)) < 1e-12
    assert np.allclose(P, P.T) and np.min(np.linalg.eigvalsh(P)) > 0
    # scalar closed form: p12 = q/(2kp), p22 = (q + 2p12)/(2kd), p11 = kd p12 + kp p22
    p12 = 3 / 200
    p22 = (3 + 2 * p12) / 40
    np.testing.assert_allclose(P[[0, 0, 2], [0, 2, 2]], [20 * p12 + 100 * p22, p12, p22])
    with pytest.raises(ControllerError, match="Hurwitz"):
        solve_P(error_system(np.full(2, -1.0), np.full(2, 20.0))[0], Q)


def test_truncation_threshold() -> None:
    rng = np.random.default_rng(3)
    U, _ = np.linalg.qr(rng.normal(size=(2, 2)))
    V, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    M = U @ np.diag([2.0, 2e-4]) @ V[:, :2].T  # σ = 2, 2e-4: ratio 1e-4
    b = rng.normal(size=2)
    full = pinv_step(M, b, threshold=1e-5)
    np.testing.assert_allclose(full, np.linalg.pinv(M) @ b, rtol=1e-10)
    cut = pinv_step(M, b, threshold=1e-3)  # σ2 < 1e-3 σ_max: not inverted
    np.testing.assert_allclose(cut, V[:, 0] * (U[:, 0] @ b) / 2.0, rtol=1e-12)
    assert abs(V[:, 1] @ cut) < 1e-14 and abs(V[:, 1] @ full) > 1e2
    assert np.all(pinv_step(M, b, 0.0, atol=3.0) == 0)  # absolute floor above σ_max
    assert np.all(pinv_step(np.zeros((2, 3)), b, 1e-3) == 0)


def one_step(name: str, gamma: float, dt: float, **kw):
    """State off the trajectory at t = 0.3 s; return (Ξ, p̂0, p̂1) after one Euler step."""
    t = 0.3
    rq, rqd, rqdd = A.reference(t)
    q, qd = rq + np.array([0.02, -0.03]), rqd + np.array([-0.1, 0.2])
    c = make(name, TH0, svd_gamma=gamma, **kw)
    x = np.concatenate([TH0, np.array([1e-3, -2e-3])[: c.n_extra()]])
    tau, _ = c.law(t, q, qd, np.zeros(2), rq, rqd, rqdd, x)
    qdd = A.forward_dynamics(q, qd, tau)  # exact acceleration under this τ
    _, xdot = c.law(t, q, qd, qdd, rq, rqd, rqdd, x)
    return A.RT.Y(q, qd, qd, qdd), TH0, TH0 + dt * xdot[:3]


@pytest.mark.parametrize("name", SVD)
def test_svd_step_removes_row_space_error(name: str) -> None:
    Xi, p0, p1 = one_step(name, gamma=50.0, dt=1 / 50.0)  # γ dt = 1
    Xp = Xi @ A.THETA
    assert np.linalg.norm(Xi @ p0 - Xp) > 0.1 * np.linalg.norm(Xp)  # a real error before
    assert np.linalg.norm(Xi @ p1 - Xp) < 1e-12 * np.linalg.norm(Xp)  # Ξ p̂ = Ξ p after
    null = np.linalg.svd(Xi)[2][-1]  # the step lies in Ξ's row space
    assert abs(null @ (p1 - p0)) < 1e-12 * np.linalg.norm(p1 - p0)
    assert np.linalg.norm(p1 - A.THETA) < np.linalg.norm(p0 - A.THETA)


def test_svd_threshold_reaches_the_step() -> None:
    Xi, p0, p1 = one_step("slotine_li_svd", 50.0, 1 / 50.0)
    _, s, Vt = np.linalg.svd(Xi)
    Xi, p0, p1 = one_step("slotine_li_svd", 50.0, 1 / 50.0, svd_threshold=(1 + s[1] / s[0]) / 2)
    step = p1 - p0  # σ2 truncated: the step is along v1 only
    assert abs(Vt[1] @ step) < 1e-12 * np.linalg.norm(step) and np.linalg.norm(step) > 1e-3


@pytest.mark.parametrize("name", SVD)
def test_svd_estimation_error_never_grows(name: str) -> None:
    q0, qd0 = A.reference(0.0)[:2]
    c = make(name, TH0)  # γ = 50 1/s, γ dt = 0.05, sampled like the harness
    out = A.rk4_closed_loop(c, A.reference, 3.0, DT, q0, qd0, sampled=True)
    err = np.linalg.norm(out["x"][:, :3] - A.THETA, axis=1)
    assert np.max(np.diff(err)) <= 1e-12 * err[0]
    assert err[-1] < 0.03 * err[0]  # measured 0.0126 (null-space part decays slowly)


@pytest.mark.parametrize("name", SVD)
def test_absolute_floor_tames_the_held_input_mismatch(name: str) -> None:
    # The harness's q̈ (MuJoCo's qacc after mj_forward at the sample) is that of the input held
    # over the period that just ended: H q̈ + h = τ_{k−1}, while the rule's b is formed with the
    # law's quantities at sample k, so b = Ξ(p − p̂) + O(τ_k − τ_{k−1}), one control period's
    # change. At the rests of §3.2 (t = 1, 2, 3 s) σ_max(Ξ) ~ 1e-3, so a relative threshold
    # alone inverts that mismatch; the floor svd_atol = 3 does not.
    q0, qd0 = A.reference(0.0)[:2]
    worst = {}
    for atol in (0.0, 3.0):
        c = make(name, TH0, extra={"svd_atol": atol})
        out = A.rk4_closed_loop(c, A.reference, 4.0, DT, q0, qd0, sampled=True, held_acc=True)
        rel = np.abs(out["x"][:, :3] - A.THETA) / A.THETA
        worst[atol] = np.max(rel[out["t"] >= 2.0])
    # measured 0.63–1.02 (with the q̈ one period old, as the harness read it before: 0.74–1.0;
    # with the q̈ of the new τ_k, which no sampled loop can measure: 0.020–0.021)
    assert worst[0.0] > 0.3
    assert worst[3.0] < 0.06  # measured 0.038–0.042 (one period old: 0.032–0.040)


def test_svd_too_large_step_grows_the_error() -> None:
    q0, qd0 = A.reference(0.0)[:2]
    c = make("slotine_li_svd", TH0, svd_gamma=2.5 / DT)  # γ dt = 2.5 > 2: Euler unstable
    out = A.rk4_closed_loop(c, A.reference, 0.02, DT, q0, qd0, sampled=True)
    err = np.linalg.norm(out["x"][:, :3] - A.THETA, axis=1)
    assert np.max(err) > 2 * err[0]


@pytest.mark.parametrize(("name", "kw", "tol"), [
    ("aid", {"extra": {"aid_q": 100.0}}, 1e-3),  # measured 1.2e-4 at 8 s
    ("slotine_li", {}, 1e-5),  # measured 2.4e-8 at 8 s
])
def test_orthodox_rules_converge_with_persistent_excitation(name, kw, tol) -> None:
    c = make(name, TH0, **kw)
    out = A.rk4_closed_loop(c, rich, 8.0, DT, *rich(0.0)[:2])
    p_t = out["x"][:, :3] - A.THETA
    assert np.max(np.abs(p_t[-1]) / A.THETA) < tol
    # the Lyapunov function does not grow (up to the integration error)
    e, ed = ref_of(out, rich) - out["q"], np.array([rich(t)[1] for t in out["t"]]) - out["qd"]
    if name == "aid":
        x = np.hstack([e, ed])
        V = np.einsum("ki,ij,kj->k", x, c.P, x) + np.sum(p_t**2 / c.gamma_inv, 1)
    else:
        r = ed + c.Lam * e
        V = 0.5 * np.einsum("ki,kij,kj->k", r, np.array([A.RT.H(q, A.THETA) for q in out["q"]]),
                            r) + 0.5 * np.sum(p_t**2 / c.gamma_inv, 1)
    assert np.max(np.diff(V)) < 1e-9 * V[0] and V[-1] < 1e-3 * V[0]


@pytest.mark.parametrize("name", ("slotine_li", "slotine_li_svd", "slotine_li_int",
                                  "slotine_li_int_svd"))
def test_t2_identity_along_a_run(name: str) -> None:
    q0, qd0 = A.reference(0.0)[:2]
    worst = []
    for dt in (DT / 2, DT / 4):
        c = make(name, TH0)
        out = A.rk4_closed_loop(c, A.reference, 0.5, dt, q0 + np.array([0.05, -0.05]), qd0)
        sides = np.array([t2_sides(c, A.THETA, q, qd, *A.reference(t), x) for t, q, qd, x in
                          zip(out["t"], out["q"], out["qd"], out["x"], strict=True)])
        W, rhs = sides.T
        dW, res = t2_residual(out["t"], W, rhs)
        scale = np.max(np.abs(rhs))
        worst.append(np.max(np.abs(res)) / scale)
        # the opposite sign of the estimation term does not fit
        wrong = rhs + 2 * (rhs + np.array([r @ (c.kd * r) for r in _metric(c, out)]))
        assert np.max(np.abs(dW - wrong)) > 1e-2 * scale
    # residual at the finite-difference level (measured ≤ 5.4e-4 of max|rhs| at dt = 0.5 ms),
    # and O(dt²): halving dt divides it by 3.7–4.0 (measured)
    assert worst[0] < 2e-3 and 3.5 < worst[0] / worst[1] < 4.5


def _metric(c, out):
    for t, q, qd, x in zip(out["t"], out["q"], out["qd"], out["x"], strict=True):
        rq, rqd, rqdd = A.reference(t)
        if getattr(c, "integrating", False):
            yield c.metric(q, qd, rq, rqd, rqdd, x)[0]
        else:
            yield rqd - qd + c.Lam * (rq - q)


def test_t2_rejects_other_controllers() -> None:
    q, qd, qdd = A.reference(0.3)
    with pytest.raises(ControllerError, match="T2"):
        t2_sides(make("aid"), A.THETA, q, qd, q, qd, qdd, A.THETA)


def test_integrating_feedback_rejects_constant_disturbance() -> None:
    d = np.array([3.0, 1.0])  # N, N m, unmodelled
    qN = np.array([0.5, 1.0])
    q0, qd0 = qN + np.array([0.05, 0.05]), np.zeros(2)
    plain = A.rk4_closed_loop(make("slotine_li", adapt=False), A.setpoint(qN), 4.0, DT, q0, qd0,
                              disturbance=d)
    integ = A.rk4_closed_loop(make("slotine_li_int", adapt=False), A.setpoint(qN), 4.0, DT, q0,
                              qd0, disturbance=d)
    # without ∫e: H ṙ + C r + K_D r = −d, at rest e = −K_D⁻¹ d / Λ
    np.testing.assert_allclose(qN - plain["q"][-1], -d / (gains().kd * 10.0), rtol=1e-6)
    assert np.max(np.abs(qN - integ["q"][-1])) < 1e-6
