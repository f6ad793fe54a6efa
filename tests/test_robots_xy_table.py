"""The XY-table MJCF (mjcf/xy_table) against its analytic reference (appendix C of 91.044).

Coordinates: the engine's ``qpos`` is ``(x2, alpha, y)`` (flexible) or ``(x, y)`` (rigid); the
report's are the wheel angles ``(phi1, phi2, phi3)``. The map is linear with the constant
Jacobian ``A`` (``oracles.xy_table.coordinate_jacobian``), so ``M_phi = A^T M_q A`` and ``h_phi = A^T h_q``
hold exactly.

What C.1 drops (derived from the kinetic energy of the tilting y-slideway, point masses):
the engine's mass matrix in (x2, alpha, y) has ``M_x,alpha = (m_y l/2 + m_e y) cos(alpha) + ...``
and ``M_x,y = m_e sin(alpha)``; C.1 takes cos = 1, sin = alpha. Hence, in wheel angles,

* ``M12 - M12_C1 = (r_x^2/b)(m_y l/2 + m_e y)(cos(alpha) - 1)``, ``M22``: -2 times that,
  ``M23 - M23_C1 = m_e r_x r_y (sin(alpha) - alpha)``; ``M11, M13 = 0, M33`` exact. All
  ``O(alpha^2)``: |error| <= alpha^2 r_x^2 (m_y l/(2b) + m_e y/b) (c = 1).
* ``h2 - h2_C1 = -r_x (m_y l/2 + m_e y) sin(alpha) alpha'^2
  + 2 m_e r_x y' alpha' (cos(alpha) - 1)``: C.1 drops a centrifugal term of ``O(alpha)``;
  ``h1`` and ``h3`` are exact.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from bench.robots.xy_table_values import THETA_REPORT, XYTableParams
from bench.sim.models import MJCF_DIR
from tests.oracles import xy_table as X

MJCF = MJCF_DIR / "xy_table"
P = XYTableParams()
A_FLEX = X.coordinate_jacobian(P)
A_RIGID = X.coordinate_jacobian(P, rigid=True)
#: the control bandwidth of §4.2 [rad/s]
OMEGA0 = 10.0
#: the alpha range of the random states [rad]; the §4.2 paths reach |alpha| ~ 0.02
ALPHA_MAX = 0.03


def _load(name: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_path(str(MJCF / name))
    return m, mujoco.MjData(m)


def _full_m(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M


def _random_flex_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Engine (qpos, qvel) with |alpha| <= ALPHA_MAX and wheel speeds up to 200 rad/s."""
    qpos = np.array(
        [rng.uniform(0.0, 1.3), rng.uniform(-ALPHA_MAX, ALPHA_MAX), rng.uniform(0.05, 1.15)]
    )
    return qpos, A_FLEX @ rng.uniform(-200.0, 200.0, 3)


def _phi_state(m: mujoco.MjModel, d: mujoco.MjData, qpos, qvel, A):
    """M, h (bias minus passive: Coriolis + spring) in wheel angles after mj_forward."""
    d.qpos[:], d.qvel[:] = qpos, qvel
    d.ctrl[:] = 0.0
    mujoco.mj_forward(m, d)
    return A.T @ _full_m(m, d) @ A, A.T @ (d.qfrc_bias - d.qfrc_passive)


# ------------------------------------------------------------------ parameters and C.2


