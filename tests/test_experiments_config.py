"""Configuration values are right or refused: nulls, types, settings that do nothing,
dimensions, memory; MuJoCo's warnings end a run as diverged and are not printed."""

from __future__ import annotations

import json
import math

import pytest

from bench.cli.main import main
from bench.errors import ConfigError
from bench.evaluation.metrics import compute
from bench.experiments.config import load_toml, parse_sets
from bench.experiments.episode import run_episode
from bench.experiments.scenarios import get_scenario


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _refused(argv: list[str], capsys: pytest.CaptureFixture[str], *words: str) -> str:
    rc, out, err = _run(argv, capsys)
    assert rc == 2, (argv, out, err)
    assert out == ""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


# --- null, booleans, numbers ------------------------------------------------------------------
@pytest.mark.parametrize("key", ["units", "adapt", "observer", "kv", "duration", "lambda", "seed"])
def test_null_refused_for_non_nullable_keys(key):
    with pytest.raises(ConfigError, match=f"{key}=null is not allowed"):
        parse_sets([f"{key}=null"])


@pytest.mark.parametrize("key", ["omega0", "gamma_inv", "divergence_bound", "ki_lambda"])
def test_null_of_nullable_key_means_its_default(key):
    assert parse_sets([f"{key}=null"]) == {key: None}
    c = "slotine_li_int" if key == "ki_lambda" else "kelly"
    sc = get_scenario("rt-equivalent")
    assert sc.effective({key: None}, c) == sc.effective({}, c)


@pytest.mark.parametrize(("item", "word"), [
    ("duration=true", "expected a number"),
    ("kv=false", "expected a number"),
    ("seed=true", "expected an integer"),
    ("adapt=1", "expected true or false"),
    ("adapt=0", "expected true or false"),
    ("adapt=2.5", "expected true or false"),
    ("duration=\"5\"", "expected a number"),
    ("kv=[]", "expected a number or a list"),
    ("kv=[[1, 2]]", "expected a number"),
    ("kv={}", "expected a number"),
    ("seed=1.5", "expected an integer"),
])
def test_wrong_types_refused(item, word):
    with pytest.raises(ConfigError, match=word):
        parse_sets([item])


@pytest.mark.parametrize("value", ["NaN", "Infinity", "-Infinity", "1e309", "-1e309"])
def test_non_finite_numbers_refused(value):
    with pytest.raises(ConfigError, match="out of range"):
        parse_sets([f"gamma_inv={value}"])


def test_bool_words_accepted():
    assert parse_sets(["adapt=false"]) == {"adapt": False}
    assert parse_sets(["adapt=off"]) == {"adapt": False}
    assert parse_sets(["adapt=yes"]) == {"adapt": True}


def test_duplicate_set_refused():
    with pytest.raises(ConfigError, match="given twice"):
        parse_sets(["kv=1", "kv=20"])
    with pytest.raises(ConfigError, match="kv=-1 is out of range"):  # not hidden by a later one
        parse_sets(["kv=-1", "kv=20"])


def test_record_every_is_gone():
    with pytest.raises(ConfigError, match="unknown configuration key 'record_every'"):
        parse_sets(["record_every=2"])


# --- TOML ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("content", "word"), [
    (b"duration = ", "not valid TOML"),
    (b"duration = 1\nduration = 2\n", "not valid TOML"),
    (b"\x00\x01\xff\xfe binary", "not UTF-8"),
    (b"[kv]\nx = 1\n", "unknown configuration key 'kv.x'"),
    (b"[kelly]\nlambda = 0\n", "kelly.lambda=0 is out of range"),
    (b"[kelly.sub]\nx = 1\n", "is a table"),
    (b"[table]\nduration = 1\n", "unknown configuration key"),
    (b"duration = true\n", "expected a number"),
    (b"nope = 1\n", "unknown configuration key"),
])
def test_bad_toml_is_one_clear_error(tmp_path, content, word):
    f = tmp_path / "c.toml"
    f.write_bytes(content)
    with pytest.raises(ConfigError, match=word):
        load_toml(f)


def test_toml_folder_is_not_a_file(tmp_path):
    with pytest.raises(ConfigError, match="is a folder"):
        load_toml(tmp_path)


