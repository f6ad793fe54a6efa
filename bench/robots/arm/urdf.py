"""A URDF as its makers ship it, made into the file MuJoCo compiles (:func:`prepare_urdf`).

A vendor's URDF is written for ROS: meshes as ``package://`` URIs, ``<transmission>``,
``<gazebo>`` and ``ros2_control`` blocks, grippers with ``<mimic>`` joints. The benchmark
writes a prepared copy into its cache folder (:func:`cache_root`), which both the plant and the
controller model read (MuJoCo compiles it; :mod:`bench.robots.arm.pinocchio_model`):

- ``<transmission>``, ``<gazebo>``, ``<ros2_control>`` elements are removed (they are not
  joints; their ``<joint>`` references must not count as joints);
- mesh URIs are resolved (:mod:`bench.robots.arm.packages`) to absolute paths; a collision
  mesh that is not found, or in a format MuJoCo cannot read (``.dae``), is dropped with its
  ``<collision>`` (dynamics need no geometry; videos then show simple shapes), said in one
  line (:attr:`PreparedURDF.notes`); ``<visual>`` elements are dropped (MuJoCo discards them);
- **the controlled joints** (:func:`choose_joints`): the ones named, else the serial chain from
  the base to the named end-effector link, else the chain from the base while it does not
  branch (a hand's fingers end it; a mimic joint and the joint it follows are never chosen);
  every other movable joint becomes ``fixed`` at its lock value (``q0`` by name, else the
  default start value, :func:`default_position`; :func:`~bench.robots.arm.urdf_tree.lock_joint`);
- a link whose inertia MuJoCo refuses (singular) gets its fixed children's inertials merged in
  (:func:`~bench.robots.arm.urdf_tree.merge_singular`, said in one line);
- mimic joints and closed chains (a link that is the child of two joints) that would be
  controlled are refused with one :class:`~bench.robots.arm.check.ArmModelError` naming them;
- MuJoCo's compiler settings: paths kept (``strippath="false"``), fixed links kept as bodies of
  their own (``fusestatic="false"``: their names stay, e.g. an end-effector link), no inertia
  balancing.

The file's ``<limit velocity>`` and ``effort`` are kept in :class:`PreparedURDF` (the
trajectory respects the first).
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from bench.robots.arm.check import ArmModelError
from bench.robots.arm.packages import resolve_uri
from bench.robots.arm.pose import default_position
from bench.robots.arm.urdf_tree import link_of, lock_joint, merge_singular

#: revision of the preparation rule (part of the cache key)
BUILD_REV = "1"
#: environment variable overriding the cache root (default: the system temp folder)
CACHE_ENV = "ADAPTIVE_BENCH_CACHE"
#: blocks of a URDF that are not the robot's kinematics or dynamics
IGNORED = ("transmission", "gazebo", "ros2_control")
MOVABLE = ("revolute", "continuous", "prismatic")
#: mesh formats MuJoCo reads
MESH_FORMATS = (".stl", ".obj", ".msh")


@dataclass(frozen=True)
class PreparedURDF:
    """The prepared copy of a URDF and what the preparation read.

    Attributes:
        path: the prepared file (in the cache folder).
        joints: the controlled joints (file order).
        locked: the other movable joints and the value each is fixed at [rad, m].
        velocity, effort: the file's ``<limit velocity>`` [rad/s, m/s] and ``effort``
            [N m, N] of the controlled joints that state one (> 0).
        notes: one line per thing the preparation changed that a user should know.
    """

    path: Path
    joints: tuple[str, ...]
    locked: tuple[tuple[str, float], ...]
    velocity: tuple[tuple[str, float], ...]
    effort: tuple[tuple[str, float], ...]
    notes: tuple[str, ...]


def cache_root() -> Path:
    """``$ADAPTIVE_BENCH_CACHE`` or the system temp folder, ``/adaptive-bench-models``."""
    return Path(os.environ.get(CACHE_ENV) or tempfile.gettempdir()) / "adaptive-bench-models"


def _fail(fname: str, message: str, joint: str = "", body: str = "") -> ArmModelError:
    return ArmModelError(f"{fname}: {message}", joint=joint, body=body)


def _limits(j: ET.Element) -> tuple[float, float]:
    lim = j.find("limit")
    if j.get("type") == "continuous" or lim is None:
        return -math.inf, math.inf
    lo, hi = float(lim.get("lower", "0")), float(lim.get("upper", "0"))
    return (lo, hi) if lo < hi else (-math.inf, math.inf)  # MuJoCo ignores lower = upper


def _check_limit(fname: str, j: ET.Element, chosen: bool) -> bool:
    """Refuse a ``<limit>`` that cannot be what its makers meant: a number that is not one,
    ``lower > upper`` (MuJoCo would drop the range: the joint would turn freely), or, on a
    controlled joint, a negative velocity limit. Returns whether a controlled joint states
    velocity 0, which shipped files use for "not given" (example-robot-data's double
    pendulum): read as no limit, and said in one line."""
    lim, name = j.find("limit"), j.get("name", "")
    if lim is None:
        return False
    vals = {}
    for attr in ("lower", "upper", "velocity", "effort"):
        text = lim.get(attr)
        if text is None:
            continue
        try:
            vals[attr] = float(text)
        except ValueError:
            raise _fail(fname, f"joint '{name}': <limit {attr}={text!r}> is not a number",
                        joint=name) from None
        if not math.isfinite(vals[attr]):
            raise _fail(fname, f"joint '{name}': <limit {attr}={text!r}> is not finite",
                        joint=name)
    lo, hi = vals.get("lower", 0.0), vals.get("upper", 0.0)
    if j.get("type") != "continuous" and lo > hi:
        raise _fail(fname, f"joint '{name}': <limit lower={lo:g} upper={hi:g}> has lower > "
                           "upper (swap them)", joint=name)
    if chosen and vals.get("velocity", 1.0) < 0.0:
        raise _fail(fname, f"joint '{name}': <limit velocity={vals['velocity']:g}> is "
                           "negative (a velocity limit is a magnitude > 0)", joint=name)
    return chosen and vals.get("velocity") == 0.0


def choose_joints(joints: Sequence[ET.Element], fname: str, named: Sequence[str] | None,
                  ee_link: str | None) -> list[str]:
    """The controlled joints (see the module docstring), file order.

    Raises:
        ArmModelError: a named joint that is not a movable joint of the file, a mimic joint
            (or one that others follow), a closed chain or an unknown end-effector link.
    """
    movable = {j.get("name", ""): j for j in joints if j.get("type") in MOVABLE}
    parent_of: dict[str, ET.Element] = {}
    for j in joints:
        child = link_of(j, "child")
        if child in parent_of:
            raise _fail(fname, f"link '{child}' is the child of joints "
                        f"'{parent_of[child].get('name')}' and '{j.get('name')}': a closed chain "
                        "(the benchmark's arms are trees of 1-DOF joints)", j.get("name", ""),
                        child)
        parent_of[child] = j
    follows = {n: m.get("joint", "") for n, j in movable.items()
               if (m := j.find("mimic")) is not None}
    led = {lead: n for n, lead in follows.items()}
    if named is not None:
        for n in named:
            if n not in movable:
                raise _fail(fname, f"joint '{n}' is not a movable joint of the file (it has "
                            f"{', '.join(movable) or 'none'})", n)
            if n in follows:
                raise _fail(fname, f"joint '{n}' is a mimic joint (it follows "
                            f"'{follows[n]}'): leave it out of the controlled joints (it is "
                            "locked)", n)
            if n in led:
                raise _fail(fname, f"joint '{n}' is followed by the mimic joint '{led[n]}': "
                            "leave both out of the controlled joints (they are locked)", n)
        return [n for n in movable if n in set(named)]
    free = {n for n in movable if n not in follows and n not in led}
    children: dict[str, list[ET.Element]] = {}
    for j in joints:
        children.setdefault(link_of(j, "parent"), []).append(j)
    links = set(children) | set(parent_of)
    roots = sorted(lk for lk in links if lk not in parent_of)
    if ee_link is not None:
        if ee_link not in links:
            raise _fail(fname, f"end-effector link '{ee_link}' is not in the file", body=ee_link)
        path, link = [], ee_link
        while link in parent_of:
            j = parent_of[link]
            path.append(j.get("name", ""))
            link = link_of(j, "parent")
        return [n for n in movable if n in set(path) & free]

    def depth(link: str) -> int:
        return max((depth(link_of(j, "child"))
                    + (j.get("name") in free) for j in children.get(link, [])), default=0)

    chosen: list[str] = []
    link = max(roots, key=depth) if roots else ""
    while True:
        subs = [(depth(link_of(j, "child"))
                 + (j.get("name") in free), j) for j in children.get(link, [])]
        subs = [s for s in subs if s[0] > 0]
        if not subs or (len(subs) > 1 and sorted(s[0] for s in subs)[-2] == max(subs)[0]):
            return [n for n in movable if n in set(chosen)]
        _, j = max(subs, key=lambda s: s[0])
        if j.get("name") in free:
            chosen.append(j.get("name", ""))
        link = link_of(j, "child")


def _meshes(robot: ET.Element, src: Path) -> list[str]:
    """Resolve the collision meshes, drop the rest (see the module docstring); the notes."""
    missing: list[str] = []
    for link in robot.findall("link"):
        for vis in link.findall("visual"):
            link.remove(vis)
        for col in link.findall("collision"):
            for mesh in col.iter("mesh"):
                uri = mesh.get("filename", "")
                path = resolve_uri(uri, src)
                if path is None or not path.is_file() or path.suffix.lower() not in MESH_FORMATS:
                    missing.append(uri)
                    link.remove(col)
                    break
                mesh.set("filename", str(path.resolve()))
    if not missing:
        return []
    return [f"{src.name}: {len(missing)} collision mesh(es) not found or not readable by MuJoCo "
            f"(first: {missing[0]}): their geometry is dropped (the dynamics need none; videos "
            "show simple shapes); --package-path or ROS_PACKAGE_PATH names package folders"]


def prepare_urdf(src: Path, joints: Sequence[str] | None = None,
                 q0: Mapping[str, float] | None = None,
                 ee_link: str | None = None) -> PreparedURDF:
    """Write (once; atomically) and return the prepared copy of ``src`` (the module docstring).

    Args:
        src: the URDF as shipped.
        joints: the controlled joints (None: :func:`choose_joints`'s default).
        q0: values by joint name; those of locked joints are their lock values.
        ee_link: the end-effector link of the default chain.

    Raises:
        ArmModelError: an unreadable file, a refused joint or chain (naming it).
    """
    fname = src.name
    try:
        tree = ET.parse(src)
    except (OSError, ET.ParseError) as exc:
        raise _fail(fname, f"not a readable URDF ({exc})") from None
    robot = tree.getroot()
    if robot.tag != "robot":
        raise _fail(fname, f"root element <{robot.tag}> is not <robot> (URDF)")
    for tag in IGNORED:
        for el in robot.findall(tag):
            robot.remove(el)
    for el in robot.findall("mujoco"):
        robot.remove(el)
    js = robot.findall("joint")
    chosen = choose_joints(js, fname, joints, ee_link)
    if not chosen:
        raise _fail(fname, "the file has no movable joint to control")
    values = dict(q0 or {})
    locked: list[tuple[str, float]] = []
    velocity: list[tuple[str, float]] = []
    effort: list[tuple[str, float]] = []
    unbounded: list[str] = []  # controlled joints stating velocity 0 (ROS: "not given")
    for j in js:
        name = j.get("name", "")
        if j.get("type") not in MOVABLE:
            continue
        lim = j.find("limit")
        zero = _check_limit(fname, j, chosen=name in chosen)
        if zero:
            unbounded.append(name)
        if j.get("type") == "revolute" and _limits(j) == (-math.inf, math.inf):
            j.set("type", "continuous")  # lower = upper: MuJoCo ignores the range (and warns)
        if name in chosen:
            for attr, stated in (("velocity", velocity), ("effort", effort)):
                v = float(lim.get(attr, "0")) if lim is not None else 0.0
                if v > 0.0:
                    stated.append((name, v))
            continue
        v = float(values.get(name, default_position(*_limits(j))))
        locked.append((name, v))
        lock_joint(j, v)
    notes = [f"{fname}: {n}" for n in merge_singular(robot, js)] + _meshes(robot, src)
    if unbounded:
        notes.append(f"{fname}: joint(s) {', '.join(unbounded)} state <limit velocity=0>: "
                     "read as no velocity limit (the trajectory is not bounded by one)")
    ET.SubElement(ET.SubElement(robot, "mujoco"), "compiler", strippath="false",
                  fusestatic="false", discardvisual="true", balanceinertia="false")
    text = ET.tostring(robot, encoding="unicode")
    key = hashlib.sha256(text.encode())
    key.update(BUILD_REV.encode())
    folder = cache_root() / f"urdf-{src.stem}-{key.hexdigest()[:12]}"
    out = folder / src.name
    if not out.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{out.name}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, out)
    return PreparedURDF(out, tuple(chosen), tuple(locked), tuple(velocity), tuple(effort),
                        tuple(notes))
