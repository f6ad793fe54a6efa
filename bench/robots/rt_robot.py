"""The RT robot of report 91.044, chapter 3: plant, controller model, θ map, trajectory.

A rotating arm (angle φ) with a translating bar (radius r) in a horizontal plane; the MJCF
model and the source of every physical value are in ``mjcf/rt_robot/``. MuJoCo orders the
joints (φ, r); the report and the controllers use q = (r, φ) and τ = (F, M) (engine notes P7).
The actuators of every variant are declared in report order (F, M).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar

import mujoco
import numpy as np

from bench.errors import ConfigError
from bench.robots.base import REPORT_PAIR, Declaration, Robot, ScenarioDecl, SweepDecl, register_robot
from bench.robots.perturbation import PlantLayout, bodies, elements
from bench.robots.perturbed_theta import inertial_delta, theta_map
from bench.robots.trajectories import Array, Trajectory, held, trajectory
from bench.sim.models import MJCF_DIR, shared_model
from bench.sim.plant import JointPlant, Plant
from benchcore.errors import OutOfRangeError, ParameterError
from benchcore.params import Params, param
from dynamics.model import FrictionColumn, PinocchioModel, RegressorModel, ThetaDef

#: variant -> scene file (each loads in the MuJoCo viewer: ``python -m mujoco.viewer``)
SCENES = {
    "equivalent": "scene.xml",
    "motor": "scene_motor.xml",
    "motor_friction": "scene_motor_friction.xml",
}

#: true parameters of the plant (§3.1 with errata E10, §3.4.3) [kg, kg m, kg m², N, N s/m]
THETA_TRUE = np.array([15.0, 5.0, 25.0 / 3.0, 10.0, 5.0])
#: working point of the §3.3 design: r0 = 1/3 m (the smallest I1) [m]
R0 = 1.0 / 3.0
#: ranges of ``rt_robot.stribeck = [Fs/Fc, v_s]``: the ratio [1], the Stribeck velocity [m/s]
STRIBECK_RATIO = (1.0, 10.0)
STRIBECK_VS = (1e-4, 10.0)


def stribeck_force(v: Array | float, fc: float, fs: float, vs: float) -> Array:
    """Stribeck friction of the translation (claim T13, values in mjcf/rt_robot/README.md).

    .. math::

        F(v) = \\bigl(F_c + (F_s - F_c)\\,e^{-(v/v_s)^2}\\bigr)\\,\\mathrm{sign}(v)

    Args:
        v: sliding velocity ṙ [m/s].
        fc: Coulomb level F_c [N].
        fs: static (breakaway) level F_s [N].
        vs: Stribeck velocity v_s [m/s].

    Returns:
        F(v) [N], the dry friction's magnitude with the sign of v (it opposes the motion);
        0 at v = 0. The viscous part is the plant's tendon damping, outside this force.
    """
    v = np.asarray(v, dtype=float)
    return stribeck_level(v, fc, fs, vs) * np.sign(v)


def stribeck_level(v: Array | float, fc: float, fs: float, vs: float) -> Array:
    """|F(v)| of :func:`stribeck_force`, and F_s at v = 0 (the breakaway level) [N]."""
    v = np.asarray(v, dtype=float)
    return fc + (fs - fc) * np.exp(-((v / vs) ** 2))


class RTRobotPlant(JointPlant):
    """RT robot in one of the variants of :data:`SCENES` (q = (r, φ), τ = (F, M))."""

    robot = "rt_robot"
    coords = ("r", "phi")
    report_names = ("r", "phi")
    report_units = ("m", "rad")
    input_units = ("N", "N m")

    def __init__(self, variant: str, physics_dt: float,
                 edit: Callable[[mujoco.MjSpec], None] | None = None,
                 stribeck: tuple[float, float] | None = None) -> None:
        """``edit``: the plant's perturbation (:meth:`RTRobot.plant_edit`); ``stribeck``:
        ``(F_s/F_c, v_s [m/s])`` of a Stribeck level on the Coulomb friction of r (variant
        ``motor_friction`` only; None: the plain Coulomb + viscous plant).

        The Stribeck friction is MuJoCo's friction loss of the tendon ``r_friction`` whose
        level :meth:`update` sets to :func:`stribeck_level` of ṙ before every control period
        (= the physics step in the chapter-3 scenarios, 0.25 ms), as the XY table's
        position-dependent friction does (bench/robots/xy_table_plant.py). The dry friction stays the
        engine's constraint, so the plant sticks at rest instead of chattering about ṙ = 0 as an
        explicit sign(ṙ) force in ``qfrc_applied`` would, and the only difference from the
        plain plant is the velocity-dependent level (the viscous part is unchanged).
        """
        self.variant = variant
        if stribeck is not None and variant != "motor_friction":
            raise ConfigError(f"rt_robot.stribeck needs variant motor_friction (the Coulomb "
                              f"friction it shapes); got variant {variant}")
        super().__init__(MJCF_DIR / "rt_robot" / SCENES[variant], physics_dt, edit,
                         private=stribeck is not None, fixed_friction=True)
        m = self.model
        jr, jphi = m.joint("r").id, m.joint("phi").id
        self.bind([m.jnt_qposadr[jr], m.jnt_qposadr[jphi]], [m.jnt_dofadr[jr], m.jnt_dofadr[jphi]])
        self.stribeck = stribeck
        if stribeck is not None:
            self._tid = m.tendon("r_friction").id
            self._vr = int(m.jnt_dofadr[jr])
            #: F_c, F_s [N] (F_c is the model's θ4, perturbation scale included), v_s [m/s]
            self.fc = float(m.tendon_frictionloss[self._tid])
            self.fs, self.vs = stribeck[0] * self.fc, float(stribeck[1])
            self.has_update = True

    def update(self, d: mujoco.MjData) -> None:
        """Set the friction loss of r to the Stribeck level of the current ṙ."""
        if self.stribeck is not None:
            self.model.tendon_frictionloss[self._tid] = stribeck_level(
                d.qvel[self._vr], self.fc, self.fs, self.vs)


@lru_cache(maxsize=4)
def rt_model(friction: bool) -> PinocchioModel:
    """The RT robot's controller model from ``mjcf/rt_robot/rt_robot.xml``.

    The declared map :math:`\\theta = T\\pi` (Pinocchio's parameters about body frames; the
    bar frame sits at the load, errata E1 and E10):

    .. math::

        \\theta_1 = m_{bar}, \\quad \\theta_2 = -(m c_x)_{bar}, \\quad
        \\theta_3 = I_{zz,disk} + I_{zz,bar}

    Friction (§3.4.3, errata E12): :math:`\\theta_4` Coulomb column :math:`+\\mathrm{sign}(\\dot r)`,
    :math:`\\theta_5` viscous column :math:`+\\dot r` (estimates carry the physical sign).
    """
    theta = (
        ThetaDef("theta1", "kg", (("bar", "m", 1.0),)),
        ThetaDef("theta2", "kg m", (("bar", "mx", -1.0),)),
        ThetaDef("theta3", "kg m^2", (("disk", "Izz", 1.0), ("bar", "Izz", 1.0))),
    )
    fric = (
        (FrictionColumn("theta4", "N", 0, "coulomb"), FrictionColumn("theta5", "N s/m", 0, "viscous"))
        if friction
        else ()
    )
    return PinocchioModel(
        MJCF_DIR / "rt_robot" / "rt_robot.xml", ("r", "phi"), ("r", "phi"), theta, fric
    )


@trajectory("rt_pick_place", "report 91.044 §3.2 (three one-second segments)")
def rt_pick_place(t: Array) -> tuple[Array, Array, Array]:
    """§3.2: a sine plus a straight line, out (0–1 s), back (1–2 s), out again (2–3 s).

    .. math::

        r_d &= \\pm\\tfrac34 (t - t_0) \\mp \\tfrac{3}{8\\pi}\\sin 2\\pi t + \\tfrac14 \\;[m],
        \\qquad \\varphi_d = \\tfrac{\\pi}{2} t - \\tfrac14 \\sin 2\\pi t \\;[rad]

    with :math:`(+, t_0 = 0)` on [0, 1], :math:`(-, t_0 = 2)` on [1, 2], :math:`(+, t_0 = 2)` on
    [2, 3]; beyond 3 s the third segment continues. Returns q = (r, φ).
    """
    w = 2.0 * np.pi
    sgn = np.where((t >= 1.0) & (t < 2.0), -1.0, 1.0)
    t0 = np.where(t < 1.0, 0.0, 2.0)
    s, c = np.sin(w * t), np.cos(w * t)
    r = sgn * (0.75 * (t - t0) - 3.0 / (8.0 * np.pi) * s) + 0.25
    rd = sgn * (0.75 - 0.75 * c)
    rdd = sgn * (1.5 * np.pi * s)
    phi = np.pi / 2.0 * t - 0.25 * s
    phid = np.pi / 2.0 - np.pi / 2.0 * c
    phidd = np.pi**2 * s
    return np.stack([r, phi], 1), np.stack([rd, phid], 1), np.stack([rdd, phidd], 1)


@dataclass(frozen=True)
class RTRobotParams(Params):
    """The RT robot's own configuration keys."""

    owner: ClassVar[str] = "rt_robot"
    estimate_friction: Any = param(None, kind="bool",
                                   doc="append friction columns θ4, θ5 (None: when the plant "
                                       "has friction)")
    disturbance: Any = param(None, unit="N, N m", lo=-1e6, hi=1e6, shape="axis",
                             doc="constant external generalised force (F, M), unmodelled")
    stribeck: Any = param(None, unit="1, m/s", shape="axis",
                          doc="[F_s/F_c, v_s]: Stribeck level on the Coulomb friction of r "
                              "(variant motor_friction; None: off; claim T13)")

    def __post_init__(self) -> None:
        super().__post_init__()
        sb = self.stribeck
        if sb is None:
            return
        allowed = (f"two numbers [F_s/F_c in [{STRIBECK_RATIO[0]:g}, {STRIBECK_RATIO[1]:g}], "
                   f"v_s in [{STRIBECK_VS[0]:g}, {STRIBECK_VS[1]:g}] m/s]")
        if not isinstance(sb, tuple) or len(sb) != 2:
            raise ParameterError(f"rt_robot.stribeck={sb!r}: expected {allowed}")
        if not (STRIBECK_RATIO[0] <= sb[0] <= STRIBECK_RATIO[1]
                and STRIBECK_VS[0] <= sb[1] <= STRIBECK_VS[1]):
            raise OutOfRangeError("rt_robot.stribeck", list(sb), allowed)