# --- settings that do nothing ---------------------------------------------------------------------
@pytest.mark.parametrize(("scenario", "controller", "over", "words"), [
    ("rt-equivalent", "kelly", {"motor_dynamics": True}, ("motor_dynamics", "xy_table")),
    ("rt-equivalent", "kelly", {"units": "linear"}, ("units", "xy_table")),
    ("xy-sim", "kelly", {"estimate_friction": False}, ("estimate_friction", "rt_robot")),
    ("xy-sim", "kelly", {"disturbance": [1.0, 1.0]}, ("disturbance", "rt_robot")),
    ("rt-equivalent", "slotine_li", {"lambda": 5.0}, ("lambda", "slotine_li", "kelly")),
    ("rt-equivalent", "kelly", {"kd": 3.0}, ("kd", "kelly", "slotine_li")),
    ("rt-equivalent", "pd", {"theta0_fraction": 0.5}, ("theta0_fraction", "pd")),
    ("rt-equivalent", "pd", {"adapt": False}, ("adapt", "pd", "adaptive controllers")),
    ("rt-equivalent", "computed_torque", {"adapt": False}, ("adapt", "computed_torque")),
    ("rt-equivalent", "slotine_li_svd", {"adapt": False, "svd_atol": 1e-3},
     ("slotine_li_svd.svd_atol", "adapt=false")),
    ("rt-equivalent", "aid", {"adapt": False, "aid.aid_q": 2.0}, ("aid.aid_q", "adapt=false")),
    ("rt-equivalent", "kelly", {"adapt": False, "gamma_inv": 5.0},
     ("kelly.gamma_inv", "adapt=false")),
    ("rt-equivalent", "kelly", {"svd_gamma": 3.0}, ("svd_gamma", "slotine_li_svd")),
    ("rt-equivalent", "kelly", {"encoder_noise": 1e-3}, ("encoder_noise", "observer=ideal")),
    ("rt-equivalent", "kelly", {"seed": 3}, ("seed", "observer=ideal")),
    ("rt-equivalent", "kelly", {"diff_cutoff": 10.0}, ("diff_cutoff", "filtered_difference")),
    ("rt-equivalent", "kelly", {"beta": 0.7}, ("beta", "omega0")),
    ("xy-exp-rigid-diagonal", "kelly", {"kalman_q": 2.0}, ("kalman.q", "kalman.gain=dare")),
    ("rt-equivalent", "kelly", {"slotine_li.kd": 3.0}, ("slotine_li.kd", "controller kelly")),
    ("rt-equivalent", "kelly", {"kalman.gain": "dare"}, ("kalman.gain", "observer=ideal")),
    ("xy-exp-rigid-diagonal", "kelly", {"kelly.kv": 3.0}, ("kelly.kv", "omega0")),
    ("rt-equivalent", "kelly", {"acceleration": "none"}, ("acceleration", "kelly")),
])
def test_setting_that_does_nothing_is_refused(scenario, controller, over, words):
    with pytest.raises(ConfigError) as exc:
        get_scenario(scenario).effective(over, controller)
    for w in words:
        assert w in str(exc.value)


def test_setting_its_default_is_accepted_anywhere():
    cfg = get_scenario("rt-equivalent").effective(
        {"motor_dynamics": False, "encoder_counts": 0, "adapt": True}, "computed_torque")
    assert "xy_table.motor_dynamics" not in cfg and "computed_torque.kv" in cfg


def test_report_kalman_gain_refused_on_the_rt_robot():
    cfg = get_scenario("rt-equivalent").effective(
        {"observer": "kalman", "input_delay": 1, "control_period": 0.008}, "kelly")
    with pytest.raises(ConfigError, match=r"kalman.gain='report'.*rt_robot"):
        run_episode(cfg, "kelly")


def test_acceleration_from_a_missing_observer_refused():
    with pytest.raises(ConfigError, match=r"acceleration='observer' needs an observer"):
        get_scenario("rt-equivalent").effective({"acceleration": "observer"}, "aid")


# --- dimensions and memory ---------------------------------------------------------------------------
@pytest.mark.parametrize(("over", "key"), [
    ({"kv": [1.0, 2.0, 3.0]}, "kv"),
    ({"kd": [1.0]}, "kd"),
    ({"gamma_inv": [1.0, 2.0]}, "gamma_inv"),
    ({"disturbance": [1.0, 2.0, 3.0]}, "disturbance"),
])
def test_wrong_length_names_the_key(over, key):
    c = "kelly" if key != "kd" else "slotine_li"
    with pytest.raises(ConfigError, match=rf"^(kelly|slotine_li|rt_robot)\.{key}="):
        get_scenario("rt-equivalent").effective(over, c)