def test_lumped_values_exact() -> None:
    got = (P.theta1, P.theta2, P.theta3, P.theta4)
    np.testing.assert_allclose(got, THETA_REPORT, rtol=1e-12, atol=0)
    np.testing.assert_allclose(P.theta, [2.34e-3, 2.80e-4, 0.40, 0.02], rtol=1e-12, atol=0)
    # the recommended radii: theta1/r_x^2 and theta2/r_y^2 are chapter 5's 46.5 kg and 4.3 kg
    assert P.theta1 / P.r_x**2 == pytest.approx(46.5, rel=1e-12)
    assert P.theta2 / P.r_y**2 == pytest.approx(4.3, rel=1e-12)
    assert P.r_x == pytest.approx(7.094e-3, abs=1e-6) and P.r_y == pytest.approx(8.069e-3, abs=1e-6)
    # every individual value is physical (positive) and J2 is the report's 0
    assert min(P.m1, P.m2, P.m_y, P.m_e, P.J1, P.J3, P.W1, P.W2, P.W3, P.k, P.b, P.l) > 0
    assert P.J2 == 0.0
    np.testing.assert_array_equal(X.analytic_c2(P), np.diag([P.theta1, P.theta2]))


def test_mjcf_values_are_the_params() -> None:
    # the numbers written into the MJCF are those of XYTableParams
    m, _ = _load("xy_table.xml")
    assert m.body("x_slide_2").mass[0] == P.m2
    assert m.body("y_slideway").mass[0] == P.m_y
    assert m.body("end_effector").mass[0] == P.m_e
    np.testing.assert_allclose(m.body("y_slideway").ipos, [0, P.l / 2, 0], rtol=1e-15)
    assert m.body("y_slideway").inertia[2] == pytest.approx(P.m_y * P.l**2 / 12, rel=1e-15)
    assert m.tendon_armature[m.tendon("phi1").id] == pytest.approx(
        P.J1 + P.m1 * P.r_x**2, rel=1e-15
    )
    assert m.tendon_armature[m.tendon("phi2").id] == P.J2
    assert m.tendon_armature[m.tendon("phi3").id] == pytest.approx(P.J3, rel=1e-15)
    fl = [m.tendon_frictionloss[m.tendon(f"phi{i}").id] for i in (1, 2, 3)]
    np.testing.assert_allclose(fl, [P.W1, P.W2, P.W3], rtol=1e-15)
    mr, _ = _load("xy_table_rigid.xml")
    assert mr.body("x_slide_1").mass[0] == P.m1
    assert mr.tendon_armature[mr.tendon("phi1").id] == pytest.approx(P.J1 + P.J2, rel=1e-15)
    for model in (m, mr):
        assert model.opt.timestep == 0.001
        fric = model.tendon_frictionloss > 0
        np.testing.assert_array_equal(model.tendon_solref_fri[fric], [[0.002, 1.0]] * fric.sum())
        np.testing.assert_array_equal(
            model.tendon_solimp_fri[fric, :3], [[0.99, 0.999, 0.001]] * fric.sum()
        )


def test_rigid_mujoco_mass_matrix_recovers_lumped_values() -> None:
    m, d = _load("scene_rigid.xml")
    assert m.nq == m.nv == 2
    rng = np.random.default_rng(1)
    for _ in range(20):
        qpos = np.array([rng.uniform(0.0, 1.3), rng.uniform(0.05, 1.15)])
        qvel = A_RIGID @ rng.uniform(-200.0, 200.0, 2)
        M, h = _phi_state(m, d, qpos, qvel, A_RIGID)
        np.testing.assert_allclose(np.diag(M), THETA_REPORT[:2], rtol=1e-12, atol=0)
        assert abs(M[0, 1]) <= 1e-15 * P.theta1
        np.testing.assert_allclose(M, X.analytic_c2(P), rtol=0, atol=1e-12 * P.theta1)
        assert np.abs(h).max() <= 1e-12  # no Coriolis, no spring, no gravity (eq. C.2)
    # the friction levels theta3 = W1 + W2, theta4 = W3 as tendon friction loss [N m]
    fl = {m.tendon(i).name: m.tendon_frictionloss[i] for i in range(m.ntendon)}
    assert fl["phi1"] == pytest.approx(THETA_REPORT[2], rel=1e-15)
    assert fl["phi3"] == pytest.approx(THETA_REPORT[3], rel=1e-15)


