"""The PUMA 560 (``mjcf/puma560/``) as an :class:`~bench.robots.arm.robot.ArmRobot`.

The model, its frames and the source of every physical value are in ``mjcf/puma560/README.md``
(Corke's Robotics Toolbox ``Puma560``: Armstrong, Khatib & Burdick 1986 as compiled by Corke &
Armstrong-Hélouvry 1994). MuJoCo simulates ``scene.xml`` (floor, light, camera ``overview``);
the controller's model is Pinocchio's base-parameter model of ``puma560.xml``: 36 base
parameters with gravity, 40 with the rotor-inertia columns (Ia3 … Ia6; Ia1 and Ia2 group with
the axis inertias).

Values of this module and their sources:

- start pose :data:`QN` = RTB's ``qn`` = (0, 45°, −180°, 0, 45°, 0), "a nominal non-singular
  configuration" (RTB): the elbow bent, the wrist away from its singularity (q5 ≠ 0);
- joint limits :data:`QLIM_DEG` = RTB's ``qlim`` (from Wang & Chen 1991; not written in the
  MJCF, see its README): they bound the trajectory together with the ±0.5 rad excursion;
- velocity limits :data:`QD_MAX_DEG` = (100, 95, 100, 150, 130, 110) °/s: the PUMA joint
  limits of Lin, Chang & Luh (1983, IEEE Trans. Automatic Control 28(12), pp. 1066–1074, their
  table of kinematic constraints), used for the PUMA 560 in the time-optimal planning
  literature since (e.g. Liu, Lai & Wu 2013, Robotics and Computer-Integrated Manufacturing);
  the trajectory stays below them;
- payload: :data:`RATED_PAYLOAD` = 2.5 kg, the PUMA 560's rated payload (Unimation), as a point
  mass on the flange face, :data:`FLANGE` = 0.056 m along z6 from the wrist centre (the end of the
  geom ``flange`` of ``puma560.xml``): ``puma560.payload_offset`` defaults to it;
- friction of the ``*-friction`` scenarios: RTB's motor-side viscous ``B`` and Coulomb ``Tc``
  (Armstrong's measurements as compiled by Corke & Armstrong-Hélouvry 1994) referred to the
  joint, as RTB's ``Link.friction`` does: viscous :math:`B G^2` [N m s/rad] and Coulomb
  :math:`|G|\\,T_c` [N m]. RTB's Coulomb friction is asymmetric (``Tc = [Tc+, Tc−]``); MuJoCo's
  friction loss is symmetric, so :data:`COULOMB` is the mean :math:`|G|(|T_c^+| + |T_c^-|)/2`
  (the asymmetry, ±5 % to ±45 % of it, the most on joint 6, is left out);
- motor lag :data:`MOTOR_LAG` = 2 ms: chosen (the XY-table's motor + current-amplifier lag,
  ``bench/robots/xy_table_plant.py``); no PUMA measurement is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from bench.robots.arm.params import ArmParams
from bench.robots.arm.robot import ArmRobot
from bench.robots.base import ChapterNote, Declaration, ScenarioDecl, register_robot
from bench.sim.models import MJCF_DIR
from benchcore.params import param

PUMA_DIR = MJCF_DIR / "puma560"
JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
_DEG = math.pi / 180.0

#: RTB's ``qn`` [rad]
QN = (0.0, 45.0 * _DEG, -180.0 * _DEG, 0.0, 45.0 * _DEG, 0.0)
#: RTB's ``qlim`` [°] (Wang & Chen 1991)
QLIM_DEG = ((-160.0, 160.0), (-45.0, 225.0), (-225.0, 45.0), (-110.0, 170.0), (-100.0, 100.0),
            (-266.0, 266.0))
#: joint velocity limits [°/s] (Lin, Chang & Luh 1983)
QD_MAX_DEG = (100.0, 95.0, 100.0, 150.0, 130.0, 110.0)
#: rated payload [kg] and the flange face along z6 from the wrist centre [m]
RATED_PAYLOAD = 2.5
FLANGE = 0.056
#: RTB ``Puma560``: gear ratios G, motor viscous friction B [N m s/rad], motor Coulomb friction
#: Tc = (Tc+, Tc−) [N m] (motor side)
GEAR = (-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686)
B_MOTOR = (1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6)
TC_MOTOR = ((0.395, -0.435), (0.126, -0.071), (0.132, -0.105), (11.2e-3, -16.9e-3),
            (9.26e-3, -14.5e-3), (3.96e-3, -10.5e-3))
#: joint-side viscous friction B G² [N m s/rad] (5.80, 9.50, 3.98, 0.412, 0.427, 0.216)
VISCOUS = tuple(b * g * g for b, g in zip(B_MOTOR, GEAR, strict=True))
#: joint-side symmetric Coulomb friction |G| (|Tc+| + |Tc−|)/2 [N m]
#: (26.0, 10.6, 6.36, 1.07, 0.854, 0.554)
COULOMB = tuple(abs(g) * (abs(tp) + abs(tm)) / 2.0 for g, (tp, tm) in zip(GEAR, TC_MOTOR,
                                                                          strict=True))
#: first-order motor + amplifier lag of the ``*-motor`` scenarios [s] (chosen)
MOTOR_LAG = 0.002
#: §5.3 bandwidth per control period [rad/s]: 2 Hz at 1 ms, 1 Hz at 8 ms (ω·T_s ≈ 0.05)
OMEGA = {0.001: 2.0 * math.pi * 2.0, 0.008: 2.0 * math.pi * 1.0}


@dataclass(frozen=True)
class Puma560Params(ArmParams):
    """The PUMA 560's configuration keys (``puma560.payload`` ...)."""

    owner: ClassVar[str] = "puma560"
    payload_offset: float = param(FLANGE, unit="m", lo=-10.0, hi=10.0,
                                  doc="payload position along z6 from the wrist centre (0.056: "
                                      "the flange face)")


