"""Fixtures shared by several test files: the robots' controller models, the arms from model
files, the scenario runner, a fixed code version for the results cache.

The code under test is imported inside the fixtures, so that a module that fails to import
fails the tests that use it, not the collection of the whole suite.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest


# --- controller models ---------------------------------------------------------------------
@pytest.fixture(scope="session")
def rt_model3() -> Any:
    """The RT robot's controller model, θ = (θ1, θ2, θ3) (no friction columns)."""
    from bench.robots.rt_robot import rt_model

    return rt_model(False)


@pytest.fixture(scope="session")
def rt_model5() -> Any:
    """The RT robot's controller model with the friction columns θ4 (Coulomb), θ5 (viscous)."""
    from bench.robots.rt_robot import rt_model

    return rt_model(True)


@pytest.fixture(scope="session")
def xy_model() -> Any:
    """The XY-table's controller model in native units: q = (φ1, φ3) [rad], eqs. 4.1–4.2
    (scale 1 per axis)."""
    from bench.robots.xy_table_model import xy_model

    return xy_model(False, 1.0, 1.0)


# --- arms from model files ------------------------------------------------------------------
@pytest.fixture(scope="module")
def write_arm(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Any]:
    """``write_arm(xml, name, suffix=".xml")`` -> path of the model file written to a
    temporary folder (one per test module)."""
    root = tmp_path_factory.mktemp("arms")

    def w(xml: str, name: str, suffix: str = ".xml") -> Any:
        p = root / f"{name}{suffix}"
        p.write_text(xml)
        return p

    return w


@pytest.fixture(scope="module")
def base_models(write_arm: Callable[..., Any]) -> dict[str, tuple[Any, Any]]:
    """name -> (base-parameter model, its MJCF path) of the arms of
    ``tests/base_model_arms.py`` (:data:`CASES`; armature and viscous columns where marked)."""
    from dynamics.base_model import BaseParameterModel
    from tests.base_model_arms import CASES, grav

    out = {}
    for name, xml, g, extra in CASES:
        p = write_arm(xml, name)
        out[name] = (BaseParameterModel(p, gravity=grav(g), armature=extra, viscous=extra), p)
    return out


@pytest.fixture(scope="module")
def arm() -> Any:
    """The test arm ``tests/data/arms/arm3.xml`` registered as ``test_arm3`` (unregistered
    afterwards; see ``tests/arm_robots.py``)."""
    from bench.robots import ROBOTS
    from bench.robots.arm.from_file import arm_robot
    from tests.arm_robots import ARM3, NAME, Q0

    cls = arm_robot(NAME, ARM3, q_start=Q0, qd_limit=(1.0, 0.8, 1.2))
    yield cls
    ROBOTS.pop(NAME, None)


@pytest.fixture(scope="module")
def urdf_arm() -> Any:
    """The planar 2R test arm ``tests/data/arms/planar2r.urdf`` registered as
    ``test_planar2r`` (unregistered afterwards)."""
    from bench.robots import ROBOTS
    from bench.robots.arm.from_file import arm_robot
    from tests.arm_robots import NAME_URDF, URDF

    cls = arm_robot(NAME_URDF, URDF, q_start=(0.2, 0.4))
    yield cls
    ROBOTS.pop(NAME_URDF, None)


# --- episodes ------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def run_scenario() -> Callable[..., Any]:
    """``run_scenario(scenario, controller, **overrides)``: one episode of a registered
    scenario with the configuration overrides, resolved for the controller."""
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario

    def run(scenario: str, controller: str, **over: Any) -> Any:
        return run_episode(get_scenario(scenario).effective(over, controller), controller)

    return run


