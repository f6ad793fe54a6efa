"""The configuration keys of an arm (``<arm>.payload``, ``<arm>.viscous`` ...).

A robot declared by subclassing :class:`~bench.robots.arm.robot.ArmRobot` has an
:class:`ArmParams` subclass whose ``owner`` is its registered name (see
:mod:`bench.robots.puma560`); :func:`~bench.robots.arm.from_file.arm_robot` makes one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from bench.robots.arm.limits import torque_limit_param
from benchcore.params import Params, param


@dataclass(frozen=True)
class ArmParams(Params):
    """The configuration keys of an arm (subclass it with ``owner`` = the robot's name).

    Every effect acts on the plant only; the controller's model starts from the nominal file.
    ``joints`` and ``q0`` choose the arm itself (which joints, where it starts): both the
    plant's and the controller's (:meth:`bench.robots.arm.robot.ArmRobot.configured`).
    """

    owner: ClassVar[str] = ""
    payload: float = param(0.0, unit="kg", lo=0.0, hi=1e4,
                           doc="point mass on the end-effector body, plant only (unknown to "
                               "the controller)")
    payload_offset: float = param(0.0, unit="m", lo=-10.0, hi=10.0,
                                  doc="payload position from the end-effector site along the "
                                      "robot's payload axis (z of the end-effector body)")
    viscous: Any = param(0.0, unit="N m s/rad | N s/m", lo=0.0, hi=1e6, shape="axis",
                         doc="viscous friction added per joint (MuJoCo damping)")
    coulomb: Any = param(0.0, unit="N m | N", lo=0.0, hi=1e6, shape="axis",
                         doc="Coulomb friction added per joint (MuJoCo frictionloss, engine "
                             "notes M3)")
    estimate_friction: Any = param(None, kind="bool",
                                   doc="controller model has viscous + Coulomb columns (None: "
                                       "when the plant has friction)")
    motor_lag: float = param(0.0, unit="s", lo=0.0, hi=1.0,
                             doc="first-order actuator lag (filterexact), unmodelled; 0: none")
    model_armature: bool = param(True, doc="controller model has the rotor-inertia (armature) "
                                           "columns; false: rotor inertia left out")
    torque_limits: Any = torque_limit_param()
    joints: Any = param(None, kind="str", shape="list",
                        doc="the controlled joints by name (a URDF's others locked at their q0; "
                            "None: the robot's, else the chain to its end effector)")
    q0: Any = param(None, unit="rad | m", lo=-1e3, hi=1e3, shape="named",
                    doc="start pose: one value per joint, or by joint name (the others: 0 "
                        "inside the limits, else mid-range); None: the robot's")
