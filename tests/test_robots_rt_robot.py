"""MuJoCo's RT robot (mjcf/rt_robot) against the analytic model of report 91.044, chapter 3.

Rigid body: eqs. 3.1–3.2 (H22 = θ3 − 2θ2 r + θ1 r², errata E1; Christoffel C of App. A).
Motor variant: eq. 3.15 (MuJoCo ``dcmotor``). Friction variant: eqs. 3.16–3.18 (MuJoCo
``frictionloss`` + ``damping`` on a fixed tendon of r: a soft constraint, see the tolerances).

MuJoCo orders the coordinates (φ, r); everything here is mapped to the report's (r, φ).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bench.sim.models import MJCF_DIR, load_model
from tests.oracles import rt_robot as A

RT_DIR = MJCF_DIR / "rt_robot"
SCENES = ("scene.xml", "scene_motor.xml", "scene_motor_friction.xml")


def _load(scene: str, dt: float | None = None) -> mujoco.MjModel:
    """The scene as the harness loads it (the friction's time constant fixed at the scene's)."""
    return load_model(RT_DIR / scene, 0.001 if dt is None else dt, fixed_friction=True)


def _index(m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """qpos and dof addresses of (r, φ)."""
    jr, jp = m.joint("r").id, m.joint("phi").id
    return (np.array([m.jnt_qposadr[jr], m.jnt_qposadr[jp]]),
            np.array([m.jnt_dofadr[jr], m.jnt_dofadr[jp]]))


def _random_states(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = rng.uniform([-1.5, -np.pi], [1.5, np.pi])  # r on both sides of the axis
        qd = rng.uniform(-3.0, 3.0, 2)
        tau = rng.uniform(-50.0, 50.0, 2)
        yield q, qd, tau


# --- rigid-body terms on random states -----------------------------------------------------
@pytest.mark.parametrize("scene", SCENES)
def test_mass_matrix_is_eq_3_2(scene):
    """mj_fullM == H(q) of eq. 3.2 in every variant (actuators/tendons add no inertia)."""
    m = _load(scene)
    d = mujoco.MjData(m)
    qi, vi = _index(m)
    M = np.zeros((m.nv, m.nv))
    worst = 0.0
    for q, qd, _ in _random_states(200):
        d.qpos[qi], d.qvel[vi] = q, qd
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        worst = max(worst, np.abs(M[np.ix_(vi, vi)] - A.H(q)).max())
    # entries up to θ3 + 2θ2·1.5 + θ1·1.5² ≈ 57 kg m²; measured 1.4e-14 (rounding of the MJCF's
    # 17-digit inertial numbers and of the composite inertia): 1e-11 is still rounding level.
    assert worst < 1e-11


def test_bias_forces_are_christoffel_C_qdot():
    """d.qfrc_bias == C(q, q̇) q̇ of App. A (the typo-free form written out in 3.1–3.2)."""
    m = _load("scene.xml")
    d = mujoco.MjData(m)
    qi, vi = _index(m)
    worst = 0.0
    for q, qd, _ in _random_states(200, seed=1):
        d.qpos[qi], d.qvel[vi] = q, qd
        mujoco.mj_forward(m, d)
        b = d.qfrc_bias[vi]
        # both the explicit (3.1–3.2) and the matrix (App. A) form
        worst = max(worst, np.abs(b - A.bias(q, qd)).max(), np.abs(b - A.C(q, qd) @ qd).max())
    # terms up to |θ1 r − θ2| q̇² ≈ 30·9 ≈ 270 N; measured 8.5e-14 (rounding): bound 1e-10
    assert worst < 1e-10


def test_forward_dynamics_matches_analytic():
    """d.qacc == H⁻¹(τ − C q̇) under the ideal actuators (ctrl = (F, M), report order)."""
    m = _load("scene.xml")
    d = mujoco.MjData(m)
    qi, vi = _index(m)
    worst = 0.0
    for q, qd, tau in _random_states(200, seed=2):
        d.qpos[qi], d.qvel[vi], d.ctrl[:] = q, qd, tau
        mujoco.mj_forward(m, d)
        worst = max(worst, np.abs(d.qacc[vi] - A.forward_dynamics(q, qd, tau)).max())
    # accelerations up to ~30 m/s²; measured 5e-15: bound 1e-11
    assert worst < 1e-11


def test_christoffel_C_makes_Hdot_minus_2C_skew():
    """The analytic reference itself: Ḣ − 2C is skew-symmetric (what Slotine-Li needs)."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        q, qd = rng.uniform(-1.5, 1.5, 2), rng.uniform(-3, 3, 2)
        h = 1e-6
        Hdot = (A.H(q + h * qd) - A.H(q - h * qd)) / (2 * h)  # dH/dt along q̇ (H has no φ)
        S = Hdot - 2.0 * A.C(q, qd)
        np.testing.assert_allclose(S + S.T, 0.0, atol=1e-7)  # central difference error ~h²


