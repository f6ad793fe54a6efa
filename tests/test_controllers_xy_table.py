"""The XY-table controller side (Pinocchio, controllers/) against eqs. 4.1–4.2 of 91.044.

The controllers' reduced model (§4.1, eq. C.2, appendix D), q = (φ1, φ3) [rad]:

    θ1 φ̈1 = T1 − θ3 sign(φ̇1),   θ2 φ̈3 = T3 − θ4 sign(φ̇3)          (4.1), (4.2)

with θ = (2.34e-3 kg m², 2.80e-4 kg m², 0.40 N m, 0.02 N m): H = diag(θ1, θ2), C = 0, g = 0
(appendix D), no coupling term between the axes. Solved for the torque, the model is linear in
θ with the regressor

    Y = [[ q̈r1, 0,    +sign(φ̇1), 0         ],
         [ 0,    q̈r2, 0,          +sign(φ̇3) ]]

whatever the controller puts in the acceleration slot (plain Y(q, q̇, q̈): q̈; Slotine-Li
Y(q, q̇, q̇r, q̈r): q̈r; Kelly's Φ(q, q̇, a, v) = Y(q, q̇, q̇ − v, a): a; C = 0, so neither q̇r
nor v enters). The friction columns are evaluated on the measured velocity q̇ (the second
argument of ``RegressorModel.Y``, ``np.sign``: sign(0) = 0), never on q̇r, as appendix D prints
them (sign(φ̇1), sign(φ̇3)).

Appendix D's typos: Φ's second row should read φ̈3d + Kv2 φ̇3e + Kp2 φ3e (errata E3: printed
φ̇3d and φ1e); the friction columns are printed −sign(·), which with eq. 4.1 would make the
estimate converge to −θ3 (errata E12). The code uses +sign(q̇), so that θ̂3, θ̂4 carry the
physical sign and Y θ is the torque that compensates friction opposing the motion.

Every check is an identity between two exact computations: tolerances are rounding level,
scaled to the terms (|θ1 q̈| ≲ 25 N m with the random states below, friction ≤ 0.4 N m).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bench.robots.xy_table import XYTable
from bench.robots.xy_table_values import XYTableParams
from bench.sim.models import MJCF_DIR
from controllers.computed_torque import ComputedTorque
from controllers.kelly import Kelly
from controllers.slotine_li import SlotineLi
from dynamics.model import PinocchioModel
from tests.oracles import xy_table as X
from tests.oracles.gains import AllGains as Gains

MJCF = MJCF_DIR / "xy_table"
#: §4.1 of WFW 91.044, typed in from the report (not imported from the code under test)
THETA = np.array([2.34e-3, 2.80e-4, 0.40, 0.02])
ATOL = 1e-12  # [N m] rounding of sums of terms ≲ 25 N m (measured: 0, the products are exact)
NATIVE = XYTable(XYTable.Params(units="native"))
LINEAR = XYTable(XYTable.Params(units="linear"))
P = XYTableParams()


def _sgn(x: float) -> float:
    """Sign as the code documents it (FrictionColumn: +sign(q̇), numpy: sign(0) = 0)."""
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def _tau_41_42(qd, acc, th=THETA):
    """Eqs. 4.1–4.2 solved for the torque: (θ1 φ̈1 + θ3 sign φ̇1, θ2 φ̈3 + θ4 sign φ̇3)."""
    return np.array([th[0] * acc[0] + th[2] * _sgn(qd[0]),
                     th[1] * acc[1] + th[3] * _sgn(qd[1])])


def _regressor(qd, acc):
    """Appendix D's Y (and Φ) with errata E3 and E12 applied: columns +sign(q̇)."""
    return np.array([[acc[0], 0.0, _sgn(qd[0]), 0.0],
                     [0.0, acc[1], 0.0, _sgn(qd[1])]])