@register_robot("rt_robot")
class RTRobot(Robot):
    """RT robot of report chapter 3 (variants equivalent / motor / motor_friction)."""

    Params = RTRobotParams
    variants = tuple(SCENES)
    listing_rank = 3  # after the arms chapter (the benchmark's listing order)
    trajectories: ClassVar[dict[str, Trajectory]] = {
        "rt_pick_place": rt_pick_place,
        # van Gerwen's 1.4-s path (§3.2, claim C8): the 0-1 s segment, then held
        "rt_pick_place_short": held(rt_pick_place, 1.0, "rt_pick_place_short",
                                    "report 91.044 §3.2 (van Gerwen's 1.4-s path)")}

    @property
    def estimate_friction(self) -> bool:
        """Whether the controller model carries the friction columns."""
        ef = self.params.estimate_friction
        return self.variant == "motor_friction" if ef is None else bool(ef)

    def plant(self) -> Plant:
        return RTRobotPlant(self.variant, self.physics_dt, self.plant_edit(),
                            self.params.stribeck)

    def model(self) -> RegressorModel:
        return rt_model(self.estimate_friction)

    def plant_layout(self) -> PlantLayout:
        """``plant.mass``, ``plant.inertia``: the bodies (disk, bar) — the bar carries the
        load; ``plant.friction``, ``plant.damping``: the translation r (θ4, θ5; variant
        ``motor_friction``); ``plant.payload``: at the load (the site ``ee``, the bar frame's
        origin: it adds to θ1 only)."""
        fric = self.variant == "motor_friction"
        entries = {"mass": bodies(("disk", "bar"), "mass"),
                   "inertia": bodies(("disk", "bar"), "inertia")}
        if fric:
            entries["friction"] = elements("tendon", ("r_friction",), "frictionloss", ("r",))
            entries["damping"] = elements("tendon", ("r_friction",), "damping", ("r",))
        nofric = (f"variant {self.variant} has no friction (variant motor_friction has "
                  "θ4, θ5 on r)")
        return PlantLayout(entries, payload_body="bar", reasons={
            "friction": nofric, "damping": nofric,
            "stiffness": "the RT robot has no spring",
            "armature": "the RT robot's plant has no rotor inertia (armature 0; the motor "
                        "variants' dcmotor is the electrical lag of eq. 3.15)"})

    def theta_true(self) -> Array:
        """θ of the plant: :data:`THETA_TRUE`, plus the perturbation's change
        :math:`T\\Delta\\pi` (:func:`~bench.robots.perturbed_theta.inertial_delta`) and the friction
        scales (θ4 by ``plant.friction``, θ5 by ``plant.damping``)."""
        th = THETA_TRUE[: 5 if self.estimate_friction else 3].copy()
        sc = self.plant_scales
        if sc.nominal:
            return th
        layout, model = self.plant_layout(), rt_model(False)
        mj = shared_model(MJCF_DIR / "rt_robot" / SCENES[self.variant], self.physics_dt)
        th[:3] += theta_map(model.pmodel, model.theta_defs) @ inertial_delta(
            model.pmodel, mj, layout, sc)
        if self.estimate_friction and self.variant == "motor_friction":
            th[3] *= sc.scale("friction", 1)[0]
            th[4] *= sc.scale("damping", 1)[0]
        return th

    def H0(self) -> Array:
        th = THETA_TRUE
        i1 = th[2] - 2.0 * th[1] * R0 + th[0] * R0**2  # I1 below eq. 3.7
        return np.diag([th[0], i1])

    def gamma_inv(self, p: int) -> Array:
        # §3.3: Γ⁻¹ = 100 I; App. B.3: friction entries 50 (as in van Gerwen).
        return np.array([100.0, 100.0, 100.0, 50.0, 50.0][:p])

    def disturbance(self) -> Array | None:
        f = self.params.disturbance
        return None if f is None else np.broadcast_to(np.asarray(f, dtype=float), (2,)).copy()

    @classmethod
    def declarations(cls) -> tuple[Declaration, ...]:
        """The RT robot's scenarios (chapter 3) and sweeps (App. B, Tar's chapter 4):
        :data:`DECLARATIONS`."""
        return DECLARATIONS