@register_robot("puma560")
class Puma560(ArmRobot):
    """PUMA 560 from ``mjcf/puma560/`` (variant ``nominal``; effects are its keys)."""

    Params = Puma560Params
    model_file = PUMA_DIR / "puma560.xml"
    scene_file = PUMA_DIR / "scene.xml"
    joints = JOINTS
    q_start = QN
    q_limits = tuple((lo * _DEG, hi * _DEG) for lo, hi in QLIM_DEG)
    qd_limit = tuple(v * _DEG for v in QD_MAX_DEG)
    omega_design = OMEGA[0.001]
    model_source = "pinocchio"  # the published results' model (ArmRobot.model_source)
    listing_rank = 1  # the arms chapter comes first in the benchmark's listings

    @classmethod
    def declarations(cls) -> tuple[Declaration, ...]:
        """The arms chapter's note and the PUMA scenarios (:func:`puma_scenarios`)."""
        return (ARMS_NOTE, *puma_scenarios())


#: the section the arms chapter's scenarios name
SECTION = "beyond the sources: PUMA 560"
#: the paragraph at the head of the arms chapter (PUMA 560 and Franka Panda)
ARMS_NOTE = ChapterNote("arms", """Not from a seed: the seeds' controllers on real arms, the PUMA 560
(6 joints) and, with the optional extra, the Franka Panda (7 joints) and two vendor arms as
shipped (UR5, xArm7: their files' torque limits and friction), with gravity, each with
its controller-side model in base parameters found from the model file by QR with column
pivoting (PUMA: 40 with the rotor inertias). Every scenario runs 5 s of the arm's exciting
trajectory (a sum of sinusoids per joint within the joint and velocity limits, started
smoothly). The gains follow one rule for every controller, the §5.3 design: ω0 = 2π·2 rad/s
per joint at 1 ms, 2π·1 rad/s at 8 ms, β = 1, giving K_v = 2βω0, K_p = ω0² (Kelly, computed
torque, AID) and K_d = 2βω0·H(q0), Λ = ω0/(2β) (Slotine-Li family) with H(q0) the nominal
inertia at the start pose; Γ⁻¹ is the robot's default, the same for every law (Jacobi's
preconditioner of the trajectory-averaged regressor, scaled so that the fastest adaptation
mode is ω/10 with ω = 2π·2 rad/s). Estimates start at the
nominal arm's base parameters (theta0_fraction = 1), except in the studies (50 %).""")


