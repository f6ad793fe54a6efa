"""Vendor arms as their makers ship them: the UR5 and the xArm7 of ``example-robot-data``.

Registered only when the optional package ``example-robot-data`` is installed (the extra
``arms``, :func:`bench.robots.panda_files.available`); without it this module registers nothing
and records ``ur5`` and ``xarm7`` as robots of that extra (``ur5-*`` asked for: the extra to
install, not "unknown").

**The files, unedited.** ``ur_description/urdf/ur5_robot.urdf`` (Universal Robots' ROS-Industrial
description) and ``xarm_description/urdf/xarm7.urdf`` (UFACTORY's) are loaded with
:func:`~bench.robots.arm.from_file.arm_robot` exactly as the package installs them
(:mod:`bench.robots.arm.urdf` prepares the copy MuJoCo compiles: ``package://`` meshes resolved,
``<transmission>`` and ros2_control blocks ignored; the controller's model is built from MuJoCo's
compiled model, :mod:`bench.robots.arm.pinocchio_model`). What the files state is the plant:

- **torque limits**: the joints' ``<limit effort>`` (UR5: 150 N m on joints 1–3, 28 N m on
  4–6; xArm7: 50, 50, 30, 30, 30, 20, 20 N m) are honoured (``<arm>.torque_limits = "file"``,
  the default) and every run reports its saturation (share, peak |τ| / limit);
- **joint friction**: the UR5 file states none (damping = friction = 0). The xArm7 file states
  ``<dynamics damping="10|5|2" friction="1">`` on every joint (MuJoCo ``damping`` and
  ``frictionloss``): the plant has it, and the controller's model then carries viscous +
  Coulomb columns (``estimate_friction`` defaults to "when the plant has friction"), estimated
  from the file's values (the nominal θ̂(0) is the truth). With it no law that uses the model
  runs: all diverge within 0.6 s at 1 ms (computed torque from the exact parameters too; at
  0.5 and 0.25 ms still, at 0.1 ms it stays bounded with up to 0.26 rad RMS per joint), and
  ``xarm7-nominal-rigid-model`` (no friction columns) stays bounded but tracks to ~0.4 rad,
  while the same file without its ``<dynamics>`` tracks to < 1 mrad (tests/test_robots_arm_zoo.py).
  The friction of the light wrist is the cause (joint 7: M77 = 1.4e-4 kg m² at q = 0 against
  2 N m s/rad and 1 N m); how it defeats the compensation is not tested (suspected: MuJoCo's
  friction loss is a constraint force, not the F_c sign(q̇) the Coulomb column cancels).
  Reported as measured (README, "Beyond the sources: vendor arms"), not hidden by editing the
  file;
- **start pose**: q = 0 where the range allows it (both arms: every joint), velocity limits
  the files' ``<limit velocity>``; the exciting trajectory stays inside both.

Values chosen here (no vendor states them for a benchmark): the payload :data:`PAYLOAD` (UR5:
2.5 kg, half its rated 5 kg; xArm7: 1.75 kg, half its rated 3.5 kg), a point mass at the
end-effector body's origin (``payload_offset`` = 0); the gains, the PUMA's rule
(:data:`bench.robots.puma560.OMEGA`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from bench.robots.base import ScenarioDecl
from bench.robots.panda_files import available

#: the vendor arms: name -> (file relative to example-robot-data's robots/ folder, label)
ARMS = {"ur5": ("ur_description/urdf/ur5_robot.urdf", "UR5"),
        "xarm7": ("xarm_description/urdf/xarm7.urdf", "xArm7")}
#: the payload of ``<arm>-payload`` [kg]: half the vendor's rated payload (UR5 5 kg, xArm7 3.5 kg)
PAYLOAD = {"ur5": 2.5, "xarm7": 1.75}
#: the chapter section the scenarios name
SECTION = "beyond the sources: vendor arms (UR5, xArm7)"
#: the laws the vendor scenarios run (empty: every controller of the benchmark)
CONTROLLERS: tuple[str, ...] = ()


def robot_file(name: str) -> Path:
    """The installed file of vendor arm ``name`` (as shipped).

    Raises:
        FileNotFoundError: the package or the file is missing.
    """
    from bench.robots.panda_files import source_dir

    path = source_dir().parent / ARMS[name][0]
    if not path.is_file():
        raise FileNotFoundError(f"example-robot-data: no {ARMS[name][0]} in {path.parent}")
    return path


def vendor_scenarios(name: str) -> list[ScenarioDecl]:
    """``<name>-nominal`` and ``<name>-payload`` (and ``<name>-payload-fixed``, adaptation off,
    for the claims carried over from A3 and A4): 5 s of the excitation at 1 ms, RK4 at 1 ms,
    §5.3 gains for every controller at ω0 = 2π·2 rad/s, estimates from the file's arm."""
    from bench.robots.puma560 import OMEGA

    n = 7 if name == "xarm7" else 6
    w = OMEGA[0.001]
    label = ARMS[name][1]
    base = {"robot": name, "duration": 5.0, "physics_dt": 0.001, "integrator": "rk4",
            "control_period": 0.001, "omega0": [w] * n, "beta": 1.0, "theta0_fraction": 1.0}
    tail = (f"; T_s = 1 ms, ω0 = 2π·{w / (2 * math.pi):g} rad/s; the file as shipped (its "
            "torque limits on)")
    pay: dict[str, Any] = {**base, f"{name}.payload": PAYLOAD[name]}
    what = f"{PAYLOAD[name]} kg point mass on the end effector, unknown to the controller"
    out = [
        ScenarioDecl(f"{name}-nominal", SECTION, (), f"{label}: plant = controller model "
                     f"(reference){tail}", "arms", base, controllers=CONTROLLERS),
        ScenarioDecl(f"{name}-payload", SECTION, (), f"{label}: {what}{tail}", "arms", pay,
                     controllers=CONTROLLERS),
        ScenarioDecl(f"{name}-payload-fixed", SECTION, (), f"{label}: {what}{tail}; adaptation "
                     "off", "arms", {**pay, "adapt": False}, controllers=CONTROLLERS),
    ]
    if name == "xarm7":  # the diagnosis of xarm7-nominal (the module docstring)
        out.append(ScenarioDecl(
            "xarm7-nominal-rigid-model", SECTION, (), f"{label}: the file's joint friction in "
            f"the plant, the controller's model without friction columns{tail}", "arms",
            {**base, "xarm7.estimate_friction": False}, controllers=CONTROLLERS))
    return out


