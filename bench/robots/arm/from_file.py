"""A robot from a model file alone: :func:`arm_robot` builds, checks and registers an
:class:`~bench.robots.arm.robot.ArmRobot` subclass at run time.

What ``run --robot-file`` (:mod:`bench.cli.robot_file`), the vendor arms
(:mod:`bench.robots.vendor_arms`) and the tests use when a file needs no module of its own: the
class gets ``model_file`` (and ``scene_file``), a :class:`~bench.robots.arm.params.ArmParams`
subclass owned by the registered name, and any other class attribute of
:class:`~bench.robots.arm.robot.ArmRobot`. The file is checked
(:meth:`~bench.robots.arm.robot.ArmRobot.inspect`) before the name is registered, so a bad file
leaves no robot behind.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

from bench.robots.arm.limits import torque_limit_param
from bench.robots.arm.params import ArmParams
from bench.robots.arm.robot import ArmRobot
from bench.robots.base import register_robot


def arm_robot(name: str, model_file: str | Path, *, scene_file: str | Path | None = None,
              params: type[ArmParams] | None = None, doc: str = "",
              **attrs: Any) -> type[ArmRobot]:
    """Register a robot made from a model file alone and return its class.

    Args:
        name: registry name (also the owner of its keys, ``<name>.payload`` ...).
        model_file, scene_file: see :class:`ArmRobot`.
        params: its :class:`~bench.robots.arm.params.ArmParams` subclass (default: one with
            ``owner = name``).
        doc: the class docstring.
        attrs: other class attributes of :class:`ArmRobot` (``q_start``, ``qd_limit``, ...);
            ``torque_limits=False`` makes ``"none"`` the default of ``<name>.torque_limits``
            (the file's limits are not honoured unless the key asks for them).

    Raises:
        ArmModelError: the file fails the consistency check.
    """
    # torque_limits=False: the robot's default is "none" (its key can still set "file")
    no_limits = attrs.pop("torque_limits", True) is False
    if params is None:
        pns: dict[str, Any] = {"owner": name, "__module__": __name__}
        if no_limits:
            pns["__annotations__"] = {"torque_limits": Any}
            pns["torque_limits"] = torque_limit_param("none")
        params = dataclass(frozen=True)(type(f"{name}_params", (ArmParams,), pns))
    ns: dict[str, Any] = {"model_file": Path(model_file), "Params": params,
                          "__doc__": doc or f"The arm of {Path(model_file).name}.",
                          "__module__": __name__, **attrs}
    if scene_file is not None:
        ns["scene_file"] = Path(scene_file)
    cls = cast(type[ArmRobot], type(f"Arm_{name}", (ArmRobot,), ns))
    cls.inspect()  # refuse a bad file before it is registered
    register_robot(name)(cls)
    return cls
