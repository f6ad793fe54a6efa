"""The robot zoo: every fixed-base arm that ``example-robot-data`` ships runs as
shipped (bench/robots/arm/urdf.py prepares it, bench/robots/arm/pinocchio_model.py builds the
controller model from MuJoCo's compiled model).

For each arm: MuJoCo's M(q), gravity and Coriolis torques equal the controller model's
(Pinocchio's ``crba``, generalised gravity and ``rnea``, and the base-parameter model's
H(q, θ), g(q, θ)) to 1e-9 at 5 poses; computed torque with exact parameters tracks the
exciting trajectory to RMS < 1 mrad at 1 ms (the discretisation bound of
tests/test_robots_arm_robot.py); Slotine-Li runs 2 s without diverging. Torque limits are
off (``torque_limits = False``): the files' effort limits are another test's. The runs use a
copy of each file without its joint ``<dynamics>`` (damping, friction): on the light wrist
links of xArm7, Z1 and Talos (M_jj ≈ 1e-3 kg m²) a stated 1 N m of friction or 2 N m s/rad of
damping is far beyond what the §5.3 gains (K_p M_jj ≈ 0.16 N m/rad) hold to 1 mrad, and
MuJoCo integrates damping implicitly (its Euler step), which computed torque's explicit
compensation does not match at damping/M_jj ≫ 1/Δt. One module-scoped setup registers the
arms (skipped without the ``arms`` extra).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from bench.experiments.episode import run_episode
from bench.experiments.scenarios import Scenario
from bench.robots import ROBOTS
from bench.robots.arm.from_file import arm_robot
from bench.robots.arm.robot import ArmRobot
from bench.robots.arm.urdf import prepare_urdf
from bench.robots.panda_files import available
from tests.arm_robots import mass_and_bias

pytestmark = pytest.mark.skipif(not available(), reason="example-robot-data (extra arms) missing")

#: the zoo: every fixed-base arm of example-robot-data 6.0.0, relative to its robots/ folder
ZOO = (
    "ur_description/urdf/ur3_robot.urdf", "ur_description/urdf/ur5_robot.urdf",
    "ur_description/urdf/ur10_robot.urdf", "ur_description/urdf/ur3_joint_limited_robot.urdf",
    "ur_description/urdf/ur5_joint_limited_robot.urdf",
    "ur_description/urdf/ur10_joint_limited_robot.urdf", "ur_description/urdf/ur3_gripper.urdf",
    "ur_description/urdf/ur5_gripper.urdf", "kinova_description/robots/kinova.urdf",
    "xarm_description/urdf/xarm7.urdf", "z1_description/urdf/z1.urdf",
    "so_arm_description/urdf/so100.urdf", "so_arm_description/urdf/so101.urdf",
    "talos_data/robots/talos_left_arm.urdf", "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    "double_pendulum_description/urdf/double_pendulum_simple.urdf",
    "panda_description/urdf/panda.urdf", "finger_edu_description/robots/finger_edu.urdf",
)
OMEGA = 2.0 * math.pi * 2.0
REL = 1e-9


def robots_dir() -> Path:
    from bench.robots.panda_files import source_dir

    return source_dir().parent


def zoo_name(rel: str) -> str:
    return "zoo_" + Path(rel).stem


def _rigid_copy(rel: str, folder: Path) -> Path:
    """The file without its joints' ``<dynamics>`` (its meshes resolve through the installed
    share folder, bench/robots/arm/packages.py)."""
    tree = ET.parse(robots_dir() / rel)
    for j in tree.getroot().iter("joint"):
        for d in j.findall("dynamics"):
            j.remove(d)
    out = folder / Path(rel).name
    tree.write(out)
    return out


@pytest.fixture(scope="module")
def zoo(tmp_path_factory):
    """The arms registered as shipped (``zoo_<stem>``) and without joint friction
    (``zoo_<stem>_rigid``), removed afterwards."""
    before = set(ROBOTS)
    folder = tmp_path_factory.mktemp("zoo")
    out = {rel: arm_robot(zoo_name(rel), robots_dir() / rel, torque_limits=False) for rel in ZOO}
    for rel in ZOO:
        arm_robot(zoo_name(rel) + "_rigid", _rigid_copy(rel, folder), torque_limits=False)
    yield out
    for k in set(ROBOTS) - before:
        ROBOTS.pop(k)


def _rel_close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    scale = max(1.0, float(np.abs(a).max()))
    err = float(np.abs(a - b).max())
    assert err <= REL * scale, f"{what}: {err:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("rel", ZOO, ids=[Path(r).stem for r in ZOO])
def test_zoo_arm_dynamics_agree(zoo, rel) -> None:
    """M, g and the Coriolis torques of the plant equal the controller model's at 5 poses."""
    cls: type[ArmRobot] = zoo[rel]
    r = cls()
    m, model = r.plant().model, r.model()
    pm = model.pmodel
    pd = pm.createData()
    th = r.theta_true()
    lo, hi = cls.limits()
    lo, hi = np.maximum(lo, -math.pi), np.minimum(hi, math.pi)
    rng = np.random.default_rng(5)
    vi = np.array(r.info.dof_adr)
    for _ in range(5):
        q, qd = rng.uniform(lo, hi), rng.uniform(-1.0, 1.0, r.info.n)
        M, g = mass_and_bias(m, q)
        _, bias = mass_and_bias(m, q, qd)
        M, g, c = M[np.ix_(vi, vi)], g[vi], bias[vi] - g[vi]
        Mp = pin.crba(pm, pd, q)
        _rel_close(M, np.triu(Mp) + np.triu(Mp, 1).T, f"{rel}: M")
        _rel_close(M, model.H(q, th), f"{rel}: H(q, θ)")
        gp = pin.computeGeneralizedGravity(pm, pd, q)
        _rel_close(g, gp, f"{rel}: g")
        _rel_close(g, model.g(q, th), f"{rel}: g(q, θ)")
        _rel_close(c, pin.rnea(pm, pd, q, qd, np.zeros(r.info.n)) - gp, f"{rel}: Coriolis")