def test_flexible_locked_wheels_give_c2_at_alpha_zero() -> None:
    # phi1 = phi2: S maps (phi1, phi3) -> (phi1, phi2, phi3); at alpha = 0 C.1 reduces to C.2
    m, d = _load("scene.xml")
    S = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    rng = np.random.default_rng(2)
    for _ in range(20):
        qpos = np.array([rng.uniform(0.0, 1.3), 0.0, rng.uniform(0.05, 1.15)])
        M, _ = _phi_state(m, d, qpos, np.zeros(3), A_FLEX)
        np.testing.assert_allclose(S.T @ M @ S, X.analytic_c2(P), rtol=0, atol=1e-12 * P.theta1)
    fl = {m.tendon(i).name: m.tendon_frictionloss[i] for i in range(m.ntendon)}
    assert fl["phi1"] + fl["phi2"] == pytest.approx(THETA_REPORT[2], rel=1e-15)
    assert fl["phi3"] == pytest.approx(THETA_REPORT[3], rel=1e-15)


# ------------------------------------------------------------------ flexible plant vs C.1


def test_flexible_mass_matrix_against_c1() -> None:
    m, d = _load("scene.xml")
    rng = np.random.default_rng(3)
    ratios = []
    for i in range(200):
        qpos, qvel = _random_flex_state(rng)
        if i == 0:
            qpos[1] = 0.0  # C.1 is exact at alpha = 0
        M, _ = _phi_state(m, d, qpos, qvel, A_FLEX)
        phi, phid = X.phi_from_qpos(P, qpos), X.phid_from_qvel(P, qvel)
        Mc, _ = X.analytic_c1(P, phi, phid)
        alpha, y = qpos[1], qpos[2]
        # derived bound of the dropped cos/sin terms (c = 1), plus rounding 1e-12 of the scale
        bound = alpha**2 * P.r_x**2 * (P.m_y * P.l / (2 * P.b) + P.m_e * y / P.b)
        err = np.abs(M - Mc)
        assert err.max() <= bound + 1e-12 * P.theta1, (qpos, err, bound)
        assert abs(M[0, 2]) <= 1e-14 * P.theta1  # M13 = 0 holds exactly for the tilting beam
        if abs(alpha) > 0.01:
            ratios.append(err[1, 1] / bound)
    # the bound is sharp: the M22 discrepancy is 2(1 - cos alpha)/alpha^2 ~ 1 of it
    assert min(ratios) > 0.999 and max(ratios) <= 1.0 + 1e-6


def test_flexible_bias_forces_against_c1() -> None:
    m, d = _load("scene.xml")
    rng = np.random.default_rng(4)
    for _ in range(200):
        qpos, qvel = _random_flex_state(rng)
        _, h = _phi_state(m, d, qpos, qvel, A_FLEX)
        phi, phid = X.phi_from_qpos(P, qpos), X.phid_from_qvel(P, qvel)
        _, hc = X.analytic_c1(P, phi, phid)
        alpha, y = qpos[1], qpos[2]
        alphad, yd = qvel[1], qvel[2]
        scale = np.abs(hc).max()
        # h1 (Coriolis + spring) and h3 (centrifugal) are exact
        assert abs(h[0] - hc[0]) <= 1e-12 * scale
        assert abs(h[2] - hc[2]) <= 1e-12 * scale
        # h2: C.1 drops -r_x (m_y l/2 + m_e y) sin(alpha) alpha'^2 (O(alpha)) and takes cos = 1
        # in 2 m_e r_x y' alpha' (cos(alpha) - y/b): bound |alpha| (...) alpha'^2 + alpha^2 (...)
        bound = abs(alpha) * P.r_x * (
            P.m_y * P.l / 2 + P.m_e * y
        ) * alphad**2 + alpha**2 * P.m_e * P.r_x * abs(yd * alphad)
        assert abs(h[1] - hc[1]) <= bound * (1 + 1e-9) + 1e-12 * scale
        # and with the derived terms added back the engine matches to rounding
        h2 = (
            hc[1]
            - P.r_x * (P.m_y * P.l / 2 + P.m_e * y) * math.sin(alpha) * alphad**2
            + 2 * P.m_e * P.r_x * yd * alphad * (math.cos(alpha) - 1)
        )
        assert abs(h[1] - h2) <= 1e-12 * scale


