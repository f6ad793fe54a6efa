"""Controllers in closed loop on the RT robot: harness (MuJoCo, sampled) vs analytic/scipy.

The harness at control period = physics step Δt: the law is evaluated at t_k, its output held
over one semi-implicit Euler step, the controller state advanced by forward Euler. Every
discrepancy with the continuous-time loop is therefore O(Δt); the tests below measure it at
Δt = 1 ms, check that it halves at 0.5 ms, and that the Richardson extrapolation
2·x(Δt/2) − x(Δt) removes it (to a few µm for Kelly, < 0.1 mm for Slotine-Li). These tests
measure the harness's discretisation, so they set Δt = 1 ms themselves (:data:`AT_1MS`): the
chapter-3 scenarios' default is 0.25 ms since the control-sampling study
(docs/convergence.md), which tests/test_oracles_rt_crossover.py checks at the default.
"""

from __future__ import annotations

import numpy as np
import pytest

from bench.experiments.episode import make_controller
from bench.experiments.scenarios import get_scenario
from bench.robots.rt_robot import rt_pick_place
from controllers.kelly import Kelly
from tests.oracles import rt_robot as A
from tests.oracles.gains import AllGains as Gains

#: the coarse rung of these discretisation tests: control period = physics step = 1 ms
AT_1MS = {"control_period": 1e-3, "physics_dt": 1e-3}


def test_harness_reference_is_section_3_2():
    """bench's rt_pick_place == the §3.2 formulas, and it is C² across the segment joints."""
    t = np.linspace(0.0, 3.0, 3001)
    q, qd, qdd = rt_pick_place(t)
    ref = [A.reference(float(s)) for s in t]
    for k, arr in enumerate((q, qd, qdd)):
        np.testing.assert_allclose(arr, np.array([r[k] for r in ref]), rtol=0, atol=1e-14)
    for tb in A.REFERENCE_BREAKS:  # position, velocity, acceleration continuous at 1 s, 2 s
        for x in rt_pick_place(np.array([tb - 1e-9, tb])):
            np.testing.assert_allclose(x[0], x[1], rtol=0, atol=1e-7)  # |jerk| ≤ 2π³: Δ ≤ 6e-8
    # endpoints of §3.2: r from 0.25 to 1 and back, φ to 3π/2
    np.testing.assert_allclose(q[[0, 1000, 2000, 3000]],
                               [[0.25, 0], [1.0, np.pi / 2], [0.25, np.pi], [1.0, 1.5 * np.pi]],
                               atol=1e-12)


# --- exact parameters, no adaptation -------------------------------------------------------
#: max |e| (r [m], φ [rad]) measured on rt-equivalent at Ts = Δt = 1 ms, θ̂ = θ, adapt off.
#: Continuous time gives e ≡ 0 (the loop starts on the trajectory with an exact model). The
#: residual is semi-implicit Euler's O(Δt) global error (≈ |q̇d|max Δt/4: 1.5 m/s, π rad/s).
EXACT_MEASURED = {
    "computed_torque": (3.75e-4, 7.44e-4),
    "kelly": (3.75e-4, 7.43e-4),
    "slotine_li": (3.77e-4, 8.44e-4),
}


@pytest.mark.parametrize("controller", sorted(EXACT_MEASURED))
def test_exact_parameters_track_at_discretisation_level(run_scenario, controller):
    """θ̂ = θ (theta0_fraction = 1; the computed torque's theta_fraction = 1 by default),
    adapt = false: error at the discretisation level.

    Bounds: 3× the measured max error at 1 ms; first order (ratio 1/2 ± 5 % at 0.5 ms); and
    at least 50× below the PD baseline (which has 59 mm / 110 mrad), which shows the model
    part does the work.
    """
    # computed torque holds its exact θ by itself (adapt is refused for a law without one)
    exact = {} if controller == "computed_torque" else {"theta0_fraction": 1.0, "adapt": False}
    ep1 = run_scenario("rt-equivalent", controller, **exact, **AT_1MS)
    ep2 = run_scenario("rt-equivalent", controller, **exact,
                       control_period=5e-4, physics_dt=5e-4)
    assert ep1.diverged is None and ep2.diverged is None
    np.testing.assert_array_equal(ep1.theta, np.tile(A.THETA, (len(ep1.t), 1)))  # frozen
    e1, e2 = np.abs(ep1.error).max(0), np.abs(ep2.error).max(0)
    assert np.all(e1 < 3.0 * np.array(EXACT_MEASURED[controller])), e1
    np.testing.assert_allclose(e2 / e1, 0.5, rtol=0.05)
    pd = np.abs(run_scenario("rt-equivalent", "pd", **AT_1MS).error).max(0)
    assert np.all(50.0 * e1 < pd), (e1, pd)


