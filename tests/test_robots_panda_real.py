"""panda-real (bench/robots/panda_real.py, bench/robots/panda_real_data.py, mjcf/panda_real/):
the table's physical consistency, the MJCF against an independent build from the same table, the
sigmoid friction in closed form and as the plant applies it, the trajectories, and the
controller side (the vendor model's θ against the plant's dynamics).

The independent build: a Pinocchio model written here directly from the DH rows
(:math:`T_{i-1,i} = R_x(\\alpha_{i-1}) T_x(a_{i-1}) R_z(q_i) T_z(d_i)`, inertia about the
centre of mass from the table's six numbers) and the friction formula evaluated with
``math.exp`` on the table's numbers; neither uses the module's code. Tolerance 1e-9
(relative to the quantity's scale), at random poses within the joint ranges and velocities
within the velocity limits.
"""

from __future__ import annotations

import importlib.metadata
import math
import tomllib

import mujoco
import numpy as np
import pytest

from bench.robots.panda_real_data import (
    GAZ_PERIOD,
    PICK_PLACE_DURATION,
    TABLE,
    friction_levels,
    friction_torque,
    gaz_excitation,
    pick_place,
)
from bench.sim.models import MJCF_DIR

TOL = 1e-9
RNG = np.random.default_rng(20190425)


def _tab() -> dict:
    with TABLE.open("rb") as fh:
        return tomllib.load(fh)


def _inertia_matrix(v: list[float]) -> np.ndarray:
    xx, xy, xz, yy, yz, zz = v
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _samples(n: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    lim = _tab()["limits"]
    lo, hi, vmax = (np.array(lim[k]) for k in ("lower", "upper", "velocity"))
    return [(RNG.uniform(lo, hi), RNG.uniform(-vmax, vmax), RNG.uniform(-5.0, 5.0, 7))
            for _ in range(n)]


# --- the table -----------------------------------------------------------------------------------
def test_table_is_physically_consistent() -> None:
    links = _tab()["links"]
    assert len(links["mass"]) == len(links["com"]) == len(links["inertia"]) == 7
    for m, inertia in zip(links["mass"], links["inertia"], strict=True):
        assert m > 0.0
        eig = np.linalg.eigvalsh(_inertia_matrix(inertia))
        assert eig.min() > 0.0  # positive definite
        a, b, c = eig
        assert a + b >= c and a + c >= b and b + c >= a  # triangle inequality (principal)
        # the pseudo-inertia's condition (Wensing et al.): diagonal moments' triangle too
        Ixx, Iyy, Izz = np.diag(_inertia_matrix(inertia))
        assert Ixx + Iyy >= Izz and Ixx + Izz >= Iyy and Iyy + Izz >= Ixx
    f = _tab()["friction"]
    assert all(p > 0.0 for p in f["phi1"]) and all(p > 0.0 for p in f["phi2"])


# --- the independent build -------------------------------------------------------------------------
def _independent_pinocchio():  # type: ignore[no-untyped-def]
    pin = pytest.importorskip("pinocchio")
    tab = _tab()
    model = pin.Model()
    parent = 0
    for i, (a, d, alpha) in enumerate(tab["dh"]["rows"]):
        ca, sa = math.cos(alpha), math.sin(alpha)
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        place = pin.SE3(Rx, np.zeros(3)) * pin.SE3(np.eye(3), np.array([a, 0.0, 0.0])) \
            * pin.SE3(np.eye(3), np.array([0.0, 0.0, d]))
        parent = model.addJoint(parent, pin.JointModelRZ(), place, f"j{i + 1}")
        model.appendBodyToJoint(parent, pin.Inertia(
            tab["links"]["mass"][i], np.array(tab["links"]["com"][i], dtype=float),
            _inertia_matrix(tab["links"]["inertia"][i])), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    return pin, model


def _mujoco_terms(m: mujoco.MjModel, q: np.ndarray, qd: np.ndarray):  # type: ignore[no-untyped-def]
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = q, 0.0
    mujoco.mj_forward(m, d)
    M = np.zeros((7, 7))
    mujoco.mj_fullM(m, d, M)
    g = d.qfrc_bias.copy()
    d.qvel[:] = qd
    mujoco.mj_forward(m, d)
    return M, g, d.qfrc_bias - g


def test_mjcf_equals_an_independent_build_from_the_dh_table() -> None:
    pin, pm = _independent_pinocchio()
    pd = pm.createData()
    m = mujoco.MjModel.from_xml_path(str(MJCF_DIR / "panda_real" / "scene.xml"))
    assert m.nv == 7 and not m.dof_armature.any() and not m.dof_damping.any()
    assert not m.dof_frictionloss.any()
    for q, qd, _ in _samples(50):
        M, g, c = _mujoco_terms(m, q, qd)
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        gp = pin.computeGeneralizedGravity(pm, pd, q)
        cp = pin.nonLinearEffects(pm, pd, q, qd) - gp
        assert np.abs(M - Mp).max() <= TOL * np.abs(Mp).max()
        assert np.abs(g - gp).max() <= TOL * max(np.abs(gp).max(), 1.0)
        assert np.abs(c - cp).max() <= TOL * max(np.abs(cp).max(), 1.0)


def test_friction_equals_the_formula_by_hand() -> None:
    f = _tab()["friction"]
    for _ in range(200):
        qd = RNG.uniform(-2.6, 2.6, 7)
        qd[RNG.integers(7)] = 0.0
        hand = [p1 / (1.0 + math.exp(-p2 * (v + p3))) - p1 / (1.0 + math.exp(-p2 * p3))
                for p1, p2, p3, v in zip(f["phi1"], f["phi2"], f["phi3"], qd, strict=True)]
        assert np.abs(friction_torque(qd) - hand).max() <= 1e-12
    assert np.abs(friction_torque(np.zeros(7))).max() <= 1e-15  # zero at rest
    up, down = friction_levels()
    assert np.allclose(friction_torque(np.full(7, 1e3)), up, atol=1e-12)
    assert np.allclose(friction_torque(np.full(7, -1e3)), down, atol=1e-12)
    assert np.allclose(up - down, f["phi1"], atol=1e-15)


# --- the trajectories ---------------------------------------------------------------------------
@pytest.mark.parametrize("traj, span", [(gaz_excitation, 21.0), (pick_place, PICK_PLACE_DURATION)])
def test_trajectory_derivatives_and_limits(traj, span) -> None:  # type: ignore[no-untyped-def]
    lim = _tab()["limits"]
    t = np.arange(0.0, span, 1e-3)
    q, qd, qdd = traj(t)
    h = 1e-6
    qp, qdp, _ = traj(t + h)
    qm, qdm, _ = traj(t - h)
    inner = (t > 0.01) & (t < span - 0.01)
    assert np.abs((qp - qm)[inner] / (2 * h) - qd[inner]).max() < 1e-6
    assert np.abs((qdp - qdm)[inner] / (2 * h) - qdd[inner]).max() < 1e-5
    assert (q >= np.array(lim["lower"])).all() and (q <= np.array(lim["upper"])).all()
    assert (np.abs(qd) <= np.array(lim["velocity"])).all()


def test_gaz_excitation_is_table_ii() -> None:
    e = _tab()["excitation"]
    t = 2.345
    q, qd, _ = gaz_excitation(np.array([t, t + GAZ_PERIOD]))
    for j in range(7):
        hand = e["q0"][j] + sum(
            e["a"][k][j] / ((k + 1) * e["wf"]) * math.sin((k + 1) * e["wf"] * t)
            - e["b"][k][j] / ((k + 1) * e["wf"]) * math.cos((k + 1) * e["wf"] * t)
            for k in range(5))
        assert abs(q[0, j] - hand) < 1e-12
    assert np.abs(q[0] - q[1]).max() < 1e-9  # periodic, 2π/ω_f
    assert np.abs(qd[0] - qd[1]).max() < 1e-9


def test_pick_place_rests_at_its_waypoints() -> None:
    from bench.robots.panda_real_data import PICK_PLACE_START, PICK_PLACE_WAYPOINTS

    t_end, q_prev = 0.0, np.array(PICK_PLACE_START)
    q0, qd0, qdd0 = pick_place(np.array([0.0]))
    assert np.allclose(q0[0], q_prev) and not qd0.any() and not qdd0.any()
    for way, dur in PICK_PLACE_WAYPOINTS:
        t_end += dur
        q, qd, _ = pick_place(np.array([t_end - 1e-9, t_end]))
        assert np.abs(q[1] - np.array(way)).max() < 1e-12
        assert np.abs(qd).max() < 1e-6


# --- the plant and the controller side (need the vendor model) -----------------------------------
def _vendor() -> None:
    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.importorskip("example_robot_data")


def _robot(**keys):  # type: ignore[no-untyped-def]
    _vendor()
    from bench.robots import get_robot

    cls = get_robot("panda_real")
    return cls(cls.Params(**keys), trajectory="gaz_excitation")


def test_plant_inverse_dynamics_reproduces_the_friction_law() -> None:
    """One physics step from (q, q̇) with ctrl = RNEA(q, q̇, q̈) + τ_f(q̇) (by hand) reaches
    q̇ + Δt q̈: the plant applies −τ_f(q̇) before the step (MuJoCo's Euler integrator)."""
    pin, pm = _independent_pinocchio()
    pd = pm.createData()
    robot = _robot()
    plant = robot.plant()
    d = mujoco.MjData(plant.model)
    f = _tab()["friction"]
    dt = plant.model.opt.timestep
    effort = np.array(_tab()["limits"]["effort"])
    for q, qd, qdd in _samples(20):
        qdd = qdd / 5.0  # |q̈| < 1 rad/s² keeps the wrist inside its 12 N m
        plant.reset(d, q, qd)
        tau_f = np.array([p1 / (1.0 + math.exp(-p2 * (v + p3))) - p1 / (1.0 + math.exp(-p2 * p3))
                          for p1, p2, p3, v in zip(f["phi1"], f["phi2"], f["phi3"], qd,
                                                   strict=True)])
        u = pin.rnea(pm, pd, q, qd, qdd) + tau_f
        assert (np.abs(u) < effort).all()  # inside the torque limits: ctrl is applied as is
        d.ctrl[:] = u
        plant.physics(d, 1)()
        assert np.abs((d.qvel - qd) / dt - qdd).max() <= 1e-7 * max(np.abs(qdd).max(), 1.0)
        assert np.abs(d.qfrc_applied + tau_f).max() <= 1e-12


def test_stepper_sets_the_friction_before_every_physics_step() -> None:
    robot = _robot()
    plant = robot.plant()
    m = plant.model
    q, qd, _ = _samples(1)[0]
    d1, d2 = mujoco.MjData(m), mujoco.MjData(m)
    for d in (d1, d2):
        plant.reset(d, q, qd)
        d.ctrl[:] = RNG.uniform(-5, 5, 7) if d is d1 else d1.ctrl
    plant.physics(d1, 8)()
    for _ in range(8):
        d2.qfrc_applied[:] = -friction_torque(d2.qvel)
        mujoco.mj_step(m, d2)
    assert np.array_equal(d1.qpos, d2.qpos) and np.array_equal(d1.qvel, d2.qvel)


def test_sample_acceleration_carries_the_friction_of_the_sample_velocity() -> None:
    """The q̈ a law reads at a sample solves the plant's dynamics with the friction of the
    sample's own q̇: RNEA(q, q̇, q̈) (the independent model) = ctrl − τ_f(q̇), not the force of
    the last physics step's start, which the data holds after the step."""
    pin, pm = _independent_pinocchio()
    pd = pm.createData()
    plant = _robot().plant()
    d = mujoco.MjData(plant.model)
    for q, qd, _ in _samples(5):
        plant.reset(d, q, qd)
        plant.begin(d, 2)
        plant.sample(0, True)
        d.ctrl[:] = RNG.uniform(-5, 5, 7)
        plant.physics(d, 1)()
        stale = d.qfrc_applied.copy()
        qs, qds, qdd = plant.sample(1, True)
        tau_f = friction_torque(qds)
        resid = pin.rnea(pm, pd, np.array(qs), np.array(qds), np.array(qdd)) + tau_f - d.ctrl
        assert np.abs(resid).max() <= 1e-8 * np.abs(d.ctrl).max()
        assert np.abs(stale + tau_f).max() > 1e-9  # the step moved q̇: the stale force differs


@pytest.mark.parametrize("friction", [False, True])
def test_theta_true_is_the_plant(friction: bool) -> None:
    """The vendor model's regressor times θ_true is the plant's rigid-body inverse dynamics
    (the independent build) plus, with friction columns, the symmetric Coulomb level φ1/2."""
    pin, pm = _independent_pinocchio()
    pd = pm.createData()
    robot = _robot(estimate_friction=friction)
    model, theta = robot.model(), robot.theta_true()
    phi1 = np.array(_tab()["friction"]["phi1"])
    for q, qd, qdd in _samples(20):
        tau = pin.rnea(pm, pd, q, qd, qdd) + (phi1 / 2 * np.sign(qd) if friction else 0.0)
        assert np.abs(model.Y(q, qd, qd, qdd) @ theta - tau).max() <= TOL * np.abs(tau).max()


def test_vendor_model_differs_by_the_hand_only() -> None:
    """The vendor θ is the plant's plus the Franka Hand on link 7: equal inverse dynamics with
    link 7 frozen out, i.e. the same links 1–6 standard parameters (link 1: those that enter)."""
    robot = _robot()
    vendor = robot.standard_parameters(plant=False)
    true = robot.standard_parameters(plant=True)
    assert np.abs(vendor[10:60] - true[10:60]).max() < 1e-12  # links 2–6 are the table's
    assert vendor[60] - true[60] == pytest.approx(0.73 + 2 * 0.015, abs=1e-9)  # the hand
    assert robot.params.controller_model == "vendor"
    r_true = _robot(controller_model="true")
    assert np.array_equal(r_true.theta_nominal(), r_true.theta_true())
    assert not np.allclose(robot.theta_nominal(), robot.theta_true())


def test_scenarios_declared() -> None:
    _vendor()
    from bench.experiments.scenarios import SCENARIOS

    names = [n for n in SCENARIOS if n.startswith("panda-real-")]
    for base in ("excitation", "pickplace"):
        for mod in ("", "-friction", "-true"):
            for ts in ("", "-8ms"):
                assert f"panda-real-{base}{mod}{ts}" in names
    assert "panda-real-excitation-fixed" in names
