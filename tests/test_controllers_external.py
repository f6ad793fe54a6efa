"""Controllers from outside the package (controllers/external.py, guard.py, plugins.py).

A user's class by file path and by module path runs like a built-in law (``run``, ``config``,
``bench``, ``mc`` with worker processes); ``examples/my_controller.py`` with σ = 0 is the
built-in Slotine-Li law, so its records must equal ``slotine_li``'s bit for bit. Entry points
of an installed distribution (a ``*.dist-info`` folder on ``sys.path``) add controllers and
robots; a broken one is one warning line and leaves the other names working. Every bad
reference is one line on stderr and exit status 2; a non-finite output ends the run as
diverged. The results cache key changes when the user's file changes.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "my_controller.py"
FILE_REF = "examples/my_controller.py:MyController"
#: the metrics that depend on the simulation only (not on the wall clock)
SKIP = ("wall_time_s",)


def _cli(*args: str, pythonpath: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([*pythonpath, str(ROOT)])}
    env.pop("ADAPTIVE_BENCH_CONTROLLERS", None)
    return subprocess.run([sys.executable, "-m", "bench", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def _metrics(out: str) -> dict[str, Any]:
    d = json.loads(out)
    return {k: v for k, v in d.items() if k not in SKIP}


# --- file path, module path, the built-in peer -----------------------------------------------
def test_file_and_module_references_run_the_example_as_slotine_li(run_scenario: Any) -> None:
    """Both references give the same metrics, and σ = 0 gives exactly slotine_li's."""
    by_file = _cli("run", "rt-motor", "--controller", FILE_REF, "--json")
    by_module = _cli("run", "rt-motor", "--controller", "my_controller:MyController", "--json",
                     pythonpath=(str(ROOT / "examples"),))
    assert by_file.returncode == 0 and by_module.returncode == 0, by_file.stderr + by_module.stderr
    a, b = _metrics(by_file.stdout), _metrics(by_module.stdout)
    assert a == b
    assert a["controller"] == "my_controller" and a["complete"] is True
    from bench.evaluation.metrics import compute

    peer = compute(run_scenario("rt-motor", "slotine_li"), "rt-motor").to_dict()
    assert a["rms_error"] == peer["rms_error"]  # bit for bit, e.g. 0.1296 m, 0.156 rad
    assert a["theta_hat_final"] == peer["theta_hat_final"]
    # measured with RK4's corrected DC-motor current (bench/sim/activation.py)
    assert a["rms_error"][0] == pytest.approx(0.1296, abs=1e-3)