def test_gravity_does_not_enter_the_joint_dynamics() -> None:
    # gravity is left on (MuJoCo default); the table is horizontal, so at rest qfrc_bias = 0
    for name in ("scene.xml", "scene_rigid.xml", "controller_model.xml"):
        m, d = _load(name)
        assert m.opt.gravity[2] == pytest.approx(-9.81)
        rng = np.random.default_rng(5)
        for _ in range(10):
            d.qpos[:] = m.qpos0
            if name == "scene.xml":
                d.qpos[1] = rng.uniform(-ALPHA_MAX, ALPHA_MAX)
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
            assert np.abs(d.qfrc_bias).max() <= 1e-12


def test_spring_force_is_k_times_wheel_difference() -> None:
    m, d = _load("scene.xml")
    rng = np.random.default_rng(6)
    spring = m.tendon("torsion_spring").id
    for _ in range(50):
        qpos, qvel = _random_flex_state(rng)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_forward(m, d)
        p1, p2, _ = X.phi_from_qpos(P, qpos)
        tau = A_FLEX.T @ d.qfrc_passive  # passive force in wheel angles [N m]
        expected = np.array([-P.k * (p1 - p2), P.k * (p1 - p2), 0.0])
        np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(A_FLEX.T @ d.qfrc_spring, expected, rtol=1e-12, atol=1e-15)
        assert d.ten_length[spring] == pytest.approx(p1 - p2, rel=1e-12, abs=1e-15)
    assert m.tendon_stiffness[spring] == P.k


def test_actuators_apply_wheel_torques() -> None:
    for name, A in (("scene.xml", A_FLEX), ("scene_rigid.xml", A_RIGID)):
        m, d = _load(name)
        assert [m.actuator(i).name for i in range(m.nu)] == ["T1", "T3"]
        d.qpos[:] = m.qpos0
        if name == "scene.xml":
            d.qpos[1] = 0.02
        d.ctrl[:] = [1.3, -0.7]
        mujoco.mj_forward(m, d)
        tau = A.T @ d.qfrc_actuator
        expected = [1.3, 0.0, -0.7] if A is A_FLEX else [1.3, -0.7]
        np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-14)


