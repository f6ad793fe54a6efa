"""The Franka Panda's model files: ``example-robot-data``'s URDF, cleaned, and the scene MJCF.

``example-robot-data`` (the extra ``arms``; its 6.0.0 wheel ships the robot files under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots/`` and no importable Python
module, so :func:`available` asks the package metadata, :func:`importlib.metadata.distribution`,
not ``find_spec``). :func:`source_dir` finds its ``panda_description`` folder (the vendor arms of
:mod:`bench.robots.vendor_arms` sit next to it); :func:`model_files` writes, at first use, a
cleaned copy into a cache folder (see :func:`cache_dir`) — the URDF that Pinocchio reads and a
scene MJCF that MuJoCo simulates (the ``panda`` robot, :mod:`bench.robots.panda`, and the
vendor model of ``panda_real``, :mod:`bench.robots.panda_real`):

- the ``<visual>`` elements are dropped (MuJoCo cannot read their ``.dae`` meshes); the
  collision meshes (``.stl``) stay as the drawn geometry, without contacts
  (``contype = conaffinity = 0``);
- ``package://example-robot-data/...`` is resolved to the installed share folder;
- the two finger joints (prismatic, one a ``<mimic>``) become fixed at 0 (fingers closed): the
  fingers' mass stays in the hand, the arm has the seven joints ``panda_joint1`` …
  ``panda_joint7``;
- the joints' ``<limit effort>`` (87 N m on joints 1–4, 12 N m on 5–7, Franka's datasheet
  peak torques) becomes their ``actuatorfrcrange`` in the scene, as MuJoCo's own URDF reader
  does: the plant honours them by default (``panda.torque_limits``,
  :mod:`bench.robots.arm.limits`);
- the joints' ``damping = 0.003`` is set to 0: it is franka_description's simulation
  placeholder (the same on every joint), not a measurement; the measured friction is the
  ``*-friction`` scenarios' (:mod:`bench.robots.panda`). With it the nominal plant equals the
  controller model, as for the PUMA;
- MuJoCo fuses the fixed links (``panda_link8``, ``panda_hand``, the fingers) into
  ``panda_link7``; the scene adds the floor, a light, the camera ``overview`` and the site
  ``ee`` at the flange (:data:`FLANGE` = 0.107 m along z7, the ``panda_joint8`` origin). The
  payload sits at that site (``panda.payload_offset`` = 0).

The scene is written at full precision (``repr`` floats, :func:`_scene_xml`), not with
MuJoCo's ``MjSpec.to_xml`` (docs/engine_notes.md).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

DIST = "example-robot-data"
JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
#: the flange (panda_joint8's origin) along z7 [m]
FLANGE = 0.107
#: revision of the cleaning rule (part of the cache key; 4: the scene's header names this
#: module, the rule is that of 3)
BUILD_REV = "4"
#: environment variable overriding the cache root (default: the system temp folder)
CACHE_ENV = "ADAPTIVE_BENCH_CACHE"


def available() -> bool:
    """Whether ``example-robot-data`` is installed (metadata only, nothing imported)."""
    try:
        importlib.metadata.distribution(DIST)
    except importlib.metadata.PackageNotFoundError:
        return importlib.util.find_spec("example_robot_data") is not None
    return True


def source_dir() -> Path:
    """The installed ``panda_description`` folder.

    Raises:
        FileNotFoundError: the package or its Panda files are missing.
    """
    tails = ("share/example-robot-data/robots/panda_description",)
    cands: list[Path] = []
    try:
        dist = importlib.metadata.distribution(DIST)
        cands += [Path(str(dist.locate_file(f"cmeel.prefix/{t}"))) for t in tails]
    except importlib.metadata.PackageNotFoundError:
        pass
    cands += [Path(sys.prefix) / t for t in tails]
    for c in cands:
        if (c / "urdf" / "panda.urdf").is_file():
            return c.resolve()
    raise FileNotFoundError(f"{DIST}: no panda_description/urdf/panda.urdf in "
                            f"{', '.join(map(str, cands))}")


def cache_dir() -> Path:
    """``<root>/adaptive-bench-models/panda-<version>-<key>/``: ``<root>`` is
    ``$ADAPTIVE_BENCH_CACHE`` or the system temp folder, ``<version>`` the package's,
    ``<key>`` 12 hex digits of SHA-256 over the source URDF's bytes, its folder (the meshes are
    referenced by absolute path) and :data:`BUILD_REV`."""
    src = source_dir()
    try:
        version = importlib.metadata.version(DIST)
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    h = hashlib.sha256((src / "urdf" / "panda.urdf").read_bytes())
    h.update(str(src).encode())
    h.update(BUILD_REV.encode())
    root = Path(os.environ.get(CACHE_ENV) or tempfile.gettempdir())
    return root / "adaptive-bench-models" / f"panda-{version}-{h.hexdigest()[:12]}"


def _clean_urdf(src: Path) -> str:
    """The cleaned URDF text (see the module docstring)."""
    import xml.etree.ElementTree as ET

    tree = ET.parse(src / "urdf" / "panda.urdf")
    robot = tree.getroot()
    for link in robot.findall("link"):
        for vis in link.findall("visual"):
            link.remove(vis)
        for mesh in link.iter("mesh"):
            fn = mesh.get("filename", "")
            pre = "package://example-robot-data/robots/panda_description/"
            if fn.startswith(pre):
                mesh.set("filename", str(src / fn[len(pre):]))
    for joint in robot.findall("joint"):
        name = joint.get("name")
        if name in FINGER_JOINTS:
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller"):
                for el in joint.findall(tag):
                    joint.remove(el)
        elif name in JOINTS:
            for dyn in joint.findall("dynamics"):
                dyn.set("damping", "0")
                dyn.set("friction", "0")
    mj = ET.SubElement(robot, "mujoco")
    ET.SubElement(mj, "compiler", strippath="false", fusestatic="true",
                  discardvisual="false", balanceinertia="false")
    return ET.tostring(robot, encoding="unicode")


def _num(v: float) -> str:
    return repr(float(v))


def _vec(v: Any) -> str:
    return " ".join(_num(x) for x in v)


def _origin(el: Any) -> tuple[list[float], list[float]]:
    """``(pos, quat)`` of a URDF ``<origin>`` (rpy: R = Rz(y) Ry(p) Rx(r)), full precision."""
    import numpy as np

    o = None if el is None else el.find("origin")
    xyz = [float(x) for x in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
    r, p, y = (float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split())
    cr, sr, cp, sp, cy, sy = (math.cos(r / 2), math.sin(r / 2), math.cos(p / 2),
                              math.sin(p / 2), math.cos(y / 2), math.sin(y / 2))
    q = np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                  cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])
    return xyz, (q / np.linalg.norm(q)).tolist()


def _scene_xml(urdf: Path) -> str:
    """The scene MJCF: the cleaned URDF written as MJCF at full precision (``repr`` floats:
    MuJoCo's own ``MjSpec.to_xml`` keeps 6 significant digits, which moves M(q) by ~1e-6 from
    Pinocchio's reading), its fixed links as welded bodies (MuJoCo composes their inertia),
    plus floor, light, camera ``overview`` and site ``ee`` on the flange."""
    import xml.etree.ElementTree as ET

    import mujoco
    import numpy as np

    robot: Any = ET.parse(urdf).getroot()  # Any: the URDF's elements are known to exist
    links: dict[str, Any] = {ln.get("name"): ln for ln in robot.findall("link")}
    children: dict[str, list[Any]] = {}
    parents = set()
    j: Any
    for j in robot.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)
        parents.add(j.find("child").get("link"))
    (root,) = [n for n in links if n not in parents]
    meshes: dict[str, str] = {}

    def geoms(link: Any, ind: str) -> list[str]:
        out = []
        for k, col in enumerate(link.findall("collision")):
            pos, quat = _origin(col)
            g = col.find("geometry")
            mesh, box = g.find("mesh"), g.find("box")
            if mesh is not None:
                fn = mesh.get("filename")
                name = meshes.setdefault(fn, f"{link.get('name')}_{k}")
                shape = f'type="mesh" mesh="{name}"'
            elif box is not None:
                shape = f'type="box" size="{_vec(float(x) / 2 for x in box.get("size").split())}"'
            else:
                continue
            out.append(f'{ind}<geom {shape} pos="{_vec(pos)}" quat="{_vec(quat)}"/>')
        return out

    def body(name: str, joint: Any, ind: str) -> list[str]:
        link: Any = links[name]
        pos, quat = _origin(joint)
        out = [f'{ind}<body name="{name}" pos="{_vec(pos)}" quat="{_vec(quat)}">']
        if joint.get("type") in ("revolute", "continuous"):
            ax = joint.find("axis").get("xyz") if joint.find("axis") is not None else "1 0 0"
            lim: Any = joint.find("limit")
            rng = (f' range="{_num(float(lim.get("lower")))} {_num(float(lim.get("upper")))}"'
                   if joint.get("type") == "revolute" and lim is not None else "")
            if lim is not None and lim.get("effort") is not None:  # the drive's peak torque
                eff = _num(float(lim.get("effort")))
                rng += f' actuatorfrcrange="-{eff} {eff}"'
            out.append(f'{ind}  <joint name="{joint.get("name")}" type="hinge" '
                       f'axis="{_vec(float(x) for x in ax.split())}"{rng}/>')
        inert: Any = link.find("inertial")
        if inert is not None and float(inert.find("mass").get("value")) > 0.0:
            ipos, iquat = _origin(inert)
            i: Any = inert.find("inertia")
            xx, yy, zz, xy, xz, yz = (float(i.get(k)) for k in ("ixx", "iyy", "izz", "ixy",
                                                                 "ixz", "iyz"))
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, np.asarray(iquat))
            R = rot.reshape(3, 3)
            Ib = R @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ R.T
            full = [Ib[0, 0], Ib[1, 1], Ib[2, 2], Ib[0, 1], Ib[0, 2], Ib[1, 2]]
            out.append(f'{ind}  <inertial pos="{_vec(ipos)}" mass="'
                       f'{_num(float(inert.find("mass").get("value")))}" '
                       f'fullinertia="{_vec(full)}"/>')
        out += geoms(link, ind + "  ")
        if name == "panda_link7":
            out.append(f'{ind}  <site name="ee" pos="0 0 {_num(FLANGE)}" size="0.01" '
                       'rgba="0.9 0.1 0.1 1" group="1"/>')
        for cj in children.get(name, []):
            out += body(cj.find("child").get("link"), cj, ind + "  ")
        out.append(f"{ind}</body>")
        return out

    tree = geoms(links[root], "    ")
    for cj in children.get(root, []):
        tree += body(cj.find("child").get("link"), cj, "    ")
    assets = [f'    <mesh name="{n}" file="{fn}"/>' for fn, n in meshes.items()]
    return "\n".join([
        "<!-- generated by bench/robots/panda_files.py from " + str(urdf.name) + ": do not edit -->",
        '<mujoco model="panda scene">',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        '  <option timestep="0.001" gravity="0 0 -9.81"/>',
        '  <statistic center="0.3 0 0.5" extent="1.2"/>',
        "  <default>",
        '    <geom contype="0" conaffinity="0" group="1" rgba="0.92 0.92 0.92 1"/>',
        '    <joint damping="0" frictionloss="0" armature="0"/>',
        "  </default>",
        "  <visual>",
        '    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>',
        '    <rgba haze="0.15 0.25 0.35 1"/>',
        '    <global azimuth="135" elevation="-20" offwidth="1280" offheight="960"/>',
        "  </visual>",
        "  <asset>",
        '    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" '
        'width="512" height="3072"/>',
        '    <texture type="2d" name="groundplane" builtin="checker" mark="edge" '
        'rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>',
        '    <material name="groundplane" texture="groundplane" texuniform="true" '
        'texrepeat="5 5" reflectance="0.2"/>',
        *assets,
        "  </asset>",
        "  <worldbody>",
        '    <light name="top" pos="0 0 4" dir="0 0 -1" type="directional" castshadow="false"/>',
        '    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>',
        # the arm reaches ≈ 0.86 m from the shoulder (z = 0.333 m)
        '    <camera name="overview" mode="fixed" pos="1.25 -1.25 0.95" '
        'xyaxes="1 1 0 -0.2 0.2 0.96"/>',
        *tree,
        "  </worldbody>",
        "</mujoco>",
        "",
    ])


def model_files() -> tuple[Path, Path]:
    """``(panda.urdf, scene.xml)`` of the cleaned copy, written at first use (atomically: a
    parallel worker reads either nothing or the whole file)."""
    folder = cache_dir()
    urdf, scene = folder / "panda.urdf", folder / "scene.xml"
    if urdf.is_file() and scene.is_file():
        return urdf, scene
    folder.mkdir(parents=True, exist_ok=True)
    src = source_dir()

    def put(path: Path, text: str) -> None:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)

    put(urdf, _clean_urdf(src))
    put(scene, _scene_xml(urdf))
    return urdf, scene


__all__ = ["CACHE_ENV", "DIST", "FLANGE", "JOINTS", "available", "cache_dir", "model_files",
           "source_dir"]