# --- the scenarios and sweeps of the RT robot (report 91.044 chapter 3, App. B; Tar ch. 4) ---
# The report's chapter-3 simulations are continuous-time: AT-Matlab chooses its own integration
# step (§3.4.2: "When the motor constants ... were chosen realistic, AT-Matlab would make the
# time-integration step very small"). They are sampled here at T_s = 0.25 ms, the cheapest rung of
# the control-sampling study (docs/convergence.md, "Chapter 3: the control sampling") at which
# every late-window error (t >= 1 s, r and phi, Kelly and Slotine-Li; rt-equivalent, -b1, rt-motor,
# rt-motor-friction) is within 10 % of continuous time (worst: 6.0 %; at 1 ms Slotine-Li's late phi
# was +30 %, at 0.5 ms +12.9 %). `rt-equivalent-8ms` shows what the harness default of 8 ms does
# to the same loop. The plant: MuJoCo's RK4 at physics_dt = T_s, converged (docs/convergence.md;
# the scene's semi-implicit Euler at 1 ms moved Kelly's late phi error from 0.134 to 0.487 mrad).
# Tar's runs on the RT robot (rt-disturbance, the T-* sweeps, the SVD/AID laws on rt-equivalent)
# share this T_s. Tar's chapter 4 derives every law in continuous time and says of its
# simulations only "To illustrate the operation of the original and modified controllers
# simulation results are detailed in Appendix A.1. ... and in Appendix A.2." (§4.5.3; the
# appendix is not in the seed): no sampling and no rate, so they are read as continuous-time
# simulations, like chapter 3's, and get the same approximation of continuous time.
# SVD tunings: the measured q̈ (MuJoCo's at the sample) is the one the input of the period that
# just ended produced, so the rule's b is off by one period's change of τ; near the rests of the
# path (t = 1, 2, 3 s) σ_max(Ξ) ~ 1e-3 amplifies that; singular values below 3 are not inverted
# (measured at 1 ms: estimates then stay within 4.2 %, 63–102 % without; see controllers/svd.py).
_RT = {"robot": "rt_robot", "trajectory": "rt_pick_place", "duration": 3.0,
       "control_period": 2.5e-4, "physics_dt": 2.5e-4, "integrator": "rk4", "svd_atol": 3.0}
