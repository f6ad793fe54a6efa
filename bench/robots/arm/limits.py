"""An arm's torque limits: what its file states, and the key that chooses them (``<arm>.torque_limits``).

A real arm's drives have a peak torque, and a model file states it in one of two places, both
read from **MuJoCo's compiled model** (the plant's reading of the file):

- the joint's actuator force range (``actuatorfrcrange``): MuJoCo turns a URDF's
  ``<limit effort>`` into it, and an MJCF may set it on the ``<joint>``;
- the force range of the file's own actuators on the joint (``forcerange``, times the
  transmission's gear), and for an ideal motor (fixed gain, no bias) its control range
  (``ctrlrange`` × gain × gear).

Where both state one, the tighter applies. The plant replaces the file's actuators by ideal
motors (:mod:`bench.robots.arm.plant`) and applies the chosen limits as the joints' actuator
force range, so that the torque the engine applies is

.. math::

    \\tau_{applied,j} = \\min(\\max(u_j, \\tau_{lo,j}), \\tau_{hi,j})

for a motor without lag (with ``motor_lag`` the clamp acts on the lagged torque). The key
``<arm>.torque_limits`` is ``"file"`` (default: the limits the file states, none where it
states none), ``"none"`` (unlimited drives, as in the sources) or a positive number or one per
joint, ±value [N m for a hinge, N for a slide].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from benchcore.errors import ParameterError
from benchcore.params import Spec

#: the words of ``<arm>.torque_limits``
WORDS = ("file", "none")
#: the largest limit a list may give [N m, N]
LIMIT_MAX = 1e9


@dataclass(frozen=True)
class TorqueLimitSpec(Spec):
    """The spec of ``<arm>.torque_limits``: ``"file"``, ``"none"``, a positive number or a
    list of positive numbers (one per joint); lists become tuples."""

    def expected(self) -> str:
        return ('"file", "none", a positive number or a list of positive numbers (one per '
                "joint)")

    def check(self, name: str, value: Any) -> Any:
        if isinstance(value, str):
            if value in WORDS:
                return value
            raise ParameterError(f"{name}={value!r}: expected {self.expected()} [{self.unit}]")
        items = list(value) if isinstance(value, list | tuple | np.ndarray) else [value]
        if not items:
            raise ParameterError(f"{name}=[]: expected {self.expected()} [{self.unit}]")
        out = []
        for x in items:
            ok = not isinstance(x, bool) and isinstance(x, int | float | np.integer | np.floating)
            if not ok or not (0.0 < float(x) <= LIMIT_MAX):
                raise ParameterError(f"{name}={value!r}: expected {self.expected()}, each in "
                                     f"(0, {LIMIT_MAX:g}] [{self.unit}]")
            out.append(float(x))
        return out[0] if not isinstance(value, list | tuple | np.ndarray) else tuple(out)


def torque_limit_param(default: str = "file") -> Any:
    """The ``torque_limits`` field of :class:`~bench.robots.arm.params.ArmParams` (``default``
    ``"none"``: a robot made without limits, :func:`~bench.robots.arm.from_file.arm_robot`)."""
    spec = TorqueLimitSpec("str", default, unit="N m | N",
                           doc='drive torque limits: "file" (what the model file states), '
                               '"none", or ± a value per joint; applied by the plant and '
                               "reported")
    return field(default=default, metadata={"spec": spec})


@lru_cache(maxsize=16)
def file_limits(scene_file: Path, joints: tuple[str, ...]) -> tuple[tuple[float, float], ...]:
    """The torque range ``(lo, hi)`` per joint that the file states (``(-inf, inf)`` where it
    states none), from MuJoCo's compiled model (see the module docstring)."""
    m = mujoco.MjModel.from_xml_path(str(scene_file))
    out = []
    for name in joints:
        j = m.joint(name).id
        lo, hi = -math.inf, math.inf
        if m.jnt_actfrclimited[j]:
            lo, hi = float(m.jnt_actfrcrange[j, 0]), float(m.jnt_actfrcrange[j, 1])
        a_lo, a_hi, found = 0.0, 0.0, False
        for a in range(m.nu):
            if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or m.actuator_trnid[a, 0] != j:
                continue
            r = _actuator_range(m, a)
            if r is None:  # one unlimited actuator: the joint's actuators are unlimited
                found, a_lo, a_hi = False, -math.inf, math.inf
                break
            found, a_lo, a_hi = True, a_lo + r[0], a_hi + r[1]
        if found:
            lo, hi = max(lo, a_lo), min(hi, a_hi)
        out.append((lo, hi))
    return tuple(out)


def _actuator_range(m: mujoco.MjModel, a: int) -> tuple[float, float] | None:
    """The joint torque range of the file's actuator ``a`` (None: unlimited)."""
    g = float(m.actuator_gear[a, 0])
    lo, hi = -math.inf, math.inf
    if m.actuator_forcelimited[a]:
        lo, hi = float(m.actuator_forcerange[a, 0]), float(m.actuator_forcerange[a, 1])
    motor = (m.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED and
             m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE)
    if motor and m.actuator_ctrllimited[a]:
        k = float(m.actuator_gainprm[a, 0])
        c = sorted((k * float(m.actuator_ctrlrange[a, 0]), k * float(m.actuator_ctrlrange[a, 1])))
        lo, hi = max(lo, c[0]), min(hi, c[1])
    if not (math.isfinite(lo) or math.isfinite(hi)):
        return None
    r = sorted((g * lo, g * hi))
    return r[0], r[1]


def resolve(value: Any, stated: Sequence[tuple[float, float]], joints: Sequence[str],
            owner: str) -> tuple[tuple[float, float], ...]:
    """The torque range per joint of ``<owner>.torque_limits = value`` (``stated``: the file's
    ranges of ``joints``, :func:`file_limits`); ``(-inf, inf)``: no limit.

    Raises:
        ParameterError: a list of another length than the joints, or a file range that does
            not contain 0 (a drive that cannot hold zero torque).
    """
    n = len(stated)
    if value == "none":
        return ((-math.inf, math.inf),) * n
    if value == "file":
        for name, (lo, hi) in zip(joints, stated, strict=True):
            if not lo < 0.0 < hi:
                raise ParameterError(f"{owner}.torque_limits='file': the file's torque range of "
                                     f"joint '{name}' is [{lo:g}, {hi:g}], which excludes 0; set "
                                     f"{owner}.torque_limits to a value per joint or 'none'")
        return tuple(stated)
    v = np.atleast_1d(np.asarray(value, dtype=float))
    if v.size == 1:
        v = np.full(n, float(v[0]))
    if v.shape != (n,):
        raise ParameterError(f"{owner}.torque_limits: expected a number or {n} values (one per "
                             f"joint), got {v.size}")
    return tuple((-float(x), float(x)) for x in v)


def limited(ranges: Sequence[tuple[float, float]]) -> bool:
    """Whether any joint has a finite limit."""
    return any(math.isfinite(lo) or math.isfinite(hi) for lo, hi in ranges)