def test_coordinate_map_matches_engine_tendons_and_inverts() -> None:
    rng = np.random.default_rng(7)
    for name, rigid in (("scene.xml", False), ("scene_rigid.xml", True)):
        m, d = _load(name)
        ids = [m.tendon(f"phi{i}").id for i in (1, 2, 3)]
        for _ in range(20):
            if rigid:
                qpos = np.array([rng.uniform(0.0, 1.3), rng.uniform(0.05, 1.15)])
                qvel = rng.uniform(-1.0, 1.0, 2)
            else:
                qpos, qvel = _random_flex_state(rng)
            d.qpos[:], d.qvel[:] = qpos, qvel
            mujoco.mj_forward(m, d)
            phi, phid = X.phi_from_qpos(P, qpos), X.phid_from_qvel(P, qvel)
            np.testing.assert_allclose(d.ten_length[ids], phi, rtol=1e-12)
            np.testing.assert_allclose(d.ten_velocity[ids], phid, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(d.sensor("phi1_pos").data, phi[0], rtol=1e-12)
            back = np.asarray(phi)[[0, 2]] if rigid else phi
            np.testing.assert_allclose(X.qpos_from_phi(P, back, rigid), qpos, rtol=1e-12, atol=1e-15)
            backv = np.asarray(phid)[[0, 2]] if rigid else phid
            np.testing.assert_allclose(
                X.qvel_from_phid(P, backv, rigid), qvel, rtol=1e-12, atol=1e-12
            )


def test_end_effector_position_against_appendix_c() -> None:
    m, d = _load("scene.xml")
    ee = m.site("ee").id
    rng = np.random.default_rng(8)
    for _ in range(100):
        qpos, _ = _random_flex_state(rng)
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)
        got = d.site_xpos[ee][:2]
        phi = X.phi_from_qpos(P, qpos)
        y = qpos[2]
        u = P.r_x * (phi[0] - phi[1]) / P.b  # engine alpha = (x1 - x2)/b, C's is arctan(u)
        # exact App. C geometry: x_e = x2 + y sin(atan u), y_e = y cos(atan u); the engine's
        # sin u, cos u differ by y u^3/3 and y u^4/3 (series), 1e-12 m for rounding
        exact = X.ee_position(P, phi)
        assert abs(got[0] - exact[0]) <= y * abs(u) ** 3 / 3 * (1 + 1e-3) + 1e-12
        assert abs(got[1] - exact[1]) <= y * u**4 / 3 * (1 + 1e-3) + 1e-12
        # small-angle form of App. C: x_e = x2 + y u, y_e = y: errors y u^3/6 and y u^2/2
        small = X.ee_position(P, phi, small_angle=True)
        assert abs(got[0] - small[0]) <= y * abs(u) ** 3 / 6 * (1 + 1e-3) + 1e-12
        assert abs(got[1] - small[1]) <= y * u**2 / 2 * (1 + 1e-3) + 1e-12
        np.testing.assert_allclose(d.sensor("ee_pos").data[:2], got, rtol=0, atol=1e-15)
    # rigid table: x_e = x, y_e = y exactly
    m, d = _load("scene_rigid.xml")
    for _ in range(20):
        d.qpos[:] = [rng.uniform(0.0, 1.3), rng.uniform(0.05, 1.15)]
        mujoco.mj_forward(m, d)
        phi = X.phi_from_qpos(P, d.qpos)
        np.testing.assert_allclose(
            d.site_xpos[m.site("ee").id][:2], X.ee_position(P, phi), atol=1e-12
        )


# ------------------------------------------------------------------ flexible mode


def test_flexible_mode_frequency_a_few_hertz_above_bandwidth() -> None:
    f_bw = OMEGA0 / (2 * math.pi)
    for y in np.linspace(0.25, 0.95, 8):  # the y range of the paths of §4.2 and §5.4
        f_free, f_held = X.flexible_mode_frequencies(P, y)
        assert 4.85 <= f_free <= 5.05, (y, f_free)
        assert 2.0 <= f_free - f_bw <= 5.0  # "a few hertz above the 10 rad/s bandwidth"
        assert 2.95 <= f_held <= 3.2
        assert f_held > f_bw


def test_flexible_mode_frequency_in_simulation() -> None:
    # free oscillation of the spring with friction off: period from the zero crossings of
    # phi1 - phi2, against the linearised C.1 (small amplitude alpha0 = 1e-3 rad)
    m, d = _load("scene.xml")
    m.tendon_frictionloss[:] = 0.0
    y = 0.5
    mujoco.mj_resetData(m, d)
    d.qpos[:] = [0.5, 1e-3, y]
    spring = m.tendon("torsion_spring").id
    s, t = [], []
    for _ in range(2000):
        mujoco.mj_step(m, d)
        s.append(d.ten_length[spring])
        t.append(d.time)
    s, t = np.array(s), np.array(t)
    idx = np.nonzero(np.sign(s[1:]) != np.sign(s[:-1]))[0]
    tz = t[idx] - s[idx] * (t[idx + 1] - t[idx]) / (s[idx + 1] - s[idx])  # linear interp.
    f_sim = (len(tz) - 1) / (2 * (tz[-1] - tz[0]))
    f_free, _ = X.flexible_mode_frequencies(P, y)
    # semi-implicit Euler at dt = 1 ms shifts a 5 Hz mode by ~(omega dt)^2/24 ~ 4e-5
    assert f_sim == pytest.approx(f_free, rel=1e-3)
    assert len(tz) >= 15


