"""The project's ``aid`` against an independent AID closed loop (tests/oracles/aid_closed_loop.py).

Scenario ``rt-equivalent`` (RT robot, ideal sensing, K_P = 100, K_D = 20, Γ⁻¹ = 100, Q = I)
at 1 ms, set here (the oracle's sampled loop is at 1 ms; the scenario samples at 0.25 ms since
the control-sampling study of docs/convergence.md), from 50 % initial estimates, where θ̂2
moves away from the truth (docs/aid_investigation.md).

* The project's run is the oracle's *sampled* loop (MuJoCo's semi-implicit Euler, forward-Euler
  estimates, q̈ of the sample's state under the input held over the period that just ended,
  computed by the oracle's own dynamics) to rounding: measured over 2 s max |Δθ̂| = 1.8e-15,
  max |Δq| = 4.4e-16. The oracle's loop with the q̈ one physics step old (what the harness read
  before it called ``mj_forward`` at the sample) is 1.0e-3 away in θ̂, the one with q̈ under
  the new τ_k 1.7e-3.
* It differs from the *continuous* loop (exact q̈) by O(T_s): measured at 2 s, max |Δθ̂| =
  3.1e-3 (θ̂3), 0.38 % of the estimates' motion; max |Δe| = 0.45 mm / 0.85 mrad; halving T_s
  halves it (ratio 2.00; with the one-step-old q̈ it was 3.3e-3 and also 2.00: the sampling
  of the law, not the q̈'s age, makes this difference).
* Along the continuous loop V = xᵀPx + p̃ᵀΓp̃ is non-increasing with V(t) + ∫xᵀQx = V(0)
  (measured to 3e-12), and θ̂2 drifts all the same: the drift is the law's, not the code's
  and not the sampling's.
* With 100 times the adaptation gain (Q = 100 I) the same law's θ̂2 dips (0.25 at 0.67 s) and
  comes back (3.44 at 2.5 s): the drift is the slow transient in which the rule first removes the
  error along the best-excited parameter direction, where θ2 has the opposite sign of θ1, θ3.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.oracles import aid_closed_loop as R

TH0 = 0.5 * R.THETA  # theta0_fraction = 0.5
T = 2.0  # horizon of the comparisons with the project [s]


@pytest.fixture(scope="module")
def project(run_scenario):
    """The project's ``aid`` on rt-equivalent from 50 % estimates, 2 s, with the scene's
    semi-implicit Euler (the scheme the sampled reference replicates; chapter 3 runs RK4,
    docs/convergence.md)."""
    ep = run_scenario("rt-equivalent", "aid", theta0_fraction=0.5, duration=T,
                      integrator="euler", control_period=1e-3, physics_dt=1e-3)
    assert ep.diverged is None
    np.testing.assert_allclose(ep.theta[0], TH0, rtol=1e-15)
    return ep


@pytest.fixture(scope="module")
def cont():
    """The continuous reference, 3 s on the project's 1-ms grid."""
    return R.continuous(3.0, TH0)


def test_project_is_the_sampled_reference_to_rounding(project) -> None:
    s = R.sampled(T, TH0, acc="sample", plant="euler")
    np.testing.assert_allclose(project.t, s["t"], atol=1e-12)
    # measured 1.8e-15 (θ̂), 4.4e-16 (q): any change of sign, term, matrix or of the q̈'s
    # instant moves these by ≥ 1e-6 (the one-step-old q̈: 1.0e-3 in θ̂, 2.4e-5 in q)
    assert np.max(np.abs(project.theta - s["p_hat"])) < 1e-9
    assert np.max(np.abs(project.q - s["q"])) < 1e-12
    assert np.max(np.abs(project.error - s["e"])) < 1e-12
    lagged = R.sampled(T, TH0, acc="previous", plant="euler")
    assert np.max(np.abs(project.theta - lagged["p_hat"])) > 1e-4  # measured 1.0e-3