# --- results cache -------------------------------------------------------------------------
@pytest.fixture
def fixed_version(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fixed code and metrics versions: the cache key must not change if a source file is
    edited while the test runs (between a reference run and the rerun). A test file that needs
    it for every test: ``pytestmark = pytest.mark.usefixtures("fixed_version")``."""
    import bench.pipeline.execute

    monkeypatch.setattr(bench.pipeline.execute, "code_version", lambda: "test-version")
    monkeypatch.setattr(bench.pipeline.execute, "metrics_version", lambda: "test-metrics")


# --- controllers from outside the package --------------------------------------------------
@pytest.fixture
def isolated_controllers(monkeypatch: pytest.MonkeyPatch) -> Any:
    """The controller registry as it was, after a test that registers user classes
    (references ``FILE.py:CLASS``, entry points): their names, identities, loaded files and
    the exported ``ADAPTIVE_BENCH_CONTROLLERS`` are removed at the end. Yields ``forget()``,
    which does the same during the test (e.g. before loading an edited file again)."""
    import os
    import sys

    from controllers import external, registry

    saved = dict(dict.items(registry.CONTROLLERS))
    identities = dict(external._IDENTITIES)
    monkeypatch.delenv(external.ENV, raising=False)  # restored at the end

    def forget() -> None:
        dict.clear(registry.CONTROLLERS)
        dict.update(registry.CONTROLLERS, saved)
        external._IDENTITIES.clear()
        external._IDENTITIES.update(identities)
        for m in [m for m in sys.modules if m.startswith(external.FILE_MODULE_PREFIX)]:
            del sys.modules[m]
        os.environ.pop(external.ENV, None)

    yield forget
    forget()


# --- the claims' robustness study (bench.mc.claims) -------------------------------------------
@pytest.fixture(scope="session")
def tiny_robustness(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A real robustness study, small: one claim with a ratio of two scenario runs, a
    relative change between two sweep points (B2-theta0, whose key theta0_fraction is also
    perturbed: relatively) and a study check; 3 episodes of 0.3 s. Returns ``folder``
    (the study's folder inside a results folder ``root``), ``summary``, ``plan``, ``claims``
    and ``overrides``."""
    from bench.mc.claims.plan import Plan
    from bench.mc.claims.study import run_robustness

    claims = [{
        "id": "X1", "source": "test", "wording": "a ratio, a relative change, a study",
        "checks": [
            {"text": "RMS r-error Kelly / Slotine-Li", "kind": "ratio",
             "a": {"scenario": "rt-equivalent", "controller": "kelly"},
             "b": {"scenario": "rt-equivalent", "controller": "slotine_li"},
             "metric": "rms_error", "coord": 0, "op": "between", "lo": 0.5, "hi": 2.0},
            {"text": "relative change of Kelly's RMS error, 0 % vs 100 % starts",
             "kind": "relative_change",
             "a": {"sweep": "B2-theta0", "value": 0.0, "controller": "kelly"},
             "b": {"sweep": "B2-theta0", "value": 1.0, "controller": "kelly"},
             "metric": "rms_error", "coord": "rss", "op": "<", "lo": 0.25},
            {"text": "a study's value", "kind": "study", "study": "chattering-limit",
             "a": ["flex/kelly", "limit_hz"], "op": ">", "lo": 0.0},
        ]}]
    plan = Plan(3, 11, ("X1",), {"rt_robot": ("plant.mass=uniform:0.1",
                                              "theta0_fraction=uniform:0.2",
                                              "kelly.kv=uniform:0.1")},
                figures=("rt-equivalent",), note="test set", n_resamples=200)
    overrides = {"duration": 0.3}
    root = tmp_path_factory.mktemp("robustness")
    folder = root / "robustness"
    summary = run_robustness(folder, plan, table=claims, overrides=overrides)
    return {"root": root, "folder": folder, "summary": summary, "plan": plan,
            "claims": claims, "overrides": overrides}


def default_sigint() -> None:
    """``preexec_fn`` of a child that a test interrupts with SIGINT: a process started from a
    non-interactive shell's background job inherits SIGINT ignored, and Python then installs no
    KeyboardInterrupt handler; the child gets the default disposition back."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