def puma_scenarios() -> list[ScenarioDecl]:
    """The PUMA scenarios of the arms chapter (not from a seed).

    The sources' robots have two joints and no gravity; these put the same controllers on the
    PUMA 560 (six joints, gravity, rotor inertia) at a 1-ms and an 8-ms control period
    (suffix ``-8ms``), each with one effect the controller's model lacks:

    - ``puma-nominal``: plant = controller model (the reference);
    - ``puma-payload``: a 2.5-kg point mass on the flange (the rated payload), unknown to the
      controller; ``puma-payload-fixed`` is the same without adaptation (for the claim that
      integrating feedback removes the payload's steady error on its own);
    - ``puma-friction``: joint viscous and Coulomb friction (RTB's values), estimated;
    - ``puma-motor``: a 2-ms first-order motor lag, unmodelled, and the rotor inertia left out
      of the controller's model.

    Each starts from the nominal arm (``theta0_fraction = 1``: the estimates start at the
    file's base parameters, i.e. what the controller knows) and runs 5 s of the excitation
    trajectory (ramp + one 4-s period) with the gains of the §5.3 design for every controller
    at the bandwidth of :data:`OMEGA` (β = 1).
    """
    out: list[ScenarioDecl] = []
    effects: tuple[tuple[str, str, dict[str, Any]], ...] = (
        ("nominal", "plant = controller model (reference)", {}),
        ("payload", f"{RATED_PAYLOAD} kg point mass on the flange, unknown to the controller",
         {"puma560.payload": RATED_PAYLOAD}),
        ("friction", "joint friction of RTB (viscous B G², Coulomb |G| Tc), estimated",
         {"puma560.viscous": [round(v, 6) for v in VISCOUS],
          "puma560.coulomb": [round(c, 6) for c in COULOMB],
          "puma560.estimate_friction": True}),
        ("motor", f"unmodelled first-order motor lag {MOTOR_LAG * 1e3:g} ms",
         {"puma560.motor_lag": MOTOR_LAG}),
    )
    for key, what, cfg in effects:
        for ts, suffix in ((0.001, ""), (0.008, "-8ms")):
            w = OMEGA[ts]
            # RK4 at 1 ms: converged (< 1e-6 on halving); the scene's Euler is not
            # (docs/convergence.md)
            config = {"robot": "puma560", "duration": 5.0, "physics_dt": 0.001, "integrator": "rk4",
                      "control_period": ts, "omega0": [w] * 6, "beta": 1.0,
                      "theta0_fraction": 1.0, **cfg}
            desc = f"PUMA 560: {what}; T_s = {ts * 1e3:g} ms, ω0 = 2π·{w / (2 * math.pi):g} rad/s"
            if key == "motor":
                config["puma560.model_armature"] = False
                desc += "; rotor inertia left out of the controller's model"
            out.append(ScenarioDecl(f"puma-{key}{suffix}", SECTION, (), desc, "arms", config))
            if key == "payload" and not suffix:
                out.append(ScenarioDecl("puma-payload-fixed", SECTION, (), desc + "; adaptation off",
                                        "arms", {**config, "adapt": False}))
    return out


__all__ = ["ARMS_NOTE", "COULOMB", "JOINTS", "QN", "VISCOUS", "Puma560", "Puma560Params",
           "puma_scenarios"]