sc, sw = ScenarioDecl.of, SweepDecl.of
DECLARATIONS: tuple[Declaration, ...] = (
    sc("rt-equivalent", "91.044 §3.4.1", ("3.6", "3.7", "3.8", "3.9", "3.10"),
       "RT robot, plant = controller model, λ = 25, 0 % initial estimates",
       chapter="3", **_RT, variant="equivalent", **{"lambda": 25.0}),
    sc("rt-motor", "91.044 §3.4.2", ("3.11", "3.12", "3.13", "3.14", "3.15"),
       "RT robot with unmodelled DC-motor dynamics (3.15), λ = 10, 100 % initial estimates",
       chapter="3", **_RT, variant="motor", theta0_fraction=1.0, **{"lambda": 10.0}),
    sc("rt-motor-friction", "91.044 §3.4.3", ("3.16", "3.17", "3.18", "3.19", "3.20",
                                              "3.21", "3.22"),
       "RT robot with motor dynamics and Coulomb + viscous friction, λ = 10, 0 % estimates",
       chapter="3", **_RT, variant="motor_friction", **{"lambda": 10.0}),
    # App. B.1 prints the initial estimates of its λ figures (B.1-B.5) as θ̂0 = [1, 1, 1]ᵀ, absolute
    # values, where the project starts §3.4.1 at 0 % (docs/claims_inventory.md D5): the second
    # reading of claim C1.
    sc("rt-equivalent-b1", "91.044 §3.4.1, App. B.1 (θ̂0 = [1, 1, 1]ᵀ)", (),
       "rt-equivalent from App. B.1's absolute initial estimates θ̂0 = [1, 1, 1]ᵀ",
       chapter="3", **_RT, variant="equivalent", theta0=[1.0, 1.0, 1.0],
       **{"lambda": 25.0}),
    sc("rt-equivalent-8ms", "91.044 §3.4.1 at T_s = 8 ms", (),
       "rt-equivalent sampled at the harness default 8 ms (not in the report)",
       chapter="3", **{**_RT, "control_period": 0.008, "physics_dt": 0.001}, variant="equivalent",
       **{"lambda": 25.0}),

    # Tar §4.5.2: a constant force/torque no controller models, for the integrating-feedback claim
    # (T3). Chosen: F = 20 N, M = 10 N m, about a third of the RMS effort of rt-equivalent (65 N,
    # 61 N m), large enough to leave a visible steady error with proportional feedback. Exact
    # initial estimates, adaptation off: the disturbance is the only model error.
    sc("rt-disturbance", "Tar §4.5.2", (),
       "rt-equivalent with a constant unmodelled disturbance (F, M) = (20 N, 10 N m); exact "
       "parameters, adaptation off (isolates the integral action)",
       chapter="3", **{**_RT, "duration": 4.0}, variant="equivalent", disturbance=[20.0, 10.0],
       theta0_fraction=1.0, adapt=False, **{"lambda": 25.0}),

    # --- appendix B sweeps --------------------------------------------------------------------
    sw("B1-lambda", "rt-equivalent", "lambda", (10.0, 25.0, 50.0), ("kelly",),
       ("B.1", "B.2", "B.3", "B.4", "B.5")),
    sw("B1-theta0", "rt-equivalent", "theta0_fraction", (0.0, 0.5, 0.75), REPORT_PAIR,
       ("B.6", "B.7", "B.8", "B.9", "B.10")),
    sw("B1-gamma", "rt-equivalent", "gamma_inv", (50.0, 100.0, 200.0), REPORT_PAIR,
       ("B.11", "B.12", "B.13", "B.14", "B.15")),
    sw("B2-lambda", "rt-motor", "lambda", (10.0, 25.0, 50.0), ("kelly",),
       ("B.16", "B.17", "B.18", "B.19", "B.20"), theta0_fraction=0.0),
    sw("B2-theta0", "rt-motor", "theta0_fraction", (0.0, 1.0), REPORT_PAIR,
       ("B.21", "B.22", "B.23", "B.24", "B.25")),
    # §3.4.3: "In appendix B.3 simulations are shown with 50 % friction compensation": the friction
    # estimates θ̂4, θ̂5 start at 50 % of their true values, θ̂1-θ̂3 at 0 % as in §3.4.3 (the
    # reading of docs/claims_inventory.md C13; WFW 91.044 does not say "all at 50 %").
    sw("B3-friction", "rt-motor-friction", "theta0_fraction", ((0.0, 0.0, 0.0, 0.5, 0.5),),
       REPORT_PAIR, ("B.26", "B.27", "B.28", "B.29", "B.30", "B.31", "B.32")),

    # --- Tar's SVD tuning: gain and truncation sweeps (Tar ch. 4, §4.4-4.5) ---------------------
    sw("T-svd-gamma", "rt-equivalent", "svd_gamma", (10.0, 50.0, 200.0),
       ("slotine_li_svd", "aid_svd"), (), chapter="tar", theta0_fraction=0.5),
    # The truncation level is max(ε_rel σ_max, svd_atol) (controllers/svd.py): with the RT robot's
    # svd_atol = 3 the relative thresholds below never decide it, so this sweep sets svd_atol = 0
    # and the relative threshold alone truncates (no run diverges; measured).
    sw("T-svd-threshold", "rt-equivalent", "svd_threshold", (1e-4, 1e-3, 1e-2),
       ("slotine_li_svd", "aid_svd"), (), chapter="tar", theta0_fraction=0.5, svd_atol=0.0),
    # Tar §4.5.1 (T8): "in the case of exact parameter estimation r → 0" (as t → ∞): rt-equivalent
    # from the exact estimates (100 %) against the improper start of T1 (50 %), the Slotine-Li laws.
    sw("T-exact-theta0", "rt-equivalent", "theta0_fraction", (0.5, 1.0),
       ("slotine_li", "slotine_li_svd"), (), chapter="tar"),
    # §3.2 (C8): van Gerwen's shorter path, the 0-1 s segment then r_d = 1 m, φ_d = π/2 held to
    # 1.4 s: "because the parameters didn't converge at this time interval, the desired trajectory
    # was enlarged".
    sw("C8-short-path", "rt-equivalent", "duration", (1.4,), REPORT_PAIR, (),
       trajectory="rt_pick_place_short"),
    # Tar §4.5.3 (T11): the controllers assume the system is not "under permanent effects of
    # external perturbations": rt-disturbance with the adaptation on, from the exact estimates,
    # without and with the disturbance (F, M) = (20 N, 10 N m).
    sw("T11-disturbance-adapt", "rt-disturbance", "disturbance", ((0.0, 0.0), (20.0, 10.0)),
       ("kelly", "slotine_li", "slotine_li_svd", "aid", "aid_svd"), (), chapter="tar",
       adapt=True),
    # T1, T7's explanation: the same runs with control and physics step both 0.1 ms, 2.5× less
    # change of τ per period than at 0.25 ms (10× less than the 1 ms first used) between the q̈
    # the rule reads and the law's τ (once the q̈ of the last physics step; now at the sample).
    sw("T1-fine-step", "rt-equivalent", "control_period", (1e-4,),
       ("slotine_li", "slotine_li_svd", "aid", "aid_svd"), (), chapter="tar",
       theta0_fraction=0.5, physics_dt=1e-4),
    sw("T-svd-gamma-fine-step", "rt-equivalent", "svd_gamma", (10.0, 50.0, 200.0),
       ("slotine_li_svd", "aid_svd"), (), chapter="tar", theta0_fraction=0.5,
       control_period=1e-4, physics_dt=1e-4),
    # --- Stribeck friction on the RT robot (claim T13) ---------------------------------------------
    # Tar §4.5.3: friction "cannot be separated into a single array". rt-motor-friction with a
    # Stribeck level on its Coulomb friction, F_s/F_c = 1.5, v_s = 0.05 m/s (chosen before the
    # runs, mjcf/rt_robot/README.md), against the plain plant; the controllers keep their linear
    # Coulomb + viscous columns θ4, θ5.
    sw("T13-stribeck", "rt-motor-friction", "stribeck", ((1.5, 0.05),), REPORT_PAIR, ()),
)
del sc, sw
