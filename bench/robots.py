"""The robot registry: each robot pairs a plant (MuJoCo) with a controller model (Pinocchio).

A :class:`Robot` is the glue a scenario needs and the only place where both sides meet: the
plant factory, the controller-side regressor model with its declared θ map, the true θ, the
nominal inertia :math:`H(q_0)` of §3.3, the desired trajectory in controller coordinates, and
robot-specific defaults (Γ⁻¹, divergence bound).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from bench.errors import UnknownNameError
from bench.plants.base import MJCF_DIR, Array, Plant
from bench.plants.rt_robot import SCENES as RT_SCENES
from bench.plants.rt_robot import THETA_TRUE as RT_THETA
from bench.plants.rt_robot import RTRobotPlant
from bench.trajectories import get_trajectory
from controllers.model import FrictionColumn, PinocchioModel, RegressorModel, ThetaDef

ROBOTS: dict[str, Robot] = {}


def register_robot(name: str) -> Callable[[type[Robot]], type[Robot]]:
    """Class decorator: instantiate the robot and add it to :data:`ROBOTS`."""

    def deco(cls: type[Robot]) -> type[Robot]:
        cls.name = name
        ROBOTS[name] = cls()
        return cls

    return deco


def get_robot(name: str) -> Robot:
    """Return the registered robot ``name``."""
    if name not in ROBOTS:
        raise UnknownNameError("robot", name, ROBOTS)
    return ROBOTS[name]


class Robot:
    """Interface of a robot entry (see :class:`RTRobot` for a complete example)."""

    name: ClassVar[str] = ""
    variants: ClassVar[tuple[str, ...]] = ()
    trajectories: ClassVar[tuple[str, ...]] = ()

    def check(self, cfg: dict[str, Any]) -> None:
        """Raise if the variant or trajectory is not one of this robot's."""
        if cfg["variant"] not in self.variants:
            raise UnknownNameError(f"variant of {self.name}", cfg["variant"], self.variants)
        if cfg["trajectory"] not in self.trajectories:
            raise UnknownNameError(
                f"trajectory of {self.name}", cfg["trajectory"], self.trajectories
            )

    def plant(self, cfg: dict[str, Any]) -> Plant:
        """A fresh plant for the configuration."""
        raise NotImplementedError

    def model(self, cfg: dict[str, Any]) -> RegressorModel:
        """The controller-side model (with friction columns if estimated)."""
        raise NotImplementedError

    def estimate_friction(self, cfg: dict[str, Any]) -> bool:
        """Whether friction is estimated (default: when the plant has friction)."""
        return bool(cfg["estimate_friction"])

    def theta_true(self, cfg: dict[str, Any]) -> Array:
        """The plant's true θ in the model's order (for initial estimates and reports)."""
        raise NotImplementedError

    def theta_nominal(self, cfg: dict[str, Any]) -> Array:
        """The θ the design uses (true θ unless the report prescribes model values)."""
        return self.theta_true(cfg)

    def H0(self, cfg: dict[str, Any]) -> Array:
        """Model inertia at the design working point (§3.3) [controller units]."""
        raise NotImplementedError

    def gamma_inv(self, cfg: dict[str, Any], p: int) -> Array:
        """Default adaptation gain Γ⁻¹ (diagonal)."""
        raise NotImplementedError

    def divergence_bound(self, cfg: dict[str, Any]) -> float:
        """Default |q_d − q| that ends a run as diverged [controller units]."""
        return 10.0

    def reference(self, cfg: dict[str, Any], t: Array) -> tuple[Array, Array, Array]:
        """Desired ``(q, q̇, q̈)`` in controller coordinates on the times ``t``."""
        return get_trajectory(cfg["trajectory"])(t)

    def reference_report(self, cfg: dict[str, Any], t: Array, ref_q: Array) -> Array:
        """Desired report coordinates (default: the controller coordinates)."""
        return ref_q


def rt_model(friction: bool) -> PinocchioModel:
    """The RT robot's controller model from ``mjcf/rt_robot/rt_robot.xml``.

    The declared map :math:`\\theta = T\\pi` (Pinocchio's parameters about body frames; the
    bar frame sits at the load, NOTES 10):

    .. math::

        \\theta_1 = m_{bar}, \\quad \\theta_2 = -(m c_x)_{bar}, \\quad
        \\theta_3 = I_{zz,disk} + I_{zz,bar}

    Friction (§3.4.3, NOTES 12): :math:`\\theta_4` Coulomb column :math:`+\\mathrm{sign}(\\dot r)`,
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


@register_robot("rt_robot")
class RTRobot(Robot):
    """RT robot of report chapter 3 (variants equivalent / motor / motor_friction)."""

    variants = tuple(RT_SCENES)
    trajectories = ("rt_pick_place",)
    #: working point of the §3.3 design: r0 = 1/3 m (the smallest I1)
    r0 = 1.0 / 3.0

    def plant(self, cfg: dict[str, Any]) -> Plant:
        return RTRobotPlant(cfg["variant"], cfg["physics_dt"])

    def estimate_friction(self, cfg: dict[str, Any]) -> bool:
        ef = cfg["estimate_friction"]
        return cfg["variant"] == "motor_friction" if ef is None else bool(ef)

    def model(self, cfg: dict[str, Any]) -> RegressorModel:
        return rt_model(self.estimate_friction(cfg))

    def theta_true(self, cfg: dict[str, Any]) -> Array:
        return RT_THETA[: 5 if self.estimate_friction(cfg) else 3].copy()

    def H0(self, cfg: dict[str, Any]) -> Array:
        th = RT_THETA
        i1 = th[2] - 2.0 * th[1] * self.r0 + th[0] * self.r0**2  # I1 below eq. 3.7
        return np.diag([th[0], i1])

    def gamma_inv(self, cfg: dict[str, Any], p: int) -> Array:
        # §3.3: Γ⁻¹ = 100 I; App. B.3: friction entries 50 (as in van Gerwen).
        return np.array([100.0, 100.0, 100.0, 50.0, 50.0][:p])