# --- open-loop trajectories -----------------------------------------------------------------
def _rollout(m: mujoco.MjModel, x0: np.ndarray, u_fn, T: float, every_s: float,
             offset: float, act0: np.ndarray | None = None) -> np.ndarray:
    """Step ``m`` with ctrl = u_fn((k + offset) dt) held over step k; sample every ``every_s``.

    Returns rows (r, φ, ṙ, φ̇[, act...]) on the grid ``j * every_s``.
    """
    d = mujoco.MjData(m)
    qi, vi = _index(m)
    d.qpos[qi], d.qvel[vi] = x0[:2], x0[2:4]
    if act0 is not None:
        d.act[:] = act0
    dt = m.opt.timestep
    N, every = round(T / dt), round(every_s / dt)
    rows = []
    for k in range(N + 1):
        if k % every == 0:
            rows.append(np.concatenate([d.qpos[qi], d.qvel[vi], d.act]))
        if k == N:
            break
        d.ctrl[:] = u_fn((k + offset) * dt)
        mujoco.mj_step(m, d)
        assert all(w.number == 0 for w in d.warning)
    return np.array(rows)


def _force(t: float) -> np.ndarray:
    return np.array([15.0 * np.sin(3.0 * t), 10.0 * np.cos(2.0 * t)])  # (F [N], M [N m])


X0_RIGID = np.array([0.5, 0.0, 0.0, 1.0])  # r = 0.5 m, φ̇ = 1 rad/s: centrifugal + Coriolis
T_OPEN = 2.0
GRID = np.linspace(0.0, T_OPEN, 201)


@pytest.fixture(scope="module")
def rigid_reference() -> np.ndarray:
    return A.integrate(A.rhs_rigid(_force), X0_RIGID, GRID)


def test_open_loop_euler_is_first_order(rigid_reference):
    """Default integrator (semi-implicit Euler, 1 ms) vs solve_ivp of 3.1–3.2 under F(t), M(t).

    Input sampled at the start of each step (what a zero-order hold does). The global error of
    semi-implicit Euler is O(dt): measured max |Δx| at 1 ms = 1.5e-3 (r [m]), 7.1e-4 (φ [rad]),
    1.7e-3 (ṙ), 1.5e-3 (φ̇) on a trajectory with |r| ≤ 2 m, |ṙ| ≤ 1.2 m/s, |φ̇| ≤ 1.5 rad/s;
    halving dt halves it (measured ratio 0.50). Bounds: 3× the measured error, ratio 1/2 ± 10 %.
    """
    errs = {}
    for dt in (1e-3, 5e-4):
        X = _rollout(_load("scene.xml", dt), X0_RIGID, _force, T_OPEN, 0.01, offset=0.0)
        errs[dt] = np.abs(X - rigid_reference).max(0)
    e1, e2 = errs[1e-3], errs[5e-4]
    assert np.all(e1 < 3.0 * np.array([1.5e-3, 7.1e-4, 1.7e-3, 1.5e-3])), e1
    np.testing.assert_allclose(e2 / e1, 0.5, rtol=0.1)


