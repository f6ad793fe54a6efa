"""The consistency check of an arm's model file: the controller model must be the plant's arm.

:func:`inspect_arm` compiles the scene with MuJoCo and refuses, with one :class:`ArmModelError`
naming the joint, body, tendon or constraint, a file the controller model cannot represent:
a free or ball joint, a body with several joints, an unnamed joint or an unnamed body carrying
a joint, a tendon or an equality constraint (Pinocchio cannot represent them, P3), joint
springs, nonlinear damping, gravity compensation or fluid forces (MuJoCo forces without a
Pinocchio counterpart), joints in another order than the robot declares. The controller model
is built from MuJoCo's compiled model of the model file (:func:`arm_model`,
:mod:`bench.robots.arm.pinocchio_model`), so it agrees with the plant by construction; the
check keeps guarding it (and a scene that simulates another arm than the model file): body
frames that differ at q = 0 or at random q, inertia, gravity or Coriolis torques that differ
(e.g. actuator armature, which the plant's ideal motors replace). What passes is kept as an
:class:`ArmInfo` (MuJoCo's reading of the file).

:func:`arm_model` builds **the controller model** (Pinocchio):
:class:`~dynamics.base_model.BaseParameterModel` of the nominal file, gravity from MuJoCo's
compiled ``<option gravity>``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from bench.errors import ConfigError
from bench.robots.arm.pinocchio_model import pinocchio_model
from dynamics.base_model import BaseParameterModel
from dynamics.structure import ModelStructureError

#: relative agreement required between MuJoCo and Pinocchio (rounding is ≲ 1e-13)
CHECK_TOL = 1e-8
#: random poses of the consistency check (besides q = 0)
CHECK_POSES = 3


class ArmModelError(ModelStructureError, ConfigError):
    """A model file whose arm the controller model (Pinocchio) cannot be.

    A :class:`~dynamics.structure.ModelStructureError` (``joint``, ``body``
    attributes) and a :class:`~bench.errors.ConfigError` (bad input: exit status 2).
    """


@dataclass(frozen=True)
class ArmInfo:
    """What the benchmark needs from a checked model file (MuJoCo's reading of it).

    Attributes:
        model_file, scene_file: the files (the controller model is MuJoCo's compilation of the
            first, the plant of the second).
        joints, kinds, bodies: joint names in order, ``"hinge"``/``"slide"``, their bodies.
        qpos_adr, dof_adr: their qpos and qvel indices.
        limits: the file's joint ranges (``±inf`` where unlimited) [rad, m].
        gravity: the compiled gravity (zero when disabled) [m/s²].
        timestep: the file's time step [s].
        damping, frictionloss, armature: per joint, as MuJoCo compiled them.
        ee_body: the end-effector body (of the ``ee`` site, else the last joint's body).
        ee_pos: the site's position in that body (zero without a site) [m].
    """

    model_file: Path
    scene_file: Path
    file_format: str
    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    bodies: tuple[str, ...]
    qpos_adr: tuple[int, ...]
    dof_adr: tuple[int, ...]
    limits: tuple[tuple[float, float], ...]
    gravity: tuple[float, float, float]
    timestep: float
    damping: tuple[float, ...]
    frictionloss: tuple[float, ...]
    armature: tuple[float, ...]
    ee_body: str
    ee_pos: tuple[float, float, float]

    @property
    def n(self) -> int:
        return len(self.joints)


def _fail(message: str, joint: str = "", body: str = "") -> ArmModelError:
    return ArmModelError(message, joint=joint, body=body)


def _check_includes(path: Path, top: Path, depth: int = 0) -> None:
    """Refuse an ``<include file=…>`` (recursively) that is not a regular file: MuJoCo would
    block reading a FIFO or never finish a device (``/dev/zero``). A file that does not
    parse as XML, or a missing include, is left to MuJoCo's own message."""
    import xml.etree.ElementTree as ET

    if depth > 20:
        raise _fail(f"{top.name}: <include> nested more than 20 deep (a cycle?)")
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError, RecursionError):
        return
    for el in root.iter("include"):
        name = el.get("file")
        if not name:
            continue
        for cand in dict.fromkeys((top.parent / name, path.parent / name)):
            if cand.exists() and not cand.is_file():
                raise _fail(f"{top.name}: <include file='{name}'> is {cand}, not a regular "
                            f"file (a folder, FIFO or device); include a model file")
            if cand.is_file():
                _check_includes(cand, top, depth + 1)
                break


def _compile(path: Path) -> mujoco.MjModel:
    if not path.exists():
        raise _fail(f"{path}: no such model file")
    if not path.is_file():  # os.stat + S_ISREG: a FIFO or a device would block MuJoCo
        raise _fail(f"{path}: not a regular file (a folder, FIFO or device)")
    _check_includes(path, path)
    try:
        return mujoco.MjSpec.from_file(str(path)).compile()
    except Exception as exc:  # MuJoCo raises ValueError with its own message
        raise _fail(f"{path.name}: MuJoCo cannot load it ({str(exc).strip()})") from None


def _name(m: mujoco.MjModel, kind: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(m, kind, i) or ""


#: model arrays that must be finite, and what they hold (for messages)
_FINITE = {"body_pos": "position", "body_quat": "orientation", "body_mass": "mass",
           "body_inertia": "inertia", "body_ipos": "centre of mass",
           "jnt_pos": "joint position", "jnt_axis": "joint axis", "qpos0": "initial position",
           "geom_size": "geom size", "geom_pos": "geom position", "dof_armature": "armature",
           "dof_damping": "damping", "jnt_range": "joint range"}


def _check_finite(m: mujoco.MjModel, fname: str) -> None:
    """Refuse a model with a NaN or infinite number (MuJoCo compiles ``pos="nan 0 0"``)."""
    B = mujoco.mjtObj.mjOBJ_BODY
    for attr, what in _FINITE.items():
        a = np.asarray(getattr(m, attr))
        if np.isfinite(a).all():
            continue
        row = int(np.argwhere(~np.isfinite(a.reshape(len(a), -1)))[0][0])
        body = row if attr.startswith("body_") else (
            int(m.jnt_bodyid[row]) if attr.startswith("jnt_") else
            int(m.geom_bodyid[row]) if attr.startswith("geom_") else None)
        at = f" of body '{_name(m, B, body) or body}'" if body is not None else ""
        raise _fail(f"{fname}: the {what}{at} is not finite ({attr} holds NaN or inf): "
                    "every number of an arm model must be finite")


def _check_mujoco(m: mujoco.MjModel, fname: str) -> None:
    """The MuJoCo-side structure: 1-DOF named joints in named bodies, nothing Pinocchio lacks."""
    B, J = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT
    _check_finite(m, fname)
    free, ball = mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL
    for j in range(m.njnt):
        jn, b = _name(m, J, j), int(m.jnt_bodyid[j])
        bn = _name(m, B, b)
        label = f"joint '{jn}'" if jn else f"an unnamed joint (#{j})"
        parent = _name(m, B, int(m.body_parentid[b])) or "world"
        where = f"body '{bn}'" if bn else f"an unnamed body (a child of '{parent}')"
        if m.jnt_type[j] == free:
            raise _fail(f"{fname}: {label} of {where} is a free joint (6 DOF, a floating base): an "
                        "arm is a chain of hinges and slides fixed to the world", jn, bn)
        if m.jnt_type[j] == ball:
            raise _fail(f"{fname}: {label} of {where} is a ball joint (3 DOF): use three hinges "
                        "in nested bodies", jn, bn)
        if not jn:
            raise _fail(f"{fname}: {label} of {where} has no name: name every joint (the "
                        "controller coordinates are the joint names)", body=bn)
        if not bn:
            raise _fail(f"{fname}: {label} sits in {where}: Pinocchio drops or renames the "
                        "joints of unnamed bodies (engine notes P2); name every body", jn)
        if m.body_jntnum[b] > 1:
            raise _fail(f"{fname}: body '{bn}' has {m.body_jntnum[b]} joints: Pinocchio makes "
                        "one composite joint of them; put each joint in its own nested body",
                        jn, bn)
        if m.jnt_stiffness[j] != 0.0 or np.any(m.jnt_stiffnesspoly[j] != 0.0):
            raise _fail(f"{fname}: {label} has a spring (stiffness): Pinocchio's model has no "
                        "joint springs", jn, bn)
        if np.any(m.dof_dampingpoly[m.jnt_dofadr[j]] != 0.0):
            raise _fail(f"{fname}: {label} has nonlinear damping: the model's friction columns "
                        "are viscous and Coulomb only", jn, bn)
    if m.ntendon:
        tn = _name(m, mujoco.mjtObj.mjOBJ_TENDON, 0) or "#0"
        raise _fail(f"{fname}: tendon '{tn}': Pinocchio cannot represent tendons (engine notes "
                    f"P3); the model has {m.ntendon} tendon(s)")
    if m.neq:
        en = _name(m, mujoco.mjtObj.mjOBJ_EQUALITY, 0) or "#0"
        kind = mujoco.mjtEq(int(m.eq_type[0])).name.removeprefix("mjEQ_").lower()
        raise _fail(f"{fname}: equality constraint '{en}' ({kind}): Pinocchio cannot represent "
                    f"equality constraints (engine notes P3); the model has {m.neq}")
    grav = np.flatnonzero(m.body_gravcomp != 0.0)
    if grav.size:
        bn = _name(m, B, int(grav[0]))
        raise _fail(f"{fname}: body '{bn}' has gravity compensation (gravcomp): Pinocchio's "
                    "model has none", body=bn)
    if m.opt.density != 0.0 or m.opt.viscosity != 0.0 or np.any(m.opt.wind != 0.0):
        raise _fail(f"{fname}: the <option> sets fluid forces (density, viscosity or wind): "
                    "Pinocchio's model has none")


def _gravity(m: mujoco.MjModel) -> tuple[float, float, float]:
    if m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY:
        return (0.0, 0.0, 0.0)
    g = m.opt.gravity
    return (float(g[0]), float(g[1]), float(g[2]))


def _check_poses(info: ArmInfo, m: mujoco.MjModel, model: BaseParameterModel) -> None:
    """Same body frames (q = 0 and random q), same inertia, gravity and Coriolis torques
    (random q and q̇)."""
    import pinocchio as pin

    pm = model.pmodel
    pd = pm.createData()
    d = mujoco.MjData(m)
    qi, vi = np.array(info.qpos_adr), np.array(info.dof_adr)
    frames = {}
    for b in info.bodies:
        fid = pm.getFrameId(b, pin.BODY) if pm.existFrame(b, pin.BODY) else pm.nframes
        if fid >= pm.nframes:
            raise _fail(f"{info.model_file.name}: body '{b}' is not in the controller model "
                        "(the scene simulates another arm than the model file)", body=b)
        frames[b] = fid
    rng = np.random.default_rng(1)
    lo = np.array([a if math.isfinite(a) else (-math.pi if k == "hinge" else -1.0)
                   for (a, _), k in zip(info.limits, info.kinds, strict=True)])
    hi = np.array([b if math.isfinite(b) else (math.pi if k == "hinge" else 1.0)
                   for (_, b), k in zip(info.limits, info.kinds, strict=True)])
    poses = [np.zeros(info.n)] + [rng.uniform(lo, hi) for _ in range(CHECK_POSES)]
    M = np.zeros((m.nv, m.nv))
    why = ("the scene simulates another arm than the model file" if info.scene_file !=
           info.model_file else "the controller model is not MuJoCo's arm")
    for k, q in enumerate(poses):
        mujoco.mj_resetData(m, d)
        d.qpos[qi] = q
        mujoco.mj_forward(m, d)
        qp = model.to_pin_q(q)
        pin.forwardKinematics(pm, pd, qp)
        pin.updateFramePlacements(pm, pd)
        at = "q = 0" if k == 0 else f"q = {np.round(q, 3).tolist()}"
        scale = 1.0 + float(np.abs(d.xpos).max())
        for j, b in enumerate(info.bodies):
            oMf = pd.oMf[frames[b]]
            bid = m.body(b).id
            dp = float(np.abs(oMf.translation - d.xpos[bid]).max())
            dr = float(np.abs(oMf.rotation - d.xmat[bid].reshape(3, 3)).max())
            if dp > CHECK_TOL * scale or dr > CHECK_TOL:
                raise _fail(
                    f"{info.model_file.name}: body '{b}' (joint '{info.joints[j]}') is placed "
                    f"differently by MuJoCo and Pinocchio at {at} (position {dp:.3g} m, "
                    f"rotation {dr:.3g} apart): {why}", info.joints[j], b)
        if k == 0:
            continue
        mujoco.mj_fullM(m, d, M)
        Mm = M[np.ix_(vi, vi)]
        Mp = pin.crba(pm, pd, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        gm = d.qfrc_bias[vi].copy()
        gp = pin.computeGeneralizedGravity(pm, pd, qp)
        qd = rng.uniform(-1.0, 1.0, info.n)
        d.qvel[vi] = qd
        mujoco.mj_forward(m, d)
        cm = d.qfrc_bias[vi] - gm
        cp = pin.rnea(pm, pd, qp, qd, np.zeros(info.n)) - gp
        for what, a, bb in (("inertia matrix", Mm, Mp), ("gravity torque", gm, gp),
                            ("Coriolis torque", cm, cp)):
            err = np.abs(a - bb)
            tol = CHECK_TOL * max(1.0, float(np.abs(a).max()))
            if err.max() > tol:
                row = int(np.unravel_index(int(np.argmax(err)), err.shape)[0])
                raise _fail(
                    f"{info.model_file.name}: MuJoCo's and Pinocchio's {what} differ at joint "
                    f"'{info.joints[row]}' (body '{info.bodies[row]}') by {err.max():.3g} at "
                    f"{at}: {why} (or actuator armature, which the plant's ideal motors "
                    "replace: give the joint its armature)", info.joints[row], info.bodies[row])


@lru_cache(maxsize=16)
def inspect_arm(model_file: Path, scene_file: Path, joints: tuple[str, ...] | None = None,
                ee_site: str = "ee", source: str = "mujoco") -> ArmInfo:
    """Read and check a model file (see the module docstring); cached per process.

    Args:
        model_file: the robot's MJCF or URDF (the controller model is MuJoCo's reading of it).
        scene_file: the file MuJoCo simulates (the model file, or a scene including it).
        joints: the joints the robot declares, in order (None: the file's).
        ee_site: the end-effector site (its body carries the payload).
        source: how the controller model is built (:func:`arm_model`).

    Raises:
        ArmModelError: naming the joint, body, tendon or constraint.
    """
    m = _compile(scene_file)
    fname = scene_file.name
    _check_mujoco(m, fname)
    J, B = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_BODY
    names = tuple(_name(m, J, j) for j in range(m.njnt))
    if not names:
        raise _fail(f"{fname}: the model has no joint")
    if joints is not None and tuple(joints) != names:
        missing = [j for j in joints if j not in names]
        if missing:
            raise _fail(f"{fname}: joint '{missing[0]}' of the robot is not in MuJoCo's model "
                        f"(it has {', '.join(names)})", missing[0])
        extra = [j for j in names if j not in joints]
        if extra:
            raise _fail(f"{fname}: MuJoCo's model has joint '{extra[0]}', which the robot does "
                        f"not declare ({', '.join(joints)})", extra[0])
        raise _fail(f"{fname}: MuJoCo orders the joints {list(names)}, the robot declares "
                    f"{list(joints)} (coordinates follow the file's order)")
    kinds = tuple("slide" if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else "hinge"
                  for j in range(m.njnt))
    bodies = tuple(_name(m, B, int(m.jnt_bodyid[j])) for j in range(m.njnt))
    dof = tuple(int(m.jnt_dofadr[j]) for j in range(m.njnt))
    limits = tuple((float(m.jnt_range[j, 0]), float(m.jnt_range[j, 1])) if m.jnt_limited[j]
                   else (-math.inf, math.inf) for j in range(m.njnt))
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, ee_site)
    if sid >= 0:
        ee_body = _name(m, B, int(m.site_bodyid[sid]))
        ee_pos = tuple(float(x) for x in m.site_pos[sid])
    else:
        ee_body, ee_pos = bodies[-1], (0.0, 0.0, 0.0)
    info = ArmInfo(
        model_file=model_file, scene_file=scene_file,
        file_format="urdf" if model_file.suffix.lower() == ".urdf" else "mjcf",
        joints=names, kinds=kinds, bodies=bodies,
        qpos_adr=tuple(int(m.jnt_qposadr[j]) for j in range(m.njnt)), dof_adr=dof,
        limits=limits, gravity=_gravity(m), timestep=float(m.opt.timestep),
        damping=tuple(float(m.dof_damping[i]) for i in dof),
        frictionloss=tuple(float(m.dof_frictionloss[i]) for i in dof),
        armature=tuple(float(m.dof_armature[i]) for i in dof),
        ee_body=ee_body, ee_pos=(ee_pos[0], ee_pos[1], ee_pos[2]),
    )
    model = arm_model(model_file, info.gravity, names, True, False, source)
    try:
        _check_poses(info, m, model)
    except mujoco.FatalError as exc:  # e.g. its stack (<size memory>) overflows
        text = "; ".join(ln.strip() for ln in str(exc).splitlines() if ln.strip())
        raise _fail(f"{fname}: MuJoCo fails on the model at rest or at a check pose "
                    f"({text})") from None
    return info


@lru_cache(maxsize=16)
def compiled_model(model_file: Path) -> mujoco.MjModel:
    """MuJoCo's compiled model of a file, structure-checked (cached; read only)."""
    m = _compile(model_file)
    _check_mujoco(m, model_file.name)
    return m


@lru_cache(maxsize=16)
def arm_model(model_file: Path, gravity: tuple[float, float, float], joints: tuple[str, ...],
              armature: bool, friction: bool, source: str = "mujoco") -> BaseParameterModel:
    """The controller model of a file in base parameters (cached: building one costs ≈ 0.1 s
    for 6 joints).

    Args:
        source: ``"mujoco"``: Pinocchio's model of MuJoCo's compilation of the file
            (:func:`~bench.robots.arm.pinocchio_model.pinocchio_model`); ``"pinocchio"``:
            Pinocchio's own parse of the file (the PUMA's and the Panda's published results,
            see :attr:`~bench.robots.arm.robot.ArmRobot.model_source`).

    Raises:
        ArmModelError: the file has other joints than ``joints`` (its structure errors).
    """
    pm = pinocchio_model(compiled_model(model_file), gravity) if source == "mujoco" else None
    try:
        return BaseParameterModel(model_file, gravity=gravity, joints=joints, armature=armature,
                                  viscous=friction, coulomb=friction, pmodel=pm)
    except ModelStructureError as exc:
        raise ArmModelError(str(exc), joint=exc.joint, body=exc.body) from None