__all__ = ["ARMS", "PAYLOAD", "SECTION", "robot_file", "vendor_scenarios"]

if not available():
    from bench.robots.base import NEEDS_EXTRA

    for _name in ARMS:
        NEEDS_EXTRA[_name] = "arms"  # `ur5-*` asked for: the extra to install, not "unknown"
else:
    from bench.robots.arm.from_file import arm_robot
    from bench.robots.arm.robot import ArmRobot
    from bench.robots.base import Declaration
    from bench.robots.puma560 import OMEGA as _OMEGA

    def _register(name: str, rank: int) -> type[ArmRobot]:
        label = ARMS[name][1]

        @classmethod  # type: ignore[misc]
        def declarations(cls: type[ArmRobot]) -> tuple[Declaration, ...]:
            return tuple(vendor_scenarios(name))

        return arm_robot(name, robot_file(name), doc=f"The {label} of example-robot-data, as "
                         "shipped (bench/robots/vendor_arms.py).",
                         omega_design=_OMEGA[0.001], listing_rank=rank,
                         declarations=declarations)

    #: the registered classes (after the PUMA 560 and the Panda in the listings)
    VENDOR_ROBOTS = {"ur5": _register("ur5", 3), "xarm7": _register("xarm7", 3)}
    __all__ += ["VENDOR_ROBOTS"]
