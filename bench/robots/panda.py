"""The Franka Emika Panda (``example-robot-data``'s URDF) as an :class:`~bench.robots.arm.robot.ArmRobot`.

Registered only when the optional package ``example-robot-data`` is installed (the extra
``arms``, :func:`bench.robots.panda_files.available`: the package metadata, not ``find_spec``);
without it this module defines and registers nothing.

**The model.** ``panda_description/urdf/panda.urdf`` (franka_description, Apache-2.0): masses,
centres of mass and inertias per link, joint limits and velocity limits as written there, in the
cleaned copy that :func:`~bench.robots.panda_files.model_files` writes at first use: the URDF
that Pinocchio reads and a scene MJCF that MuJoCo simulates (:mod:`bench.robots.panda_files`
lists the edits: visuals dropped, the fingers fixed closed, the joints' ``<limit effort>``
(87 N m on joints 1–4, 12 N m on 5–7) as the plant's torque limits, honoured by default
(``panda.torque_limits``, :mod:`bench.robots.arm.limits`), franka_description's placeholder
damping set to 0, the site ``ee`` at the flange, where the payload sits:
``panda.payload_offset`` = 0).

No rotor inertia: the URDF has none (armature 0), so the controller's model leaves the
rotor-inertia columns out (``panda.model_armature`` defaults to false).

Values of this module and their sources:

- start pose :data:`Q_READY` = (0, −π/4, 0, −3π/4, 0, π/2, π/4), the Panda's usual "ready"
  pose (franka_ros / MoveIt's ``ready`` state);
- velocity limits :data:`QD_MAX` = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61) rad/s, the
  URDF's ``<limit velocity>`` (Franka's datasheet values); the joint ranges are the URDF's;
- payload :data:`PAYLOAD` = 1.5 kg on the flange (chosen: half of the Panda's rated 3 kg);
- friction of the ``*-friction`` scenarios: Gaz, Cognetti, Oliva, Robuffo Giordano & De Luca,
  "Dynamic identification of the Franka Emika Panda robot with retrieval of feasible parameters
  using penalty-based optimization", IEEE RA-L 4(4), 2019, pp. 4147–4154, and the authors'
  released model (``get_FrictionTorque.m`` of github.com/marcocognetti/FrankaEmikaPandaDynModel):
  per joint :math:`\\tau_f = \\varphi_1/(1 + e^{-\\varphi_2(\\dot q + \\varphi_3)}) -
  \\varphi_1/(1 + e^{-\\varphi_2\\varphi_3})` with

  ======  =======  =======  ========  =======  =======  ========  =========
  joint    1        2        3         4        5        6         7
  ======  =======  =======  ========  =======  =======  ========  =========
  φ1 N m  0.54615  0.87224  0.64068   1.2794   0.83904  0.30301   0.56489
  φ2 s    5.1181   9.0657   10.136    5.5903   8.3469   17.133    10.336
  φ3 r/s  0.039533 0.025882 −0.04607  0.036194 0.026226 −0.021047 0.0035526
  ======  =======  =======  ========  =======  =======  ========  =========

  a sign-like friction that saturates within 1/φ2 ≈ 0.06–0.2 rad/s, at the levels
  :math:`\\varphi_1(1 - \\sigma_0)` forward and :math:`-\\varphi_1\\sigma_0` backward,
  :math:`\\sigma_0 = 1/(1 + e^{-\\varphi_2\\varphi_3})`. MuJoCo's friction loss is symmetric, so
  :data:`COULOMB` = the mean of the two levels, :math:`\\varphi_1/2` [N m] (the offset
  :math:`\\varphi_1(1/2 - \\sigma_0)`, 0.005–0.073 N m, the most on joint 3, and the smooth
  transition are left out); the fitted model has no term growing with speed, so
  :data:`VISCOUS` is 0;
- motor lag :data:`MOTOR_LAG` = 2 ms: chosen as for the PUMA (no Panda measurement used);
- gains: the PUMA's rule (:data:`bench.robots.puma560.OMEGA`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from bench.robots.base import ScenarioDecl
from bench.robots.panda_files import JOINTS, available, cache_dir, model_files

#: the Panda's "ready" pose [rad]
Q_READY = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)
#: the URDF's <limit velocity> [rad/s]
QD_MAX = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
#: payload of the ``panda-payload`` scenarios [kg]
PAYLOAD = 1.5
#: Gaz et al. (2019) sigmoid friction per joint: φ1 [N m], φ2 [s/rad], φ3 [rad/s]
PHI1 = (0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489)
PHI2 = (5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336)
PHI3 = (0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526)
#: symmetric Coulomb friction φ1/2 [N m]
COULOMB = tuple(p / 2.0 for p in PHI1)
#: viscous friction [N m s/rad] (the fitted model has none)
VISCOUS = (0.0,) * 7
#: first-order motor lag of the ``*-motor`` scenarios [s] (chosen)
MOTOR_LAG = 0.002


def panda_scenarios() -> list[ScenarioDecl]:
    """The Panda scenarios of the arms chapter: the PUMA's pattern
    (:func:`bench.robots.puma560.puma_scenarios`): 5 s of the excitation, §5.3 gains for every
    controller at :data:`~bench.robots.puma560.OMEGA`, estimates from the nominal arm. Empty
    without the package."""
    if not available():
        return []
    from bench.robots.puma560 import OMEGA

    n = len(JOINTS)
    effects: tuple[tuple[str, str, dict[str, Any]], ...] = (
        ("nominal", "plant = controller model (reference)", {}),
        ("payload", f"{PAYLOAD} kg point mass on the flange, unknown to the controller",
         {"panda.payload": PAYLOAD}),
        ("friction", "joint Coulomb friction of Gaz et al. 2019 (φ1/2), estimated",
         {"panda.viscous": list(VISCOUS), "panda.coulomb": [round(c, 6) for c in COULOMB],
          "panda.estimate_friction": True}),
        ("motor", f"unmodelled first-order motor lag {MOTOR_LAG * 1e3:g} ms",
         {"panda.motor_lag": MOTOR_LAG}),
    )
    out: list[ScenarioDecl] = []
    for key, what, cfg in effects:
        for ts, suffix in ((0.001, ""), (0.008, "-8ms")):
            w = OMEGA[ts]
            # RK4 at 1 ms: converged (< 1e-6 on halving); the scene's Euler is not
            # (docs/convergence.md)
            config = {"robot": "panda", "duration": 5.0, "physics_dt": 0.001, "integrator": "rk4",
                      "control_period": ts, "omega0": [w] * n, "beta": 1.0,
                      "theta0_fraction": 1.0, **cfg}
            desc = (f"Franka Panda: {what}; T_s = {ts * 1e3:g} ms, "
                    f"ω0 = 2π·{w / (2 * math.pi):g} rad/s")
            out.append(ScenarioDecl(f"panda-{key}{suffix}", "beyond the sources: Franka Panda", (),
                                    desc, "arms", config))
    return out


__all__ = ["COULOMB", "MOTOR_LAG", "PAYLOAD", "PHI1", "PHI2", "PHI3", "QD_MAX", "Q_READY",
           "VISCOUS", "panda_scenarios"]

if not available():
    from bench.robots.base import NEEDS_EXTRA

    NEEDS_EXTRA["panda"] = "arms"  # `panda-*` asked for: the extra to install, not "unknown"
else:
    from dataclasses import dataclass
    from typing import ClassVar

    from bench.robots.arm.params import ArmParams
    from bench.robots.arm.robot import ArmRobot
    from bench.robots.base import Declaration, register_robot
    from bench.robots.puma560 import OMEGA as _OMEGA
    from benchcore.params import param

    @dataclass(frozen=True)
    class PandaParams(ArmParams):
        """The Panda's configuration keys (``panda.payload`` ...)."""

        owner: ClassVar[str] = "panda"
        model_armature: bool = param(False, doc="controller model has the rotor-inertia "
                                                "(armature) columns (the URDF has none)")

    @register_robot("panda")
    class Panda(ArmRobot):
        """Franka Emika Panda from example-robot-data (7 arm joints, fingers fixed)."""

        Params = PandaParams
        model_file = cache_dir() / "panda.urdf"
        scene_file = cache_dir() / "scene.xml"
        joints = JOINTS
        q_start = Q_READY
        qd_limit = QD_MAX
        omega_design = _OMEGA[0.001]
        model_source = "pinocchio"  # the published results' model (ArmRobot.model_source)
        listing_rank = 2  # after the PUMA 560, in the arms chapter

        @classmethod
        def declarations(cls) -> tuple[Declaration, ...]:
            """The Panda scenarios (:func:`panda_scenarios`)."""
            return tuple(panda_scenarios())

        @classmethod
        def files(cls) -> tuple[Path, Path]:
            """The cleaned copy, written at first use
            (:func:`~bench.robots.panda_files.model_files`)."""
            urdf, scene = model_files()
            return urdf.resolve(), scene.resolve()

    __all__ += ["Panda", "PandaParams"]
