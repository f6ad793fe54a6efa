"""bench.cli.main, the command-line contract: ``run --json`` prints one JSON object, bad
input exits 2 with one line (``python -m bench`` in a subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bench.evaluation.metrics import compute
from bench.experiments.episode import run_episode
from bench.experiments.scenarios import get_scenario
from tests.oracles import rt_robot as A

ROOT = Path(__file__).resolve().parents[1]


# --- CLI ---------------------------------------------------------------------------------------
REQUIRED = ("scenario", "controller", "coords", "rms_error", "max_error", "rms_error_after_1s",
            "theta_names", "theta_hat_final", "diverged", "wall_time_s")
RUN = ["run", "rt-equivalent", "--controller", "kelly", "--json"]
GOOD = {
    "ok": [*RUN, "--set", "duration=1.5"],
    "diverged": ["run", "rt-equivalent-8ms", "--controller", "kelly", "--json",
                 "--set", "gamma_inv=1e9"],
}
#: name -> (arguments, words the single stderr line must contain)
BAD = {
    "unknown-scenario": (["run", "no-such-scenario", "--controller", "kelly", "--json"],
                         ("no-such-scenario", "rt-equivalent")),
    "unknown-controller": (["run", "rt-equivalent", "--controller", "no_such_ctrl", "--json"],
                           ("no_such_ctrl", "slotine_li")),
    "unknown-key": ([*RUN, "--set", "no_such_key=1"], ("no_such_key", "config SCENARIO")),
    "near-key": ([*RUN, "--set", "contrl_period=1"],
                 ("contrl_period", "did you mean control_period")),
    "duration-range": ([*RUN, "--set", "duration=-1"], ("duration", "0.01", "600")),
    "duration-nan": ([*RUN, "--set", "duration=NaN"], ("duration", "nan")),
    "unknown-variant": ([*RUN, "--set", "variant=no_such_variant"],
                        ("no_such_variant", "motor_friction")),
    "lambda-range": ([*RUN, "--set", "lambda=0"], ("lambda",)),
    "theta0-range": ([*RUN, "--set", "theta0_fraction=20"], ("theta0_fraction", "10")),
    "gamma-length": ([*RUN, "--set", "gamma_inv=[1,2]"], ("gamma_inv", "3")),
    "not-a-number": ([*RUN, "--set", "lambda=abc"], ("lambda", "abc")),
    # rt-equivalent's physics_dt is 0.25 ms: 0.3 ms is not a multiple of it
    "non-multiple": ([*RUN, "--set", "control_period=0.0003"],
                     ("control_period", "0.0003", "physics_dt")),
    "non-multiple-dt": ([*RUN, "--set", "physics_dt=0.003"], ("physics_dt", "0.003")),
    "set-syntax": ([*RUN, "--set", "duration"], ("--set", "duration")),
    "missing-controller": (["run", "rt-equivalent", "--json"], ("--controller",)),
}


@pytest.fixture(scope="module")
def cli_results():
    """Run every CLI case as ``sys.executable -m bench ...``, two at a time (2 cores)."""
    cases = {**GOOD, **{k: v[0] for k, v in BAD.items()}}
    out: dict[str, subprocess.CompletedProcess] = {}
    names = list(cases)
    for i in range(0, len(names), 2):
        procs = {n: subprocess.Popen([sys.executable, "-m", "bench", *cases[n]], cwd=ROOT,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for n in names[i : i + 2]}
        for n, p in procs.items():
            so, se = p.communicate(timeout=120)
            out[n] = subprocess.CompletedProcess(p.args, p.returncode, so, se)
    return out


def _one_json_object(stdout: str) -> dict:
    obj, end = json.JSONDecoder().raw_decode(stdout.strip())
    assert stdout.strip()[end:] == "", "more than one JSON value on stdout"
    assert isinstance(obj, dict)
    return obj


def test_cli_run_json_contract(cli_results):
    """Exactly one JSON object, the required keys, report order, SI units, physical sign; the
    numbers are those of run_episode + compute in this process (deterministic across runs)."""
    res = cli_results["ok"]
    assert res.returncode == 0, res.stderr
    obj = _one_json_object(res.stdout)
    assert set(REQUIRED) <= set(obj)
    assert obj["scenario"] == "rt-equivalent" and obj["controller"] == "kelly"
    assert obj["coords"] == ["r", "phi"]
    assert obj["theta_names"] == ["theta1", "theta2", "theta3"]
    for k in ("rms_error", "max_error", "rms_error_after_1s"):
        assert len(obj[k]) == 2 and all(isinstance(x, float) and x >= 0 for x in obj[k])
    assert len(obj["theta_hat_final"]) == 3
    assert obj["diverged"] is False and obj["wall_time_s"] > 0
    ep = run_episode(get_scenario("rt-equivalent").effective({"duration": 1.5}, "kelly"), "kelly")
    met = compute(ep, "rt-equivalent").to_dict()
    for k in ("rms_error", "max_error", "rms_error_after_1s", "theta_hat_final"):
        np.testing.assert_allclose(obj[k], met[k], rtol=1e-12, atol=0)
    # estimates grow from 0 % towards θ with the physical sign
    assert all(0 < x < y for x, y in zip(obj["theta_hat_final"], A.THETA, strict=True))


def test_cli_diverged_run_is_still_one_json_object(cli_results):
    """A diverging run exits 0 with one JSON object (MuJoCo's warning goes to stderr)."""
    res = cli_results["diverged"]
    assert res.returncode == 0, res.stderr
    obj = _one_json_object(res.stdout)
    assert obj["diverged"] is True and set(REQUIRED) <= set(obj)


@pytest.mark.parametrize("case", sorted(BAD))
def test_cli_bad_input_exits_2_with_one_line(cli_results, case):
    res = cli_results[case]
    words = BAD[case][1]
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].strip(), res.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.mark.parametrize("sc", ["xy-sim", "xy-exp-flex-circle"])
def test_cli_contract_xy(sc: str) -> None:
    out = subprocess.run([sys.executable, "-m", "bench", "run", sc, "--controller", "kelly",
                          "--set", "duration=0.5", "--json"], capture_output=True, text=True,
                         check=True)
    obj = json.loads(out.stdout)
    for key in ("scenario", "controller", "coords", "rms_error", "max_error",
                "rms_error_after_1s", "theta_names", "theta_hat_final", "diverged",
                "wall_time_s"):
        assert key in obj
    assert obj["theta_names"] == ["theta1", "theta2", "theta3", "theta4"]
    assert obj["coords"][:2] in (["x", "y"], ["x_motor", "y_motor"])