def test_keys_in_set_and_toml(isolated_controllers: Any, tmp_path: Path,
                              capsys: pytest.CaptureFixture[str]) -> None:
    """The class's section is ``[my_controller]``: --set, its short alias and TOML."""
    from bench.cli.main import main

    assert main(["config", "rt-motor", "--controller", FILE_REF,
                 "--set", "my_controller.sigma=2"]) == 0
    out = capsys.readouterr().out
    assert "[my_controller]" in out and "\nsigma = 2" in out
    toml = tmp_path / "c.toml"
    toml.write_text("[my_controller]\nsigma = 3.5\nkd = [100, 50]\n")
    assert main(["config", "rt-motor", "--controller", FILE_REF, "--config", str(toml)]) == 0
    out = capsys.readouterr().out
    assert "\nsigma = 3.5" in out and "\nkd = [100.0, 50.0]" in out
    assert main(["config", "rt-motor", "--controller", FILE_REF, "--set", "sigma=-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "sigma" in err and "[0, 1000]" in err


def test_a_run_with_sigma_differs_from_slotine_li(isolated_controllers: Any,
                                                  run_scenario: Any) -> None:
    """σ > 0 changes the law (the peer check above is not vacuous): the estimates leak."""
    import controllers

    name = controllers.get(str(EXAMPLE) + ":MyController").name
    base = run_scenario("rt-motor", "slotine_li", duration=1.0)
    leak = run_scenario("rt-motor", name, duration=1.0, **{"my_controller.sigma": 5.0})
    # |θ̂ − θ̂0| after 1 s is smaller with the leakage (θ̂0 = θ: 100 % initial estimates)
    assert np.abs(leak.theta[-1] - leak.theta[0]).max() < np.abs(
        base.theta[-1] - base.theta[0]).max()


# --- worker processes ----------------------------------------------------------------------
def test_mc_with_two_processes(tmp_path: Path) -> None:
    """Each episode runs both laws on the same draw of theta0_fraction: identical rows."""
    import pyarrow.parquet as pq

    out = tmp_path / "mc"
    r = _cli("mc", "rt-motor", "--controller", FILE_REF, "--controller", "slotine_li",
             "--episodes", "2", "--jobs", "2", "--set", "duration=1.2",
             "--perturb", "theta0_fraction=abs-uniform:0.5:1.5", "--out", str(out))
    assert r.returncode == 0, r.stderr
    rows = pq.read_table(out / "episodes.parquet").to_pylist()
    by = {(row["episode"], row["controller"]): row for row in rows}
    assert sorted(by) == [(0, "my_controller"), (0, "slotine_li"), (1, "my_controller"),
                          (1, "slotine_li")]
    draws = [by[(i, "my_controller")]["theta0_fraction"] for i in (0, 1)]
    assert draws[0] != draws[1] and all(0.5 <= d <= 1.5 for d in draws)
    for i in (0, 1):
        mine, peer = by[(i, "my_controller")], by[(i, "slotine_li")]
        cols = [k for k in mine if k.startswith(("rms_error", "theta_hat_final"))]
        assert cols and all(mine[k] == peer[k] for k in cols)


def _rms_in_worker(name: str) -> list[float]:
    """In a fresh (spawned) process: an episode of a controller known by its name only."""
    from bench.evaluation.metrics import compute
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario

    ep = run_episode(get_scenario("rt-motor").effective({"duration": 0.5}, name), name)
    return list(compute(ep, "rt-motor").to_dict()["rms_error"])


def test_spawned_worker_resolves_the_name(isolated_controllers: Any, run_scenario: Any) -> None:
    """A spawned worker (no inherited registry, as a Dask worker's) gets only the name."""
    import controllers
    from bench.evaluation.metrics import compute
    from controllers.external import ENV

    name = controllers.get(FILE_REF).name
    assert json.loads(os.environ[ENV]) == {name: f"{EXAMPLE}:MyController"}
    here = compute(run_scenario("rt-motor", name, duration=0.5), "rt-motor").to_dict()
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        there = pool.submit(_rms_in_worker, name).result(timeout=600)
    assert there == here["rms_error"]


# --- entry points --------------------------------------------------------------------------
PLUGIN = '''
import numpy as np
from controllers import Controller

class ZeroLaw(Controller):
    """No input at all."""
    adaptive = False

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        return np.zeros(self.n), np.zeros_like(x)
'''
ENTRY_POINTS = """[adaptive_bench.controllers]
zero_law = demo_plugin:ZeroLaw
broken_law = no_such_module_xyz:Foo
kelly = demo_plugin:ZeroLaw

[adaptive_bench.robots]
test_cart = tests.plugin_cart.cart_robot
"""


def _distribution(folder: Path) -> Path:
    info = folder / "demo_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: demo-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    (folder / "demo_plugin.py").write_text(PLUGIN)
    return folder


def test_entry_points_from_a_distribution(tmp_path: Path) -> None:
    site = str(_distribution(tmp_path / "site"))
    listed = _cli("list", pythonpath=(site,))
    assert listed.returncode == 0, listed.stderr
    assert "zero_law" in listed.stdout and "test-cart-sine" in listed.stdout  # robot's scenario
    assert "  kelly " in listed.stdout and "Kelly's adaptive computed torque" in listed.stdout
    warnings = listed.stderr.strip().splitlines()
    assert len(warnings) == 2 and all(w.startswith("adaptive-bench: warning: entry point")
                                      and "'demo-plugin 0.1'" in w for w in warnings)
    assert "broken_law = no_such_module_xyz:Foo" in warnings[0]
    assert "'kelly' is already the controller controllers.kelly.Kelly" in warnings[1]
    ok = _cli("run", "rt-motor", "--controller", "zero_law", "--set", "duration=0.2", "--json",
              pythonpath=(site,))
    assert ok.returncode == 0, ok.stderr
    met = json.loads(ok.stdout)
    assert met["controller"] == "zero_law" and met["rms_effort"] == [0.0, 0.0]
    bad = _cli("run", "rt-motor", "--controller", "broken_law", pythonpath=(site,))
    last = bad.stderr.strip().splitlines()[-1]
    assert bad.returncode == 2 and bad.stdout == ""
    assert last.startswith("python -m bench run: error: entry point 'broken_law")
    assert "'demo-plugin 0.1'" in last and "ModuleNotFoundError" in last


def test_registry_loads_entry_points_at_first_read(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """Lazy: nothing is loaded (or printed) before the first read; once only."""
    from benchcore.errors import ControllerError
    from benchcore.plugins import CONTROLLER_GROUP, PluginRegistry
    from controllers import CONTROLLERS, external

    monkeypatch.syspath_prepend(str(_distribution(tmp_path)))
    monkeypatch.delitem(sys.modules, "demo_plugin", raising=False)
    reg: PluginRegistry[Any] = PluginRegistry(
        CONTROLLER_GROUP, lambda n, o: external.accept_entry_point(n, o, reg))
    dict.update(reg, dict.items(CONTROLLERS))
    assert not reg._loaded and capsys.readouterr().err == ""
    assert "zero_law" in reg and reg["kelly"] is CONTROLLERS["kelly"]
    assert reg["zero_law"].name == "zero_law"
    assert sorted(reg.broken) == ["broken_law", "kelly"]
    assert len(capsys.readouterr().err.strip().splitlines()) == 2
    assert len(reg) == len(CONTROLLERS) + 1 and capsys.readouterr().err == ""  # once
    with pytest.raises(ControllerError, match=r"not a subclass of controllers\.Controller"):
        external.accept_entry_point("x", object, reg)


# --- bad references: one line, exit 2 ------------------------------------------------------
BAD = '''
import numpy as np
from controllers import Controller


class _Base(Controller):
    adaptive = False

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        return 50.0 * (ref_q - q) + 10.0 * (ref_qd - qd), np.zeros_like(x)


class CtorFails(_Base):
    name = "ctor_fails"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        raise ValueError("the gain table is missing")


class TauShape(_Base):
    name = "tau_shape"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        return np.zeros(self.n + 1), np.zeros_like(x)


class XdotShape(_Base):
    name = "xdot_shape"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        return np.zeros(self.n), np.zeros(x.size + 2)


class Raises(_Base):
    name = "law_raises"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        if t >= 0.1:
            raise ZeroDivisionError("a bug of the user")
        return super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)


class GoesNaN(_Base):
    name = "goes_nan"

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        tau, xdot = super().law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)
        return (tau * np.nan if t >= 0.2 else tau), xdot


class Taken(_Base):
    name = "kelly"


def not_a_class():
    return None
'''


@pytest.fixture
def bad_file(tmp_path: Path) -> Path:
    p = tmp_path / "bad_laws.py"
    p.write_text(BAD)
    return p


def _run(capsys: pytest.CaptureFixture[str], ref: str, *extra: str) -> tuple[int, str, str]:
    from bench.cli.main import main

    rc = main(["run", "rt-motor", "--controller", ref, "--set", "duration=0.5", "--json",
               *extra])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.mark.parametrize(("ref", "says"), [
    ("no_such_module_xyz:Foo", "no module named 'no_such_module_xyz'"),
    ("examples/no_such_file.py:Foo", "file examples/no_such_file.py does not exist"),
    ("examples/my_controller.py:NoSuchClass", "has no class 'NoSuchClass' (its controllers: "
                                              "MyController)"),
    ("examples/my_controller.py:MyParams", "MyParams is a class, not a subclass of "
                                           "controllers.Controller"),
    ("examples/my_controller.py:", "expected MODULE:CLASS or FILE.py:CLASS"),
])
def test_bad_reference(isolated_controllers: Any, capsys: pytest.CaptureFixture[str],
                       ref: str, says: str) -> None:
    rc, out, err = _run(capsys, ref)
    assert (rc, out) == (2, "")
    assert err.count("\n") == 1 and f"controller '{ref}'" in err and says in err


@pytest.mark.parametrize(("cls", "says"), [
    ("not_a_class", "not_a_class is a function, not a subclass of controllers.Controller"),
    ("Taken", "its name 'kelly' is already the controller controllers.kelly.Kelly"),
    ("CtorFails", "the constructor failed: ValueError: the gain table is missing"),
    ("TauShape", "law returned tau of shape (3,) at sample 0 (t = 0 s); expected (2,)"),
    ("XdotShape", "law returned xdot of shape (5,) at sample 0 (t = 0 s); expected (3,)"),
    # rt-motor samples at 0.25 ms: t = 0.1 s is sample 400
    ("Raises", "law failed at sample 400 (t = 0.1 s): ZeroDivisionError: a bug of the user"),
])
def test_bad_class(isolated_controllers: Any, capsys: pytest.CaptureFixture[str],
                   bad_file: Path, cls: str, says: str) -> None:
    ref = f"{bad_file}:{cls}"
    rc, out, err = _run(capsys, ref)
    assert (rc, out) == (2, "")
    assert err.count("\n") == 1 and str(bad_file) in err and says in err, err


def test_non_finite_output_ends_the_run_as_diverged(isolated_controllers: Any, bad_file: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = _run(capsys, f"{bad_file}:GoesNaN")
    met = json.loads(out)
    assert (rc, err) == (0, "")
    assert met["diverged"] is True and met["complete"] is False
    assert met["diverged_at"] == pytest.approx(0.2, abs=1e-9)  # the first NaN sample
    assert "non-finite" in met["diverged_reason"] and met["rms_error"] == [None, None]


# --- the results cache ---------------------------------------------------------------------
def test_cache_key_follows_the_users_file(isolated_controllers: Any, fixed_version: None,
                                          tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """``bench``: reused while the file is unchanged, recomputed after an edit."""
    from bench.cli.main import main

    src = tmp_path / "user" / "my_controller.py"
    src.parent.mkdir()
    src.write_text(EXAMPLE.read_text())
    ref, out = f"{src}:MyController", tmp_path / "results"
    sidecar = out / "runs" / "rt-motor__my_controller.json"

    def bench() -> tuple[str, dict[str, Any]]:
        assert main(["bench", "--scenario", "rt-motor", "--controller", ref, "--out", str(out),
                     "--quiet"]) == 0
        return capsys.readouterr().out, json.loads(sidecar.read_text())

    line1, run1 = bench()
    line2, run2 = bench()
    assert "1 runs (0 from cache" in line1 and "1 runs (1 from cache" in line2
    assert run1["hash"] == run2["hash"]
    src.write_text(src.read_text() + "\n# an edit that changes no number\n")
    isolated_controllers()  # a new process would load the edited file: as here, from now on
    line3, run3 = bench()
    assert "1 runs (0 from cache" in line3 and run3["hash"] != run1["hash"]
    assert run3["metrics"]["rms_error"] == run1["metrics"]["rms_error"]


def test_builtin_cache_keys_are_unchanged() -> None:
    """The key of a built-in controller is the former one (no rerun of existing results)."""
    import hashlib

    from bench.results.key import config_hash

    libs = {"mujoco": "1", "pinocchio": "2", "numpy": "3"}
    former = hashlib.sha256(json.dumps({"cfg": {"a": 1.0}, "controller": "kelly", "code": "v",
                                        "libraries": libs}, sort_keys=True).encode()
                            ).hexdigest()[:16]
    assert config_hash({"a": 1.0}, "kelly", "v", libs) == former


HELPED = '''
from pathlib import Path

import numpy as np
from controllers import Controller
from user_helper_xyz import scale

GAIN = float((Path(__file__).parent / "gains.txt").read_text())


class Helped(Controller):
    name = "helped"
    adaptive = False

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        return scale(GAIN) * (ref_q - q), np.zeros_like(x)
'''


def test_keys_follow_helper_modules_and_data_files(isolated_controllers: Any, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """The run and study keys change when a data file next to the controller or a helper
    module it imports (from another folder on the path) changes; not for a file elsewhere."""
    import controllers
    from bench.mc.study import study_key
    from bench.results.key import config_hash

    user, lib = tmp_path / "user", tmp_path / "lib"
    user.mkdir()
    lib.mkdir()
    (user / "ctrl.py").write_text(HELPED)
    (user / "gains.txt").write_text("200\n")
    (lib / "user_helper_xyz.py").write_text("def scale(g):\n    return g\n")
    monkeypatch.syspath_prepend(str(lib))
    ref = f"{user / 'ctrl.py'}:Helped"

    def keys() -> tuple[str, str]:
        isolated_controllers()
        sys.modules.pop("user_helper_xyz", None)
        name = controllers.get(ref).name
        return (config_hash({"a": 1.0}, name, "v", {}),
                study_key("rt-motor", [name], 0, [], {}))

    k1 = keys()
    assert keys() == k1  # unchanged files: the same keys
    (user / "gains.txt").write_text("5\n")
    k2 = keys()
    assert k2[0] != k1[0] and k2[1] != k1[1]
    (lib / "user_helper_xyz.py").write_text("def scale(g):\n    return 2 * g\n")
    k3 = keys()
    assert k3[0] != k2[0] and k3[1] != k2[1]
    (tmp_path / "elsewhere.txt").write_text("not the controller's")
    assert keys() == k3