# ------------------------------------------------------------------ friction


def _creep_speed(m: mujoco.MjModel, tendon: str, accel_free: float) -> float:
    """Creep speed of MuJoCo's soft friction loss under a sub-static load [rad/s].

    Inside the friction box the constraint acceleration is d * a_ref + (1 - d) * a_free with
    a_ref = -b v, b = 2/(d_max timeconst) (dampratio 1) and d = d(0) = solimp[0] (a friction
    constraint has no violation): steady creep v = (1 - d)/(d b) * a_free.
    """
    i = m.tendon(tendon).id
    timeconst, d0, dmax = m.tendon_solref_fri[i, 0], *m.tendon_solimp_fri[i, :2]
    assert timeconst == pytest.approx(2 * m.opt.timestep)  # engine notes M3: 2*timestep
    return (1 - d0) / (d0 * 2.0 / (dmax * timeconst)) * abs(accel_free)


def _run_rigid(T, phid0=(0.0, 0.0), n=500):
    m, d = _load("scene_rigid.xml")
    mujoco.mj_resetData(m, d)
    d.qvel[:] = X.qvel_from_phid(P, phid0, rigid=True)
    d.ctrl[:] = T
    phi0 = np.array(X.phi_from_qpos(P, d.qpos))[[0, 2]]
    phi, phid, phidd = [], [], []
    for _ in range(n):
        mujoco.mj_step(m, d)
        phi.append(np.array(X.phi_from_qpos(P, d.qpos))[[0, 2]] - phi0)
        phid.append(np.array(X.phid_from_qvel(P, d.qvel))[[0, 2]])
        phidd.append(np.array(X.phid_from_qvel(P, d.qacc))[[0, 2]])
    return m, np.array(phi), np.array(phid), np.array(phidd)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rigid_friction_above_level_gives_coulomb_acceleration(sign: float) -> None:
    # above the friction level the friction force saturates at the box bound: exact Coulomb
    T = sign * np.array([1.0, 0.05])  # [N m] > (0.40, 0.02)
    th = np.array([P.theta1, P.theta2])
    a = (T - X.friction_c2(P, T)) / th  # eq. C.2 with sign(phi') = sign(T)
    m, phi, phid, phidd = _run_rigid(T)
    np.testing.assert_allclose(phidd, np.broadcast_to(a, phidd.shape), rtol=1e-12)
    t = np.arange(1, len(phi) + 1) * m.opt.timestep
    np.testing.assert_allclose(phid[-1], a * t[-1], rtol=1e-12)
    # semi-implicit Euler: phi_n = a dt^2 n(n+1)/2 = a t^2/2 (1 + dt/t) exactly
    np.testing.assert_allclose(phi[-1], 0.5 * a * t[-1] ** 2 * (1 + m.opt.timestep / t[-1]))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rigid_friction_below_level_sticks(sign: float) -> None:
    # sign() model: no motion at all; soft friction loss: creep at the speed of _creep_speed
    T = sign * np.array([0.39, 0.019])  # [N m], 97 % of the friction levels
    m, phi, phid, _ = _run_rigid(T, n=1000)
    th = np.array([P.theta1, P.theta2])
    for j, tendon in enumerate(("phi1", "phi3")):
        v_creep = _creep_speed(m, tendon, T[j] / th[j])
        assert abs(phid[-1, j]) == pytest.approx(v_creep, rel=0.02)
        assert np.abs(phi[:, j]).max() <= 1.02 * v_creep * 1.0  # over 1 s
        # creep is ~2e-5 of the free motion a t^2/2 under the same torque over 1 s
        assert np.abs(phi[-1, j]) <= 1e-4 * 0.5 * abs(T[j]) / th[j]


