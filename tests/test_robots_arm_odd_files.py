"""Odd model files are one line each (bench.robots.arm.check, bench.robots.arm.urdf): NaN
numbers, a URDF limit with lower > upper, a negative velocity limit, a limit that is not a
number are refused; a zero velocity limit is read as none and said in one note; a one-joint
arm runs."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from bench.cli.main import main
from bench.robots import ROBOTS
from bench.robots.arm.check import ArmModelError
from bench.robots.arm.urdf import prepare_urdf
from tests.arm_robots import DATA

VENDOR = DATA / "vendor2r.urdf"
ONE = """<mujoco model="one">
  <worldbody>
    <body name="link1" pos="{pos}">
      <joint name="j1" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="{mass}"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(autouse=True)
def _unregister():
    from bench.experiments.scenarios import SCENARIOS

    before_r, before_s = set(ROBOTS), set(SCENARIOS)
    yield
    for k in set(ROBOTS) - before_r:
        ROBOTS.pop(k)
    for k in set(SCENARIOS) - before_s:
        SCENARIOS.pop(k)


def _run(path: Path, capsys, controller: str = "kelly") -> tuple[int, str, str]:
    rc = main(["run", "--robot-file", str(path), "--controller", controller,
               "--set", "duration=0.05"])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("pos,mass,says", [
    ("nan 0 0", "1", "the position of body 'link1' is not finite"),
    ("0 inf 0", "1", "the position of body 'link1' is not finite"),
    ("0 0 0", "inf", "MuJoCo cannot load it"),  # MuJoCo's own refusal, one line
])
def test_non_finite_numbers_are_one_line(tmp_path, capsys, pos, mass, says):
    p = tmp_path / "odd.xml"
    p.write_text(ONE.format(pos=pos, mass=mass))
    rc, out, err = _run(p, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and out == "" and len(lines) == 1, err
    assert "internal error" not in err and says in err, err


def test_a_one_joint_arm_runs(tmp_path, capsys):
    p = tmp_path / "one.xml"
    p.write_text(ONE.format(pos="0 0 0", mass="1"))
    rc, out, err = _run(p, capsys)
    assert rc == 0, err
    assert "file-one" in out and "j1=" in out


def _edit(tmp_path: Path, joint: str, **attrs: str) -> Path:
    root = ET.parse(VENDOR).getroot()
    j = next(j for j in root.findall("joint") if j.get("name") == joint)
    j.find("limit").attrib.update(attrs)
    out = tmp_path / "vendor2r.urdf"
    ET.ElementTree(root).write(out)
    return out


@pytest.mark.parametrize("attrs,says", [
    ({"lower": "2", "upper": "-2"}, "joint 'shoulder': <limit lower=2 upper=-2> has lower > upper"),
    ({"velocity": "-1"}, "joint 'shoulder': <limit velocity=-1> is negative"),
    ({"effort": "lots"}, "<limit effort='lots'> is not a number"),
    ({"upper": "nan"}, "<limit upper='nan'> is not finite"),
])
def test_urdf_limits_that_cannot_be_meant_are_one_line(tmp_path, attrs, says):
    with pytest.raises(ArmModelError) as e:
        prepare_urdf(_edit(tmp_path, "shoulder", **attrs))
    assert says in str(e.value) and "\n" not in str(e.value)


def test_zero_velocity_limit_is_said_in_one_line(tmp_path):
    """Shipped files state velocity 0 for "not given" (example-robot-data's double pendulum):
    read as no limit, and said in one note; a locked joint's is not worth a word."""
    prep = prepare_urdf(_edit(tmp_path, "shoulder", velocity="0"))
    zero = [n for n in prep.notes if "velocity=0" in n]
    assert len(zero) == 1 and "shoulder" in zero[0] and "no velocity limit" in zero[0]
    assert dict(prep.velocity) == {"elbow": 2.0}
    locked = prepare_urdf(_edit(tmp_path, "shoulder", velocity="0"), ["elbow"])
    assert locked.joints == ("elbow",) and not any("velocity=0" in n for n in locked.notes)


#: two boxes on a floor: contacts at q = 0 that a small <size memory> cannot hold
BOXES = """<mujoco model="boxes"><size memory="{memory}"/>
  <worldbody><geom name="floor" type="plane" size="5 5 0.1" pos="0 0 -0.05"/>
    <body name="link1"><joint name="j1" type="hinge" axis="0 1 0"/>
      <geom type="box" size="0.15 0.1 0.1" pos="0.15 0 0" mass="1"/>
      <body name="link2" pos="0.3 0 0"><joint name="j2" type="hinge" axis="0 1 0"/>
        <geom type="box" size="0.15 0.1 0.1" pos="0.15 0 0" mass="1"/></body>
    </body>
  </worldbody>
</mujoco>
"""
#: a two-link arm and a stop (a world sphere) that link 1 touches for q1 in about [0.15, 0.75]
#: rad: never at q = 0 or at the check poses (bench.robots.arm.check), but during the run
#: (the reference swings q1 by 0.5 rad); 800 bytes of memory hold no contact
STOP = """<mujoco model="stop"><size memory="800"/>
  <worldbody>
    <geom name="stop" type="sphere" size="0.02" pos="0.1351 0 -0.0653"/>
    <body name="link1"><joint name="j1" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
      <body name="link2" pos="0.3 0 0"><joint name="j2" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1" contype="0"
              conaffinity="0"/></body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("memory", [600, 10000])
def test_a_stack_that_overflows_at_rest_is_refused_at_load(tmp_path, capsys, memory):
    """Contacts at q = 0 that the file's <size memory> cannot hold: MuJoCo's error at the
    check's first pose is one line, exit 2 (it was an internal error)."""
    p = tmp_path / "boxes.xml"
    p.write_text(BOXES.format(memory=memory))
    rc, out, err = _run(p, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and out == "" and len(lines) == 1, err
    assert "MuJoCo fails on the model" in err and "stack overflow" in err, err
    assert "internal error" not in err


def _stop_arm(tmp_path: Path) -> Path:
    p = tmp_path / "stop.xml"
    p.write_text(STOP)
    return p


def test_a_stack_that_overflows_mid_run_ends_it_as_diverged(tmp_path, capsys):
    """The stop is hit at t ≈ 0.8 s; MuJoCo's mj_stackAlloc error there ends the run as
    diverged with its time and the engine's message (it was an internal error), no score."""
    import json

    rc = main(["run", "--robot-file", str(_stop_arm(tmp_path)), "--controller", "kelly",
               "--set", "duration=2", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0 and "internal error" not in err, err
    rec = json.loads(out)
    assert rec["diverged"] is True and 0.1 < rec["diverged_at"] < 2.0, rec["diverged_at"]
    why = rec["diverged_reason"]
    assert why.startswith("MuJoCo error: mj_stackAlloc") and "\n" not in why
    assert "stack overflow" in why and "size memory" in why
    assert rec["rms_error"] == [None, None]


def test_a_stack_overflow_ends_one_episode_of_a_batch_as_alone(tmp_path, capsys):
    """In a batch the episode whose step raised ends as it does alone; one that ends before
    the stop is reached completes, and the others are not disturbed."""
    from bench.experiments.episode import episode_setup, run_episode
    from bench.experiments.scenarios import get_scenario
    from bench.sim.batch import simulate_batch

    assert main(["run", "--robot-file", str(_stop_arm(tmp_path)), "--controller", "kelly",
                 "--set", "duration=0.05"]) == 0  # registers file-stop
    capsys.readouterr()
    sc = get_scenario("file-stop")
    cfgs = [sc.effective({"duration": d}, "kelly") for d in (0.5, 2.0, 2.0)]
    alone = [run_episode(c, "kelly") for c in cfgs]
    batch = simulate_batch([episode_setup(c, "kelly") for c in cfgs])
    assert alone[0].diverged is None and batch[0].diverged is None
    for a, b in zip(alone, batch, strict=True):
        assert a.diverged == b.diverged and a.mujoco_warnings == b.mujoco_warnings
        assert np.array_equal(a.q, b.q) and np.array_equal(a.u, b.u)
    assert alone[1].diverged["reason"].startswith("MuJoCo error: mj_stackAlloc")


def test_a_stack_overflow_in_a_study_is_a_diverged_row(tmp_path, capsys):
    """Through ``mc`` (the batched path): each episode is a row diverged with the reason."""
    import pandas as pd

    out = tmp_path / "S"
    rc = main(["mc", "--robot-file", str(_stop_arm(tmp_path)), "--controller", "kelly",
               "--episodes", "2", "--out", str(out), "--set", "duration=2"])
    _, err = capsys.readouterr()
    assert rc == 0 and "internal error" not in err, err
    rows = pd.read_parquet(out / "episodes.parquet")
    assert rows["diverged"].all()
    assert rows["diverged_reason"].str.startswith("MuJoCo error: mj_stackAlloc").all()
