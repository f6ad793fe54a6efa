"""``run --robot-file``: a user's arm file runs with no code; bad files are one clear line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.cli.main import main

ARMS = Path(__file__).with_name("data") / "arms"


@pytest.fixture(autouse=True, scope="module")
def _unregister():
    """The file's robot and scenario are registered in this process: remove them after."""
    from bench.experiments.scenarios import SCENARIOS
    from bench.robots import ROBOTS

    before_r, before_s = set(ROBOTS), set(SCENARIOS)
    yield
    for k in set(ROBOTS) - before_r:
        ROBOTS.pop(k)
    for k in set(SCENARIOS) - before_s:
        SCENARIOS.pop(k)


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_a_user_file_runs_with_no_code(capsys):
    rc, out, _ = _run(["run", "--robot-file", str(ARMS / "arm3.xml"), "--controller",
                       "computed_torque", "--set", "duration=2", "--json"], capsys)
    r = json.loads(out)
    assert rc == 0 and not r["diverged"] and r["scenario"] == "file-arm3"
    assert len(r["coords"]) == 3
    assert max(r["rms_error_after_1s"]) < 1e-3  # exact model: discretisation-level tracking
    assert r["engine_warnings"] == []  # the record of what the engines said loading it


def test_a_dropped_collision_mesh_is_in_the_runs_record(tmp_path, capsys):
    """A URDF whose collision mesh is not found runs without it; the one stderr line and the
    run's JSON (``model_notes``) both say so."""
    urdf = tmp_path / "onelink.urdf"
    urdf.write_text(
        '<robot name="r"><link name="base"/><link name="l1"><collision><geometry>'
        '<mesh filename="package://no_such_pkg/meshes/x.stl"/></geometry></collision>'
        '<inertial><mass value="1"/><origin xyz="0.1 0 0"/><inertia ixx="0.01" iyy="0.01" '
        'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link><joint name="j1" '
        'type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>')
    rc, out, err = _run(["run", "--robot-file", str(urdf), "--controller", "slotine_li",
                         "--set", "duration=0.5", "--json"], capsys)
    r = json.loads(out)
    assert rc == 0 and len(r["model_notes"]) == 1
    assert "collision mesh(es) not found" in r["model_notes"][0]
    assert "package://no_such_pkg/meshes/x.stl" in r["model_notes"][0]
    assert r["model_notes"][0] in err


def test_the_same_file_from_a_config_file(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'robot_file = "{ARMS / "arm3.xml"}"\nduration = 1.5\n')
    rc, out, _ = _run(["run", "--config", str(cfg), "--controller", "kelly", "--json"], capsys)
    assert rc == 0 and json.loads(out)["scenario"] == "file-arm3"