def test_rigid_friction_decelerates_and_stops() -> None:
    # zero torque from phid0: deceleration W/theta, stop at t_s = theta |v0|/W, then at rest
    v0 = np.array([10.0, 5.0])
    th, W = np.array([P.theta1, P.theta2]), np.array([P.theta3, P.theta4])
    m, phi, phid, phidd = _run_rigid((0.0, 0.0), v0, n=300)
    dt = m.opt.timestep
    np.testing.assert_allclose(phidd[5], -W / th, rtol=1e-12)
    for j in range(2):
        # stop: speed below 1 % of v0 (the soft constraint then removes the rest of the last
        # step's speed within its time constant 2 dt)
        t_stop = (np.argmax(np.abs(phid[:, j]) < 1e-2 * v0[j]) + 1) * dt
        assert abs(t_stop - th[j] * v0[j] / W[j]) <= dt
        # distance v0^2 theta/(2W), less v0 dt/2 of the semi-implicit Euler sum, within dt v0
        dist = th[j] * v0[j] ** 2 / (2 * W[j]) - v0[j] * dt / 2
        assert abs(phi[-1, j] - dist) <= dt * v0[j]
        assert abs(phid[-1, j]) <= 1e-6  # stays at rest (zero load: no creep)


def test_flexible_y_friction_and_x_stick_slip_with_spring() -> None:
    m, d = _load("scene.xml")
    # y axis at alpha = 0: decoupled, Coulomb acceleration (T3 - W3)/theta2
    mujoco.mj_resetData(m, d)
    d.ctrl[:] = [0.0, 0.05]
    for _ in range(50):
        mujoco.mj_step(m, d)
    acc = X.phid_from_qvel(P, d.qacc)
    assert acc[2] == pytest.approx((0.05 - P.W3) / P.theta2, rel=1e-12)
    assert abs(acc[0]) <= 1e-9 and abs(acc[1]) <= 1e-9
    assert X.friction_c1(P, (1.0, -1.0, 0.5)) == pytest.approx([-P.W1, P.W2, -P.W3])

    # x: T1 = 0.25 N m with W1 = W2 = 0.20 N m. Sign() model: wheel 2 sticks (spring torque
    # stays below W2), wheel 1 swings on the spring, M11 phi1'' + k phi1 = T1 - W1, and stops
    # after half a period pi sqrt(M11/k) at phi1 = 2 (T1 - W1)/k, where k phi1 + W1 > T1 holds
    # it. The soft friction loss creeps at ~(1 - d)/(d b) a_free ~ 2e-3 rad/s meanwhile.
    mujoco.mj_resetData(m, d)
    T1 = 0.25
    d.ctrl[:] = [T1, 0.0]
    phi0 = np.array(X.phi_from_qpos(P, d.qpos))
    M11 = X.analytic_c1(P, phi0, np.zeros(3))[0][0, 0]
    phi, phid = [], []
    for _ in range(400):
        mujoco.mj_step(m, d)
        phi.append(np.array(X.phi_from_qpos(P, d.qpos)) - phi0)
        phid.append(X.phid_from_qvel(P, d.qvel))
    phi, phid = np.array(phi), np.array(phid)
    dt = m.opt.timestep
    v_peak = (T1 - P.W1) / math.sqrt(P.k * M11)
    assert phid[:, 0].max() == pytest.approx(v_peak, rel=1e-3)
    i_peak = int(np.argmax(phid[:, 0]))
    i_stop = i_peak + int(np.argmax(phid[i_peak:, 0] < 0.01 * v_peak))
    assert (i_stop + 1) * dt == pytest.approx(math.pi * math.sqrt(M11 / P.k), abs=2 * dt)
    assert phi[i_stop, 0] == pytest.approx(2 * (T1 - P.W1) / P.k, rel=1e-3)
    # wheel 2 and the end effector stay: creep only, bounded by the creep speed under the
    # largest sub-static load W2 on the wheel-2 inertia M22, over the whole run
    M22 = X.analytic_c1(P, phi0, np.zeros(3))[0][1, 1]
    assert np.abs(phi[:, 1]).max() <= _creep_speed(m, "phi2", P.W2 / M22) * len(phi) * dt
    assert np.abs(phi[:, 2]).max() <= 1e-6
    # after the stop: creep only, far below the swing speed
    assert np.abs(phid[i_stop + 20 :, 0]).max() <= 1e-3 * v_peak


