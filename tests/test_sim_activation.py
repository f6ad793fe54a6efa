"""bench.sim.activation: MuJoCo's RK4 and the exactly integrated activations (a dcmotor's
current, filterexact), checked against MuJoCo's own step and an independent DOP853 solution of
the RT robot's motor variant (eqs. 3.1-3.2 and 3.15, tests/oracles/rt_robot.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bench.sim import activation as A
from bench.sim.models import MJCF_DIR
from tests.oracles.rt_robot import integrate, rhs_motor

SCENE = MJCF_DIR / "rt_robot" / "scene_motor.xml"
FILTER = """<mujoco><worldbody><body><joint name="j" type="hinge"/><geom size="0.1" mass="1"/>
</body></worldbody><actuator>
<general joint="j" dyntype="filterexact" dynprm="0.04"/>
<general joint="j" dyntype="filter" dynprm="0.04"/>
</actuator></mujoco>"""


def _motor(h: float, integrator: str = "rk4") -> mujoco.MjModel:
    m = mujoco.MjModel.from_xml_path(str(SCENE))
    m.opt.timestep = h
    m.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    m.actuator_actearly[:] = 0
    return m


def test_mujocos_rk4_applies_the_exact_filter_factor_to_the_combined_derivative() -> None:
    """The engine behaviour the correction undoes (it fails if MuJoCo changes it): one RK4
    step of the current from a known state, the mechanics nearly frozen over 1 ms, lands on
    w0 + k τ (1 - e^{-h/τ}) with k the exact mean slope, not on the exact w(h)."""
    h, tau = 1e-3, 0.04  # τ = L/R = 1/25 (actuators_dcmotor.xml)
    m = _motor(h)
    d = mujoco.MjData(m)
    d.act[:], d.ctrl[:] = [0.2, 0.5], [10.0, 20.0]
    mujoco.mj_forward(m, d)
    w0 = d.act.copy()
    mujoco.mj_step(m, d)
    w_inf = d.ctrl / 25.0  # (u - K ω)/R with ω = 0 at the start
    exact = w_inf + (w0 - w_inf) * np.exp(-h / tau)
    k = (exact - w0) / h
    mujoco_rule = w0 + k * tau * -np.expm1(-h / tau)
    assert np.max(np.abs(d.act - exact)) > 5e-5  # MuJoCo's error: h²k/(2τ) ≈ 6e-5, 9e-5
    assert np.max(np.abs(d.act - mujoco_rule)) < 1e-7  # the ω the step builds up: ~3e-8


def test_the_scale_only_under_rk4_and_only_for_the_exact_activations() -> None:
    m = mujoco.MjModel.from_xml_string(FILTER)
    assert A.rk4_scale(m) is None  # Euler: MuJoCo's exact integral is right
    m.opt.integrator = A.RK4
    adr, fac = A.rk4_scale(m)
    assert adr.tolist() == [0]  # the filterexact, not the (Euler-stepped) filter
    h, tau = m.opt.timestep, 0.04
    assert fac[0] == pytest.approx(h / (tau * (1 - np.exp(-h / tau))), rel=1e-12)
    assert fac[0] - 1 == pytest.approx(h / (2 * tau), rel=0.01)  # the first-order gap
    assert A.rk4_scale(mujoco.MjModel.from_xml_path(str(MJCF_DIR / "rt_robot" / "scene.xml"))
                       ) is None  # no activation at all


def _open_loop(h: float, corrected: bool) -> np.ndarray:
    """The motor plant 1 s under a held voltage (1 ms periods); (r, φ, ṙ, φ̇, i_F, i_M)."""
    m = _motor(h)
    d = mujoco.MjData(m)
    jr, jp = m.joint("r").qposadr[0], m.joint("phi").qposadr[0]
    vr, vp = m.joint("r").dofadr[0], m.joint("phi").dofadr[0]
    d.qpos[jr] = 0.5
    mujoco.mj_forward(m, d)
    n = round(1e-3 / h)
    scale = A.rk4_scale(m)
    step = (A.corrected_steps(m, d, n, scale) if corrected
            else (lambda: mujoco.mj_step(m, d, n)))
    for k in range(1000):
        d.ctrl[:] = _voltage(k)
        step()
    return np.array([d.qpos[jr], d.qpos[jp], d.qvel[vr], d.qvel[vp], *d.act])


def _voltage(k: int) -> np.ndarray:
    t = k * 1e-3
    return np.array([60.0 * np.sin(2 * np.pi * t) + 20.0, 40.0 * np.cos(3.0 * t)])


def test_corrected_rk4_matches_an_independent_solution_of_eq_3_15() -> None:
    """MuJoCo's RK4 alone: the current off by 6e-3 A after 1 s, halving with the step (first
    order); corrected, the state agrees with DOP853 (rtol 1e-11) at 1 ms to 5e-11 in (q, q̇)
    and 2e-9 A in the current (RK4's own error; measured)."""
    tev = np.arange(1001) * 1e-3
    f = rhs_motor(lambda t: _voltage(min(int(t * 1e3 + 1e-9), 999)))
    ref = integrate(f, np.array([0.5, 0, 0, 0, 0, 0.0]), tev, breaks=tuple(tev[1:-1]))[-1]
    raw1, raw2 = (np.abs(_open_loop(h, False) - ref).max() for h in (1e-3, 5e-4))
    assert raw1 > 5e-3 and raw2 / raw1 == pytest.approx(0.5, abs=0.02)
    err = np.abs(_open_loop(1e-3, True) - ref)
    assert err[:4].max() < 1e-9 and err[4:].max() < 1e-8


def test_use_integrator_rk4_clears_actearly(run_scenario) -> None:
    from bench.robots.rt_robot import RTRobotPlant

    p = RTRobotPlant("motor", 1e-3)
    assert p.model.actuator_actearly.all()  # MuJoCo's default for a dcmotor
    shared = p.model
    p.use_integrator("rk4")
    assert not p.model.actuator_actearly.any() and shared.actuator_actearly.all()
    q = RTRobotPlant("motor", 1e-3)
    q.use_integrator("euler")
    assert q.model.actuator_actearly.all()  # a one-step scheme keeps it
