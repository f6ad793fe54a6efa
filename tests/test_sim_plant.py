"""bench.sim.plant: the scenes (mjcf/), shared compiled models and data."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bench.experiments.episode import run_episode
from bench.experiments.scenarios import get_scenario
from bench.sim.models import MJCF_DIR


def test_shared_models_and_data_leave_no_trace():
    """Plants share compiled models and one MjData per model (bench.sim.plant): a run is
    bit-identical whether it comes first in the process or after runs of other scenarios on
    the same model, and the harmonic-friction plant (which rewrites friction every period)
    works on its own copy, leaving the shared model as compiled."""
    from bench.robots.xy_table_plant import SCENES, _with_motor_lag
    from bench.sim.models import load_model, shared_model

    cfg_a = get_scenario("xy-exp-flex-diagonal").effective({"duration": 0.3}, "kelly")
    first = run_episode(cfg_a, "kelly")
    for other in ("xy-sim", "xy-exp-flex-circle", "xy-sim-circle"):
        run_episode(get_scenario(other).effective({"duration": 0.3}, "slotine_li"), "slotine_li")
    again = run_episode(cfg_a, "kelly")
    for key in ("q", "qd", "u", "theta", "report"):
        assert np.array_equal(getattr(first, key), getattr(again, key)), key
    assert cfg_a["xy_table.harmonic_friction"] > 0 and cfg_a["xy_table.motor_dynamics"]
    scene = MJCF_DIR / "xy_table" / SCENES[cfg_a["variant"]]
    shared = shared_model(scene, cfg_a["physics_dt"], _with_motor_lag, True)
    fresh = load_model(scene, cfg_a["physics_dt"], _with_motor_lag, fixed_friction=True)
    assert np.array_equal(shared.tendon_frictionloss, fresh.tendon_frictionloss)


# --- the friction's time constant (engine notes M3, docs/convergence.md) -----------------
def test_fixed_friction_keeps_the_authored_time_constant_at_every_step():
    """``fixed_friction``: the scene's 2 ms at 1, 1/4 and 1/16 ms (one friction model);
    tied (the default, the arms): 2 physics steps."""
    from bench.errors import ConfigError
    from bench.sim.models import load_model

    scene = MJCF_DIR / "xy_table" / "scene.xml"
    for dt in (1e-3, 2.5e-4, 6.25e-5):
        fixed, tied = load_model(scene, dt, fixed_friction=True), load_model(scene, dt)
        fric = fixed.tendon_frictionloss > 0
        assert fric.sum() == 3 and fixed.opt.timestep == tied.opt.timestep == dt
        np.testing.assert_array_equal(fixed.tendon_solref_fri[fric, 0], 0.002)
        np.testing.assert_allclose(tied.tendon_solref_fri[fric, 0], 2 * dt, rtol=1e-12)
    # above half the time constant MuJoCo would clamp it to 2 steps: refused, not changed
    with pytest.raises(ConfigError, match=r"physics_dt=0.002: scene.xml's friction time "
                                          r"constant 0.002 s needs physics_dt <= 0.001 s"):
        load_model(scene, 0.002, fixed_friction=True)
    assert load_model(MJCF_DIR / "rt_robot" / "scene.xml", 0.002, fixed_friction=True)


@pytest.mark.parametrize(("scenario", "tendons"), [("xy-sim", ("phi1", "phi2", "phi3")),
                                                   ("rt-motor-friction", ("r_friction",))])
def test_the_friction_plants_have_a_fixed_time_constant(scenario, tendons):
    """The XY table's and the RT robot's plants load their friction with the scene's time
    constant, whatever the step."""
    for dt in (1e-3, 2.5e-4):
        spec = get_scenario(scenario).effective({"physics_dt": dt, "control_period": 1e-3}, "kelly")
        m = spec.robot.built.plant().model
        for t in tendons:
            assert m.tendon_solref_fri[m.tendon(t).id, 0] == 0.002


# --- scenes --------------------------------------------------------------------------------
SCENE_FILES = sorted(MJCF_DIR.glob("**/scene*.xml"))


def test_scene_glob_finds_the_rt_scenes():
    names = {p.relative_to(MJCF_DIR).as_posix() for p in SCENE_FILES}
    assert {"rt_robot/scene.xml", "rt_robot/scene_motor.xml",
            "rt_robot/scene_motor_friction.xml"} <= names


@pytest.mark.parametrize("scene", SCENE_FILES, ids=lambda p: p.relative_to(MJCF_DIR).as_posix())
def test_scene_loads_and_steps_without_warning(scene):
    """Compile as the viewer would, 100 steps under random controls (ctrlrange if limited,
    else ±100: tens of m/s² on the RT robot, far more than the benchmark asks), no warning."""
    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    limited = m.actuator_ctrllimited.astype(bool)
    lo = np.where(limited, m.actuator_ctrlrange[:, 0], -100.0)
    hi = np.where(limited, m.actuator_ctrlrange[:, 1], 100.0)
    assert m.nu > 0
    for _ in range(100):
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d)
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    assert np.abs(d.qvel).max() > 0.0  # the controls reached the joints