def test_project_is_within_O_of_the_sample_period_of_the_continuous_reference(project,
                                                                             cont) -> None:
    n = len(project.t)
    pc, ec = cont["p_hat"][:n], cont["e"][:n]
    dp = np.max(np.abs(project.theta - pc), 0)
    motion = np.abs(project.theta[-1] - project.theta[0])  # (0.67, 1.06, 0.82)
    # measured (1.45, 2.69, 3.11)e-3, i.e. ≤ 0.38 % of the motion
    assert np.all(dp < 0.01) and np.all(dp < 0.015 * motion)
    # measured 0.45 mm, 0.85 mrad (max); RMS over 2 s 30.2 vs 30.5 mm, 29.2 vs 29.7 mrad
    assert np.all(np.max(np.abs(project.error - ec), 0) < [1.5e-3, 2.5e-3])
    np.testing.assert_allclose(R.rms(project.error), R.rms(ec), rtol=0.03)
    # the difference is first order in T_s: halving it halves the deviation (over 1 s,
    # measured 3.1e-3 at 1 ms, ratio 2.00)
    m = round(1.0 / 1e-3)
    d1 = np.max(np.abs(R.sampled(1.0, TH0)["p_hat"] - pc[:m]))
    d2 = np.max(np.abs(R.sampled(1.0, TH0, dt=5e-4)["p_hat"][::2] - pc[:m]))
    assert 1.8 < d1 / d2 < 2.2


def test_continuous_reference_keeps_V_non_increasing_and_drifts(cont) -> None:
    V, intQ, p = cont["V"], cont["intQ"], cont["p_hat"]
    # (A5): V̇ = −xᵀQx exactly (measured: |V + ∫xᵀQx − V(0)| ≤ 3e-12, max ΔV = −5.9e-14)
    assert np.max(np.abs(V + intQ - V[0])) < 1e-9 * V[0]
    assert np.max(np.diff(V)) <= 1e-12
    # ... and θ̂2 moves away from θ2 = 5 while the Γ-norm of the estimation error falls
    pt2 = np.sum((p - R.THETA) ** 2, 1) / 100.0
    assert p[-1, 1] < 1.5  # measured 1.204 at 3 s (project 1.202)
    assert abs(p[-1, 1] - R.THETA[1]) > abs(p[0, 1] - R.THETA[1]) + 1.0
    assert pt2[-1] < pt2[0] - 0.1  # measured 0.799 -> 0.684


def test_faster_adaptation_turns_the_drift_back() -> None:
    out = R.continuous(2.5, TH0, g=R.Gains(q_weight=100.0), rtol=1e-9, atol=1e-11)
    p, t, V = out["p_hat"][:, 1], out["t"], out["V"]
    k = int(np.argmin(p))
    assert p[k] < 0.5 and t[k] < 1.5  # measured 0.25 at 0.67 s
    assert p[-1] > 3.0  # measured 3.44 at 2.5 s (3.36 at 3 s, 4.08 at 10 s)
    assert np.max(np.diff(V)) <= 1e-10 and V[-1] < 0.2 * V[0]  # 0.799 -> 0.10


def test_Q_and_gamma_inv_are_one_gain() -> None:
    """P ∝ q_Q, so the rule depends on Γ⁻¹ q_Q alone (Q = 10 I ≡ Γ⁻¹ = 1000)."""
    a = R.sampled(0.5, TH0, g=R.Gains(q_weight=10.0))["p_hat"]
    b = R.sampled(0.5, TH0, g=R.Gains(gamma_inv=np.full(3, 1000.0)))["p_hat"]
    assert np.max(np.abs(a - b)) < 1e-12
    assert np.max(np.abs(a - R.sampled(0.5, TH0)["p_hat"])) > 0.1


def test_excitation_of_the_first_three_seconds() -> None:
    """Why θ̂2 goes down: the best-excited direction has θ2 against θ1 and θ3, and 92 % of the
    initial error lies in the direction excited 44 times less."""
    w, v = np.linalg.eigh(R.gramian(R.pick_place_continued, 0.0, 3.0))
    assert 30.0 < w[-1] / w[0] < 60.0  # measured 44.5
    strong, weak = v[:, -1] * np.sign(v[1, -1]), v[:, 0] * np.sign(v[0, 0])
    assert strong[1] > 0 and strong[0] < 0 and strong[2] < 0  # (−0.31, 0.80, −0.51)
    assert np.all(weak > 0)  # (0.75, 0.54, 0.39)
    pt0 = TH0 - R.THETA
    assert (weak @ pt0) ** 2 > 0.9 * (pt0 @ pt0)  # measured 0.922
    # removing only the strong component of p̃0 sends θ̂2 to 0.56 (from 2.5)
    assert (TH0 - (strong @ pt0) * strong)[1] < 1.0
