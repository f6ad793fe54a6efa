"""The Franka Panda robot (bench/robots/panda.py and its files, bench/robots/panda_files.py;
optional extra ``arms``): the cleaned model against Pinocchio's reading of the same URDF, the
base parameters, the trajectory, computed torque with exact parameters, every controller, the
proposed scenarios.

Skipped without ``example-robot-data`` (its 6.0.0 wheel has no Python module: the check is
the package metadata, as in the robot module). The closed-loop bound is that of
tests/test_robots_arm_robot.py: rms(e_i) ≤ T_s rms(q̈_d,i)/ω for computed torque with exact
parameters.
"""

from __future__ import annotations

import importlib.metadata
import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

try:
    importlib.metadata.distribution("example-robot-data")
except importlib.metadata.PackageNotFoundError:
    pytest.importorskip("example_robot_data")  # skips: the package is not installed

import controllers
from bench.experiments.episode import run_episode
from bench.experiments.scenarios import Scenario
from bench.robots import get_robot
from bench.robots.panda import (
    COULOMB,
    PAYLOAD,
    PHI1,
    PHI2,
    PHI3,
    Q_READY,
    QD_MAX,
    Panda,
    panda_scenarios,
)
from bench.robots.panda_files import FLANGE, JOINTS, cache_dir, model_files, source_dir
from bench.robots.puma560 import OMEGA

REL = 1e-12


def _mass(m: mujoco.MjModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M, d.qfrc_bias.copy()


def test_registered_seven_joints_scene_camera_site() -> None:
    assert get_robot("panda") is Panda
    r = Panda()
    m = r.plant().model
    assert r.info.joints == JOINTS == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert r.plant().coords == JOINTS and m.nu == 7 and m.njnt == 7
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "overview") >= 0
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "ee") >= 0
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor") >= 0 and m.nlight >= 1
    assert r.info.ee_body == "panda_link7" and r.info.ee_pos == (0.0, 0.0, FLANGE)
    assert r.info.gravity == (0.0, 0.0, -9.81) and m.opt.timestep == 0.001
    assert not any(r.info.damping) and not any(r.info.armature) and not r.has_friction
    urdf, scene = model_files()
    assert urdf.parent == scene.parent == cache_dir()
    assert cache_dir().name.startswith(f"panda-{importlib.metadata.version('example-robot-data')}-")


def test_limits_and_velocities_are_the_urdf_s() -> None:
    root = ET.parse(source_dir() / "urdf" / "panda.urdf").getroot()
    lim = {j.get("name"): j.find("limit") for j in root.findall("joint")}
    assert QD_MAX == tuple(float(lim[j].get("velocity")) for j in JOINTS)
    lo, hi = Panda.limits()
    np.testing.assert_array_equal(lo, [float(lim[j].get("lower")) for j in JOINTS])
    np.testing.assert_array_equal(hi, [float(lim[j].get("upper")) for j in JOINTS])
    # the source's fingers are prismatic (one a mimic) and its joints damped: both removed
    assert lim["panda_finger_joint1"] is not None


def test_mujoco_equals_pinocchio_on_the_source_urdf() -> None:
    """M(q) and g(q) of the plant (MuJoCo) equal Pinocchio's reading of the *source* URDF
    (fingers locked at 0) at random poses, to rounding."""
    import pinocchio as pin

    full = pin.buildModelFromUrdf(str(source_dir() / "urdf" / "panda.urdf"))
    fingers = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    pm = pin.buildReducedModel(full, fingers, pin.neutral(full))
    assert tuple(pm.names[1:]) == JOINTS
    pd = pm.createData()
    m = Panda().plant().model
    lo, hi = Panda.limits()
    rng = np.random.default_rng(7)
    for q in [np.array(Q_READY), *rng.uniform(lo, hi, (5, 7))]:
        M, g = _mass(m, q)
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        gp = pin.computeGeneralizedGravity(pm, pd, q)
        np.testing.assert_allclose(M, Mp, rtol=0, atol=REL * np.abs(M).max())
        np.testing.assert_allclose(g, gp, rtol=0, atol=REL * np.abs(g).max())


def test_base_parameter_counts() -> None:
    """43 base parameters with gravity (Gaz et al. 2019 find 43 for the Panda), 48 with the
    rotor-inertia columns (Ia3 … Ia7), 57 with viscous + Coulomb per joint."""
    model = Panda().model()
    assert model.p == 43
    with_ia = Panda(Panda.Params(model_armature=True)).model()
    assert with_ia.p == 48
    assert [n for n in with_ia.theta_names if n.startswith("Ia_")] == [
        f"Ia_panda_joint{i}" for i in range(3, 8)]
    assert Panda(Panda.Params(viscous=1.0)).model().p == 57


