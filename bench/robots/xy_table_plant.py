"""The XY-table's plant (report 91.044 §4.1, App. C; chapter 5's unmodelled effects): the
MuJoCo scene read and driven in the controller's coordinates (:mod:`bench.robots.xy_table`
holds the robot).

Engine coordinates (``mjcf/xy_table/README.md``): flexible ``(x2 [m], α [rad], y [m])`` with
:math:`\\varphi_1 = (x_2 + b\\alpha)/r_x`, :math:`\\varphi_2 = x_2/r_x`,
:math:`\\varphi_3 = y/r_y`; rigid ``(x [m], y [m])`` with :math:`\\varphi_1 = \\varphi_2 = x/r_x`.

Controller coordinates: ``native`` units q = (φ1, φ3) [rad], inputs (T1, T3) [N m] (chapter 4);
``linear`` units q = (r_x φ1, r_y φ3) = (x_motor, y_motor) [m], inputs (F1, F3) = (T1/r_x,
T3/r_y) [N] (chapter 5, eqs. 5.1–5.2).

Feedback weighting (§4.2, van Gerwen): with ``weight_ee`` = W_e the controller sees
:math:`W_m\\varphi + W_e\\,x_e/r` per axis, :math:`W_m = 1 - W_e`.

Unmodelled effects of §5.3, each switchable:

- ``motor_dynamics``: motor + current amplifier. A DC motor driven by a current amplifier that
  compensates back-EMF delivers the commanded torque through the electrical lag
  :math:`\\tau_e = L/R` (MuJoCo's ``dcmotor`` with ``input="ff"`` reduces to this); realised as a
  first-order actuator filter with :math:`\\tau_e` = :data:`TAU_E` (chosen: 2 ms, a small servo
  motor, L = 2 mH, R = 1 Ω).
- ``harmonic_friction`` = a: bad bearings, friction
  :math:`W_i(\\varphi_i) = W_{i,0}(1 + a\\sin\\varphi_i)`, once per wheel revolution, refreshed
  every control period.

Drive effects a real belt table has and the report does not model (off by default; chosen
values in ``mjcf/xy_table/README.md``, "Drive effects"; :mod:`bench.robots.xy_table_drive`):
``backlash`` and ``belt_compliance`` (multiples of the chosen gap and compliance 1/k; either
gives each drive a motor rotor of its own, which the encoder then reads), ``carriage_friction``
= b: each guide's friction :math:`W_0(1 + b\\,g(s))` with the carriage's position s on its rail.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from bench.robots.perturbation import chain
from bench.robots.xy_table_drive import DriveEdit, rail_factor
from bench.robots.xy_table_values import XYTableParams
from bench.sim.models import MJCF_DIR
from bench.sim.plant import Array, Plant

SCENES = {"flexible": "scene.xml", "rigid": "scene_rigid.xml"}
#: electrical time constant of motor + amplifier [s] (chosen, see module docstring)
TAU_E = 0.002


class XYTablePlant(Plant):
    """XY-table, flexible (torsion spring) or rigid."""

    robot = "xy_table"

    def __init__(
        self,
        variant: str,
        physics_dt: float,
        units: str = "native",
        weight_ee: float = 0.0,
        motor_dynamics: bool = False,
        harmonic_friction: float = 0.0,
        params: XYTableParams | None = None,
        edit: Callable[[mujoco.MjSpec], None] | None = None,
        drive: DriveEdit | None = None,
        carriage_friction: float = 0.0,
    ) -> None:
        """``edit``: the plant's perturbation (:meth:`XYTable.plant_edit`), applied after the
        motor lag and the ``drive`` edit (backlash, belt compliance); ``carriage_friction``:
        b of the position-dependent guide friction."""
        self.variant = variant
        self.p = params or XYTableParams()
        self.rigid = variant == "rigid"
        self.linear = units == "linear"
        self.we = weight_ee
        edit = chain(_with_motor_lag if motor_dynamics else None, drive, edit)
        # position-dependent friction rewrites the model's friction loss each period: own copy
        varying = harmonic_friction > 0.0 or carriage_friction > 0.0
        super().__init__(MJCF_DIR / "xy_table" / SCENES[variant], physics_dt, edit,
                         private=varying, fixed_friction=True)
        r = np.array([self.p.r_x, self.p.r_y])
        self._s = r if self.linear else np.ones(2)  # controller coordinate per wheel angle
        self._r = r
        self.coords = ("x_motor", "y_motor") if self.linear else ("phi1", "phi3")
        # τ: the motors' torques (native units, chapter 4) or the equivalent forces at the
        # wheel radius (§5.1's linear units)
        self.input_units = ("N", "N") if self.linear else ("N m", "N m")
        if self.linear:
            self.report_names = ("x_motor", "y_motor", "x", "y")
            self.report_units = ("m", "m", "m", "m")
        else:
            self.report_names = ("x", "y")
            self.report_units = ("m", "m")
        self.a = harmonic_friction
        self.b = carriage_friction
        self.has_update = varying
        m = self.model
        #: qpos / dof addresses of the motor rotors (None: the motor is the wheel)
        self._mq = self._mv = None
        if drive is not None:
            ids = [m.joint(n).id for n in ("motor_1", "motor_3")]
            self._mq, self._mv = m.jnt_qposadr[ids], m.jnt_dofadr[ids]
        self._fric_ids = np.array([m.tendon(n).id for n in ("phi1", "phi2", "phi3")
                                   if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, n) >= 0])
        self._fric0 = m.tendon_frictionloss[self._fric_ids].copy()

    # --- coordinate maps ------------------------------------------------------------------
    def _phi13(self, qpos: Array) -> Array:
        """(φ1, φ3) of engine positions or velocities (… × nq) [rad]."""
        p = self.p
        if self.rigid:
            return qpos[..., [0, 1]] / np.array([p.r_x, p.r_y])
        return np.stack([(qpos[..., 0] + p.b * qpos[..., 1]) / p.r_x, qpos[..., 2] / p.r_y], -1)

    def _motor13(self, qpos: Array, vel: bool = False) -> Array:
        """Motor angles (or, ``vel``, rates) of axes x, y (… × nq or nv) [rad]: the rotors'
        with a drive edit, else the wheels' (φ1, φ3)."""
        if self._mq is None:
            return self._phi13(qpos)
        return qpos[..., self._mv if vel else self._mq]

    def _ee(self, qpos: Array) -> Array:
        """End-effector (x_e, y_e) [m]: x2 + y sin α, y cos α (exact engine kinematics)."""
        if self.rigid:
            return qpos[..., [0, 1]]
        x2, al, y = qpos[..., 0], qpos[..., 1], qpos[..., 2]
        return np.stack([x2 + y * np.sin(al), y * np.cos(al)], -1)

    def _ee_vel(self, qpos: Array, qvel: Array) -> Array:
        if self.rigid:
            return qvel[[0, 1]]
        al, y = qpos[1], qpos[2]
        return np.array([qvel[0] + qvel[2] * np.sin(al) + y * np.cos(al) * qvel[1],
                         qvel[2] * np.cos(al) - y * np.sin(al) * qvel[1]])

    # --- Plant ------------------------------------------------------------------------------
    def reset(self, d: mujoco.MjData, q0: Array, qd0: Array) -> None:
        mujoco.mj_resetData(self.model, d)
        phi, phid = q0 / self._s, qd0 / self._s
        if self.rigid:
            d.qpos[:2] = phi * self._r
            d.qvel[:2] = phid * self._r
        else:
            d.qpos[:3] = [phi[0] * self.p.r_x, 0.0, phi[1] * self.p.r_y]
            d.qvel[:3] = [phid[0] * self.p.r_x, 0.0, phid[1] * self.p.r_y]
        if self._mq is not None:  # the unloaded drive: motor angle = wheel angle
            d.qpos[self._mq], d.qvel[self._mv] = phi, phid
        mujoco.mj_forward(self.model, d)

    def read(self, d: mujoco.MjData) -> tuple[Array, Array, Array]:
        phi, phidd = self._motor13(d.qpos), self._motor13(d.qacc, True)
        phid = self._motor13(d.qvel, True)
        if self.we > 0.0:
            w = self.we
            phi = (1 - w) * phi + w * self._ee(d.qpos) / self._r
            phid = (1 - w) * phid + w * self._ee_vel(d.qpos, d.qvel) / self._r
        return phi * self._s, phid * self._s, phidd * self._s

    def positions(self, d: mujoco.MjData) -> Array:
        """Motor positions (wheels 1 and 3, or the rotors), as the encoders see them."""
        return self._motor13(d.qpos) * self._s

    def write(self, d: mujoco.MjData, u: Array) -> None:
        d.ctrl[:] = u * self._s  # T = r F in linear units

    def update(self, d: mujoco.MjData) -> None:
        phi = np.array(self._phi_all(d.qpos))
        n = len(self._fric_ids)
        f = 1.0 + self.a * np.sin(phi[:n])
        if self.b > 0.0:
            f = f * self.carriage_factors(d.qpos)
        self.model.tendon_frictionloss[self._fric_ids] = self._fric0 * f

    def carriage_factors(self, qpos: Array) -> Array:
        """Friction factors :math:`1 + b\\,g(s)` of the friction tendons φ1, φ2, φ3
        at the carriages' positions: x-slide 1 at x2 + b α, x-slide 2 at x2 (rigid: both at x;
        φ2 has no friction there) on the x rail [0, 1.3] m, the end effector at y on the beam
        [0.05, 1.15] m."""
        x_lo, x_hi, y_lo, y_hi = 0.0, 1.3, 0.05, 1.15  # the joint ranges of the MJCF
        if self.rigid:
            s = [(qpos[0], x_lo, x_hi), (qpos[0], x_lo, x_hi), (qpos[1], y_lo, y_hi)]
        else:
            s = [(qpos[0] + self.p.b * qpos[1], x_lo, x_hi), (qpos[0], x_lo, x_hi),
                 (qpos[2], y_lo, y_hi)]
        return np.array([float(rail_factor(v, lo, hi, self.b)) for v, lo, hi in s])

    def _phi_all(self, qpos: Array) -> tuple[float, ...]:
        p = self.p
        if self.rigid:
            return (qpos[0] / p.r_x, qpos[0] / p.r_x, qpos[1] / p.r_y)
        return ((qpos[0] + p.b * qpos[1]) / p.r_x, qpos[0] / p.r_x, qpos[2] / p.r_y)

    def report_coords(self, qpos: Array, qvel: Array) -> Array:
        ee = self._ee(qpos)
        if self.linear:
            return np.hstack([self._motor13(qpos) * self._r, ee])
        return ee


def _with_motor_lag(spec: mujoco.MjSpec) -> None:
    """Give every actuator the first-order lag of motor + amplifier (τ_e = TAU_E)."""
    for act in spec.actuators:
        act.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
        act.dynprm[0] = TAU_E
        act.gainprm[0] = 1.0