# --- the environment the CLI runs in ---------------------------------------------------------
def _env(**extra: str) -> dict[str, str]:
    import os

    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "PYTHONPATH": str(ROOT), **extra}
    return env


@pytest.mark.parametrize("env", [{"LC_ALL": "C", "PYTHONUTF8": "0"},
                                 {"PYTHONIOENCODING": "ascii"}])
def test_the_cli_prints_under_an_ascii_locale(env: dict[str, str]) -> None:
    """``list`` (≥, ω in its text) and ``list --json`` print, as UTF-8."""
    r = subprocess.run([sys.executable, "-m", "bench", "list"], cwd=ROOT, env=_env(**env),
                       capture_output=True, timeout=300)
    assert r.returncode == 0 and r.stderr == b"", r.stderr.decode(errors="replace")
    assert "rt-equivalent" in r.stdout.decode("utf-8")
    r = subprocess.run([sys.executable, "-m", "bench", "list", "--json"], cwd=ROOT,
                       env=_env(**env), capture_output=True, timeout=300)
    assert r.returncode == 0, r.stderr
    json.loads(r.stdout.decode("utf-8"))


@pytest.mark.parametrize(("stdout", "says"), [("closed", "stdout: it is closed"),
                                              ("/dev/full", "No space left on device")])
def test_a_failed_write_of_stdout_is_an_error(stdout: str, says: str) -> None:
    """Nothing written is not success: status 2 and one line on stderr."""
    import os

    if stdout == "/dev/full" and not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    cmd = [sys.executable, "-m", "bench", "run", "rt-motor", "--controller", "kelly",
           "--set", "duration=0.05", "--json"]
    if stdout == "closed":
        r = subprocess.run(["sh", "-c", '"$@" >&-', "sh", *cmd], cwd=ROOT, env=_env(),
                           capture_output=False, stderr=subprocess.PIPE, timeout=300)
    else:
        with open(stdout, "w") as fh:
            r = subprocess.run(cmd, cwd=ROOT, env=_env(), stdout=fh, stderr=subprocess.PIPE,
                               timeout=300)
    err = r.stderr.decode()
    assert r.returncode == 2 and err.count("\n") == 1 and says in err, err
