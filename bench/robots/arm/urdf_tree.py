r"""Edits of a URDF's kinematic tree that keep its dynamics (:mod:`bench.robots.arm.urdf`'s
preparation of a vendor's file):

- :func:`lock_joint`: a movable joint made ``fixed`` at a value, its ``<origin>`` composed with
  the joint's motion at that value (a hinge: Rodrigues' rotation about its axis; a slide: a
  translation along it), written at full precision (``repr`` floats);
- :func:`merge_singular`: the inertials of fixed child links merged into a link whose inertia
  MuJoCo refuses (not zero, an eigenvalue ≤ 0, e.g. a thin rod's): mass, centre of mass and
  the inertia about it of the welded bodies (the parallel-axis theorem), the same dynamics;
- :func:`link_of`: the ``link`` a joint's ``<parent>`` or ``<child>`` names.

Rotations are URDF's ``rpy``: :math:`R = R_z(y)\,R_y(p)\,R_x(r)`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any

import numpy as np


def link_of(j: ET.Element, tag: str) -> str:
    """The ``link`` of a joint's ``<parent>`` or ``<child>``."""
    el = j.find(tag)
    return "" if el is None else el.get("link", "")


def _rpy_matrix(rpy: Sequence[float]) -> Any:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y),
                              math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _matrix_rpy(R: Any) -> tuple[float, float, float]:
    p = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    return math.atan2(R[2, 1], R[2, 2]), p, math.atan2(R[1, 0], R[0, 0])


def lock_joint(j: ET.Element, value: float) -> None:
    """Make a movable joint ``fixed`` at ``value`` (its origin composed with the motion)."""
    o = j.find("origin")
    if o is None:
        o = ET.SubElement(j, "origin")
    xyz = np.array([float(x) for x in o.get("xyz", "0 0 0").split()])
    R = _rpy_matrix([float(x) for x in o.get("rpy", "0 0 0").split()])
    ax = j.find("axis")
    u = np.array([float(x) for x in (ax.get("xyz", "1 0 0") if ax is not None else "1 0 0")
                  .split()])
    u = u / np.linalg.norm(u)
    if value != 0.0:
        if j.get("type") == "prismatic":
            xyz = xyz + R @ (value * u)
        else:
            K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
            R = R @ (np.eye(3) + math.sin(value) * K + (1 - math.cos(value)) * K @ K)
        o.set("xyz", " ".join(repr(float(x)) for x in xyz))
        o.set("rpy", " ".join(repr(x) for x in _matrix_rpy(R)))
    j.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration"):
        for el in j.findall(tag):
            j.remove(el)


def _inertial(link: ET.Element) -> tuple[float, Any, Any] | None:
    """``(mass, com, inertia about the com)`` of a link in its frame (None: no inertial)."""
    el = link.find("inertial")
    if el is None or el.find("mass") is None:
        return None
    o = el.find("origin")
    R = _rpy_matrix([float(x) for x in (o.get("rpy", "0 0 0") if o is not None
                                        else "0 0 0").split()])
    c = np.array([float(x) for x in (o.get("xyz", "0 0 0") if o is not None
                                     else "0 0 0").split()])
    i = el.find("inertia")
    v = {k: float(i.get(k, "0")) if i is not None else 0.0
         for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    Ic = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                   [v["ixz"], v["iyz"], v["izz"]]])
    return float(el.find("mass").get("value", "0")), c, R @ Ic @ R.T  # type: ignore[union-attr]


def merge_singular(robot: ET.Element, joints: Sequence[ET.Element]) -> list[str]:
    """Merge the inertials of fixed child links into a link whose inertia MuJoCo refuses (not
    zero, an eigenvalue ≤ 0, e.g. a thin rod's): the welded bodies' sum is the same dynamics.
    The notes."""
    links = {lk.get("name", ""): lk for lk in robot.findall("link")}
    notes = []
    for name, link in links.items():
        own = _inertial(link)
        if own is None or own[0] <= 0.0 or not np.any(own[2]):  # MuJoCo takes a point mass
            continue
        if np.linalg.eigvalsh(own[2]).min() > 0.0:
            continue
        parts, merged = [own], []
        for j in joints:
            child = links.get(link_of(j, "child"))
            if j.get("type") != "fixed" or link_of(j, "parent") != name or child is None:
                continue
            ci = _inertial(child)
            if ci is None or ci[0] <= 0.0:
                continue
            o = j.find("origin")
            R = _rpy_matrix([float(x) for x in (o.get("rpy", "0 0 0") if o is not None
                                                else "0 0 0").split()])
            t = np.array([float(x) for x in (o.get("xyz", "0 0 0") if o is not None
                                             else "0 0 0").split()])
            parts.append((ci[0], t + R @ ci[1], R @ ci[2] @ R.T))
            child.remove(child.find("inertial"))  # type: ignore[arg-type]
            merged.append(child.get("name", ""))
        if not merged:
            continue
        m = sum(p[0] for p in parts)
        c = sum(p[0] * p[1] for p in parts) / m
        Ic = sum(p[2] + p[0] * (np.dot(p[1] - c, p[1] - c) * np.eye(3)
                                - np.outer(p[1] - c, p[1] - c)) for p in parts)
        el = link.find("inertial")
        for sub in list(el):  # type: ignore[arg-type]
            el.remove(sub)  # type: ignore[union-attr]
        ET.SubElement(el, "origin", xyz=" ".join(repr(float(x)) for x in c),  # type: ignore[arg-type]
                      rpy="0 0 0")
        ET.SubElement(el, "mass", value=repr(float(m)))  # type: ignore[arg-type]
        ET.SubElement(el, "inertia", **{k: repr(float(Ic[a, b])) for k, (a, b) in (  # type: ignore[arg-type]
            ("ixx", (0, 0)), ("iyy", (1, 1)), ("izz", (2, 2)), ("ixy", (0, 1)), ("ixz", (0, 2)),
            ("iyz", (1, 2)))})
        notes.append(f"link '{name}' has a singular inertia: the fixed link(s) "
                     f"{', '.join(merged)} merged into it (the same welded dynamics)")
    return notes
