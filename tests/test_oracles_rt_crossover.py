"""Claim C1's crossover (report 91.044 §3.4.1) and chapter 3's control sampling against
independent loops (tests/oracles/rt_crossover.py; docs/crossover.md, docs/convergence.md).

Scenario ``rt-equivalent`` (RT robot, 0 % initial estimates, §3.3 gains; the plant by MuJoCo's
RK4 at the control period). WFW 91.044 says Kelly's errors are larger in the first ~0.5 s and
smaller afterwards. Measured (Kelly / Slotine-Li, RMS per coordinate (r, φ)):

============  ==================  =====================  ==================  =================
window [s]    continuous oracle   project (default,      project at 1 ms     scene's Euler
                                  0.25 ms)               (old default)       at 1 ms
============  ==================  =====================  ==================  =================
[0, 0.5)      1.287, 1.249        1.286, 1.245           1.284, 1.231        1.286, 1.247
[0.5, 1)      1.878, 2.360        1.872, 2.354           1.826, 2.354        1.781, 2.446
[1, 3]        0.221, 0.313        0.217, 0.279           0.211, 0.218        0.183, 0.635
[0.25, 0.5)   1.271, 0.776        1.270, 0.772           1.266, 0.748        1.267, 1.373
============  ==================  =====================  ==================  =================

At 1 ms the project is the sampled-data loop with converged physics: the same laws sampled at
1 ms with the plant integrated exactly over each period (``sampled(plant="exact")``) agree with
it to 6e-13. What is left against continuous time is the control sampling, first order in T_s
(the late deviation halves with T_s). At 1 ms it put Slotine-Li's late φ error 30 % above
continuous time; the scenarios' default T_s is the one the control-sampling study chose
(docs/convergence.md) so that every late-window error is within 10 % (asserted here at the
default read from the scenario, for rt-equivalent, rt-equivalent-b1 and rt-motor). The scene's
semi-implicit Euler at 1 ms (the default before docs/convergence.md) moved Kelly's late φ
error by +228 % and made the [0.25, 0.5) φ ratio 1.373; with converged physics it is 0.77, as
in continuous time.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.oracles import rt_crossover as X

T = 3.0  # rt-equivalent's duration [s]
#: V2's "larger": R > 1/0.95
LARGER = 1.0526315789473684


@pytest.fixture(scope="module")
def oracle():
    """The continuous loops on the 1-ms grid: (t, e_Kelly, e_Slotine-Li)."""
    k, s = X.kelly(T), X.slotine_li(T)
    return k["t"], k["e"], s["e"]


def _project(run_scenario, **over):
    """Both laws' runs of ``rt-equivalent`` with ``over``, on the 1-ms grid (every k-th sample
    where the control period is shorter)."""
    eps = []
    for c in ("kelly", "slotine_li"):
        ep = run_scenario("rt-equivalent", c, **over)
        assert ep.diverged is None
        eps.append(ep)
    k = round(1e-3 / float(eps[0].t[1] - eps[0].t[0]))
    return eps[0].t[::k], eps[0].error[::k], eps[1].error[::k]


@pytest.fixture(scope="module")
def project(run_scenario):
    """The project's two runs at the scenario's own settings (its default T_s, RK4 at T_s)."""
    return _project(run_scenario)


@pytest.fixture(scope="module")
def project_1ms(run_scenario):
    """Control and RK4 physics at 1 ms (the default before the control-sampling study)."""
    return _project(run_scenario, control_period=1e-3, physics_dt=1e-3)


@pytest.fixture(scope="module")
def project_euler(run_scenario):
    """Control at 1 ms with the scene file's semi-implicit Euler at 1 ms (the old physics)."""
    return _project(run_scenario, control_period=1e-3, physics_dt=1e-3, integrator="euler")


@pytest.fixture(scope="module")
def project_half(run_scenario):
    """Control at 0.5 ms (RK4 at 0.5 ms), on the 1-ms grid."""
    return _project(run_scenario, control_period=5e-4, physics_dt=5e-4)


def test_oracle_samples_the_project_grid(oracle, project) -> None:
    np.testing.assert_allclose(oracle[0], project[0], atol=1e-12)
    # both start on the path at rest with θ̂ = 0: the first error is zero
    assert np.max(np.abs(oracle[1][0])) < 1e-12 and np.max(np.abs(project[1][0])) < 1e-12


def test_project_is_the_sampled_loop_with_exact_physics(project_1ms) -> None:
    t, ek, es = project_1ms
    for e, c in ((ek, "kelly"), (es, "slotine_li")):
        s = X.sampled(c, T, plant="exact")
        np.testing.assert_allclose(s["t"], t, atol=1e-12)
        # measured 5.7e-13 (Kelly), 3.9e-13 (Slotine-Li): RK4 at 1 ms is the exact flow of
        # the plant under the held input to rounding; the scene's Euler is 3e-4 away
        assert np.max(np.abs(s["e"] - e)) < 1e-10


def test_scene_euler_is_the_semi_implicit_scheme(project_euler) -> None:
    _t, ek, es = project_euler
    for e, c in ((ek, "kelly"), (es, "slotine_li")):
        s = X.sampled(c, T)
        # measured ~1e-16: the replica of MuJoCo's Euler step
        assert np.max(np.abs(s["e"] - e)) < 1e-12


def _oracle_of(spec, controller: str) -> dict:
    """The continuous loop of ``controller`` with the scenario's gains, initial estimates and
    plant variant (the motor of eq. 3.15 for ``motor``), on the scenario's sample grid."""
    law = spec.laws[0]
    p, th0 = law.params, np.asarray(law.theta0, float)
    assert spec.robot.variant in ("equivalent", "motor")
    kw = {"theta0": th0, "dt": spec.timing.control_period, "motor": spec.robot.variant == "motor"}
    if controller == "kelly":
        g = X.KellyGains(kv=p.kv, kp=p.kp, lam=p.lam, gamma_inv=np.asarray(p.gamma_inv, float))
        return X.kelly(spec.timing.duration, g=g, **kw)
    g2 = X.SlotineLiGains(kd=np.asarray(p.kd, float), lam=p.Lambda,
                          gamma_inv=np.asarray(p.gamma_inv, float))
    return X.slotine_li(spec.timing.duration, g=g2, **kw)


def _late_rms(t, e):
    late = t >= 1.0 - 1e-12
    return np.sqrt(np.mean(e[late] ** 2, 0))


@pytest.mark.parametrize("scenario", ["rt-equivalent", "rt-equivalent-b1", "rt-motor"])
@pytest.mark.parametrize("controller", ["kelly", "slotine_li"])
def test_default_late_errors_agree_with_continuous_time(run_scenario, scenario,
                                                        controller) -> None:
    """The requirement (docs/convergence.md, "Chapter 3: the control sampling"): at the
    scenario's default settings every RMS error over t ≥ 1 s is within 10 % of the continuous
    loop. Measured at the default T_s = 0.25 ms (deviation r, φ): rt-equivalent Kelly −0.4 %,
    −5.8 %, Slotine-Li +1.4 %, +5.9 %; rt-equivalent-b1 Kelly −0.5 %, −6.0 %, Slotine-Li
    +1.3 %, +5.4 %; rt-motor Kelly +0.4 %, +0.7 %, Slotine-Li −0.0 %, −0.8 %."""
    from bench.experiments.scenarios import get_scenario

    spec = get_scenario(scenario).effective({}, controller)
    ep = run_scenario(scenario, controller)
    assert ep.diverged is None
    ref = _oracle_of(spec, controller)
    np.testing.assert_allclose(ep.t, ref["t"], atol=1e-12)
    np.testing.assert_allclose(_late_rms(ep.t, ep.error), _late_rms(ref["t"], ref["e"]),
                               rtol=0.10)


def test_the_coarser_rungs_missed_the_requirement(oracle, project_1ms, project_half,
                                                  project_euler) -> None:
    """Why the default T_s is neither 1 ms nor 0.5 ms (the rungs above 0.25 ms of the study):
    Slotine-Li's late φ error is 30 % above the continuous loop at 1 ms (0.617 against
    0.475 mrad; r +6.6 %) and 12.9 % above at 0.5 ms; Kelly's (+1.4 %, −9.6 %) was inside at
    1 ms. The scene's Euler at 1 ms gave Kelly (0.2149, 0.4874) mm/mrad: φ +228 %."""
    t = oracle[0]
    np.testing.assert_allclose(_late_rms(t, project_1ms[1]), _late_rms(t, oracle[1]), rtol=0.10)
    assert _late_rms(t, project_1ms[2])[1] > 1.25 * _late_rms(t, oracle[2])[1]
    assert _late_rms(t, project_half[2])[1] > 1.10 * _late_rms(t, oracle[2])[1]
    assert _late_rms(t, project_euler[1])[1] > 3.0 * _late_rms(t, oracle[1])[1]


def test_first_half_second_kelly_larger_and_agrees(oracle, project) -> None:
    ro = X.window_ratio(*oracle, 0.0, 0.5)
    rp = X.window_ratio(*project, 0.0, 0.5)
    # measured oracle (1.287, 1.249), project (1.286, 1.245); at 1 ms it was (1.284, 1.231)
    np.testing.assert_allclose(rp, ro, rtol=0.01)
    assert np.all(ro > LARGER) and np.all(rp > LARGER)


def test_second_half_second_kelly_still_larger(oracle, project, project_1ms,
                                               project_half) -> None:
    ro = X.window_ratio(*oracle, 0.5, 1.0)
    rp = X.window_ratio(*project, 0.5, 1.0)
    r1 = X.window_ratio(*project_1ms, 0.5, 1.0)
    rh = X.window_ratio(*project_half, 0.5, 1.0)
    # the source's "smaller after ~0.5 s" fails in continuous time as well: ×1.9, ×2.4
    assert np.all(ro > 1.5) and np.all(rp > 1.5)
    # measured deviation (r, φ): 2.8 %, 0.3 % at T_s = 1 ms; 0.9 %, 0.4 % at 0.5 ms;
    # 0.3 %, 0.2 % at the default 0.25 ms
    np.testing.assert_allclose(r1, ro, rtol=0.04)
    np.testing.assert_allclose(rh, ro, rtol=0.015)
    np.testing.assert_allclose(rp, ro, rtol=0.006)


