"""``python -m bench config``: the values a run reads, each marked with its origin."""

from __future__ import annotations

import re
import tomllib

import numpy as np
import pytest

from bench.cli.main import main


def _config(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[str, dict]:
    assert main(["config", *argv]) == 0
    out = capsys.readouterr().out
    return out, tomllib.loads(out)


def _origin(text: str, table: str, key: str) -> tuple[str, str]:
    """(value, origin) of ``key`` in ``[table]`` ("" for the run-level keys)."""
    body = text if not table else text.split(f"\n[{table}]\n", 1)[1].split("\n[", 1)[0]
    m = re.search(rf"^#? ?{re.escape(key)} = (.*?)  # \[([^\]]+)\]", body, re.M)
    assert m, (table, key)
    return m.group(1), m.group(2)


def test_gamma_inv_is_the_robot_default_the_run_uses(capsys):
    from bench.experiments.episode import make_controller
    from bench.experiments.scenarios import get_scenario
    from bench.robots.rt_robot import RTRobot

    text, data = _config(capsys, "rt-equivalent")
    for c in ("kelly", "slotine_li", "aid"):
        assert data[c]["gamma_inv"] == [100.0, 100.0, 100.0]
        assert _origin(text, c, "gamma_inv")[1] == "robot default"
    assert list(RTRobot().gamma_inv(3)) == [100.0, 100.0, 100.0]
    # what the built controller holds is what config printed
    ctrl = make_controller("kelly", get_scenario("rt-equivalent").effective({}, "kelly"))
    np.testing.assert_array_equal(np.ravel(ctrl.params.gamma_inv), [100.0, 100.0, 100.0])


def test_each_origin_is_marked(capsys, tmp_path):
    toml = tmp_path / "c.toml"
    toml.write_text("[kelly]\nkv = 30.0\n")
    text, _ = _config(capsys, "rt-equivalent", "--controller", "kelly", "--set", "lambda=10",
                         "--config", str(toml))
    assert _origin(text, "kelly", "lambda") == ("10.0", "--set")  # the scenario's 25, overridden
    assert _origin(text, "kelly", "kv") == ("30.0", "--config")
    assert _origin(text, "kelly", "kp") == ("100.0", "controller default")
    # the chapter-3 scenarios sample at 0.25 ms (docs/convergence.md, control sampling)
    assert _origin(text, "", "control_period") == ("0.00025", "scenario")
    assert _origin(text, "", "physics_dt") == ("0.00025", "scenario")
    assert _origin(text, "", "divergence_bound")[1] == "robot default"
    assert _origin(text, "", "omega0") == ("(unset)", "default")
    # without the user's keys the same values come from the scenario and the defaults
    text, _ = _config(capsys, "rt-equivalent", "--controller", "kelly")
    assert _origin(text, "kelly", "lambda") == ("25.0", "scenario")
    assert _origin(text, "kelly", "kv") == ("20.0", "controller default")


def test_designed_gains_are_marked_as_the_design(capsys):
    text, data = _config(capsys, "xy-exp-flex-diagonal", "--controller", "kelly")
    w0 = data["omega0"]
    assert _origin(text, "", "omega0")[1] == "scenario"
    assert _origin(text, "kelly", "kv")[1] == "§5.3 design"
    np.testing.assert_allclose(data["kelly"]["kp"], np.square(w0), rtol=1e-12)  # K_p = ω0²
    np.testing.assert_allclose(data["kelly"]["kv"], 2 * 0.7 * np.asarray(w0), rtol=1e-12)


def test_per_controller_keys_are_named_without_a_controller(capsys):
    text, _ = _config(capsys, "xy-exp-flex-diagonal")
    assert "# this scenario also sets per controller (kelly: omega0 = [" in text
    text, _ = _config(capsys, "rt-equivalent")
    assert "per controller" not in text


def test_one_controller_shows_what_the_specification_decided(capsys):
    text, data = _config(capsys, "rt-motor", "--controller", "computed_torque",
                         "--set", "theta_fraction=0.5")
    (line,) = [ln for ln in text.splitlines() if ln.startswith("# decided:")]
    assert line == ("# decided: initial estimates θ̂(0) of computed_torque = [7.5, 2.5, "
                    "4.166666666666667] [model units]")
    assert data["computed_torque"]["theta_fraction"] == 0.5
    assert _origin(text, "computed_torque", "theta_fraction") == ("0.5", "--set")
    text, _ = _config(capsys, "rt-motor")
    assert "# decided:" not in text


def test_an_arm_says_its_start_pose(capsys):
    """The start pose by joint: the PUMA's own (QN, Corke's nominal pose), then with
    ``puma560.q0`` by name (the joints not named keep the default rule, 0 inside the limits)."""
    text, data = _config(capsys, "puma-nominal")
    (line,) = [ln for ln in text.splitlines() if ln.startswith("# start pose")]
    assert line == ("# start pose q0 [rad, m]: j1 = 0, j2 = 0.785398, j3 = -3.14159, j4 = 0, "
                    "j5 = 0.785398, j6 = 0")
    text, data = _config(capsys, "puma-nominal", "--set", 'puma560.q0={"j2": 0.5}')
    (line,) = [ln for ln in text.splitlines() if ln.startswith("# start pose")]
    assert line == ("# start pose q0 [rad, m]: j1 = 0, j2 = 0.5, j3 = 0, j4 = 0, j5 = 0, "
                    "j6 = 0")
    assert data["puma560"]["q0"] == {"j2": 0.5}  # the TOML reads back as a table
    text, _ = _config(capsys, "rt-equivalent")
    assert "# start pose" not in text