def test_plant_equals_the_model_with_payload() -> None:
    r = Panda(Panda.Params(payload=PAYLOAD))
    m, model, th = r.plant().model, r.model(), r.theta_true()
    assert m.body("bench_payload").mass[0] == PAYLOAD
    lo, hi = Panda.limits()
    for q in [np.array(Q_READY), *np.random.default_rng(3).uniform(lo, hi, (3, 7))]:
        M, g = _mass(m, q)
        np.testing.assert_allclose(model.H(q, th), M, rtol=0, atol=1e-9 * np.abs(M).max())
        np.testing.assert_allclose(model.g(q, th), g, rtol=0, atol=1e-9 * np.abs(g).max())


def test_friction_is_gaz_2019_half_amplitude() -> None:
    """Coulomb = φ1/2, the mean of the saturated levels φ1(1 − σ0) and φ1σ0."""
    s0 = 1.0 / (1.0 + np.exp(-np.array(PHI2) * np.array(PHI3)))
    fwd, bwd = np.array(PHI1) * (1 - s0), np.array(PHI1) * s0
    np.testing.assert_allclose((fwd + bwd) / 2, COULOMB, rtol=1e-15)
    np.testing.assert_allclose(COULOMB, [0.273075, 0.43612, 0.32034, 0.6397, 0.41952, 0.151505,
                                         0.282445], rtol=1e-12)
    # the asymmetry left out [N m]: 0.005 (joint 7) … 0.073 (joint 3)
    np.testing.assert_allclose(np.abs(fwd - bwd) / 2, [0.0275, 0.0509, 0.0735, 0.0645, 0.0457,
                                                       0.0270, 0.0052], atol=1e-4)


def test_trajectory_starts_at_ready_and_respects_the_limits() -> None:
    t = np.linspace(0.0, 8.0, 8001)
    q, qd, qdd = Panda().reference(t)
    np.testing.assert_allclose(q[0], Q_READY, atol=0)
    assert np.all(qd[0] == 0.0) and np.all(qdd[0] == 0.0)
    lo, hi = Panda.limits()
    assert np.all(q.min(0) > lo) and np.all(q.max(0) < hi)
    assert np.all(np.abs(qd).max(0) < np.array(QD_MAX))


def test_computed_torque_with_exact_parameters() -> None:
    """2 s at 1 ms: rms(e_i) ≤ T_s rms(q̈_d,i)/ω, above half of it."""
    w = OMEGA[0.001]
    ep = run_episode({"robot": "panda", "omega0": [w] * 7, "beta": 1.0, "duration": 2.0,
                      "control_period": 0.001, "theta_fraction": 1.0}, "computed_torque")
    assert ep.diverged is None
    qdd = Panda().reference(ep.t)[2]
    bound = 0.001 * np.sqrt((qdd**2).mean(0)) / w
    rms = np.sqrt((ep.error**2).mean(0))
    assert np.all(rms <= bound) and np.all(rms >= 0.5 * bound), (rms, bound)


@pytest.mark.parametrize("name", sorted(controllers.CONTROLLERS))
def test_every_controller_runs_on_the_payload_scenario(name) -> None:
    """0.3 s of ``panda-payload``: finishes or is recorded as diverged, never raises."""
    (decl,) = [d for d in panda_scenarios() if d.name == "panda-payload"]
    sc = Scenario("panda-payload", "Franka Panda", (), "", config={**decl.config, "duration": 0.3})
    ep = run_episode(sc.effective(controller=name), name)
    assert np.isfinite(ep.q).all()
    if ep.diverged is None:
        assert len(ep.t) == 300
    else:
        assert ep.diverged["reason"]


def test_proposed_scenarios() -> None:
    sc = panda_scenarios()
    names = [s.name for s in sc]
    assert len(set(names)) == len(names) == 8
    assert {n.removesuffix("-8ms") for n in names} == {"panda-nominal", "panda-payload",
                                                       "panda-friction", "panda-motor"}
    from bench.experiments.scenarios import SCENARIOS

    assert set(names) <= set(SCENARIOS)
    for d in sc:
        assert d.chapter == "arms"
        s = Scenario(d.name, d.section, (), d.description, config=d.config, chapter=d.chapter)
        cfg = s.effective()
        w = OMEGA[d.config["control_period"]]
        assert cfg["computed_torque.kp"] == pytest.approx([w**2] * 7)
        assert cfg["slotine_li.Lambda"] == pytest.approx([w / 2] * 7)
    assert math.isclose(OMEGA[0.008], 2 * math.pi)