# --- convergence of the estimates ----------------------------------------------------------
#: max_i |θ̂_i − θ_i|/θ_i measured on rt-equivalent (0 % start, λ = 25, Γ⁻¹ = 100 I, 1 ms):
#: at 1 s and at the end (3 s). The continuous-time loop (scipy) ends at 0.32 % (Kelly) and
#: 1.07 % (Slotine-Li): the remaining offset is the finite excitation time, not the sampling.
CONV_MEASURED = {"kelly": (0.055, 0.0040), "slotine_li": (0.36, 0.013)}


@pytest.mark.parametrize("controller", sorted(CONV_MEASURED))
def test_estimates_converge_in_rt_equivalent(run_scenario, controller):
    """From 0 % the estimates reach θ = (15, 5, 25/3): within 1.2 % (Kelly) / 4 % (Slotine-Li)
    at 3 s (3× the measured 0.40 % / 1.3 %), and the error shrinks ≥ 5× from 1 s to 3 s."""
    ep = run_scenario("rt-equivalent", controller, **AT_1MS)
    assert ep.diverged is None
    rel = np.abs(ep.theta - A.THETA) / A.THETA
    at1, end = rel[np.searchsorted(ep.t, 1.0)].max(), rel[-1].max()
    assert end < 3.0 * CONV_MEASURED[controller][1], end
    assert end < at1 / 5.0, (at1, end)
    np.testing.assert_array_equal(ep.theta[0], 0.0)


# --- Kelly's acceleration-free filter ------------------------------------------------------
def test_kelly_filter_equals_direct_form_of_2_3(rt_model3):
    """w-form (errata E8, through Kelly.law) == the direct v̇ + λv = −(q̈e + Kv q̇e + Kp qe).

    A known smooth qe(t) (with its analytic derivatives) is fed to Kelly.law as q = 0,
    q_d = qe; both ODEs are integrated by DOP853 at rtol 1e-11. Measured |Δv| = 2e-12 for
    |v| ≤ 2; bound 1e-8 (integration-tolerance level). Sensitivity: a direct form that drops
    q̈e differs by 0.04 (asserted > 1e-2), so the comparison would catch a missing term.
    """
    def qe(t):
        return np.array([0.1 * np.sin(3 * t) + 0.05 * t * t, 0.2 * np.cos(2 * t) - 0.2])

    def qde(t):
        return np.array([0.3 * np.cos(3 * t) + 0.1 * t, -0.4 * np.sin(2 * t)])

    def qdde(t):
        return np.array([-0.9 * np.sin(3 * t) + 0.1, -0.8 * np.cos(2 * t)])

    kv, kp, lam = np.array([20.0, 15.0]), np.array([100.0, 80.0]), 25.0
    g = Gains(kv=kv, kp=kp, lam=lam, kd=np.ones(2), Lam=np.ones(2), gamma_inv=np.ones(3),
              H0=np.eye(2))
    ctrl = Kelly(rt_model3, g.of(Kelly), A.THETA, adapt=False)
    z = np.zeros(2)

    def f_w(t, x):
        _, xdot = ctrl.law(t, z, z, None, qe(t), qde(t), qdde(t), x)
        return xdot

    def f_v(t, v):
        return -lam * v - (qdde(t) + kv * qde(t) + kp * qe(t))

    def f_v_wrong(t, v):  # the filter without the acceleration error
        return -lam * v - (kv * qde(t) + kp * qe(t))

    t = np.linspace(0.0, 3.0, 301)
    x0 = ctrl.initial_state(z, z, qe(0.0), qde(0.0))
    X = A.integrate(f_w, x0, t)
    v_w = np.array([ctrl.filter_v(x, z, qde(s)) for x, s in zip(X, t, strict=True)])
    v_d = A.integrate(f_v, np.zeros(2), t)
    np.testing.assert_array_equal(X[:, :3], np.tile(A.THETA, (len(t), 1)))
    assert np.abs(v_d).max() > 0.1  # a non-trivial signal
    np.testing.assert_allclose(v_w, v_d, rtol=0, atol=1e-8)
    assert np.abs(v_w - A.integrate(f_v_wrong, np.zeros(2), t)).max() > 1e-2


