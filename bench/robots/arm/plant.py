"""The arm's plant in MuJoCo: the edits of the nominal file and the plant they make.

The scene file (default: the model file) is compiled through :class:`mujoco.MjSpec` with the
edits of :class:`ArmEdit`: one ideal torque ``motor`` per joint in joint order (gear 1, no
control or force limit; the file's own actuators are replaced, since a servo, a gear, a limit
or actuator dynamics would break ``ctrl = τ``), the file's joint damping, friction loss and
armature kept, the torque limits of ``torque_limits`` applied as the joints' actuator force
range and no other (a URDF's effort limit, which MuJoCo reads into that range, applies only
when chosen, :mod:`bench.robots.arm.limits`), and the effects of
:class:`~bench.robots.arm.params.ArmParams`: a point-mass ``payload`` on the end-effector
body, added joint friction (``viscous`` as joint ``damping``, ``coulomb`` as ``frictionloss``;
every joint with friction loss, the file's too, gets the solver settings of engine notes M3), a
first-order actuator lag (``motor_lag``, ``filterexact``, engine notes M7); ``contacts`` false
removes the geoms' contacts (a vendor URDF's collision meshes). Controller coordinates are the
joints in file order, ``q = qpos`` of the hinges and slides (a ``direct`` plant,
:class:`ArmPlant`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from bench.robots.arm.check import ArmInfo
from bench.sim.plant import JointPlant

#: MuJoCo's friction-loss solver settings that track sign() (engine notes M3); the time
#: constant is authored as 2 · the file's time step and rescaled by
#: :func:`~bench.sim.models.load_model`
SOLREF_FRICTION_STEPS = 2.0
SOLIMP_FRICTION = (0.99, 0.999, 0.001, 0.5, 2.0)
#: name of the body the payload edit adds (a point mass, no joint)
PAYLOAD_BODY = "bench_payload"


@dataclass(frozen=True)
class ArmEdit:
    """The plant's edits of the nominal file (hashable: plants of one configuration share
    the compiled model, :func:`~bench.sim.models.shared_model`)."""

    joints: tuple[str, ...]
    ee_body: str = ""
    payload: float = 0.0
    payload_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    viscous: tuple[float, ...] = ()
    coulomb: tuple[float, ...] = ()
    motor_lag: float = 0.0
    #: the joints' torque ranges ``(lo, hi)`` (``±inf``: none), applied as their actuator
    #: force range (:mod:`bench.robots.arm.limits`); empty: none
    torque_limits: tuple[tuple[float, float], ...] = ()
    #: keep the geoms' contacts; false: none (a vendor URDF's collision meshes)
    contacts: bool = True

    def __call__(self, spec: mujoco.MjSpec) -> None:
        names: dict[str, str] = {}
        for act in list(spec.actuators):  # the file's ideal motors keep their names
            if act.trntype == mujoco.mjtTrn.mjTRN_JOINT and act.target in self.joints:
                names.setdefault(act.target, act.name)
            spec.delete(act)
        for j in self.joints:
            a = spec.add_actuator()
            a.set_to_motor()
            a.name = names.get(j) or f"motor_{j}"
            a.target, a.trntype = j, mujoco.mjtTrn.mjTRN_JOINT
            a.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
            a.ctrllimited = a.forcelimited = a.actlimited = mujoco.mjtLimited.mjLIMITED_FALSE
            if self.motor_lag > 0.0:
                a.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
                a.dynprm = [self.motor_lag] + [0.0] * 9
        if self.payload > 0.0:
            b = spec.body(self.ee_body).add_body()
            b.name, b.pos = PAYLOAD_BODY, list(self.payload_pos)
            b.mass, b.inertia, b.explicitinertial = self.payload, [0.0, 0.0, 0.0], True
            b.ipos, b.iquat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]  # ipos is unset (NaN) else
            site = b.add_site()  # drawn in videos; a site has no mass
            site.name, site.size = PAYLOAD_BODY, [0.03, 0.0, 0.0]
            site.rgba = [0.95, 0.55, 0.1, 1.0]
        if not self.contacts:
            for g in spec.geoms:
                g.contype = g.conaffinity = 0
        ts = spec.option.timestep
        for i, j in enumerate(self.joints):
            jt = spec.joint(j)
            lo, hi = self.torque_limits[i] if self.torque_limits else (-np.inf, np.inf)
            if np.isfinite(lo) or np.isfinite(hi):  # ±inf: MuJoCo clamps to the finite side
                jt.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
                jt.actfrcrange = [max(lo, -1e30), min(hi, 1e30)]
            else:  # the file's range (a URDF's effort) is not applied silently
                jt.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
            if self.viscous and self.viscous[i] > 0.0:
                damp = np.array(jt.damping, dtype=float)
                damp[0] += self.viscous[i]
                jt.damping = damp
            if self.coulomb and self.coulomb[i] > 0.0:
                jt.frictionloss = float(jt.frictionloss) + self.coulomb[i]
            if float(jt.frictionloss) > 0.0:  # added or the file's (a vendor URDF's friction)
                jt.solref_friction = [SOLREF_FRICTION_STEPS * ts, 1.0]
                jt.solimp_friction = list(SOLIMP_FRICTION)


class ArmPlant(JointPlant):
    """An arm in MuJoCo: ``q = qpos`` of its joints, ``ctrl = τ`` (a direct plant).

    ``torque_limits``: the joints' torque ranges the edit applies (empty: none); ``lagged``:
    the edit adds actuator lag. With either the applied torque can differ from the commanded
    one, and the plant records it (:attr:`~bench.sim.plant.Plant.reads_applied`).
    """

    def __init__(self, robot: str, info: ArmInfo, physics_dt: float,
                 edit: Callable[[mujoco.MjSpec], None] | None,
                 torque_limits: tuple[tuple[float, float], ...] = (),
                 lagged: bool = False) -> None:
        self.robot = robot
        self.variant = "nominal"
        super().__init__(info.scene_file, physics_dt, edit)
        self.info = info
        self.coords = info.joints
        self.report_names = info.joints
        self.report_units = tuple("rad" if k == "hinge" else "m" for k in info.kinds)
        self.input_units = tuple("N m" if k == "hinge" else "N" for k in info.kinds)
        self.bind(info.qpos_adr, info.dof_adr)
        if torque_limits:
            self.input_limits = np.array(torque_limits, dtype=float).reshape(self.n, 2)
        self.reads_applied = bool(torque_limits) or lagged