def _states(n: int, seed: int):
    """Random (q, q̇, q̇r, q̈r, θ): wheel angles of many turns, speeds of both signs (≤ 200 rad/s,
    every 10th component exactly 0), accelerations ≤ 1e4 rad/s², θ of either sign."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        qd = rng.uniform(-200.0, 200.0, 2)
        if k % 10 == 3:
            qd[k % 2] = 0.0
        yield (rng.uniform(-100.0, 100.0, 2), qd, rng.uniform(-200.0, 200.0, 2),
               rng.uniform(-1e4, 1e4, 2), THETA * rng.uniform(-3.0, 3.0, 4))


# ------------------------------------------------------------------ parameter map


def test_theta_from_mjcf_is_report_theta(xy_model) -> None:
    """θ = Tπ from controller_model.xml gives θ1, θ2 of §4.1; names, units, order, friction."""
    np.testing.assert_allclose(xy_model.theta_from_mjcf(), THETA[:2], rtol=1e-12, atol=0)
    np.testing.assert_allclose(NATIVE.theta_true(), THETA, rtol=1e-12,
                               atol=0)
    assert xy_model.coords == ("phi1", "phi3")
    assert xy_model.theta_names == ("theta1", "theta2", "theta3", "theta4")
    assert xy_model.theta_units == ("kg m^2", "kg m^2", "N m", "N m")
    assert [(f.coord, f.kind) for f in xy_model.friction] == [(0, "coulomb"), (1, "coulomb")]
    # the MJCF's friction loss is the same θ3, θ4 (Pinocchio reads it; rnea ignores it)
    np.testing.assert_allclose(xy_model.pmodel.upperDryFrictionLimit, THETA[2:], rtol=1e-12)


def test_declared_map_loses_nothing(xy_model) -> None:
    """Y_std(q, q̇, q̈) π (all 20 standard parameters, masses 1 kg included) == Y_θ θ1,2 ==
    diag(θ1, θ2) q̈: nothing outside the map acts (no C, no g, no coupling)."""
    pi = xy_model.standard_parameters()
    th = xy_model.theta_from_mjcf()
    for q, qd, _, qdd, _ in _states(100, 30):
        full = xy_model.standard_regressor(q, qd, qdd) @ pi
        red = xy_model.Y(q, qd, qd, qdd)[:, :2] @ th
        np.testing.assert_allclose(red, full, rtol=0, atol=ATOL)
        np.testing.assert_allclose(full, THETA[:2] * qdd, rtol=0, atol=ATOL)


# ------------------------------------------------------------------ regressors × θ vs 4.1–4.2


def test_plain_regressor_times_theta_is_eqs_41_42(xy_model) -> None:
    """Y(q, q̇, q̇, q̈) θ (computed torque, AID) == eqs. 4.1–4.2 for true and random θ."""
    for q, qd, _, qdd, th in _states(200, 31):
        Y = xy_model.Y(q, qd, qd, qdd)
        np.testing.assert_allclose(Y @ THETA, _tau_41_42(qd, qdd), rtol=0, atol=ATOL)
        np.testing.assert_allclose(Y @ th, _tau_41_42(qd, qdd, th), rtol=0, atol=ATOL)
        np.testing.assert_allclose(Y, _regressor(qd, qdd), rtol=0, atol=ATOL)


def test_slotine_li_regressor_times_theta_is_eqs_41_42(xy_model) -> None:
    """Y(q, q̇, q̇r, q̈r) θ == H q̈r + C q̇r + f(q̇) = (θ1 q̈r1 + θ3 sign φ̇1, θ2 q̈r2 + θ4 sign φ̇3):
    q̇r ≠ q̇ does not enter (C = 0), friction on the measured q̇, not on q̇r."""
    for q, qd, qdr, qddr, th in _states(200, 32):
        Y = xy_model.Y(q, qd, qdr, qddr)
        np.testing.assert_allclose(Y @ THETA, _tau_41_42(qd, qddr), rtol=0, atol=ATOL)
        np.testing.assert_allclose(Y @ th, _tau_41_42(qd, qddr, th), rtol=0, atol=ATOL)
        np.testing.assert_allclose(Y, _regressor(qd, qddr), rtol=0, atol=ATOL)
        # friction column from q̇: differs from sign(q̇r) wherever the signs differ
        np.testing.assert_array_equal(Y[:, 2:], np.diag(np.sign(qd)))


def test_kelly_phi_times_theta_is_eqs_41_42(xy_model) -> None:
    """Φ(q, q̇, a, v) = Y(q, q̇, q̇ − v, a): Φ θ = H a + C(q̇ − v) + f(q̇) = (θ1 a1 + θ3 sign φ̇1,
    θ2 a2 + θ4 sign φ̇3); the filter state v does not enter (C = 0)."""
    rng = np.random.default_rng(33)
    for q, qd, _, a, th in _states(200, 34):
        v = rng.uniform(-50.0, 50.0, 2)
        Phi = xy_model.Phi(q, qd, a, v)
        np.testing.assert_allclose(Phi, xy_model.Y(q, qd, qd - v, a), rtol=0, atol=ATOL)
        np.testing.assert_allclose(Phi @ th, _tau_41_42(qd, a, th), rtol=0, atol=ATOL)
        np.testing.assert_allclose(Phi, _regressor(qd, a), rtol=0, atol=ATOL)


def test_structure_decoupled_C_zero_g_zero(xy_model) -> None:
    """Column θ1 only in row φ1, θ2 only in row φ3, θ3 only in row φ1, θ4 only in row φ3
    (exact zeros); H = diag(θ1, θ2) independent of q; h(q, q̇) = C q̇ + g + f = f (C = 0, g = 0);
    the inertial columns do not depend on q, q̇, q̇r (only on q̈r)."""
    zero_mask = np.array([[False, True, False, True], [True, False, True, False]])
    for q, qd, qdr, qddr, th in _states(100, 35):
        Y = xy_model.Y(q, qd, qdr, qddr)
        np.testing.assert_array_equal(Y[zero_mask], 0.0)
        assert Y[0, 0] == pytest.approx(qddr[0], rel=1e-14)  # the inertial entries are q̈r
        assert Y[1, 1] == pytest.approx(qddr[1], rel=1e-14)
        # velocities off: the inertial part is unchanged (no C q̇r term anywhere)
        Y0 = xy_model.Y(np.zeros(2), np.zeros(2), np.zeros(2), qddr)
        np.testing.assert_allclose(Y[:, :2], Y0[:, :2], rtol=0, atol=ATOL)
        np.testing.assert_allclose(xy_model.H(q, th), np.diag(th[:2]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(xy_model.h(q, qd, th), th[2:] * np.sign(qd), rtol=0,
                                   atol=1e-15)
        # no acceleration: Y θ is the friction alone, C q̇r + g = 0 for any q̇r
        Yv = xy_model.Y(q, qd, qdr, np.zeros(2))
        np.testing.assert_allclose(Yv[:, :2], 0.0, rtol=0, atol=1e-15)


def test_regressor_linear_in_reference_acceleration(xy_model) -> None:
    """Y is affine in q̈r with slope diag in θ1, θ2 (the polarised two-call form must not leak
    the velocity into the inertial columns): Y(q̈a + q̈b) − Y(q̈b) = Y(q̈a) − Y(0).
    (Linearity in θ itself, Y(θa + θb) = Yθa + Yθb, is that of a matrix product: not tested.)"""
    rng = np.random.default_rng(36)
    for q, qd, qdr, qa, _ in _states(50, 37):
        qb = rng.uniform(-1e4, 1e4, 2)
        lhs = xy_model.Y(q, qd, qdr, qa + qb) - xy_model.Y(q, qd, qdr, qb)
        rhs = xy_model.Y(q, qd, qdr, qa) - xy_model.Y(q, qd, qdr, np.zeros(2))
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-11)


def test_gravity_on_changes_nothing() -> None:
    """With gravity (0, 0, −9.81) in Pinocchio (vertical hinge axes, centres of mass on them)
    the regressor is the same: g = 0 of appendix D holds for the model, not by switching it off."""
    mdl = NATIVE.model()
    grav = PinocchioModel(MJCF / "controller_model.xml", mdl.coords, ("phi1", "phi3"),
                          mdl.theta_defs, mdl.friction, gravity=(0.0, 0.0, -9.81))
    np.testing.assert_array_equal(grav.pmodel.gravity.linear, [0.0, 0.0, -9.81])
    for q, qd, qdr, qddr, _ in _states(50, 38):
        np.testing.assert_allclose(grav.Y(q, qd, qdr, qddr), mdl.Y(q, qd, qdr, qddr), rtol=0,
                                   atol=1e-12)


# ------------------------------------------------------------------ friction columns (App. D)


def test_friction_columns_follow_appendix_d_with_physical_sign(xy_model) -> None:
    """Columns +sign(φ̇1), +sign(φ̇3) (App. D's −sign corrected, errata E12): with θ3, θ4 > 0 the
    friction part of Y θ has the sign of the motion, i.e. the plant's friction −θ sign(q̇) of
    eq. 4.1 opposes it and the model torque compensates it exactly; sign(0) = 0."""
    for qd, want in [((3.0, -0.5), (1.0, -1.0)), ((-1e-9, 7e-9), (-1.0, 1.0)),
                     ((0.0, 0.0), (0.0, 0.0)), ((0.0, -200.0), (0.0, -1.0))]:
        qd = np.array(qd)
        np.testing.assert_array_equal(xy_model.friction_columns(qd), np.diag(want))
        Y = xy_model.Y(np.zeros(2), qd, np.zeros(2), np.zeros(2))
        np.testing.assert_array_equal(Y[:, 2:], np.diag(want))
        f = Y @ THETA  # the torque that compensates friction at rest acceleration
        np.testing.assert_allclose(f, THETA[2:] * np.array(want), rtol=1e-15, atol=0)
        assert np.all(f * qd >= 0.0)  # compensation along q̇: plant friction −f opposes q̇
    # appendix D as printed (−sign) would need θ̂3, θ̂4 < 0 to give the same torque
    qd = np.array([2.0, -3.0])
    printed = np.array([[0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    Y = xy_model.Y(np.zeros(2), qd, qd, np.zeros(2))
    np.testing.assert_allclose(Y @ THETA, printed @ (THETA * [1, 1, -1, -1]), rtol=1e-15)
    assert np.abs(Y - printed).max() == 2.0


# ------------------------------------------------------------------ the control laws


def _gains(rng: np.random.Generator) -> Gains:
    return Gains(kv=rng.uniform(5, 30, 2), kp=rng.uniform(50, 200, 2), lam=rng.uniform(5, 50),
                 kd=rng.uniform(0.01, 1, 2), Lam=rng.uniform(5, 20, 2),
                 gamma_inv=rng.uniform(1e-8, 1e-1, 4), H0=np.diag(THETA[:2]))


def _ref(q, qd, rng):
    return (q + rng.uniform(-0.5, 0.5, 2), qd + rng.uniform(-5, 5, 2),
            rng.uniform(-1e3, 1e3, 2))


def test_kelly_law_uses_appendix_d_phi(xy_model) -> None:
    """Kelly.law: τ = Φθ̂, θ̂̇ = −Γ⁻¹Φᵀv with App. D's Φ, errata E3 fixed (second row
    φ̈3d + Kv2 φ̇3e + Kp2 φ3e) and +sign columns; not the printed second row."""
    rng = np.random.default_rng(39)
    for q, qd, _, _, th in _states(50, 40):
        g = _gains(rng)
        rq, rqd, rqdd = _ref(q, qd, rng)
        w = rng.uniform(-5, 5, 2)
        tau, xdot = Kelly(xy_model, g.of(Kelly), th).law(0.0, q, qd, None, rq, rqd, rqdd,
                                            np.concatenate([th, w]))
        qe, qde = rq - q, rqd - qd
        v = w - qde
        a = rqdd + g.kv * qde + g.kp * qe
        Phi = _regressor(qd, a)
        np.testing.assert_allclose(tau, Phi @ th, rtol=0, atol=ATOL)
        np.testing.assert_allclose(tau, _tau_41_42(qd, a, th), rtol=0, atol=ATOL)
        np.testing.assert_allclose(xdot[:4], -g.gamma_inv * (Phi.T @ v), rtol=1e-12, atol=1e-15)
        # the printed second row (φ̇3d, φ1e) would give another torque on the y axis
        printed_a2 = rqd[1] + g.kv[1] * qde[1] + g.kp[1] * qe[0]
        assert abs(tau[1] - (th[1] * printed_a2 + th[3] * np.sign(qd[1]))) > 1e3 * ATOL


def test_slotine_li_and_computed_torque_laws(xy_model) -> None:
    """SlotineLi.law: τ = Yθ̂ − Kd s with App. D's Y (q̈r = q̈d + Λq̇e, +sign(q̇) columns),
    θ̂̇ = −Γ⁻¹Yᵀs; ComputedTorque: τ = diag(θ1, θ2) a + (θ3, θ4) sign(q̇)."""
    rng = np.random.default_rng(41)
    for q, qd, _, _, th in _states(50, 42):
        g = _gains(rng)
        rq, rqd, rqdd = _ref(q, qd, rng)
        qe, qde = rq - q, rqd - qd
        tau, xdot = SlotineLi(xy_model, g.of(SlotineLi), th).law(0.0, q, qd, None, rq, rqd, rqdd, th)
        qdr, qddr = rqd + g.Lam * qe, rqdd + g.Lam * qde
        s = qd - qdr
        Y = _regressor(qd, qddr)
        np.testing.assert_allclose(tau, _tau_41_42(qd, qddr, th) - g.kd * s, rtol=0, atol=ATOL)
        np.testing.assert_allclose(xdot, -g.gamma_inv * (Y.T @ s), rtol=1e-12, atol=1e-15)
        tau, _ = ComputedTorque(xy_model, g.of(ComputedTorque), th).law(0.0, q, qd, None, rq, rqd, rqdd, th)
        a = rqdd + g.kv * qde + g.kp * qe
        np.testing.assert_allclose(tau, _tau_41_42(qd, a, th), rtol=0, atol=ATOL)


# ------------------------------------------------------------------ other units, the plant


def test_linear_units_are_eqs_51_52() -> None:
    """units = linear: q = (r_x φ1, r_y φ3), θ_lin = (θ1/r_x², θ2/r_y², θ3/r_x, θ4/r_y):
    Y_lin θ_lin = (θ1 ẍ/r_x² + θ3 sign(ẋ)/r_x, ...) = (4.1–4.2 torques)/r, same model as 5.1–5.2."""
    lin = LINEAR.model()
    r = np.array([P.r_x, P.r_y])
    th_lin = LINEAR.theta_true()
    np.testing.assert_allclose(th_lin, THETA / np.concatenate([r**2, r]), rtol=1e-12)
    np.testing.assert_allclose(lin.theta_from_mjcf(), th_lin[:2], rtol=1e-12)
    np.testing.assert_allclose(th_lin[:2], [46.5, 4.3], rtol=1e-12)  # errata E11: §5.1 masses
    for q, qd, qdr, qddr, _ in _states(50, 43):
        x, xd, xdr, xddr = r * q, r * qd, r * qdr, r * qddr
        F = lin.Y(x, xd, xdr, xddr) @ th_lin
        np.testing.assert_allclose(F, _tau_41_42(qd, qddr) / r, rtol=1e-12, atol=1e-9)


def test_regressor_matches_mujoco_rigid_plant() -> None:
    """xy_table_rigid.xml (the rigid plant of eq. C.2, wheel angles as tendons): with the wheels
    moving (|φ̇| ≥ 1 rad/s, friction loss saturated at its bound) and torques T, MuJoCo's
    φ̈ satisfies Y(φ, φ̇, φ̇, φ̈) θ = T, i.e. eqs. 4.1–4.2 (measured ≲ 4e-16 N m). Below
    ≈ 0.5 rad/s the soft friction loss is not yet saturated (engine notes M3: not sign()): at zero torque
    and φ̇ = 0.01 rad/s it gives (0.377, 0.017) N m instead of (0.40, 0.02)."""
    m = mujoco.MjModel.from_xml_path(str(MJCF / "xy_table_rigid.xml"))
    d = mujoco.MjData(m)
    A = X.coordinate_jacobian(P, rigid=True)  # qvel = A φ̇
    mdl = NATIVE.model()
    rng = np.random.default_rng(44)
    for _ in range(50):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = rng.uniform([0.2, 0.2], [1.1, 1.0])
        phid = rng.choice([-1.0, 1.0], 2) * rng.uniform(1.0, 50.0, 2)
        d.qvel[:] = A @ phid
        T = rng.uniform(-1.0, 1.0, 2) * np.array([1.0, 0.05])
        d.ctrl[:] = T
        mujoco.mj_forward(m, d)
        phidd = np.linalg.solve(A, d.qacc)
        phi = np.linalg.solve(A, d.qpos)
        tau = mdl.Y(phi, phid, phid, phidd) @ THETA
        np.testing.assert_allclose(tau, T, rtol=0, atol=1e-12)
        np.testing.assert_allclose(_tau_41_42(phid, phidd), T, rtol=0, atol=1e-12)
