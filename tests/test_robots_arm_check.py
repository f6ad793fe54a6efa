"""The consistency check of an arm's model file (bench/robots/arm/check.py): the planted-error
files are tests/data/arms/arm3.xml with one edit each, written to a temporary folder; each is
refused with one ArmModelError naming the joint, body, tendon or constraint, and what MuJoCo
reads (the controller model is built from its compiled model) passes: a second root body, bodies
inside a <frame>, a jointless root body with a pos."""

from __future__ import annotations

import pytest

from bench.errors import ConfigError
from bench.robots import ROBOTS
from bench.robots.arm.check import ArmModelError, inspect_arm
from bench.robots.arm.from_file import arm_robot
from dynamics.structure import ModelStructureError
from tests.arm_robots import ARM3

BASE = ARM3.read_text()
ELBOW = '<joint name="elbow" type="hinge" axis="0 1 0" range="-2 2" armature="0.015"/>'
WAIST = '<joint name="waist" type="hinge" axis="0 0 1" armature="0.05"/>'
FOREARM = '<body name="forearm" pos="0.4 0 0">'


def _edit(old: str, new: str, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


PLANTED = [
    ("free joint", _edit(WAIST, '<freejoint name="waist"/>'), None,
     r"joint 'waist' of body 'base_link' is a free joint"),
    ("ball joint", _edit(ELBOW, '<joint name="elbow" type="ball"/>'), None,
     r"joint 'elbow' of body 'forearm' is a ball joint"),
    ("unnamed body", _edit(FOREARM, '<body pos="0.4 0 0">'), None,
     r"joint 'elbow' sits in an unnamed body \(a child of 'upper_arm'\)"),
    ("two joints in a body", _edit(ELBOW, ELBOW + '<joint name="roll" axis="1 0 0"/>'), None,
     r"body 'forearm' has 2 joints"),
    ("tendon", _edit("</worldbody>", '</worldbody><tendon><fixed name="coupling">'
                     '<joint joint="shoulder" coef="1"/><joint joint="elbow" coef="-1"/>'
                     '</fixed></tendon>'), None, r"tendon 'coupling': Pinocchio cannot"),
    ("equality", _edit("</worldbody>", '</worldbody><equality><joint name="lock_elbow" '
                       'joint1="elbow" joint2="shoulder"/></equality>'), None,
     r"equality constraint 'lock_elbow' \(joint\): Pinocchio cannot"),
    ("joint order swap", BASE, ("shoulder", "waist", "elbow"),
     r"MuJoCo orders the joints \['waist', 'shoulder', 'elbow'\], the robot declares "
     r"\['shoulder', 'waist', 'elbow'\]"),
    ("declared joint missing", BASE, ("waist", "shoulder", "wrist"),
     r"joint 'wrist' of the robot is not in MuJoCo's model"),
    ("joint spring", _edit(ELBOW, ELBOW.replace("/>", ' stiffness="3"/>')), None,
     r"joint 'elbow' has a spring"),
    ("actuator armature", _edit("</worldbody>", '</worldbody><actuator><motor name="m" '
                                'joint="elbow" armature="0.1"/></actuator>'), None,
     r"inertia matrix differ at joint 'elbow' \(body 'forearm'\)"),
]


@pytest.mark.parametrize(("what", "xml", "joints", "match"), PLANTED, ids=[p[0] for p in PLANTED])
def test_consistency_check_refuses_planted_errors(tmp_path, what, xml, joints, match) -> None:
    """Each planted error is refused at construction with one ArmModelError (a ConfigError and
    a ModelStructureError) naming the joint, body, tendon or constraint; nothing is
    registered."""
    p = tmp_path / "bad.xml"
    p.write_text(xml)
    with pytest.raises(ArmModelError, match=match) as info:
        inspect_arm(p, p, joints)
    assert isinstance(info.value, ConfigError) and isinstance(info.value, ModelStructureError)
    assert "\n" not in str(info.value)
    with pytest.raises(ArmModelError):
        arm_robot("test_bad_arm", p, joints=joints)
    assert "test_bad_arm" not in ROBOTS


def test_consistency_check_compares_the_poses_of_scene_and_model(tmp_path) -> None:
    """A scene that simulates another arm than the model file: a longer upper arm differs at
    q = 0, a flipped elbow axis only away from q = 0; a scene without the elbow misses a joint
    Pinocchio reads; the file as its own scene passes."""
    inspect_arm(ARM3, ARM3)
    cases = [
        (_edit(FOREARM, '<body name="forearm" pos="0.45 0 0">'),
         r"body 'forearm' \(joint 'elbow'\) is placed differently by MuJoCo and Pinocchio at "
         r"q = 0"),
        (_edit(ELBOW, ELBOW.replace('axis="0 1 0"', 'axis="0 -1 0"')),
         r"body 'forearm' \(joint 'elbow'\) is placed differently .* at q = \["),
        (_edit(ELBOW, ""), r"Pinocchio read joint 'elbow', not in the expected joints"),
    ]
    for k, (xml, match) in enumerate(cases):
        scene = tmp_path / f"scene{k}.xml"
        scene.write_text(xml)
        with pytest.raises(ArmModelError, match=match):
            inspect_arm(ARM3, scene)


def test_consistency_check_accepts_what_both_read_alike(tmp_path) -> None:
    """A joint ``ref``, degrees with Euler angles and an offset, tilted joint: both engines
    agree (the controller model is MuJoCo's reading)."""
    xml = _edit(ELBOW, ELBOW.replace('axis="0 1 0"', 'pos="0.05 0 0.02" axis="0 1 0.2" ref="0.3"'))
    xml = _edit(FOREARM, '<body name="forearm" pos="0.4 0 0" euler="0.3 0.2 0.1">', xml)
    p = tmp_path / "alike.xml"
    p.write_text(xml)
    assert inspect_arm(p, p).joints == ("waist", "shoulder", "elbow")


ACCEPTED = [
    ("a second root body", _edit("  </worldbody>", '<body name="extra" pos="1 0 0">'
                                 '<joint name="slider" type="slide" axis="1 0 0" ref="0.2"/>'
                                 '<inertial pos="0 0 0" mass="1" diaginertia="0.01 '
                                 '0.01 0.01"/></body></worldbody>'),
     ("waist", "shoulder", "elbow", "slider")),
    ("joints in a <frame>", _edit(FOREARM, '<frame pos="0 0 0.1" euler="0 0.2 0">' + FOREARM).replace(
        "</body>\n      </body>\n    </body>", "</body></frame>\n      </body>\n    </body>"),
     ("waist", "shoulder", "elbow")),
    ("a jointless root body with a pos (an arm on a pedestal)",
     _edit("    </body>\n  </worldbody>", "    </body>\n    </body>\n  </worldbody>",
           _edit('    <body name="base_link" pos="0 0 0.1">',
                 '    <body name="pedestal_top" pos="0.2 -0.1 0.1" euler="0 0 0.4">\n'
                 '    <body name="base_link" pos="0 0 0.1">')),
     ("waist", "shoulder", "elbow")),
]


@pytest.mark.parametrize(("what", "xml", "joints"), ACCEPTED, ids=[a[0] for a in ACCEPTED])
def test_consistency_check_accepts_what_mujoco_reads(tmp_path, what, xml, joints) -> None:
    """Files that a second parser (Pinocchio's MJCF reader) got wrong pass: the controller
    model is built from MuJoCo's compiled model, and the check (frames, M, g, Coriolis at random
    poses) holds."""
    p = tmp_path / "ok.xml"
    p.write_text(xml)
    assert inspect_arm(p, p).joints == joints
