"""The controller side (Pinocchio, controllers/) against the analytic RT model.

Kelly (eq. 2.4, App. A with the typos of errata E1–E3 fixed):
    Φ θ = H(q, θ) a + C(q, q̇, θ)(q̇ − v),  a = q̈d + Kv q̇e + Kp qe;
Slotine-Li (eq. 2.7, derived instead of van Gerwen's typo'd Y, errata E2):
    Y θ = H(q, θ) q̈r + C(q, q̇, θ) q̇r;
friction columns (errata E12): +sign(ṙ), +ṙ on the r row, estimates with the physical sign.

Every check is an identity between two exact computations: tolerances are rounding level,
scaled to the size of the terms (|entries| ≲ 1e3 with the random states below).
"""

from __future__ import annotations

import numpy as np
import pytest

from controllers.computed_torque import ComputedTorque
from controllers.kelly import Kelly
from controllers.pd import PD
from controllers.slotine_li import SlotineLi
from tests.oracles import rt_robot as A
from tests.oracles.gains import AllGains as Gains

ATOL = 1e-10  # rounding of sums of terms ≲ 1e3 (measured ≲ 1e-13)


def _states(n: int, seed: int):
    """Random (q, q̇, q̇r, q̈r, θ): r on both sides of the axis, ṙ of both signs."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (rng.uniform([-1.5, -np.pi], [1.5, np.pi]), rng.uniform(-3, 3, 2),
               rng.uniform(-3, 3, 2), rng.uniform(-20, 20, 2),
               rng.uniform([-20, -10, -10, -15, -10], [20, 10, 10, 15, 10]))


def _friction_cols(qd):
    return np.array([[np.sign(qd[0]), qd[0]], [0.0, 0.0]])


def test_theta_from_mjcf_is_report_theta(rt_model3, rt_model5):
    """The declared map θ = Tπ recovers (15, 5, 25/3) from rt_robot.xml (measured 1.8e-15)."""
    for mdl in (rt_model3, rt_model5):
        np.testing.assert_allclose(mdl.theta_from_mjcf(), A.THETA, rtol=0, atol=1e-9)
    assert rt_model3.theta_names == ("theta1", "theta2", "theta3")
    assert rt_model5.theta_names == ("theta1", "theta2", "theta3", "theta4", "theta5")
    assert rt_model3.coords == ("r", "phi")


def test_declared_map_loses_nothing(rt_model3):
    """Y_std(q, q̇, q̈) π == Y_θ(q, q̇, q̇, q̈) θ: the parameters outside the map do not act.

    Y_std π is Pinocchio's inverse dynamics with the MJCF's standard parameters π (10 per body);
    Y_θ θ uses only the three report parameters. Also both equal H q̈ + C q̇ (analytic).
    """
    pi = rt_model3.standard_parameters()
    th = rt_model3.theta_from_mjcf()
    for q, qd, _, qdd, _ in _states(100, 10):
        full = rt_model3.standard_regressor(q, qd, qdd) @ pi
        red = rt_model3.Y(q, qd, qd, qdd) @ th
        np.testing.assert_allclose(red, full, rtol=0, atol=ATOL)
        np.testing.assert_allclose(full, A.H(q) @ qdd + A.C(q, qd) @ qd, rtol=0, atol=ATOL)


def test_slotine_li_regressor_is_H_qddr_plus_C_qdr(rt_model3, rt_model5):
    """Y(q, q̇, q̇r, q̈r) θ == H q̈r + C(q, q̇) q̇r (Christoffel C, q̇r ≠ q̇) for any θ."""
    for q, qd, qdr, qddr, th in _states(200, 11):
        Y3 = rt_model3.Y(q, qd, qdr, qddr)
        np.testing.assert_allclose(Y3, A.regressor(q, qd, qdr, qddr), rtol=0, atol=ATOL)
        want = A.H(q, th) @ qddr + A.C(q, qd, th) @ qdr
        np.testing.assert_allclose(Y3 @ th[:3], want, rtol=0, atol=ATOL)
        Y5 = rt_model5.Y(q, qd, qdr, qddr)
        np.testing.assert_allclose(Y5[:, :3], Y3, rtol=0, atol=ATOL)
        np.testing.assert_array_equal(Y5[:, 3:], _friction_cols(qd))  # +sign(ṙ), +ṙ on r
        fw = np.array([th[3] * np.sign(qd[0]) + th[4] * qd[0], 0.0])
        np.testing.assert_allclose(Y5 @ th, want + fw, rtol=0, atol=ATOL)


def test_slotine_li_regressor_not_van_gerwens_printed_Y(rt_model3):
    """Guard against the App. A typos (errata E2): the printed Y differs from the derived one."""
    q, qd, qdr, qddr = np.array([0.7, 0.3]), np.array([0.4, -1.1]), np.array([0.9, 0.5]), \
        np.array([2.0, -3.0])
    r, phid, rd = q[0], qd[1], qd[0]
    phie = qdr[1] - qd[1]  # any reading of "φ̇e"; the point is the printed structure
    printed = np.array([
        [qddr[0] - r * phid * phie, phid * qdr[1], 0.0],
        [r * r * qddr[1] + r * phid * qdr[0], -2.0 * qddr[1] - rd * qdr[1], qddr[1]],
    ])
    assert np.abs(rt_model3.Y(q, qd, qdr, qddr) - printed).max() > 0.1


def test_kelly_phi_is_H_a_plus_C_qd_minus_v(rt_model3, rt_model5):
    """Φ(q, q̇, a, v) = Y(q, q̇, q̇ − v, a): Φ θ = H a + C (q̇ − v) [+ friction], App. A fixed."""
    rng = np.random.default_rng(12)
    for q, qd, _, a, th in _states(200, 13):
        v = rng.uniform(-2, 2, 2)
        want = A.H(q, th) @ a + A.C(q, qd, th) @ qd - A.C(q, qd, th) @ v  # eq. 2.2, four terms
        Phi3 = rt_model3.Phi(q, qd, a, v)  # Kelly's own two-call form
        np.testing.assert_allclose(Phi3 @ th[:3], want, rtol=0, atol=ATOL)
        np.testing.assert_allclose(Phi3, A.regressor(q, qd, qd - v, a), rtol=0, atol=ATOL)
        np.testing.assert_allclose(Phi3, rt_model3.Y(q, qd, qd - v, a), rtol=0, atol=ATOL)
        Phi5 = rt_model5.Phi(q, qd, a, v)
        fw = np.array([th[3] * np.sign(qd[0]) + th[4] * qd[0], 0.0])
        np.testing.assert_allclose(Phi5 @ th, want + fw, rtol=0, atol=ATOL)
        np.testing.assert_allclose(Phi5, rt_model5.Y(q, qd, qd - v, a), rtol=0, atol=ATOL)


def test_polarised_regressors_with_gravity_against_pinocchio_dynamics(rt_model3):
    """With gravity in the plane of motion the two-call forms keep g once:
    Y θ = H q̈r + C(q, q̇) q̇r + g(q) and Φ θ = H a + C(q̇ − v) + g(q), against Pinocchio's own
    crba, Coriolis matrix (Christoffel) and generalised gravity at the MJCF's parameters."""
    import pinocchio as pin

    from bench.sim.models import MJCF_DIR
    from dynamics.model import PinocchioModel

    base = rt_model3
    grav = PinocchioModel(MJCF_DIR / "rt_robot" / "rt_robot.xml", base.coords, ("r", "phi"),
                          base.theta_defs, gravity=(0.0, -9.81, 0.0))
    pm = grav.pmodel
    pdat = pm.createData()
    rows = [pm.joints[pm.getJointId(j)].idx_v for j in base.coords]  # report row i in pin order
    th = grav.theta_from_mjcf()
    rng = np.random.default_rng(15)
    g_max = 0.0
    for q, qd, qdr, qddr, _ in _states(100, 16):
        v = rng.uniform(-2, 2, 2)
        qp, vp = grav.to_pin(q), grav.to_pin(qd)
        H = pin.crba(pm, pdat, qp)
        H = np.triu(H) + np.triu(H, 1).T
        C = pin.computeCoriolisMatrix(pm, pdat, qp, vp)
        g = pin.computeGeneralizedGravity(pm, pdat, qp)
        g_max = max(g_max, float(np.abs(g).max()))
        want_y = (H @ grav.to_pin(qddr) + C @ grav.to_pin(qdr) + g)[rows]
        want_phi = (H @ grav.to_pin(qddr) + C @ grav.to_pin(qd - v) + g)[rows]
        np.testing.assert_allclose(grav.Y(q, qd, qdr, qddr) @ th, want_y, rtol=0, atol=ATOL)
        np.testing.assert_allclose(grav.Phi(q, qd, qddr, v) @ th, want_phi, rtol=0, atol=ATOL)
    assert g_max > 10.0  # gravity does enter (≈ 15 kg · 9.81 m/s² on r)


def test_model_H_and_h(rt_model3, rt_model5):
    """H(q, θ) and h = C q̇ (+ friction) from the model equal eq. 3.2 and 3.1–3.2."""
    for q, qd, _, _, th in _states(100, 14):
        np.testing.assert_allclose(rt_model3.H(q, th[:3]), A.H(q, th), rtol=0, atol=ATOL)
        np.testing.assert_allclose(rt_model5.H(q, th), A.H(q, th), rtol=0, atol=ATOL)
        np.testing.assert_allclose(rt_model3.h(q, qd, th[:3]), A.bias(q, qd, th), rtol=0,
                                   atol=ATOL)


# --- the control laws on random states ----------------------------------------------------
def _gains(p: int, rng: np.random.Generator) -> Gains:
    return Gains(kv=rng.uniform(5, 30, 2), kp=rng.uniform(50, 200, 2), lam=rng.uniform(5, 50),
                 kd=rng.uniform(50, 200, 2), Lam=rng.uniform(5, 20, 2),
                 gamma_inv=rng.uniform(10, 200, p), H0=np.diag(rng.uniform(1, 20, 2)))


@pytest.mark.parametrize("friction", [False, True])
def test_kelly_law(rt_model3, rt_model5, friction):
    """Kelly.law: τ = Φθ̂ (2.4), θ̂̇ = −Γ⁻¹Φᵀv (2.5), ẇ = −λw + (λ − Kv)q̇e − Kp qe (errata E8)."""
    mdl, p = (rt_model5, 5) if friction else (rt_model3, 3)
    rng = np.random.default_rng(15)
    for q, qd, qdd_d, _, th in _states(50, 16):
        g = _gains(p, rng)
        ctrl = Kelly(mdl, g.of(Kelly), th[:p])
        rq, rqd = q + rng.uniform(-0.1, 0.1, 2), qd + rng.uniform(-0.5, 0.5, 2)
        w = rng.uniform(-1, 1, 2)
        x = np.concatenate([th[:p], w])
        tau, xdot = ctrl.law(0.0, q, qd, None, rq, rqd, qdd_d, x)
        qe, qde = rq - q, rqd - qd
        v = w - qde
        a = qdd_d + g.kv * qde + g.kp * qe
        Phi = A.regressor(q, qd, qd - v, a)
        if friction:
            Phi = np.hstack([Phi, _friction_cols(qd)])
        np.testing.assert_allclose(tau, Phi @ th[:p], rtol=0, atol=ATOL)
        np.testing.assert_allclose(xdot[:p], -g.gamma_inv * (Phi.T @ v), rtol=1e-12, atol=1e-8)
        np.testing.assert_allclose(
            xdot[p:], -g.lam * w + (g.lam - g.kv) * qde - g.kp * qe, rtol=0, atol=ATOL)
        np.testing.assert_allclose(ctrl.filter_v(x, qd, rqd), v, rtol=0, atol=1e-15)
        # adaptation off: estimates frozen, filter still runs
        _, xdot_off = Kelly(mdl, g.of(Kelly), th[:p], adapt=False).law(0.0, q, qd, None, rq, rqd,
                                                            qdd_d, x)
        np.testing.assert_array_equal(xdot_off[:p], 0.0)
        np.testing.assert_allclose(xdot_off[p:], xdot[p:], rtol=0, atol=0)
    # v(0) = 0: w(0) = q̇e(0)
    x0 = Kelly(mdl, g.of(Kelly), th[:p]).initial_state(q, qd, rq, rqd)
    np.testing.assert_allclose(x0[p:], rqd - qd, rtol=0, atol=0)