@pytest.mark.parametrize("xml", [
    '<mujoco><worldbody><body name="b"><freejoint/><geom size=".1"/></body></worldbody></mujoco>',
    '<mujoco><worldbody><body name="b"><joint name="j" type="ball"/><geom size=".1"/></body>'
    '</worldbody></mujoco>',
    '<mujoco><worldbody><body><joint name="j" type="hinge"/><geom size=".1"/></body>'
    '</worldbody></mujoco>',
    "not xml at all",
])
def test_a_bad_file_is_one_line(tmp_path, capsys, xml):
    f = tmp_path / "bad.xml"
    f.write_text(xml)
    rc, out, err = _run(["run", "--robot-file", str(f), "--controller", "kelly", "--json"],
                        capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and out == "" and len(lines) == 1, err


def test_scenario_and_file_exclusive(capsys):
    rc, _, err = _run(["run", "rt-equivalent", "--robot-file", str(ARMS / "arm3.xml"),
                       "--controller", "kelly"], capsys)
    assert rc == 2 and "not both" in err
    rc, _, err = _run(["run", "--controller", "kelly"], capsys)
    assert rc == 2 and "--robot-file" in err


def test_the_files_keys_by_their_full_name(capsys):
    """``--set file_<stem>.payload=2`` (the README's key) is the robot's payload: the run differs
    from the unloaded one, and equals the one with the short key."""
    base = ["run", "--robot-file", str(ARMS / "arm3.xml"), "--controller", "pd", "--set",
            "duration=0.5", "--json"]
    runs = {}
    for label, extra in (("none", []), ("full", ["--set", "file_arm3.payload=2"]),
                         ("short", ["--set", "payload=2"])):
        rc, out, err = _run([*base, *extra], capsys)
        assert rc == 0, err
        runs[label] = json.loads(out)["rms_error"]
    assert runs["full"] == runs["short"] != runs["none"]


def test_a_files_key_without_the_file_says_how_to_load_it(capsys):
    rc, _, err = _run(["config", "rt-equivalent", "--set", "file_nofile.payload=2"], capsys)
    assert rc == 2 and "--robot-file nofile.xml" in err and len(err.splitlines()) == 1


def test_config_takes_the_file(capsys):
    rc, out, err = _run(["config", "--robot-file", str(ARMS / "arm3.xml"), "--set",
                         "file_arm3.payload=2"], capsys)
    assert rc == 0, err
    assert 'robot = "file_arm3"' in out and "[file_arm3]\npayload = 2.0  # [--set]" in out
    rc, _, err = _run(["config"], capsys)
    assert rc == 2 and "--robot-file" in err


def test_config_takes_the_file_from_a_config_file(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'robot_file = "{ARMS / "arm3.xml"}"\n[file_arm3]\npayload = 1.5\n')
    rc, out, err = _run(["config", "--config", str(cfg)], capsys)
    assert rc == 0, err
    assert "[file_arm3]\npayload = 1.5  # [--config]" in out


def test_tune_takes_the_file(tmp_path, capsys):
    rc, out, err = _run(["tune", "--robot-file", str(ARMS / "arm3.xml"), "--controller", "pd",
                         "--param", "file_arm3.payload", "--values", "0", "2", "--set",
                         "duration=2.05", "--out", str(tmp_path / "r"), "--json", "--quiet"],
                        capsys)
    assert rc == 0, err
    res = json.loads(out)
    assert res["scenario"] == "file-arm3" and [r["value"] for r in res["rows"]] == [0, 2]
    assert res["best"] == 0  # PD without a model of the payload tracks worse with it


def test_mc_takes_the_file(tmp_path, capsys):
    # 1.05 s: the study's statistic (the RMS error over t ≥ 1 s) needs a sample past 1 s
    rc, out, err = _run(["mc", "--robot-file", str(ARMS / "arm3.xml"), "--controller", "pd",
                         "--episodes", "2", "--perturb", "file_arm3.payload=abs-uniform:0:1",
                         "--set", "duration=1.05", "--scheduler", "serial",
                         "--out", str(tmp_path / "s"), "--json", "--quiet"], capsys)
    assert rc == 0, err
    assert json.loads(out)["scenario"] == "file-arm3"
    rc, _, err = _run(["mc", "--robot-file", str(ARMS / "arm3.xml"), "--controller", "pd",
                       "--episodes", "2", "--scheduler", "dask-local",
                       "--out", str(tmp_path / "d")], capsys)
    assert rc == 2 and "dask-local" in err and not (tmp_path / "d").exists()


def test_suite_takes_the_file(tmp_path, capsys):
    rc, _, err = _run(["suite", "--robot-file", str(ARMS / "arm3.xml"), "--controller", "pd",
                       "--out", str(tmp_path / "r"), "--quiet"], capsys)
    assert rc == 0, err
    rows = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert [(r["scenario"], r["controller"]) for r in rows] == [("file-arm3", "pd")]
    rc, _, err = _run(["suite", "--robot-file", str(ARMS / "arm3.xml"), "--scenario",
                       "rt-equivalent", "--out", str(tmp_path / "q")], capsys)
    assert rc == 2 and "not both" in err


def test_video_takes_the_file(tmp_path):
    """In a fresh interpreter (MuJoCo reads MUJOCO_GL at import): the file's robot is loaded
    after EGL is selected, and the MP4 is written."""
    from tests.egl_subprocess import run_python

    out = tmp_path / "v.mp4"
    res = run_python(["-m", "bench", "video", "--robot-file", str(ARMS / "arm3.xml"),
                      "--controller", "pd", "--set", "duration=0.2", "--width", "64",
                      "--height", "48", "--fps", "10", "--out", str(out), "--quiet"])
    if res.returncode == 2 and "EGL" in res.stderr:
        pytest.skip(f"no EGL: {res.stderr.strip()}")
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == str(out) and out.stat().st_size > 0


def test_start_pose_and_joints_are_keys(tmp_path, capsys):
    """``<robot>.q0`` by name (TOML inline table) or as a list moves the start of the exciting
    trajectory; ``<robot>.joints`` of a URDF controls those joints and locks the others at
    their q0; a name the arm does not have is one line naming the key."""
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario

    base = ["run", "--robot-file", str(ARMS / "arm3.xml"), "--controller", "computed_torque",
            "--set", "duration=0.3", "--json", "--save"]
    for i, q0 in enumerate(('{"shoulder": 0.3}', "[0.1, 0.2, 0.3]")):
        rc, _, err = _run([*base, str(tmp_path / f"{i}.npz"), "--set", f"file_arm3.q0={q0}"],
                          capsys)
        assert rc == 0, err
    import numpy as np

    from bench.results.npz import load_episode

    assert np.allclose(load_episode(tmp_path / "0.npz").ref_q[0], [0.0, 0.3, 0.0])
    assert np.allclose(load_episode(tmp_path / "1.npz").ref_q[0], [0.1, 0.2, 0.3])
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'robot_file = "{ARMS / "vendor2r.urdf"}"\nduration = 0.3\n'
                   '[file_vendor2r]\njoints = ["elbow"]\nq0 = {shoulder = 0.4}\n')
    rc, out, err = _run(["config", "--config", str(cfg)], capsys)
    assert rc == 0, err
    assert 'joints = ["elbow"]  # [--config]' in out and 'q0 = {"shoulder" = 0.4}' in out
    spec = get_scenario("file-vendor2r").effective(
        {"file_vendor2r.joints": ["elbow"], "file_vendor2r.q0": {"shoulder": 0.4}},
        "computed_torque")
    robot = spec.robot.built
    assert robot.info.joints == ("elbow",) and robot.prepared().locked == (("shoulder", 0.4),)
    ep = run_episode(spec, "computed_torque")
    assert ep.ref_q.shape[1] == 1 and max(abs(ep.q[:, 0] - ep.ref_q[:, 0])) < 1e-3
    rc, _, err = _run(["run", "--robot-file", str(ARMS / "arm3.xml"), "--controller", "pd",
                       "--set", 'file_arm3.q0={"nope": 1}'], capsys)
    assert rc == 2 and "file_arm3.q0 (start pose) names joint 'nope'" in err
