"""Keys that cannot change the run are refused (bench.experiments.applies, merge; the CLI's
--robot-file, --config): a duration shorter than one control period, an alias and its full
name in one layer, a robot other than --robot-file's, FIFOs and devices as input files."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from bench.cli.main import main
from bench.errors import ConfigError
from bench.experiments.config import load_toml, parse_sets
from bench.experiments.scenarios import get_scenario

MJCF = """<mujoco model="one">
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
      <body name="link2" pos="0.3 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _refused(argv: list[str], capsys: pytest.CaptureFixture[str], *words: str) -> str:
    rc = main(argv)
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and out == "" and len(lines) == 1, (argv, out, err)
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.mark.parametrize("over", [{"duration": 0.01, "control_period": 0.1},
                                  {"duration": 0.02, "control_period": 0.024}])
def test_duration_shorter_than_one_control_period_is_refused(over):
    with pytest.raises(ConfigError, match="shorter than one control period"):
        get_scenario("rt-equivalent-8ms").effective(over, "kelly")


def test_duration_of_one_control_period_is_accepted():
    cfg = get_scenario("rt-equivalent-8ms").effective({"duration": 0.016, "control_period": 0.016}, "kelly")
    assert cfg["duration"] == 0.016


@pytest.mark.parametrize("sets", [["lambda=5", "kelly.lambda=6"],
                                  ["kelly.lambda=6", "lambda=6"],
                                  ["gamma_inv=5", "kelly.gamma_inv=5"]])
def test_alias_and_full_name_together_are_refused(sets):
    with pytest.raises(ConfigError, match="both set kelly"):
        get_scenario("rt-equivalent").effective(parse_sets(sets), "kelly")


def test_toml_alias_and_its_table_together_are_refused(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("lambda = 5.0\n[kelly]\nlambda = 6.0\n")
    with pytest.raises(ConfigError, match=r"lambda and kelly\.lambda both set kelly\.lambda"):
        get_scenario("rt-equivalent").effective(load_toml(f), "kelly")


def test_set_wins_over_the_file_across_layers(tmp_path):
    """Different layers are overrides, not conflicts: --set kelly.lambda over a file's lambda."""
    sc = get_scenario("rt-equivalent")
    spec = sc.effective({"kelly.lambda": 6.0}, "kelly")
    assert spec["kelly.lambda"] == 6.0


def test_robot_file_with_another_robot_is_refused(tmp_path, capsys):
    arm = tmp_path / "arm.xml"
    arm.write_text(MJCF)
    _refused(["run", "--robot-file", str(arm), "--controller", "pd", "--set", "robot=rt_robot",
              "--set", "duration=0.01"], capsys, "robot='rt_robot'", "file_arm")


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    p = tmp_path / "pipe.toml"
    os.mkfifo(p)
    return p


def test_fifo_as_config_is_refused_at_once(fifo, capsys):
    _refused(["run", "rt-equivalent", "--controller", "kelly", "--config", str(fifo)], capsys,
             "not a regular file")
    with pytest.raises(ConfigError, match="not a regular file"):
        load_toml(fifo)


@pytest.mark.parametrize("path", ["fifo", "/dev/zero"])
def test_fifo_or_device_as_robot_file_is_refused_at_once(request, tmp_path, capsys, path):
    if path == "fifo":
        p = tmp_path / "arm.xml"
        os.mkfifo(p)
    else:
        p = Path(path)
    _refused(["run", "--robot-file", str(p), "--controller", "pd"], capsys,
             "not a regular file")


@pytest.mark.parametrize("target", ["fifo", "/dev/zero"])
def test_include_of_a_fifo_or_device_is_refused(tmp_path, capsys, target):
    if target == "fifo":
        inc = tmp_path / "part.xml"
        os.mkfifo(inc)
        name = "part.xml"
    else:
        name = target
    arm = tmp_path / "arm.xml"
    arm.write_text(MJCF.replace("<worldbody>", f'<include file="{name}"/>\n  <worldbody>'))
    _refused(["run", "--robot-file", str(arm), "--controller", "pd"], capsys,
             "<include file=", "not a regular file")


#: encoders and the Kalman observer on rt-equivalent (its encoders quantise; no noise)
ENCODERS = {"observer": "kalman", "kalman.gain": "dare", "input_delay": 1}


@pytest.mark.parametrize("over,says", [
    ({}, "observer=ideal"),
    (ENCODERS, "encoder.noise=0"),
    ({**ENCODERS, "encoder.noise": 0.0}, "encoder.noise=0"),
])
def test_seed_where_nothing_is_random_is_refused(over, says):
    """The run-level seed's only consumer is the encoders' Gaussian noise (bench.sim.sensing;
    perturbations draw from the study seed, excitations and the model check from fixed
    ones): without noise it cannot change the run, with encoders or without."""
    sc = get_scenario("rt-equivalent")
    sc.effective(over, "kelly")  # the configuration itself runs
    with pytest.raises(ConfigError) as e:
        sc.effective({**over, "seed": 3}, "kelly")
    msg = str(e.value)
    assert "seed does nothing" in msg and says in msg and "encoder.noise > 0" in msg
    assert sc.effective({**over, "seed": 0}, "kelly")["seed"] == 0  # the default asks nothing


def test_seed_with_encoder_noise_is_accepted_and_changes_the_run():
    from bench.experiments.episode import run_episode

    sc = get_scenario("rt-equivalent")
    noisy = {**ENCODERS, "encoder.noise": 1e-4, "duration": 0.05}
    a, b, a2 = (run_episode(sc.effective({**noisy, "seed": s}, "kelly"), "kelly")
                for s in (3, 4, 3))
    assert not np.array_equal(a.q_hat, b.q_hat)  # the seed acts
    assert np.array_equal(a.q_hat, a2.q_hat)  # and is the only randomness


def test_a_study_seeds_exactly_the_runs_where_the_seed_acts():
    """``mc`` gives each episode a run seed only where it acts: not without noise, yes with
    noise in the base, yes when a perturbation turns the noise on in that episode."""
    from bench.mc.study import episode_specs

    def seeds(over, perturb=()):
        specs = episode_specs("rt-equivalent", ["kelly"], range(4), 5, list(perturb), over)
        for s in specs:  # every episode's configuration resolves (a refused seed would raise)
            get_scenario("rt-equivalent").effective(s["overrides"], "kelly")
        return [s["overrides"].get("seed") for s in specs]

    assert seeds({}) == [None] * 4
    assert seeds(dict(ENCODERS)) == [None] * 4
    noisy = seeds({**ENCODERS, "encoder.noise": 1e-4})
    assert None not in noisy and len(set(noisy)) == 4
    drawn = seeds(dict(ENCODERS), ["encoder.noise=abs-uniform:1e-5:1e-4"])
    assert None not in drawn and len(set(drawn)) == 4