@pytest.mark.parametrize("friction", [False, True])
def test_slotine_li_law(rt_model3, rt_model5, friction):
    """SlotineLi.law: τ = Yθ̂ − Kd s (2.6), θ̂̇ = −Γ⁻¹Yᵀs (2.8), q̇r = q̇d + Λqe, s = q̇ − q̇r."""
    mdl, p = (rt_model5, 5) if friction else (rt_model3, 3)
    rng = np.random.default_rng(17)
    for q, qd, qdd_d, _, th in _states(50, 18):
        g = _gains(p, rng)
        rq, rqd = q + rng.uniform(-0.1, 0.1, 2), qd + rng.uniform(-0.5, 0.5, 2)
        tau, xdot = SlotineLi(mdl, g.of(SlotineLi), th[:p]).law(0.0, q, qd, None, rq, rqd, qdd_d, th[:p])
        qe, qde = rq - q, rqd - qd
        qdr, qddr = rqd + g.Lam * qe, qdd_d + g.Lam * qde
        s = qd - qdr
        Y = A.regressor(q, qd, qdr, qddr)
        if friction:
            Y = np.hstack([Y, _friction_cols(qd)])
        np.testing.assert_allclose(tau, Y @ th[:p] - g.kd * s, rtol=0, atol=ATOL)
        np.testing.assert_allclose(xdot, -g.gamma_inv * (Y.T @ s), rtol=1e-12, atol=1e-8)


def test_baseline_laws(rt_model3):
    """computed_torque: τ = H(θ̂)a + C(θ̂)q̇; pd: τ = H0(Kv q̇e + Kp qe) (§3.3)."""
    rng = np.random.default_rng(19)
    for q, qd, qdd_d, _, th in _states(50, 20):
        g = _gains(3, rng)
        rq, rqd = q + rng.uniform(-0.1, 0.1, 2), qd + rng.uniform(-0.5, 0.5, 2)
        qe, qde = rq - q, rqd - qd
        a = qdd_d + g.kv * qde + g.kp * qe
        tau, xdot = ComputedTorque(rt_model3, g.of(ComputedTorque), th[:3]).law(0.0, q, qd, None, rq,
                                                                                rqd, qdd_d, th[:3])
        np.testing.assert_allclose(tau, A.H(q, th) @ a + A.bias(q, qd, th), rtol=0, atol=ATOL)
        np.testing.assert_array_equal(xdot, 0.0)
        tau, _ = PD(rt_model3, g.of(PD), th[:3]).law(0.0, q, qd, None, rq, rqd, qdd_d, th[:3])
        np.testing.assert_allclose(tau, g.H0 @ (g.kv * qde + g.kp * qe), rtol=0, atol=ATOL)
