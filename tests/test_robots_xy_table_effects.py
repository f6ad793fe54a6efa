"""The XY-table's drive effects (bench/robots/xy_table_drive.py, ``mjcf/xy_table/README.md``
"Drive effects") against analytic expectations: backlash is a dead zone of the gap g
(motor angle minus wheel angle stays within ±g/2, to the stop's softness), the carriage friction
is W0 (1 + b g(s)) at the carriage position, the belt deflects by T/k under a held torque, and
with every effect off the plant is bit for bit the nominal one.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from bench.errors import OutOfRangeError
from bench.robots.xy_table import XYTable
from bench.robots.xy_table_values import (
    BACKLASH_GAP,
    BELT_STIFFNESS,
    CARRIAGE_FRICTION_B,
    XYTableParams,
)
from bench.sim.models import MJCF_DIR

P = XYTableParams()
#: path centre of §5.4 in wheel angles (φ1, φ3) [rad]
Q_CENTRE = np.array([0.8 / P.r_x, 0.8 / P.r_y])
#: physics step for the belt mode (bench/robots/xy_table_drive.py: ω dt ≤ 0.5) [s]
DT_BELT = 0.0002


def _plant(variant: str = "rigid", dt: float = 0.001, **keys: float):  # type: ignore[no-untyped-def]
    params = XYTable.Params(**keys)  # type: ignore[arg-type]
    robot = XYTable(params, variant=variant, trajectory="xy_diagonal_5", physics_dt=dt)
    plant = robot.plant()
    d = plant.data()
    plant.reset(d, Q_CENTRE, np.zeros(2))
    return plant, plant.model, d


def _coupling(m: mujoco.MjModel, d: mujoco.MjData, axis: str) -> float:
    """Motor angle − wheel angle of one drive [rad] (the length of tendon drive_1 / drive_3)."""
    return float(d.ten_length[m.tendon(f"drive_{axis}").id])


def _wheel(m: mujoco.MjModel, d: mujoco.MjData, axis: str) -> float:
    return float(d.ten_length[m.tendon(f"phi{axis}").id])


# --- defaults ------------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", ["rigid", "flexible"])
def test_defaults_are_the_nominal_model_bit_for_bit(variant: str) -> None:
    """Every effect off (explicit zeros): the plant's model is the XML's, and 300 steps under
    the same torques give the same states to the last bit."""
    plant, m, d = _plant(variant, backlash=0.0, belt_compliance=0.0, carriage_friction=0.0)
    assert not plant.has_update
    scene = "scene_rigid.xml" if variant == "rigid" else "scene.xml"
    ref = mujoco.MjModel.from_xml_path(str(MJCF_DIR / "xy_table" / scene))
    assert (m.nq, m.nv, m.ntendon, m.nbody) == (ref.nq, ref.nv, ref.ntendon, ref.nbody)
    dr = mujoco.MjData(ref)
    dr.qpos[:], dr.qvel[:] = d.qpos, d.qvel
    mujoco.mj_forward(ref, dr)
    for k in range(300):
        d.ctrl[:] = dr.ctrl[:] = [0.5 * math.sin(0.02 * k), 0.03 * math.cos(0.03 * k)]
        mujoco.mj_step(m, d)
        mujoco.mj_step(ref, dr)
    assert np.array_equal(d.qpos, dr.qpos) and np.array_equal(d.qvel, dr.qvel)


def test_equal_settings_share_the_compiled_model() -> None:
    """The drive edit is hashable: two plants of one setting share one compiled model."""
    a = _plant(backlash=1.0)[1]
    b = _plant(backlash=1.0)[1]
    c = _plant(backlash=2.0)[1]
    assert a is b and a is not c


# --- backlash ------------------------------------------------------------------------------------
def test_backlash_is_a_dead_zone_of_the_gap() -> None:
    """A torque below the friction level turns the free rotor through half the gap
    (θ_m = ½ (T/J1) t², the carriage does not move) and stops it at +g/2."""
    plant, m, d = _plant(backlash=1.0)
    g, T = BACKLASH_GAP, 0.01  # T < W1 + W2 = 0.4 N m: the carriage stays
    phi0, m0 = _wheel(m, d, "1"), float(d.qpos[plant._mq[0]])
    t_contact = math.sqrt(g * P.J1 / T)  # ½ (T/J1) t² = g/2
    n_free = int(0.9 * t_contact / m.opt.timestep)
    d.ctrl[:] = [T, 0.0]
    for _ in range(n_free):
        mujoco.mj_step(m, d)
    t = n_free * m.opt.timestep
    turned = float(d.qpos[plant._mq[0]]) - m0
    # semi-implicit Euler: θ_n = a h² n(n+1)/2 for a constant acceleration a (to the rotor
    # body's own 1e-12 kg m², 4e-9 of J1)
    assert turned == pytest.approx(0.5 * T / P.J1 * m.opt.timestep**2 * n_free * (n_free + 1),
                                   rel=1e-8)
    assert t < t_contact
    assert abs(_wheel(m, d, "1") - phi0) < 1e-12
    for _ in range(200):
        mujoco.mj_step(m, d)
    c = _coupling(m, d, "1")
    assert g / 2 <= c <= g / 2 * 1.02  # the stop's softness: < 2 % of the half gap
    assert abs(_wheel(m, d, "1") - phi0) < 0.01 * g  # friction holds it (creep only)


def test_backlash_slow_ramp_lags_by_half_the_gap_after_reversal() -> None:
    """The motor follows a slow triangle (stiff PD in the test): going forward the carriage
    lags the motor by g/2, after the reversal it stays put until the motor has crossed the
    gap g, and then leads it by g/2."""
    plant, m, d = _plant(backlash=1.0)
    g, h, iq = BACKLASH_GAP, m.opt.timestep, plant._mq[0]
    iv = plant._mv[0]
    m0 = float(d.qpos[iq])
    v, n_half = 0.1, 1000  # rad/s, steps per leg: 0.1 rad = 34 g each way
    ref, cs, wheel = m0, [], []
    for k in range(2 * n_half):
        ref += v * h if k < n_half else -v * h
        d.ctrl[:] = [20.0 * (ref - d.qpos[iq]) - 0.1 * d.qvel[iv], 0.0]  # ω h ≤ 0.3
        mujoco.mj_step(m, d)
        cs.append(_coupling(m, d, "1"))
        wheel.append(_wheel(m, d, "1"))
    cs_a, wheel_a = np.array(cs), np.array(wheel)
    # steady legs: c = ±(g/2 + δ), δ the soft stop's steady penetration under the friction
    # torque W through it (engine notes M3 and M10: δ = (1 − d)/d · a0/k, d = 0.99,
    # k = 1/(0.999 · 0.002 s)², a0 = W (1/J1 + 1/J_L) the relative acceleration it resists)
    w, j_load = P.W1 + P.W2, P.theta1 - P.J1
    delta = (1 - 0.99) / 0.99 * w * (1 / P.J1 + 1 / j_load) * (0.999 * 0.002) ** 2
    assert delta < 0.06 * g / 2  # the stop is stiff against the gap
    assert cs_a[n_half - 50:n_half] == pytest.approx(g / 2 + delta, rel=0.03 * delta / g)
    assert cs_a[-50:] == pytest.approx(-g / 2 - delta, rel=0.03 * delta / g)
    # after the reversal the carriage stands still while the motor crosses the gap
    rev = n_half + np.argmax(cs_a[n_half:] < g / 2)
    cross = n_half + np.argmax(cs_a[n_half:] < -g / 2)
    assert np.ptp(wheel_a[rev:cross]) < 0.02 * g
    motor_travel = (cs_a[rev] - cs_a[cross])
    assert motor_travel == pytest.approx(g, rel=0.05)


# --- position-dependent carriage friction ----------------------------------------------------
@pytest.mark.parametrize("x,y", [(0.0, 0.05), (0.65, 0.6), (0.95, 0.8), (1.3, 1.15)])
def test_carriage_friction_is_w0_times_rail_factor(x: float, y: float) -> None:
    """The model's friction loss at the carriage positions is W0 (1 + b g(s)),
    g(s) = (2s − (lo + hi))/(hi − lo) on the rails x ∈ [0, 1.3] m, y ∈ [0.05, 1.15] m."""
    b = CARRIAGE_FRICTION_B
    plant, m, d = _plant(carriage_friction=1.0)
    d.qpos[:2] = [x, y]
    plant.update(d)
    w = m.tendon_frictionloss
    assert w[m.tendon("phi1").id] == pytest.approx(
        (P.W1 + P.W2) * (1 + b * (2 * x - 1.3) / 1.3), rel=1e-14)
    assert w[m.tendon("phi3").id] == pytest.approx(P.W3 * (1 + b * (2 * y - 1.2) / 1.1),
                                                   rel=1e-14)


def test_carriage_friction_flexible_each_slide_at_its_own_position() -> None:
    plant, m, d = _plant("flexible", carriage_friction=2.0)
    b = 2.0 * CARRIAGE_FRICTION_B
    d.qpos[:3] = [0.4, 0.05, 0.9]  # x2, α, y: x-slide 1 at 0.4 + 1.2 · 0.05 = 0.46 m
    plant.update(d)
    w = m.tendon_frictionloss
    assert w[m.tendon("phi1").id] == pytest.approx(P.W1 * (1 + b * (2 * 0.46 - 1.3) / 1.3))
    assert w[m.tendon("phi2").id] == pytest.approx(P.W2 * (1 + b * (2 * 0.4 - 1.3) / 1.3))
    assert w[m.tendon("phi3").id] == pytest.approx(P.W3 * (1 + b * (2 * 0.9 - 1.2) / 1.1))


@pytest.mark.parametrize("x", [0.2, 1.1])
def test_carriage_friction_sets_the_coulomb_acceleration(x: float) -> None:
    """Pushed at 1.5 W(x) from rest, the x-axis accelerates at (T − W(x))/θ1 (the friction
    loss saturates at its bound, mjcf/xy_table/README.md "Friction")."""
    plant, m, d = _plant(carriage_friction=1.0)
    plant.reset(d, np.array([x / P.r_x, Q_CENTRE[1]]), np.zeros(2))
    plant.update(d)
    w = (P.W1 + P.W2) * (1 + CARRIAGE_FRICTION_B * (2 * x - 1.3) / 1.3)
    d.ctrl[:] = [1.5 * w, 0.0]
    for _ in range(20):
        mujoco.mj_step(m, d)
    phid = d.qvel[0] / P.r_x
    assert phid / (20 * m.opt.timestep) == pytest.approx(0.5 * w / P.theta1, rel=1e-6)


# --- belt compliance -------------------------------------------------------------------------
@pytest.mark.parametrize("scale,backlash", [(1.0, 0.0), (2.0, 0.0), (1.0, 1.0)])
def test_belt_deflects_by_torque_over_stiffness(scale: float, backlash: float) -> None:
    """A torque below the friction level, held: the carriage stays and the belt deflects by
    T/k (with backlash: g/2 + T/k, the dead-band spring)."""
    _, m, d = _plant(dt=DT_BELT, belt_compliance=scale, backlash=backlash)
    k = BELT_STIFFNESS / scale
    T = (0.2, 0.01)  # below W1 + W2 = 0.4 N m and W3 = 0.02 N m
    d.ctrl[:] = T
    for _ in range(int(0.4 / DT_BELT)):
        mujoco.mj_step(m, d)
    gap = backlash * BACKLASH_GAP / 2
    assert _coupling(m, d, "1") == pytest.approx(gap + T[0] / k, rel=1e-4)
    assert _coupling(m, d, "3") == pytest.approx(gap + T[1] / k, rel=1e-4)


def test_belt_compliance_refuses_a_step_too_coarse_for_its_mode() -> None:
    with pytest.raises(OutOfRangeError, match=r"xy_table\.belt_compliance.*physics_dt"):
        XYTable(XYTable.Params(belt_compliance=1.0), variant="rigid", physics_dt=0.001)


def test_encoders_read_the_motor_and_armature_moves_to_the_rotor() -> None:
    """With a drive the controller sees the rotor angle; J1, J3 are the rotors' armature,
    and ``plant.armature`` scales them there."""
    plant, m, d = _plant(dt=DT_BELT, belt_compliance=1.0)
    d.qpos[plant._mq[0]] += 1e-3
    mujoco.mj_forward(m, d)
    assert plant.positions(d)[0] == pytest.approx(Q_CENTRE[0] + 1e-3, rel=1e-15)
    def arm(m: mujoco.MjModel, j: str) -> float:
        return float(m.dof_armature[m.jnt_dofadr[m.joint(j).id]])

    assert arm(m, "motor_1") == P.J1
    assert m.tendon_armature[m.tendon("phi1").id] == 0.0
    robot = XYTable(XYTable.Params(belt_compliance=1.0), variant="rigid", physics_dt=DT_BELT)
    m2 = robot.perturb({"armature": [2.0, 1.0]}).plant().model
    assert arm(m2, "motor_1") == pytest.approx(2.0 * P.J1)
    assert arm(m2, "motor_3") == pytest.approx(P.J3)
