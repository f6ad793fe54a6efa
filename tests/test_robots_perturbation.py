"""Plant-parameter perturbations (``plant.*``, bench.robots.perturbation): the nominal plant is
bit for bit today's, the perturbed MjModel holds exactly the scaled values, the Monte Carlo
draws them per body, and bad input is refused with the key, the range or the reason."""

from __future__ import annotations

import math

import numpy as np
import pyarrow.parquet as pq
import pytest

from bench.errors import ConfigError, OutOfRangeError, UnknownNameError
from bench.experiments.episode import run_episode
from bench.experiments.scenarios import get_scenario
from bench.robots.perturbation import PAYLOAD_BODY
from bench.robots.xy_table_values import VALUES
from bench.sim.models import shared_model


def robot_of(scenario: str, over: dict, controller: str = "slotine_li"):
    return get_scenario(scenario).effective(over, controller).robot.built


# --- the nominal plant --------------------------------------------------------------------------
def test_defaults_bit_identical():
    """The keys at their nominal values change nothing: the same compiled model (no edit), the
    same episode arrays."""
    sc = "rt-motor-friction"
    nominal = {"plant.mass": [1.0, 1.0], "plant.inertia": 1.0, "plant.friction": [1.0],
               "plant.damping": 1.0, "plant.payload": 0.0}
    a = run_episode(get_scenario(sc).effective({"duration": 0.5}, "kelly"), "kelly")
    b = run_episode(get_scenario(sc).effective({"duration": 0.5, **nominal}, "kelly"), "kelly")
    for f in ("t", "q", "qd", "u", "theta", "qpos", "theta_true"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    robot = robot_of(sc, nominal)
    assert robot.plant_edit() is None
    # the plant's own call (lru_cache keys positional and keyword arguments apart)
    assert robot.plant().model is shared_model(robot.plant().scene, robot.physics_dt, None, True)


def test_resolved_config_holds_nominal_lists():
    cfg = get_scenario("rt-motor").effective({}, "kelly")
    plant = {k: v for k, v in cfg.items() if k.startswith("plant.")}
    assert plant == {"plant.mass": [1.0, 1.0], "plant.inertia": [1.0, 1.0],
                     "plant.payload": 0.0}
    cfg = get_scenario("xy-sim").effective({}, "kelly")
    assert cfg["plant.mass"] == [1.0] * 4 and cfg["plant.friction"] == [1.0] * 3
    assert "plant.damping" not in cfg
    cfg = get_scenario("puma-nominal").effective({"plant.mass": 1.5}, "kelly")
    assert cfg["plant.mass"] == [1.5] * 6 and "plant.friction" not in cfg


# --- the scaled models ----------------------------------------------------------------------------
def test_rt_robot_scaled_model():
    s_m, s_i, s_f, s_d, mp = [1.3, 0.8], [0.7, 1.2], 0.5, 1.7, 3.0
    robot = robot_of("rt-motor-friction", {"plant.mass": s_m, "plant.inertia": s_i,
                                           "plant.friction": s_f, "plant.damping": s_d,
                                           "plant.payload": mp})
    m0, m = shared_model(robot.plant().scene, robot.physics_dt, None), robot.plant().model
    for b, sm, si in zip(("disk", "bar"), s_m, s_i, strict=True):
        i = m0.body(b).id
        assert m.body_mass[i] == pytest.approx(sm * m0.body_mass[i], rel=1e-14)
        np.testing.assert_allclose(m.body_inertia[i], sm * si * m0.body_inertia[i], rtol=1e-14)
        np.testing.assert_array_equal(m.body_ipos[i], m0.body_ipos[i])
    t = m0.tendon("r_friction").id
    assert m.tendon_frictionloss[t] == pytest.approx(s_f * 10.0, rel=1e-14)
    assert m.tendon_damping[t] == pytest.approx(s_d * 5.0, rel=1e-14)
    p = m.body(PAYLOAD_BODY)
    assert p.mass[0] == mp and m.body_parentid[p.id] == m0.body("bar").id
    np.testing.assert_array_equal(p.pos, [0.0, 0.0, 0.0])


@pytest.mark.parametrize("variant", ["flexible", "rigid"])
def test_xy_table_scaled_model(variant):
    rigid = variant == "rigid"
    sc = "xy-sim-rigid" if rigid else "xy-sim"
    s_m, s_j = [1.2, 0.9, 1.1, 0.8], [1.3, 0.7]
    s_f = [0.6, 1.4] if rigid else [0.6, 1.4, 1.1]
    over = {"plant.mass": s_m, "plant.armature": s_j, "plant.friction": s_f,
            "plant.payload": 0.5}
    if not rigid:
        over |= {"plant.inertia": 1.5, "plant.stiffness": 0.8}
    robot = robot_of(sc, over)
    m0, m = shared_model(robot.plant().scene, robot.physics_dt, None), robot.plant().model
    v = VALUES
    masses = dict(zip(("x_slide_1", "x_slide_2", "y_slideway", "end_effector"), s_m, strict=True))
    for b, s in masses.items():
        if b == "x_slide_1" and not rigid:
            continue  # a part of tendon phi1's armature (below)
        i = m0.body(b).id
        si = 1.5 if b == "y_slideway" and not rigid else 1.0
        assert m.body_mass[i] == pytest.approx(s * m0.body_mass[i], rel=1e-14)
        np.testing.assert_allclose(m.body_inertia[i], s * si * m0.body_inertia[i], rtol=1e-14)
    ten = {n: m0.tendon(n).id for n in ("phi1", "phi2", "phi3")}
    arm1 = s_j[0] * v.J1 + (v.J2 if rigid else s_m[0] * v.m1 * v.r_x**2)
    assert m.tendon_armature[ten["phi1"]] == pytest.approx(arm1, rel=1e-12)
    assert m.tendon_armature[ten["phi3"]] == pytest.approx(s_j[1] * v.J3, rel=1e-12)
    w = [(v.W1 + v.W2, "phi1"), (v.W3, "phi3")] if rigid else \
        [(v.W1, "phi1"), (v.W2, "phi2"), (v.W3, "phi3")]
    for s, (w0, n) in zip(s_f, w, strict=True):
        assert m.tendon_frictionloss[ten[n]] == pytest.approx(s * w0, rel=1e-14)
    if not rigid:
        k = m0.tendon("torsion_spring").id
        assert m.tendon_stiffness[k] == pytest.approx(0.8 * v.k, rel=1e-14)
    assert m.body(PAYLOAD_BODY).mass[0] == 0.5
    assert m.body_parentid[m.body(PAYLOAD_BODY).id] == m0.body("end_effector").id


def test_puma_scaled_model():
    rng = np.random.default_rng(5)
    s = {k: rng.uniform(0.6, 1.4, 6).round(3).tolist()
         for k in ("mass", "inertia", "armature", "damping", "friction")}
    robot = robot_of("puma-friction", {f"plant.{k}": v for k, v in s.items()}
                     | {"plant.payload": 1.5})
    plant = robot.plant()
    m = plant.model
    m0 = shared_model(plant.scene, robot.physics_dt, robot.edit())  # the nominal arm
    i = robot.info
    for j, b in enumerate(i.bodies):
        bid = m0.body(b).id
        assert m.body_mass[bid] == pytest.approx(s["mass"][j] * m0.body_mass[bid], rel=1e-14)
        np.testing.assert_allclose(m.body_inertia[bid],
                                   s["mass"][j] * s["inertia"][j] * m0.body_inertia[bid],
                                   rtol=1e-12)
    dof = np.array(i.dof_adr)
    for key, arr in (("armature", "dof_armature"), ("damping", "dof_damping"),
                     ("friction", "dof_frictionloss")):
        np.testing.assert_allclose(getattr(m, arr)[dof], np.array(s[key]) * getattr(m0, arr)[dof],
                                   rtol=1e-14)
    assert m0.dof_frictionloss[dof].min() > 0.0  # the friction scenario's RTB values
    from bench.robots.arm.plant import PAYLOAD_BODY as ARM_PAYLOAD

    p = m.body(ARM_PAYLOAD)
    assert p.mass[0] == 1.5 and m.body_parentid[p.id] == m0.body(i.ee_body).id


# --- the Monte Carlo ------------------------------------------------------------------------------
def test_monte_carlo_per_body_draws(tmp_path):
    from bench.mc.study import run_study

    out = run_study("rt-motor", ["kelly", "slotine_li"], 4, 0, ["plant.mass=uniform:0.1"],
                    tmp_path, overrides={"duration": 1.0}, n_resamples=200)
    rows = pq.read_table(out / "episodes.parquet").to_pylist()
    assert len(rows) == 8
    cols = ("plant.mass[0]", "plant.mass[1]")
    for r in rows:
        assert all(0.9 <= r[c] <= 1.1 for c in cols)
    by_ep: dict[int, list[dict]] = {}
    for r in rows:
        by_ep.setdefault(r["episode"], []).append(r)
    for pair in by_ep.values():  # both controllers see the same draw
        assert {tuple(r[c] for c in cols) for r in pair} == {tuple(pair[0][c] for c in cols)}
    draws = {tuple(r[c] for c in cols) for r in rows}
    assert len(draws) == 4
    for ctrl in ("kelly", "slotine_li"):  # the episodes differ (the plant differs)
        errs = [r["rms_error[r]"] for r in rows if r["controller"] == ctrl]
        assert len(set(errs)) == 4 and all(math.isfinite(e) for e in errs)


# --- bad input ------------------------------------------------------------------------------------
def test_unknown_key_lists_valid():
    with pytest.raises(UnknownNameError) as e:
        get_scenario("rt-motor").effective({"plant.masss": 1.1}, "kelly")
    for k in ("mass", "inertia", "friction", "damping", "stiffness", "armature", "payload"):
        assert k in str(e.value)


@pytest.mark.parametrize("value", [0.0, -1.0, [1.0, 0.0]])
def test_bad_scale_names_key_and_range(value):
    with pytest.raises(OutOfRangeError) as e:
        get_scenario("rt-motor").effective({"plant.mass": value}, "kelly")
    assert "plant.mass" in str(e.value) and "[0.001, 1000]" in str(e.value)


def test_bad_payload_and_length():
    with pytest.raises(OutOfRangeError, match=r"plant.payload.*\[0, 100\]"):
        get_scenario("rt-motor").effective({"plant.payload": -1.0}, "kelly")
    with pytest.raises(OutOfRangeError, match=r"list of 2 values.*disk, bar"):
        get_scenario("rt-motor").effective({"plant.mass": [1.0, 1.0, 1.0]}, "kelly")
    with pytest.raises(OutOfRangeError, match=r"list of 3 values.*W1, W2, W3"):
        get_scenario("xy-sim").effective({"plant.friction": [1.0, 1.0]}, "kelly")


@pytest.mark.parametrize("scenario, key, why", [
    ("rt-motor", "plant.stiffness", "no spring"),
    ("rt-motor", "plant.friction", "no friction"),
    ("rt-equivalent", "plant.armature", "no rotor inertia"),
    ("xy-sim", "plant.damping", "no viscous friction"),
    ("xy-sim-rigid", "plant.stiffness", "no spring"),
    ("xy-sim-rigid", "plant.inertia", "turns"),
    ("puma-nominal", "plant.friction", "puma560.coulomb"),
    ("puma-nominal", "plant.stiffness", "no springs"),
])
def test_key_that_does_nothing_is_refused(scenario, key, why):
    with pytest.raises(ConfigError, match=f"{key} does nothing for robot .*{why}"):
        get_scenario(scenario).effective({key: 1.1}, "kelly")


def test_arm_payload_not_twice():
    with pytest.raises(ConfigError, match=r"plant\.payload and puma560\.payload are both set"):
        get_scenario("puma-payload").effective({"plant.payload": 1.0}, "kelly")
    # the same point mass through either key: the same plant and θ
    a = robot_of("puma-nominal", {"plant.payload": 2.5})
    b = robot_of("puma-payload", {})
    assert a.edit() == b.edit()
    np.testing.assert_array_equal(a.theta_true(), b.theta_true())


def test_monte_carlo_refuses_with_reason(tmp_path):
    from bench.mc.study import run_study

    with pytest.raises(ConfigError, match=r"plant\.stiffness does nothing.*no spring"):
        run_study("rt-motor", ["kelly"], 2, 0, ["plant.stiffness=uniform:0.1"], tmp_path)


def test_cli_refusal_is_one_line(capsys):
    from bench.__main__ import main

    rc = main(["run", "rt-motor", "--controller", "kelly", "--set", "plant.stiffness=2",
               "--json"])
    assert rc == 2
    err = capsys.readouterr()
    assert err.out == "" and len(err.err.strip().splitlines()) == 1
    assert "plant.stiffness does nothing" in err.err