def test_open_loop_rk4_converges_to_solve_ivp(rigid_reference):
    """The same model with MuJoCo's RK4 and the input held at the step midpoint: O(dt²).

    This separates the model (exact) from the integrator: measured 2.7e-7 at 1 ms, ratio
    0.25 at 0.5 ms. Bounds: 1e-6 (3.6×), ratio in (0.2, 0.3).
    """
    errs = {}
    for dt in (1e-3, 5e-4):
        m = _load("scene.xml", dt)
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        X = _rollout(m, X0_RIGID, _force, T_OPEN, 0.01, offset=0.5)
        errs[dt] = np.abs(X - rigid_reference).max()
    assert errs[1e-3] < 1e-6
    assert 0.2 < errs[5e-4] / errs[1e-3] < 0.3


# --- motor variant (eq. 3.15) --------------------------------------------------------------
def test_dcmotor_act_dot_is_eq_3_15():
    """d.act (the motor torque T_e = k_t i, k_t = 1) obeys eq. 3.15 on random states.

    Ṫe = −(ra/la) Te − (ke kt/la) ω + (kt/la) u_r with ra = 25, la = ke = kt = 1, ω = joint
    velocity (gear 1). MuJoCo integrates the current exactly over a step with ω and u frozen
    (and, actearly, applies the end-of-step torque in that step): both are checked exactly.
    """
    m = _load("scene_motor.xml")
    d = mujoco.MjData(m)
    qi, vi = _index(m)
    dt = m.opt.timestep
    rng = np.random.default_rng(4)
    e = np.exp(-A.RA / A.LA * dt)
    for _ in range(100):
        q, w = rng.uniform(-1.5, 1.5, 2), rng.uniform(-3, 3, 2)
        te, u = rng.uniform(-5, 5, 2), rng.uniform(-150, 150, 2)
        d.qpos[qi], d.qvel[vi], d.act[:], d.ctrl[:] = q, w, te, u  # act, ctrl: (F, M) order
        mujoco.mj_forward(m, d)
        rhs = -(A.RA / A.LA) * te - (A.KE * A.KT / A.LA) * w + (A.KT / A.LA) * u
        np.testing.assert_allclose(d.act_dot, rhs, rtol=1e-12, atol=1e-11)
        te_next = e * te + (1.0 - e) * (A.KT / A.RA) * (u - A.KE * w)  # exact over the step
        np.testing.assert_allclose(d.actuator_force, te_next, rtol=1e-12, atol=1e-12)
        mujoco.mj_step(m, d)
        np.testing.assert_allclose(d.act, te_next, rtol=1e-12, atol=1e-12)


def _voltage(t: float) -> np.ndarray:
    return np.array([200.0 * np.sin(3.0 * t), 100.0 * np.cos(2.0 * t) + 50.0])  # u_r [V]


def test_motor_variant_trajectory_vs_ode():
    """scene_motor under voltages u_r(t) vs solve_ivp of (3.1, 3.2, 3.15), 6 states.

    Input at the step midpoint (second order for the exactly-integrated motor current).
    Measured at 1 ms: |Δ(r, φ, ṙ, φ̇)| ≤ (3.8, 4.8, 2.7, 4.1)e-4, |ΔTe| ≤ (5.0, 1.5)e-5 (torques
    up to 8 N); at 0.5 ms the states halve (Euler, O(dt)) and Te quarters. Bounds 3×.
    """
    x0 = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
    grid = np.linspace(0.0, 2.0, 201)
    ref = A.integrate(A.rhs_motor(_voltage), x0, grid)
    errs = {}
    for dt in (1e-3, 5e-4):
        X = _rollout(_load("scene_motor.xml", dt), x0, _voltage, 2.0, 0.01, offset=0.5)
        errs[dt] = np.abs(X - ref).max(0)
    e1, e2 = errs[1e-3], errs[5e-4]
    assert np.all(e1 < 3.0 * np.array([3.8e-4, 4.8e-4, 2.7e-4, 4.1e-4, 5.0e-5, 1.5e-5])), e1
    np.testing.assert_allclose(e2[:4] / e1[:4], 0.5, rtol=0.15)
    assert np.all(e2[4:] / e1[4:] < 0.35)  # second order in Te (measured 0.25, 0.22)