@pytest.mark.parametrize("rel", ZOO, ids=[Path(r).stem for r in ZOO])
def test_zoo_arm_runs(zoo, rel) -> None:
    """Exact computed torque tracks the excitation to < 1 mrad RMS at 1 ms; Slotine-Li runs 2 s
    without diverging (the file without joint friction, the module docstring)."""
    name = zoo_name(rel) + "_rigid"
    ep = run_episode({"robot": name, "omega0": OMEGA, "duration": 2.0, "control_period": 0.001,
                      "theta_fraction": 1.0}, "computed_torque")
    assert ep.diverged is None
    assert float(np.sqrt((ep.error**2).mean(0)).max()) < 1e-3
    n = zoo[rel].inspect().n
    sc = Scenario("zoo", "", (), "", config={
        "robot": name, "omega0": [OMEGA] * n, "beta": 1.0, "duration": 2.0,
        "control_period": 0.001, "kd": 1.0, "theta0_fraction": 1.0})
    ep = run_episode(sc.effective(controller="slotine_li"), "slotine_li")
    assert ep.diverged is None and np.isfinite(ep.q).all()


def test_zoo_arm_choices(zoo) -> None:
    """The default joints: the arm's chain, fingers and mimic joints locked (Panda: 7 of 9);
    a start pose from the limits (Kinova's joint 2 excludes 0: mid-range); the files' velocity
    limits bound the trajectory."""
    panda = zoo["panda_description/urdf/panda.urdf"]
    assert panda.inspect().joints == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert {n for n, _ in panda.prepared().locked} == {"panda_finger_joint1",
                                                       "panda_finger_joint2"}
    kinova = zoo["kinova_description/robots/kinova.urdf"]
    lo, hi = kinova.limits()
    q0 = kinova.start_pose()
    assert np.all((lo < q0) & (q0 < hi)) and q0[1] == pytest.approx(0.5 * (lo[1] + hi[1]))
    ur5 = zoo["ur_description/urdf/ur5_robot.urdf"]
    _, V, _ = ur5.excitation().bounds()
    assert np.all(V <= ur5.velocity_limits() + 1e-12)
    assert ur5.velocity_limits()[0] == 3.15  # the URDF's <limit velocity>


def test_zoo_panda_joints_can_be_named() -> None:
    """``joints`` names the controlled joints, the rest are locked at ``q_start``'s values."""
    src = robots_dir() / "panda_description/urdf/panda.urdf"
    prep = prepare_urdf(src, [f"panda_joint{i}" for i in range(1, 5)],
                        {"panda_joint6": 1.0, "panda_finger_joint1": 0.01})
    assert prep.joints == tuple(f"panda_joint{i}" for i in range(1, 5))
    assert dict(prep.locked)["panda_joint6"] == 1.0
    assert dict(prep.locked)["panda_finger_joint1"] == 0.01
