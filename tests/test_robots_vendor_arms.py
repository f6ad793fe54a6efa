"""The vendor arms of the arms chapter (bench/robots/vendor_arms.py): UR5 and xArm7 of
``example-robot-data`` as shipped, their scenarios, torque limits and friction from the files,
the claims carried over (A11-A13), and the module without the extra (nothing registered, the
claims table still loads).

The registered tests are skipped without ``example-robot-data``; the last one runs a fresh
interpreter in which the package looks uninstalled (as tests/test_cli_errors.py does).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.robots.panda_files import available

needs_arms = pytest.mark.skipif(not available(), reason="example-robot-data (extra arms) missing")

#: the files' <limit effort> [N m] (ur5_robot.urdf, xarm7.urdf)
EFFORT = {"ur5": (150.0, 150.0, 150.0, 28.0, 28.0, 28.0),
          "xarm7": (50.0, 50.0, 30.0, 30.0, 30.0, 20.0, 20.0)}
#: xarm7.urdf's <dynamics damping friction> per joint
XARM_DAMPING = (10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 2.0)


@needs_arms
@pytest.mark.parametrize("name", ["ur5", "xarm7"])
def test_registered_as_shipped_with_the_file_s_torque_limits(name) -> None:
    """The file loads unedited; the plant's torque range is the file's effort limit."""
    from bench.robots import get_robot
    from bench.robots.vendor_arms import robot_file

    cls = get_robot(name)
    assert cls.model_file == robot_file(name)
    r = cls()
    assert r.torque_limits == tuple((-e, e) for e in EFFORT[name])
    np.testing.assert_array_equal(r.start_pose(), np.zeros(len(EFFORT[name])))  # q = 0 inside
    _, V, _ = cls.excitation().bounds()
    assert np.all(V <= cls.velocity_limits() + 1e-12)


@needs_arms
def test_friction_is_the_file_s() -> None:
    """UR5: none; xArm7: the file's damping and 1 N m friction loss, estimated by default."""
    from bench.robots import get_robot

    ur5, xarm = get_robot("ur5")(), get_robot("xarm7")()
    assert not ur5.has_friction and not ur5.estimate_friction
    assert xarm.info.damping == XARM_DAMPING and xarm.info.frictionloss == (1.0,) * 7
    assert xarm.estimate_friction


@needs_arms
def test_scenarios_resolve_with_every_controller() -> None:
    """Nominal, payload (half the rated payload) and payload-fixed per arm, 5 s at 1 ms, RK4,
    every controller; the xArm7's diagnosis without friction columns."""
    import controllers
    from bench.experiments.scenarios import SCENARIOS
    from bench.pipeline.jobs import all_jobs

    names = [f"{a}-{k}" for a in ("ur5", "xarm7") for k in ("nominal", "payload",
                                                             "payload-fixed")]
    names.append("xarm7-nominal-rigid-model")
    for name in names:
        sc = SCENARIOS[name]
        cfg = sc.effective()
        assert sc.chapter == "arms" and cfg["duration"] == 5.0
        assert cfg["control_period"] == 0.001 and cfg["integrator"] == "rk4"
        assert cfg["omega0"] == [2.0 * math.pi * 2.0] * len(cfg["omega0"])
    assert SCENARIOS["ur5-payload"].effective()["ur5.payload"] == 2.5
    assert SCENARIOS["xarm7-payload"].effective()["xarm7.payload"] == 1.75
    assert SCENARIOS["ur5-payload-fixed"].effective()["adapt"] is False
    assert SCENARIOS["xarm7-nominal-rigid-model"].effective()["xarm7.estimate_friction"] is False
    jobs = all_jobs(scenarios=["ur5-nominal"])
    assert [j.controller for j in jobs] == list(controllers.CONTROLLERS)


@needs_arms
def test_carried_over_claims_load_and_name_the_vendor_runs() -> None:
    """A11-A13 follow A1, A3, A4 (same kinds, phrases and thresholds) on ur5-* and xarm7-*."""
    from bench.evaluation.claims import load_claims

    by = {c["id"]: c for c in load_claims()}
    for new, old in (("A11", "A1"), ("A12", "A3"), ("A13", "A4")):
        assert by[new]["source"].startswith("not from the sources: " + old)
        rules = {(c["phrase"], c["kind"], c["op"], c["lo"], c.get("hi")) for c in by[new]["checks"]}
        assert rules <= {(c["phrase"], c["kind"], c["op"], c["lo"], c.get("hi"))
                         for c in by[old]["checks"]}
        runs = [v["scenario"] for c in by[new]["checks"] for k, v in c.items()
                if isinstance(v, dict) and "scenario" in v]
        assert {r.split("-")[0] for r in runs} == {"ur5", "xarm7"}


#: a fresh interpreter in which ``example-robot-data`` (the extra ``arms``) looks uninstalled
_NO_ARMS = """
import importlib.metadata, importlib.util
real_dist, real_spec = importlib.metadata.distribution, importlib.util.find_spec
def dist(name):
    if name == "example-robot-data":
        raise importlib.metadata.PackageNotFoundError(name)
    return real_dist(name)
importlib.metadata.distribution = dist
importlib.util.find_spec = lambda n, *a: None if n == "example_robot_data" else real_spec(n, *a)
from bench.robots import ROBOTS
from bench.experiments.scenarios import SCENARIOS
from bench.evaluation.claims import evaluate_claims, load_claims
assert not {"ur5", "xarm7"} & set(ROBOTS), sorted(ROBOTS)
assert not [s for s in SCENARIOS if s.startswith(("ur5", "xarm7"))]
ids = {c["id"] for c in load_claims()}
assert {"A11", "A12", "A13"} <= ids
out = {c["id"]: c for c in evaluate_claims([])}
assert out["A11"]["verdict"] == "not evaluated", out["A11"]["verdict"]
print("ok")
"""


def test_without_the_extra_nothing_registers_and_the_claims_load() -> None:
    """Without ``example-robot-data``: no vendor robot or scenario; the claims table loads and
    the vendor claims are not evaluated (their runs need the extra), not an error."""
    from tests.egl_subprocess import run_python

    res = run_python(["-c", _NO_ARMS], timeout=300)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr
