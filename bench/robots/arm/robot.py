"""The arm robot of the benchmark: :class:`ArmRobot`, a serial arm from a model file.

A robot is declared by subclassing (``model_file`` and a
:class:`~bench.robots.arm.params.ArmParams` subclass whose ``owner`` is the registered name,
see :mod:`bench.robots.puma560`) or, for a file alone, with
:func:`~bench.robots.arm.from_file.arm_robot`. Constructing one reads and checks the file
(:mod:`bench.robots.arm.check`); its plant is MuJoCo's (:mod:`bench.robots.arm.plant`), its
controller model Pinocchio's base-parameter model of the nominal file, with the rotor-inertia
(armature) columns unless ``model_armature`` is false and viscous + Coulomb columns when
``estimate_friction``.

**The desired trajectory** ``excitation`` is :mod:`bench.robots.arm.excitation`'s;
**the gains** come from the run-level §5.3 design (``omega0`` and ``beta``,
:mod:`bench.experiments.design`) with :math:`H(q_0)` from :meth:`ArmRobot.H0`; **Γ⁻¹** from the
regressor along the trajectory (:meth:`ArmRobot.gamma_inv`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, cast

import numpy as np

from bench.errors import ConfigError
from bench.robots.arm.check import ArmInfo, arm_model, inspect_arm
from bench.robots.arm.configured import configured
from bench.robots.arm.excitation import SumOfSines, excitation
from bench.robots.arm.gamma import default_gamma_inv
from bench.robots.arm.limits import file_limits, limited, resolve
from bench.robots.arm.params import ArmParams
from bench.robots.arm.plant import ArmEdit, ArmPlant
from bench.robots.arm.pose import start_pose
from bench.robots.arm.urdf import PreparedURDF, prepare_urdf
from bench.robots.base import Robot
from bench.robots.perturbation import PlantLayout, bodies, chain, elements
from bench.robots.perturbed_theta import inertial_delta
from bench.robots.trajectories import Array, Trajectory
from bench.sim.models import shared_model
from bench.sim.plant import Plant
from benchcore.params import Params as ParamsBase
from dynamics.base_model import BaseParameterModel


class _Excitation:
    """Sum of sinusoids per joint with a C² start (an arm's ``excitation``, built on first use:
    it needs the file)."""

    def __init__(self, cls: type[ArmRobot]) -> None:
        self.cls = cls

    def __call__(self, t: Array) -> tuple[Array, Array, Array]:
        return self.cls.excitation()(t)


class ArmRobot(Robot):
    """A serial arm from a model file (see the module docstring).

    Class attributes a robot sets (``model_file`` is required):

    - ``model_file``: MJCF or URDF; ``scene_file``: what MuJoCo simulates (default the model
      file; a scene with floor, light, camera ``overview`` and site ``ee`` for videos);
    - ``joints``: the joints it expects, in order (None: the file's); of a URDF, the controlled
      joints, the others locked (None: the serial chain to ``ee_link``, else from the base while
      it does not branch, :mod:`bench.robots.arm.urdf`); ``q_start``: start pose, by joint
      name (a URDF's locked joints too: their lock values) or one value per joint (None:
      :func:`~bench.robots.arm.pose.default_position` per joint: 0 inside the limits, else
      mid-range); ``q_limits``: limits for the trajectory besides the file's ranges
      (e.g. from the literature, when the file has none);
    - ``qd_limit``: velocity limit per joint (or one for all) that the trajectory respects
      [rad/s, m/s]; default a URDF's ``<limit velocity>``, else 1 rad/s (hinges), 0.2 m/s
      (slides);
    - ``half_range``: excursion without finite limits (0.5 rad, 0.1 m); ``f_base``,
      ``harmonics``, ``ramp``: see :func:`~bench.robots.arm.excitation.excitation`;
    - ``omega_design``: the bandwidth the default Γ⁻¹ assumes [rad/s];
      ``divergence``: the divergence bound [rad, m]; ``payload_axis``: direction of
      ``payload_offset`` in the end-effector body;
    - ``model_source``: ``"mujoco"`` (default): the controller model is built from MuJoCo's
      compiled model of ``model_file`` (:mod:`bench.robots.arm.pinocchio_model`), so it is the
      plant's arm by construction; ``"pinocchio"``: Pinocchio parses the file itself. The two
      agree to rounding (≲ 1e-15, the consistency check), but runs with Coulomb friction or
      AID amplify the last bits, so the PUMA and the Panda keep the parse their published
      results were made with.
    """

    Params: ClassVar[type[ParamsBase]] = ArmParams
    variants = ("nominal",)
    trajectories: ClassVar[dict[str, Trajectory]] = {}

    model_file: ClassVar[Path]
    scene_file: ClassVar[Path | None] = None
    joints: ClassVar[tuple[str, ...] | None] = None
    ee_link: ClassVar[str | None] = None
    q_start: ClassVar[Mapping[str, float] | tuple[float, ...] | None] = None
    q_limits: ClassVar[tuple[tuple[float, float], ...] | None] = None
    qd_limit: ClassVar[float | tuple[float, ...] | None] = None
    half_range: ClassVar[tuple[float, float]] = (0.5, 0.1)
    f_base: ClassVar[float] = 0.25
    harmonics: ClassVar[int] = 4
    ramp: ClassVar[float] = 1.0
    omega_design: ClassVar[float] = 4.0 * math.pi
    divergence: ClassVar[float] = 1.0
    payload_axis: ClassVar[tuple[float, float, float]] = (0.0, 0.0, 1.0)
    model_source: ClassVar[str] = "mujoco"

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.trajectories = {"excitation": Trajectory(
            "excitation", "sum of sinusoids with a C² start (bench/robots/arm/excitation.py)",
            _Excitation(cls))}

    def __init__(self, params: ParamsBase | None = None, variant: str | None = None,
                 trajectory: str | None = None, physics_dt: float = 0.001) -> None:
        if self.Params.owner != self.name:
            raise ConfigError(f"robot {self.name!r}: its Params must have owner = "
                              f"{self.name!r} (has {self.Params.owner!r})")
        if params is not None:  # <arm>.joints / <arm>.q0: the arm itself is another
            p: Any = params
            self.__class__ = type(self).configured(p.joints, p.q0)
        super().__init__(params, variant, trajectory, physics_dt)
        self.info = self.inspect()
        p = self.params
        n = self.info.n
        self._viscous = _per_joint(p.viscous, n, f"{self.name}.viscous")
        self._coulomb = _per_joint(p.coulomb, n, f"{self.name}.coulomb")
        #: the plant's torque range per joint (``<arm>.torque_limits``; ``±inf``: none)
        self.torque_limits = resolve(p.torque_limits,
                                     file_limits(self.info.scene_file, self.info.joints),
                                     self.info.joints, self.name)

    # --- the file ----------------------------------------------------------------------------
    @classmethod
    def configured(cls, joints: tuple[str, ...] | None,
                   q0: Mapping[str, float] | tuple[float, ...] | None) -> type[ArmRobot]:
        """The robot with ``<arm>.joints`` / ``<arm>.q0`` given
        (:func:`~bench.robots.arm.configured.configured`); ``cls`` when neither is."""
        return cast(type[ArmRobot], configured(cls, joints, q0))

    @classmethod
    def prepared(cls) -> PreparedURDF | None:
        """The prepared copy of a URDF model file that is its own scene
        (:func:`~bench.robots.arm.urdf.prepare_urdf`, once per class); None for an MJCF."""
        if cls.scene_file is not None or Path(cls.model_file).suffix.lower() != ".urdf":
            return None
        cached = cls.__dict__.get("_prepared_cache")
        if cached is None:
            q0 = cls.q_start if isinstance(cls.q_start, Mapping) else None
            cached = prepare_urdf(Path(cls.model_file).resolve(), cls.joints, q0, cls.ee_link)
            cls._prepared_cache = cached  # type: ignore[attr-defined]
        return cached

    @classmethod
    def files(cls) -> tuple[Path, Path]:
        """``(model_file, scene_file)`` as absolute paths (a URDF's prepared copy for both)."""
        prep = cls.prepared()
        if prep is not None:
            return prep.path, prep.path
        model = Path(cls.model_file).resolve()
        return model, Path(cls.scene_file).resolve() if cls.scene_file is not None else model

    @classmethod
    def inspect(cls) -> ArmInfo:
        """The checked reading of the file (:func:`~bench.robots.arm.check.inspect_arm`, cached)."""
        model, scene = cls.files()
        joints = None if cls.prepared() is not None else cls.joints
        return inspect_arm(model, scene, joints, cls.ee_site, cls.model_source)

    @classmethod
    def start_pose(cls) -> Array:
        """q0 [rad, m] (``q_start``, :func:`~bench.robots.arm.pose.start_pose`)."""
        info, prep = cls.inspect(), cls.prepared()
        lo, hi = cls.limits()
        locked = tuple(n for n, _ in prep.locked) if prep is not None else ()
        return start_pose(cls.name, cls.q_start, info.joints, list(zip(lo, hi, strict=True)),
                          locked)

    @classmethod
    def limits(cls) -> tuple[Array, Array]:
        """Joint limits for the trajectory: the file's ranges and ``q_limits``, the tighter."""
        info = cls.inspect()
        lo = np.array([a for a, _ in info.limits])
        hi = np.array([b for _, b in info.limits])
        if cls.q_limits is not None:
            extra = np.asarray(cls.q_limits, dtype=float)
            lo, hi = np.maximum(lo, extra[:, 0]), np.minimum(hi, extra[:, 1])
        return lo, hi

    @classmethod
    def velocity_limits(cls) -> Array:
        """|q̇| limit of the trajectory per joint [rad/s, m/s]."""
        info, prep = cls.inspect(), cls.prepared()
        if cls.qd_limit is None:
            stated = dict(prep.velocity) if prep is not None else {}
            return np.array([stated.get(j, 1.0 if k == "hinge" else 0.2)
                             for j, k in zip(info.joints, info.kinds, strict=True)])
        return _per_joint(cls.qd_limit, info.n, f"{cls.name} qd_limit")

    @classmethod
    def excitation(cls) -> SumOfSines:
        """The ``excitation`` trajectory (:func:`~bench.robots.arm.excitation.excitation`; built
        once per class)."""
        cached = cls.__dict__.get("_excitation_cache")
        if cached is None:
            info = cls.inspect()
            lo, hi = cls.limits()
            half = [cls.half_range[0] if k == "hinge" else cls.half_range[1] for k in info.kinds]
            cached = excitation(cls.name, cls.start_pose(), lo, hi, cls.velocity_limits(), half,
                                f_base=cls.f_base, harmonics=cls.harmonics, ramp=cls.ramp,
                                joints=info.joints)
            cls._excitation_cache = cached  # type: ignore[attr-defined]
        return cached

    # --- configuration -------------------------------------------------------------------------
    @property
    def has_friction(self) -> bool:
        """Whether the plant has joint friction (the file's or added)."""
        i = self.info
        return bool(any(i.damping) or any(i.frictionloss) or self._viscous.any()
                    or self._coulomb.any())

    @property
    def estimate_friction(self) -> bool:
        """Whether the controller model carries viscous and Coulomb columns."""
        ef = self.params.estimate_friction
        return self.has_friction if ef is None else bool(ef)

    @property
    def payload(self) -> float:
        """The plant's payload [kg]: ``<arm>.payload`` or, the same point mass, ``plant.payload``
        (:meth:`perturb` refuses both)."""
        return float(self.params.payload) or float(self.plant_scales.payload)

    def perturb(self, values: Mapping[str, Any]) -> ArmRobot:
        """See :meth:`Robot.perturb`; ``plant.payload`` is the arm's own payload (at
        ``payload_offset``), so it and ``<arm>.payload`` are not both set."""
        super().perturb(values)
        if self.params.payload > 0.0 and self.plant_scales.payload > 0.0:
            raise ConfigError(f"plant.payload and {self.name}.payload are both set: they are the "
                              f"same point mass on the end effector; set one")
        return self

    def plant_layout(self) -> PlantLayout:
        """``plant.mass``, ``plant.inertia``: one entry per joint's body (in joint order; a
        body fused by MuJoCo, e.g. the Panda's hand, scales with its link); ``plant.friction``,
        ``plant.damping``, ``plant.armature``: one per joint, of the plant's Coulomb friction
        (file + ``coulomb``), viscous friction (file + ``viscous``) and rotor inertia, where
        the run has any; ``plant.payload``: ``<arm>.payload``'s point mass."""
        i = self.info
        entries = {"mass": bodies(i.bodies, "mass"), "inertia": bodies(i.bodies, "inertia")}
        reasons = {"stiffness": "an arm has no springs (the consistency check refuses joint "
                                "stiffness)"}
        have = {"friction": (np.asarray(i.frictionloss) + self._coulomb, "frictionloss",
                             f"the run has no Coulomb friction (set {self.name}.coulomb)"),
                "damping": (np.asarray(i.damping) + self._viscous, "damping",
                            f"the run has no viscous friction (set {self.name}.viscous)"),
                "armature": (np.asarray(i.armature), "armature",
                             "the model file has no rotor inertia (armature)")}
        for key, (vals, attr, why) in have.items():
            if np.any(vals > 0.0):
                entries[key] = elements("joint", i.joints, attr)
            else:
                reasons[key] = why
        return PlantLayout(entries, payload_body=i.ee_body, payload_pos=self.edit().payload_pos,
                           reasons=reasons)

    def edit(self) -> ArmEdit:
        """The plant's edits of the file for this configuration."""
        p, i = self.params, self.info
        pos = np.asarray(i.ee_pos) + p.payload_offset * np.asarray(self.payload_axis, dtype=float)
        return ArmEdit(joints=i.joints, ee_body=i.ee_body, payload=self.payload,
                       payload_pos=(float(pos[0]), float(pos[1]), float(pos[2])),
                       viscous=tuple(self._viscous.tolist()),
                       coulomb=tuple(self._coulomb.tolist()), motor_lag=float(p.motor_lag),
                       torque_limits=self.torque_limits if limited(self.torque_limits) else (),
                       contacts=self.prepared() is None)

    # --- Robot ---------------------------------------------------------------------------------
    def plant(self) -> Plant:
        edit = chain(self.edit(), self.plant_edit(payload=False))  # the payload: ArmEdit's
        e = self.edit()
        return ArmPlant(self.name, self.info, self.physics_dt, edit, e.torque_limits,
                        lagged=e.motor_lag > 0.0)

    def model(self) -> BaseParameterModel:
        i = self.info
        return arm_model(i.model_file, i.gravity, i.joints, bool(self.params.model_armature),
                         self.estimate_friction, self.model_source)

    def standard_parameters(self, plant: bool = True) -> Array:
        """The standard parameters π of the model's columns: the plant's (file + payload +
        added friction, with the ``plant.*`` perturbation) or, with ``plant=False``, the nominal
        file's."""
        import pinocchio as pin

        model, i = self.model(), self.info
        vis, cou = np.asarray(i.damping), np.asarray(i.frictionloss)
        arm = np.asarray(i.armature)
        sc = self.plant_scales
        if plant:
            vis, cou = vis + self._viscous, cou + self._coulomb
            if not sc.nominal:
                vis, cou = vis * sc.scale("damping", i.n), cou * sc.scale("friction", i.n)
                arm = arm * sc.scale("armature", i.n)
        pi = model.standard_parameters(armature=arm.tolist(), viscous=vis.tolist(),
                                       coulomb=cou.tolist())
        if plant and not sc.nominal:
            pi = pi.copy()
            nominal = shared_model(i.scene_file, self.physics_dt, self.edit())
            d = inertial_delta(model.pmodel, nominal, self.plant_layout(), sc, payload=0.0)
            pi[: len(d)] += d
        if plant and self.payload > 0.0:
            pm = model.pmodel
            f = pm.frames[pm.getFrameId(i.ee_body, pin.BODY)]
            c_body = np.asarray(self.edit().payload_pos)
            c_joint = f.placement.rotation @ c_body + f.placement.translation
            j = int(f.parentJoint)
            pi = pi.copy()
            pi[10 * (j - 1): 10 * j] += pin.Inertia(self.payload, c_joint,
                                                    np.zeros((3, 3))).toDynamicParameters()
        return pi

    def theta_true(self) -> Array:
        """The plant's base parameters :math:`\\theta_b = K\\pi`, payload and added friction
        included (the values an adaptive law should converge to)."""
        return self.model().K @ self.standard_parameters(plant=True)

    def theta_nominal(self) -> Array:
        """The nominal file's base parameters (what the controller's model starts from)."""
        return self.model().K @ self.standard_parameters(plant=False)

    def H0(self) -> Array:
        """:math:`M(q_0)` of the nominal arm, rotor inertia included (also when the
        controller's model leaves it out: the design uses the arm's physical inertia)."""
        import pinocchio as pin

        model = arm_model(self.info.model_file, self.info.gravity, self.info.joints, True, False,
                          self.model_source)
        pm = model.pmodel
        H = pin.crba(pm, pm.createData(), model.to_pin_q(self.start_pose()))
        return np.triu(H) + np.triu(H, 1).T

    def gamma_inv(self, p: int) -> Array:
        """Default Γ⁻¹: diagonal, equalising the parameters' adaptation rates
        (:func:`~bench.robots.arm.gamma.default_gamma_inv` along the trajectory, the §5.3 design
        at ``omega_design``; computed once per class, trajectory and model columns). Other laws
        get the same Γ⁻¹."""
        key = (type(self), self.trajectory, bool(self.params.model_armature),
               self.estimate_friction, float(self.omega_design))
        g = _GAMMA.get(key)
        if g is None:
            g = _GAMMA[key] = default_gamma_inv(self.trajectories[self.trajectory],
                                                self.ramp + 1.0 / self.f_base, self.model(),
                                                self.H0(), float(self.omega_design))
        if p != len(g):
            raise ConfigError(f"robot {self.name!r}: Γ⁻¹ for {p} parameters asked, the model "
                              f"has {len(g)}")
        return g.copy()

    def divergence_bound(self) -> float:
        return float(self.divergence)


_GAMMA: dict[tuple[Any, ...], Array] = {}


def _per_joint(v: Any, n: int, label: str) -> Array:
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ConfigError(f"{label}: expected a number or {n} values (one per joint), got "
                          f"{a.size}")
    return a.copy()