# --- friction variant (eqs. 3.16–3.18) -----------------------------------------------------
def _friction_plant(dt: float = 0.001) -> mujoco.MjModel:
    """scene_motor_friction with the motors switched off, so a force can be applied directly."""
    m = _load("scene_motor_friction.xml", dt)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION
    return m


def _push(m: mujoco.MjModel, F: float, r0: float, rd0: float, T: float):
    """Apply F on r (φ at rest: no coupling); return (t, qacc_r, analytic acc, ṙ, r) per step."""
    d = mujoco.MjData(m)
    qi, vi = _index(m)
    d.qpos[qi[0]], d.qvel[vi[0]] = r0, rd0
    dt = m.opt.timestep
    rows = []
    for k in range(round(T / dt)):
        d.qfrc_applied[vi[0]] = F
        mujoco.mj_forward(m, d)
        rd = d.qvel[vi[0]]
        a_an = A.forward_dynamics(d.qpos[qi], d.qvel[vi], np.array([F, 0.0]),
                                  f_ext=A.friction_force(d.qvel[vi]))[0]
        rows.append((k * dt, d.qacc[vi[0]], a_an, rd, d.qpos[qi[0]]))
        mujoco.mj_step(m, d)
        assert all(w.number == 0 for w in d.warning)
    return np.array(rows).T, d


@pytest.mark.parametrize("F", [40.0, -40.0, 15.0])
def test_friction_sliding_matches_coulomb_plus_viscous(F):
    """Sliding under |F| > θ4 = 10 N: r̈ = (F − 10 sign ṙ − 5 ṙ)/θ1, ṙ(t) exponential.

    While sliding, MuJoCo's friction-loss constraint force saturates at exactly the friction
    loss, so the acceleration is the sign() model to rounding (measured 7e-16; bound 1e-12).
    The velocity follows ṙ∞ + (ṙ0 − ṙ∞) e^{−θ5 t/θ1}, ṙ∞ = (F − 10 sign F)/5, to the O(dt) of
    Euler with implicit damping: measured 2.2e-4 m/s (|F| = 40), 2e-5 (F = 15); bound 7e-4.
    """
    s = np.sign(F)
    (t, acc, acc_an, rd, _), _ = _push(_friction_plant(), F, 0.5, 0.5 * s, 1.0)
    assert np.all(np.sign(rd) == s)  # it slid throughout
    np.testing.assert_allclose(acc, acc_an, rtol=0, atol=1e-12)
    vinf = (F - 10.0 * s) / 5.0
    v_an = vinf + (0.5 * s - vinf) * np.exp(-5.0 * t / 15.0)
    assert np.abs(rd - v_an).max() < 7e-4


