"""An arm with its joints or start pose chosen by keys (``<arm>.joints``, ``<arm>.q0``).

An :class:`~bench.robots.arm.robot.ArmRobot` caches per class what it reads from its file:
the prepared URDF (which joints are controlled, where the others are locked), the checked
reading of the file, the exciting trajectory centred on the start pose, Γ⁻¹ along it. The keys
``joints`` and ``q0`` change all of these, so a robot with them given is a subclass with those
as its class attributes ``joints`` and ``q_start`` (one per robot and pair of values, kept for
the process): every cache is then that arm's, and the registered robot is untouched.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: the configured subclasses, by (robot class, joints, q0)
_CONFIGURED: dict[tuple[Any, Any], Any] = {}


def configured(cls: Any, joints: tuple[str, ...] | None,
               q0: Mapping[str, float] | tuple[float, ...] | None) -> Any:
    """``cls`` (an ``ArmRobot`` subclass) with ``joints`` and ``q_start`` set from the keys
    (each None: the robot's own); ``cls`` itself when neither is given.

    Raises:
        ArmModelError: the joints do not fit the file (one line naming them).
        ConfigError: the start pose names a joint the arm does not have, has the wrong
            length or lies outside a joint's limits (naming the joint).
    """
    if joints is None and q0 is None:
        return cls
    key = (tuple(joints) if joints is not None else None,
           tuple(sorted(q0.items())) if isinstance(q0, Mapping) else
           tuple(q0) if q0 is not None else None)
    found: Any = _CONFIGURED.get((cls, key))
    if found is None:
        attrs: dict[str, Any] = {"__module__": cls.__module__, "__doc__": cls.__doc__,
                                 "name": cls.name}
        if joints is not None:
            attrs["joints"] = tuple(joints)
        if q0 is not None:
            attrs["q_start"] = dict(q0) if isinstance(q0, Mapping) else tuple(q0)
        found = type(cls.__name__, (cls,), attrs)
        found.inspect()  # refuse a bad choice of joints here
        found.start_pose()  # and a bad start pose
        _CONFIGURED[(cls, key)] = found
    return found