def test_after_one_second_kelly_smaller(oracle, project, project_1ms, project_half) -> None:
    ro = X.window_ratio(*oracle, 1.0, T)
    rp = X.window_ratio(*project, 1.0, T)
    r1 = X.window_ratio(*project_1ms, 1.0, T)
    rh = X.window_ratio(*project_half, 1.0, T)
    # measured oracle (0.221, 0.313), T_s = 1 ms (0.211, 0.218), 0.5 ms (0.214, 0.251),
    # the default 0.25 ms (0.217, 0.279)
    assert np.all(ro < 0.5) and np.all(rp < 0.5) and np.all(r1 < 0.5) and np.all(rh < 0.5)
    # φ moves towards the continuous ratio as T_s falls (the control sampling)
    assert abs(rp[1] - ro[1]) < 0.75 * abs(rh[1] - ro[1]) < 0.75**2 * abs(r1[1] - ro[1])


def test_late_difference_is_the_control_sampling(oracle, project, project_1ms,
                                                 project_half) -> None:
    late = oracle[0] >= 1.0
    for j in (1, 2):  # Kelly, Slotine-Li
        d1 = np.max(np.abs(project_1ms[j] - oracle[j])[late], 0)
        d2 = np.max(np.abs(project_half[j] - oracle[j])[late], 0)
        d4 = np.max(np.abs(project[j] - oracle[j])[late], 0)
        # measured Kelly (0.14 mm, 0.18 mrad), Slotine-Li (0.33 mm, 0.66 mrad) at T_s = 1 ms;
        # Kelly (0.034, 0.044), Slotine-Li (0.072, 0.153) at the default 0.25 ms
        assert np.all(d1 < 1e-3) and np.all(d4 < 2e-4)
        np.testing.assert_allclose(d1 / d2, 2.0, rtol=0.12)  # first order in T_s
        assert np.all((3.5 < d1 / d4) & (d1 / d4 < 5.0))  # ×4 for a quarter of T_s


def test_phi_window_before_the_mark_fails_with_converged_physics(
        oracle, project, project_1ms, project_euler) -> None:
    # C1's local check "RMS φ-error over [0.25, 0.5) s, Kelly / Slotine-Li > 1/0.95": measured
    # oracle 0.776, project 0.772 (0.748 at 1 ms); only the scene's Euler at 1 ms passed it
    # (1.373)
    ro = X.window_ratio(*oracle, 0.25, 0.5)[1]
    rp = X.window_ratio(*project, 0.25, 0.5)[1]
    r1 = X.window_ratio(*project_1ms, 0.25, 0.5)[1]
    re = X.window_ratio(*project_euler, 0.25, 0.5)[1]
    assert ro < 0.9 and rp < 0.9 and r1 < 0.9 < LARGER < re
    assert rp == pytest.approx(ro, rel=0.01) and r1 == pytest.approx(ro, rel=0.05)
    # r there: 20 mm errors, no such effect (1.271 vs 1.270)
    assert X.window_ratio(*oracle, 0.25, 0.5)[0] == pytest.approx(
        X.window_ratio(*project, 0.25, 0.5)[0], rel=0.005)


def test_crossover_near_one_second_not_half(oracle, project) -> None:
    co, ro = X.running_ratio(*oracle)
    cp, rp = X.running_ratio(*project)
    for j in (0, 1):
        to = X.first_below(co, ro[:, j], after=0.5)
        tp = X.first_below(cp, rp[:, j], after=0.5)
        # measured r 0.865 / 0.859 s, φ 1.076 / 1.047 s (oracle / project; at 1 ms the
        # project's were 0.840, 0.988 s)
        assert to is not None and tp is not None
        assert 0.8 < to < 1.1 and 0.8 < tp < 1.1
        assert abs(to - tp) < 0.05
        # up to the crossing the ratio stays above 1 from 0.5 s (Kelly larger)
        m = (co >= 0.5) & (co < min(to, tp) - 1e-9)
        assert np.all(ro[m, j] >= 1.0) and np.all(rp[m, j] >= 1.0)
    # in the oracle r then stays below 1 to the end; φ after one excursion at the 2-s stroke
    # reversal (both φ errors < 0.05 mrad there)
    assert X.crossover(co, ro[:, 0], 0.5) == pytest.approx(X.first_below(co, ro[:, 0], 0.5))
    t_phi = X.crossover(co, ro[:, 1], 0.5)
    assert t_phi is not None and 2.0 < t_phi < 2.2


def test_running_ratio_equals_window_ratio(oracle) -> None:
    t, ek, es = oracle
    c, r = X.running_ratio(t, ek, es, width=0.25)
    i = int(np.argmin(np.abs(c - 0.625)))
    np.testing.assert_allclose(r[i], X.window_ratio(t, ek, es, 0.5, 0.75), rtol=1e-12)
