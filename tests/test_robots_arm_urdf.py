"""A URDF as its makers ship it (bench/robots/arm/urdf.py): tests/data/arms/vendor2r.urdf
(package:// meshes that do not exist, transmissions, gazebo and ros2_control blocks, effort and
velocity limits, an elbow whose range excludes 0) loads and runs with no edits; mimic joints and
closed chains are refused with one line naming them; locked joints keep the arm's dynamics."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from bench.cli.main import main
from bench.robots import ROBOTS
from bench.robots.arm.check import ArmModelError
from bench.robots.arm.from_file import arm_robot
from bench.robots.arm.urdf import prepare_urdf
from bench.robots.panda_files import available
from tests.arm_robots import DATA, mass_and_bias

VENDOR = DATA / "vendor2r.urdf"


@pytest.fixture(autouse=True)
def _unregister():
    from bench.experiments.scenarios import SCENARIOS

    before_r, before_s = set(ROBOTS), set(SCENARIOS)
    yield
    for k in set(ROBOTS) - before_r:
        ROBOTS.pop(k)
    for k in set(SCENARIOS) - before_s:
        SCENARIOS.pop(k)


def test_a_vendor_urdf_loads_as_shipped() -> None:
    """Meshes not found: the geometry is dropped with one line; the transmissions are no joints;
    the elbow starts mid-range; the file's velocity limits bound the trajectory; the file's
    effort limits are the plant's joint force ranges unless ``torque_limits`` is false."""
    prep = prepare_urdf(VENDOR)
    assert prep.joints == ("shoulder", "elbow") and prep.locked == ()
    assert len(prep.notes) == 1 and "no_such_description" in prep.notes[0]
    assert "videos show simple shapes" in prep.notes[0] and "\n" not in prep.notes[0]
    assert dict(prep.velocity) == {"shoulder": 1.5, "elbow": 2.0}
    assert dict(prep.effort) == {"shoulder": 40.0, "elbow": 20.0}
    text = prep.path.read_text()
    assert "transmission" not in text and "gazebo" not in text and "ros2_control" not in text
    cls = arm_robot("test_vendor2r", VENDOR)
    assert cls.inspect().joints == ("shoulder", "elbow")
    np.testing.assert_allclose(cls.start_pose(), [0.0, 1.35])
    np.testing.assert_array_equal(cls.velocity_limits(), [1.5, 2.0])
    m = cls().plant().model
    np.testing.assert_array_equal(m.jnt_actfrclimited, [True, True])
    np.testing.assert_array_equal(m.jnt_actfrcrange[:, 1], [40.0, 20.0])
    free = arm_robot("test_vendor2r_free", VENDOR, torque_limits=False)().plant().model
    np.testing.assert_array_equal(free.jnt_actfrclimited, [False, False])
    assert not np.any(free.geom_contype) and not np.any(free.geom_conaffinity)


def test_a_vendor_urdf_runs_from_the_cli(capsys) -> None:
    """``run --robot-file`` on the file as shipped: one line about the meshes, then the run."""
    rc = main(["run", "--robot-file", str(VENDOR), "--controller", "computed_torque", "--set",
               "duration=1.5", "--json"])
    out, err = capsys.readouterr()
    r = json.loads(out)
    assert rc == 0 and not r["diverged"] and r["coords"] == ["shoulder", "elbow"]
    assert err.count("collision mesh(es) not found") == 1


def _edit_urdf(tmp_path: Path, edit) -> Path:
    tree = ET.parse(VENDOR)
    edit(tree.getroot())
    p = tmp_path / "edited.urdf"
    tree.write(p)
    return p


def test_mimic_joints_and_closed_chains_are_refused(tmp_path) -> None:
    """A controlled mimic joint (and the joint it follows) and a link with two parents are one
    ArmModelError each, naming them; by default a mimic pair is locked, not controlled."""
    def mimic(root: ET.Element) -> None:
        elbow = next(j for j in root.findall("joint") if j.get("name") == "elbow")
        ET.SubElement(elbow, "mimic", joint="shoulder", multiplier="1")

    p = _edit_urdf(tmp_path, mimic)
    with pytest.raises(ArmModelError, match=r"joint 'elbow' is a mimic joint \(it follows "
                                            r"'shoulder'\)"):
        prepare_urdf(p, ["elbow"])
    with pytest.raises(ArmModelError, match=r"joint 'shoulder' is followed by the mimic joint"):
        prepare_urdf(p, ["shoulder"])
    with pytest.raises(ArmModelError, match="no movable joint to control"):
        prepare_urdf(p)

    def closed(root: ET.Element) -> None:
        j = ET.SubElement(root, "joint", name="loop", type="fixed")
        ET.SubElement(j, "parent", link="base_link")
        ET.SubElement(j, "child", link="fore")

    with pytest.raises(ArmModelError, match=r"link 'fore' is the child of joints 'elbow' and "
                                            r"'loop': a closed chain"):
        prepare_urdf(_edit_urdf(tmp_path, closed))


def test_a_locked_joint_is_fixed_at_its_value() -> None:
    """Controlling the shoulder alone locks the elbow at ``q0``'s value: the plant's M(q) equals
    the full arm's at that elbow angle."""
    full = arm_robot("test_vendor2r_full", VENDOR, torque_limits=False)
    one = arm_robot("test_vendor2r_one", VENDOR, joints=("shoulder",),
                    q_start={"elbow": 0.7}, torque_limits=False)
    prep = one.prepared()
    assert one.inspect().joints == ("shoulder",)
    assert prep is not None and prep.locked == (("elbow", 0.7),)
    q = np.array([0.4, 0.7])
    M_full, g_full = mass_and_bias(mujoco.MjModel.from_xml_path(str(full.files()[1])), q)
    M_one, g_one = mass_and_bias(mujoco.MjModel.from_xml_path(str(one.files()[1])), q[:1])
    np.testing.assert_allclose(M_one[0, 0], M_full[0, 0], rtol=1e-12)
    np.testing.assert_allclose(g_one[0], g_full[0], rtol=1e-12)


@pytest.mark.skipif(not available(), reason="example-robot-data (extra arms) missing")
def test_example_robot_data_packages_resolve() -> None:
    """``package://example-robot-data/...`` resolves through the file's ancestors: UR5's
    meshes are all found (no note)."""
    from bench.robots.panda_files import source_dir

    ur5 = source_dir().parent / "ur_description" / "urdf" / "ur5_robot.urdf"
    assert prepare_urdf(ur5).notes == ()