@pytest.mark.parametrize("F", [5.0, 9.0, 9.9])
def test_friction_sub_static_force_sticks(F):
    """|F| < θ4 from rest: the sign() model does not move; the soft constraint creeps.

    Measured creep over 1 s: 3.4e-6 m (5 N) … 6.7e-6 m (9.9 N), a creep velocity ≈ 7e-7 F m/s.
    Bound 2e-5 m and 2e-5 m/s (3×). The settings of engine notes M3 (solreffriction = 2·dt,
    solimpfriction 0.99 0.999) matter: MuJoCo's defaults creep ≈ 100× more (measured 3.5e-4 m
    at 5 N); the test asserts at least 30×.
    """
    m = _friction_plant()
    qi, vi = _index(m)
    _, d = _push(m, F, 0.5, 0.0, 1.0)
    creep = abs(d.qpos[qi[0]] - 0.5)
    assert creep < 2e-5
    assert abs(d.qvel[vi[0]]) < 2e-5
    m_def = _friction_plant()
    m_def.tendon_solref_fri[:] = (0.02, 1.0)  # MuJoCo's default friction solref / solimp
    m_def.tendon_solimp_fri[:, :3] = (0.9, 0.95, 0.001)
    _, d_def = _push(m_def, F, 0.5, 0.0, 1.0)
    assert abs(d_def.qpos[qi[0]] - 0.5) > 30.0 * creep


def test_friction_coasting_stops_where_the_sign_model_stops():
    """From ṙ0 = 0.5 m/s with F = 0: ṙ = −2 + 2.5 e^{−t/3} until ṙ = 0, then at rest.

    Stop at t* = 3 ln(5/4) = 0.669 s, r* = r0 − 2t* + 7.5(1 − e^{−t*/3}) = r0 + 0.1611 m. Measured
    |Δr*| = 2.8e-4 m at 1 ms (O(dt): 1.4e-4 at 0.5 ms) and |ṙ| ~ 1e-14 after the stop. Bounds:
    1e-3 m; |ṙ| < 1e-6 m/s from t* + 20 ms on (the sign() model sticks: no creep without force).
    """
    tstar = 3.0 * np.log(2.5 / 2.0)
    rstar = -2.0 * tstar + 7.5 * (1.0 - np.exp(-tstar / 3.0))
    (t, _, _, rd, r), _ = _push(_friction_plant(), 0.0, 0.0, 0.5, 1.5)
    assert abs(r[-1] - rstar) < 1e-3
    assert np.abs(rd[t > tstar + 0.02]).max() < 1e-6
    assert np.all(rd[t < tstar - 0.02] > 0.0)  # still sliding before the stop


def test_motor_friction_variant_vs_ode_while_sliding():
    """The full scene_motor_friction (voltages in) vs solve_ivp of (3.1, 3.2, 3.15–3.18).

    ṙ stays > 0 (u_F ≈ 500 V keeps T_e ≈ 20 N > θ4 + θ5 ṙ), so sign(ṙ) is constant and the
    ODE smooth. Measured at 1 ms: |Δ(r, φ, ṙ, φ̇)| ≤ (4.3, 4.6, 1.8, 4.4)e-4, |ΔTe| ≤ (2.8,
    0.6)e-5: the same O(dt) as without friction (the saturated friction constraint adds
    nothing). Bounds 3×, and first order at 0.5 ms.
    """
    def u_fn(t):
        return np.array([500.0 + 100.0 * np.sin(3.0 * t), 100.0 * np.cos(2.0 * t) + 50.0])

    x0 = np.array([0.3, 0.0, 0.5, 0.0, 20.0, 0.0])
    grid = np.linspace(0.0, 1.0, 101)
    ref = A.integrate(A.rhs_motor(u_fn, friction=True), x0, grid)
    assert ref[:, 2].min() > 0.1
    errs = {}
    for dt in (1e-3, 5e-4):
        X = _rollout(_load("scene_motor_friction.xml", dt), x0[:4], u_fn, 1.0, 0.01,
                     offset=0.5, act0=x0[4:])
        errs[dt] = np.abs(X - ref).max(0)
    e1, e2 = errs[1e-3], errs[5e-4]
    assert np.all(e1 < 3.0 * np.array([4.3e-4, 4.6e-4, 1.8e-4, 4.4e-4, 2.8e-5, 0.7e-5])), e1
    np.testing.assert_allclose(e2[:4] / e1[:4], 0.5, rtol=0.15)