# --- harness vs continuous-time closed loop -----------------------------------------------
#: measured on the 3-s run (θ̂(0) = 0 %, adaptation on, the scenario's gains):
#:   d1 = max |e_harness(1 ms) − e_scipy| per coordinate (r [m], φ [rad]),
#:   dr = max |2 e(0.5 ms) − e(1 ms) − e_scipy| (Richardson),
#:   th1, thr = the same for θ̂ (max over parameters).
#: Max |e_scipy| is (20.8 mm, 9.7 mrad) Kelly, (17.0 mm, 8.4 mrad) Slotine-Li, (95 mm, 64 mrad)
#: Kelly + motor: d1 is 2.6 % / 10 % of it (not 1e-3): semi-implicit Euler's position offset
#: (~|q̇| Δt/4, the same floor as in the exact-parameter test) against errors of only ~10 mrad.
CLOSED_MEASURED = {
    ("rt-equivalent", "kelly"): dict(d1=(5.4e-4, 9.8e-4), dr=(3.8e-6, 6.2e-6),
                                     th1=0.14, thr=6.2e-3),
    ("rt-equivalent", "slotine_li"): dict(d1=(5.8e-4, 9.4e-4), dr=(6.8e-5, 7.8e-5),
                                          th1=0.66, thr=8.8e-2),
    # the motor's current integrated by RK4 to RK4's order (bench/sim/activation.py): dr is
    # the sampling's O(Δt²) alone, 1/4 of it at (0.5, 0.25) ms (measured 0.246, 0.247, and
    # 0.247 for θ̂'s thr); with MuJoCo's first-order update of the current it was
    # dr = (3.1e-6, 3.9e-6), th1 = 2.6, thr = 2.2e-2
    ("rt-motor", "kelly"): dict(d1=(9.7e-4, 1.2e-3), dr=(1.4e-5, 1.5e-5),
                                th1=6.8, thr=7.9e-2),
}


@pytest.mark.parametrize("case", list(CLOSED_MEASURED), ids=lambda c: f"{c[0]}-{c[1]}")
def test_harness_matches_continuous_closed_loop(run_scenario, case):
    """Harness at Ts = Δt vs solve_ivp of plant + controller.law (oracles.rt_robot.closed_loop).

    Bounds: 3× each measured number; the 1-ms difference halves at 0.5 ms (ratio 1/2 ± 20 %;
    measured 0.50/0.50 Kelly, 0.44/0.47 Slotine-Li, whose O(Δt²) part is larger, see dr),
    i.e. it is the discretisation and nothing else (a wrong sign, a missing term or a
    misordered coordinate would not converge away).
    """
    scenario, controller = case
    meas = CLOSED_MEASURED[case]
    ep1 = run_scenario(scenario, controller, **AT_1MS)
    ep2 = run_scenario(scenario, controller, control_period=5e-4, physics_dt=5e-4)
    assert ep1.config["control_period"] == ep1.config["physics_dt"] == 1e-3
    assert ep1.diverged is None and ep2.diverged is None
    cfg = get_scenario(scenario).effective({}, controller)
    cl = A.closed_loop(make_controller(controller, cfg), ep1.t, ep1.q[0], ep1.qd[0],
                       motor=cfg["variant"] != "equivalent")
    d1 = np.abs(ep1.error - cl["error"]).max(0)
    d2 = np.abs(ep2.error[::2] - cl["error"]).max(0)
    dr = np.abs(2.0 * ep2.error[::2] - ep1.error - cl["error"]).max(0)
    p = ep1.theta.shape[1]
    th1 = np.abs(ep1.theta - cl["x"][:, :p]).max()
    thr = np.abs(2.0 * ep2.theta[::2] - ep1.theta - cl["x"][:, :p]).max()
    assert np.all(d1 < 3.0 * np.array(meas["d1"])), d1
    np.testing.assert_allclose(d2 / d1, 0.5, rtol=0.2)
    assert np.all(dr < 3.0 * np.array(meas["dr"])), dr
    assert th1 < 3.0 * meas["th1"], th1
    assert thr < 3.0 * meas["thr"], thr