# ------------------------------------------------------------------ loading and Pinocchio


@pytest.mark.parametrize("name", ["scene.xml", "scene_rigid.xml", "controller_model.xml"])
def test_models_load_and_step_without_warnings(name: str) -> None:
    m, d = _load(name)
    assert m.opt.timestep == 0.001
    assert [m.actuator(i).name for i in range(m.nu)] == ["T1", "T3"]
    for i in range(m.nbody):
        assert m.body(i).name  # every body is named (Pinocchio drops unnamed ones)
    if name.startswith("scene"):
        assert m.camera("overview").id >= 0
    rng = np.random.default_rng(9)
    mujoco.mj_resetData(m, d)
    for _ in range(200):
        d.ctrl[:] = rng.uniform(-2.0, 2.0, 2) * np.array([P.theta3, P.theta4])
        mujoco.mj_step(m, d)
    warnings = {k: v for k, v in mujoco.mjtWarning.__members__.items() if k != "mjNWARNING"}
    assert len(warnings) == len(d.warning)
    for key, w in warnings.items():
        assert d.warning[int(w)].number == 0, (name, key)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert np.abs(d.qvel).max() > 0  # the random torques did move it


def test_overview_camera_sees_the_workspace() -> None:
    # project the corners of the workspace (paths: centre 0.5 / 0.8 m, radius <= 0.25 m) and
    # the slideway ends into the camera image: all inside the 45 deg field of view
    m, d = _load("scene.xml")
    mujoco.mj_forward(m, d)
    cam = m.camera("overview").id
    pos, R = d.cam_xpos[cam], d.cam_xmat[cam].reshape(3, 3)
    half = math.radians(m.cam_fovy[cam]) / 2
    aspect = 4 / 3
    for x in (0.25, 1.05, -0.15, 1.45):
        for y in (0.0, 0.25, 1.05, 1.2):
            v = R.T @ (np.array([x, y, 0.1]) - pos)  # camera frame, looking along -z
            assert v[2] < 0
            assert abs(v[1] / -v[2]) < math.tan(half)
            assert abs(v[0] / -v[2]) < math.tan(half) * aspect


def test_pinocchio_controller_model() -> None:
    model = pin.buildModelFromMJCF(str(MJCF / "controller_model.xml"))
    assert model.nq == 2 and model.nv == 2
    assert list(model.names)[1:] == ["phi1", "phi3"]
    data = model.createData()
    rng = np.random.default_rng(10)
    for _ in range(10):
        q = rng.uniform(-10.0, 10.0, 2)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(M, np.diag(THETA_REPORT[:2]), rtol=1e-12, atol=1e-18)
        # C = 0, g = 0 (eq. 2.1 matrices of appendix D), with Pinocchio's default gravity
        v = rng.uniform(-50.0, 50.0, 2)
        np.testing.assert_allclose(pin.rnea(model, data, q, v, np.zeros(2)), 0.0, atol=1e-15)
    np.testing.assert_allclose(model.upperDryFrictionLimit, THETA_REPORT[2:], rtol=1e-15)
    # the same model in MuJoCo
    m, d = _load("controller_model.xml")
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(_full_m(m, d), np.diag(THETA_REPORT[:2]), rtol=1e-12, atol=0)