def test_episode_that_cannot_fit_is_refused_up_front(capsys):
    line = _refused(["run", "rt-equivalent", "--controller", "kelly", "--set", "duration=600",
                     "--set", "control_period=1e-6", "--set", "physics_dt=1e-6", "--json"],
                    capsys, "GiB", "600,000,000")
    assert "control samples" in line


# --- MuJoCo warnings -------------------------------------------------------------------------------
def test_bad_ctrl_warning_ends_the_run_as_diverged(capfd):
    """A huge input: MuJoCo zeroes it and warns; the run is recorded as diverged there."""
    # the scene's Euler (chapter 3's RK4 leaves the error bound first at these gains)
    rc = main(["run", "rt-equivalent", "--controller", "kelly", "--set", "physics_dt=0.01",
               "--set", "control_period=0.01", "--set", "kp=1e7", "--set", "kv=1e5",
               "--set", "integrator=euler", "--json"])
    out, err = capfd.readouterr()
    assert rc == 0 and err == ""  # MuJoCo's own message is captured, not printed
    r = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert r["diverged"] and "mjWARN_BADCTRL" in r["diverged_reason"]
    assert "Nan, Inf or huge value in CTRL" in r["diverged_reason"]
    assert r["diverged_at"] <= 0.05
    assert all(v is None for v in r["rms_error"]) and r["J_e"] is None
    assert r["complete"] is False and r["ran_s"] == pytest.approx(r["diverged_at"] + 0.01)


def test_diverged_at_is_the_first_warning_not_the_error_bound():
    # at 1 ms (the time below was measured there; rt-equivalent samples at 0.25 ms)
    cfg = get_scenario("rt-equivalent").effective(
        {"lambda": 1e4, "control_period": 1e-3, "physics_dt": 1e-3}, "kelly")
    ep = run_episode(cfg, "kelly")
    assert ep.diverged is not None and "mjWARN" in ep.diverged["reason"]
    assert ep.diverged["time"] == pytest.approx(0.012, abs=2e-3)
    assert ep.mujoco_warnings and "Time = " in ep.mujoco_warnings[0]
    met = compute(ep)
    assert met.rms_error == [None, None]
    assert all(math.isfinite(v) for v in met.rms_error_until_divergence)


def test_warning_hook_is_restored_after_a_run():
    import mujoco

    before = mujoco.get_mju_user_warning()
    run_episode(get_scenario("rt-equivalent").effective({"lambda": 1e4}, "kelly"), "kelly")
    assert mujoco.get_mju_user_warning() is before


def test_toml_tables_are_owners_keys(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("duration = 1.0\nlambda = 5.0\n[kelly]\nkv = [1.0, 2.0]\n[kalman]\ngain = 'dare'\n")
    assert load_toml(f) == {"duration": 1.0, "lambda": 5.0, "kelly.kv": [1.0, 2.0],
                            "kalman.gain": "dare"}


def test_owned_keys_and_aliases_name_the_same_value():
    sc = get_scenario("rt-equivalent")
    a = sc.effective({"lambda": 7.0, "gamma_inv": 50.0}, "kelly")
    b = sc.effective({"kelly.lambda": 7.0, "kelly.gamma_inv": 50.0}, "kelly")
    assert a == b and a["kelly.lambda"] == 7.0 and a["kelly.gamma_inv"] == 50.0
    with pytest.raises(ConfigError, match="given twice"):
        parse_sets(["kalman_q=1", "kalman.q=2"])


def test_a_run_holds_only_the_keys_it_reads():
    cfg = get_scenario("rt-equivalent").effective({}, "slotine_li")
    owners = {k.split(".")[0] for k in cfg if "." in k}
    assert owners == {"rt_robot", "slotine_li", "plant"}
    assert cfg["slotine_li.gamma_inv"] == [100.0, 100.0, 100.0]  # the robot's default, filled
    cfg = get_scenario("xy-exp-rigid-circle").effective({}, "kelly")
    assert {k.split(".")[0] for k in cfg if "." in k} == {"xy_table", "encoder", "kalman", "kelly",
                                                         "plant"}


@pytest.mark.parametrize("key", ["q", "r", "gain", "bd", "counts", "noise", "cutoff"])
def test_sensing_keys_have_no_bare_alias(key):
    """Only the documented old names are aliases of sensing keys (kalman_q, encoder_counts…)."""
    with pytest.raises(ConfigError, match=f"unknown configuration key '{key}'"):
        parse_sets([f"{key}=1"])
