"""panda-real: the Panda Gaz et al. identified on a real robot as the plant, the vendor's
model in every controller.

**The plant** is ``mjcf/panda_real/`` (kinematics from the modified-DH table, the identified
masses, centres of mass and inertias, no rotor inertia; the numbers and their sources:
``mjcf/panda_real/README.md``) plus Table I's sigmoid joint friction
(:func:`~bench.robots.panda_real_data.friction_torque`). MuJoCo has no such friction law, so
:class:`PandaRealPlant` applies it as a generalised force: before **every physics step** (not
once per control period) it sets

.. math::

    \\texttt{qfrc\\_applied} = -\\tau_f(\\dot q_k) \\; (+ \\text{a run's constant disturbance}),

with :math:`\\dot q_k` the velocity at the start of the step, then calls ``mj_step`` once
(:meth:`PandaRealPlant.physics`, the hook of :meth:`bench.sim.plant.Plant.physics`). It is an
explicit evaluation: the sigmoid's largest slope :math:`\\varphi_1\\varphi_2/4` (1.98 N m s/rad,
joint 2) over the smallest joint inertia along the runs gives a friction time constant well
above the 1-ms step (README: the step-halving check). Joint ranges and the datasheet torque
limits (87 / 12 N m, MuJoCo's ``actuatorfrcrange``) are the plant's.

**The controllers' model** is the vendor's: the ``panda`` robot's URDF
(:mod:`bench.robots.panda`, example-robot-data's franka_description, cleaned by
:mod:`bench.robots.panda_files`), in the same frames (the URDF's joint origins are the
modified-DH rows, checked by the tests), without rotor-inertia columns and, unless
``estimate_friction``, without friction columns. Its base parameters
:math:`\\theta_b = K\\pi` (the vendor model's :math:`K`) give the estimates' start
(``theta0_fraction`` × :meth:`PandaReal.theta_nominal`) and the truth
(:meth:`PandaReal.theta_true`: :math:`K` times the table's standard parameters; the friction
columns' truth is viscous 0 and the symmetric Coulomb level φ1/2,
:func:`~bench.robots.panda_real_data.equivalent_coulomb`, the sigmoid itself has no column).
``panda_real.controller_model = "true"`` starts every law (and computed torque) from the
truth instead: the reference "computed torque with the true model". The gains are designed on
the vendor model in both (:meth:`PandaReal.H0`), so such runs differ only in θ̂(0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco
import numpy as np

from bench.errors import ConfigError
from bench.robots.arm.plant import ArmPlant
from bench.robots.base import ChapterNote, Declaration, ScenarioDecl
from bench.robots.panda_files import available as vendor_available
from bench.robots.panda_real_data import (
    GAZ_DURATION,
    GAZ_PERIOD,
    PANDA_REAL_DIR,
    PICK_PLACE_DURATION,
    friction_params,
    gaz_excitation,
    pick_place,
    sigmoid_friction,
)
from bench.robots.trajectories import Array, Trajectory

JOINTS = tuple(f"joint{i}" for i in range(1, 8))
CHAPTER = "panda-real"
SECTION = "beyond the sources: panda-real (Gaz et al. 2019)"
#: the scenarios' durations [s]: the paper's 21 s of Table II; one pick-and-place cycle
DURATION = {"gaz_excitation": GAZ_DURATION, "pick_place": PICK_PLACE_DURATION}




class PandaRealPlant(ArmPlant):
    """The panda-real arm in MuJoCo with Table I's friction applied before every physics
    step (module docstring); ``friction=False``: the rigid body alone."""

    def __init__(self, *args: Any, friction: bool = True, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p1, p2, p3 = friction_params()
        self.friction = friction
        self._fric = (p1, p2, p3)
        self._dist = np.zeros(len(self.coords))

    def friction_force(self, qd: Array) -> Array:
        """The friction's generalised force on the joints, −τ_f(q̇) [N m] (0 without)."""
        if not self.friction:
            return np.zeros(len(self.coords))
        return -sigmoid_friction(np.asarray(qd, dtype=float), *self._fric)

    def _set_force(self, d: mujoco.MjData) -> None:
        d.qfrc_applied[self._vi] = self._dist + self.friction_force(d.qvel[self._vi])

    def reset(self, d: mujoco.MjData, q0: Array, qd0: Array) -> None:
        self._dist[:] = 0.0
        super().reset(d, q0, qd0)
        self._set_force(d)
        mujoco.mj_forward(self.model, d)

    def disturb(self, d: mujoco.MjData, f: Array) -> None:
        self._dist[:] = np.asarray(f, dtype=float)
        self._set_force(d)

    def sample(self, k: int, acceleration: bool) -> tuple[Array, Array, Array | None]:
        """:meth:`bench.sim.plant.Plant.sample`, with the friction force set for the sample's
        velocity before its ``mj_forward``: after :meth:`physics` the data holds the force of
        the last step's start, so q̈ at the sample would carry τ_f of a velocity one step old
        (the force set here is overwritten before the next step, the trajectory is unchanged)."""
        if acceleration:
            self._set_force(self._d)
        return super().sample(k, acceleration)

    def physics(self, d: mujoco.MjData, nstep: int) -> Any:
        """``nstep`` physics steps, the friction force set before each."""
        m, vi, dist = self.model, self._vi, self._dist
        step, qvel, qfrc = mujoco.mj_step, d.qvel, d.qfrc_applied
        if not self.friction:
            return lambda: step(m, d, nstep)
        p1, p2, p3 = self._fric

        def run() -> None:
            for _ in range(nstep):
                qfrc[vi] = dist - sigmoid_friction(qvel[vi], p1, p2, p3)
                step(m, d)

        return run


#: the chapter's paragraph
NOTE = ChapterNote(CHAPTER, """Not from the sources: the situation adaptive control exists for. The
plant is panda-real, the Franka Panda whose dynamics Gaz et al. (RA-L 2019) identified on a real
robot (their feasible link parameters and their sigmoid joint friction, applied before every
physics step; mjcf/panda_real/README.md); every controller's model and initial estimates are the
vendor's (franka_description's URDF, the panda robot's model). In this repository that URDF
carries the same seven links' inertials as Gaz et al.'s table (example-robot-data copied
them), plus the Franka Hand (0.73 kg and two 0.015-kg fingers on link 7) that panda-real does
not carry, and no friction: the vendor-model error here is the hand the controller expects and
the friction it does not. Runs: the paper's exciting trajectory (Table II, 21 s) and a 7-s
pick-and-place cycle, at 1 ms and 8 ms, without and (-friction) with viscous + Coulomb columns;
-true runs start every law from the truth (computed torque with the true model). Gains: the
arms chapter's rule (§5.3, ω0 = 2π·2 rad/s at 1 ms, 2π·1 rad/s at 8 ms, β = 1) on the vendor
model's H(q0), the same in every run.""")


#: the laws the benchmark runs this chapter's scenarios with: the three its claims compare
#: (A7-A10). A 21-s run of the 7-joint arm at 1 ms takes 10-25 s, so every registered law on
#: all 14 scenarios would add about half an hour to ``make bench``; ``run --controller`` runs
#: any other law on them.
CONTROLLERS = ("computed_torque", "kelly", "slotine_li")


def panda_real_scenarios() -> list[ScenarioDecl]:
    """The ``panda-real-*`` scenarios (empty without the vendor model's package): per
    trajectory (``excitation``: Table II; ``pickplace``), control period (1 ms, ``-8ms``) and
    model (vendor; ``-friction``: with friction columns; ``-true``: started from the truth)."""
    if not vendor_available():
        return []
    from bench.robots.puma560 import OMEGA

    out: list[ScenarioDecl] = []
    for traj, key in (("gaz_excitation", "excitation"), ("pick_place", "pickplace")):
        for model, mkey, mcfg in (("vendor model", "", {}),
                                  ("vendor model with viscous + Coulomb columns", "-friction",
                                   {"panda_real.estimate_friction": True}),
                                  ("the true model with friction columns (reference)", "-true",
                                   {"panda_real.controller_model": "true",
                                    "panda_real.estimate_friction": True})):
            for ts, suffix in ((0.001, ""), (0.008, "-8ms")):
                w = OMEGA[ts]
                config = {"robot": "panda_real", "trajectory": traj,
                          "duration": DURATION[traj], "physics_dt": 0.001,
                          "control_period": ts, "omega0": [w] * 7, "beta": 1.0,
                          "theta0_fraction": 1.0, **mcfg}
                desc = (f"panda-real plant, {model}; {traj}; T_s = {ts * 1e3:g} ms, "
                        f"ω0 = 2π·{w / (2 * math.pi):g} rad/s")
                name = f"panda-real-{key}{mkey}{suffix}"
                out.append(ScenarioDecl(name, SECTION, (), desc, CHAPTER, config,
                                        controllers=CONTROLLERS))
                if not mkey and ts == 0.001:  # for A7, as puma-payload-fixed for A4
                    out.append(ScenarioDecl(name.replace(key, f"{key}-fixed", 1), SECTION, (),
                                            desc + "; adaptation off", CHAPTER,
                                            {**config, "adapt": False},
                                            controllers=CONTROLLERS))
    out.append(gaz_log_scenario())
    return out


#: the built-in identification log: computed torque with the vendor model (friction
#: columns at 0, i.e. no friction compensation) on Table II's trajectory for its 21 s at 1 ms
GAZ_LOG = "panda-gaz-excitation"


def gaz_log_scenario() -> ScenarioDecl:
    """:data:`GAZ_LOG`: the run whose stored ``t, q, qd, tau`` is a simulated log of
    panda-real on Gaz et al.'s exciting trajectory (``run panda-gaz-excitation --save
    log.npz``, then ``identify log.npz --robot panda_real``; the study
    ``I-identify-panda-real`` adds the sensor noise). The controller's model has the friction
    columns, so an identification from it is a ``theta0`` of the ``-friction`` scenarios."""
    from bench.robots.puma560 import OMEGA

    w = OMEGA[0.001]
    config = {"robot": "panda_real", "trajectory": "gaz_excitation", "duration": GAZ_DURATION,
              "physics_dt": 0.001, "control_period": 0.001, "omega0": [w] * 7, "beta": 1.0,
              "theta0_fraction": 1.0, "panda_real.estimate_friction": True}
    return ScenarioDecl(GAZ_LOG, SECTION, (), "identification log: panda-real plant, computed "
                        "torque with the vendor model (friction columns at 0); gaz_excitation "
                        "(Table II), 21 s, T_s = 1 ms", CHAPTER, config,
                        controllers=("computed_torque",))


__all__ = ["CHAPTER", "GAZ_LOG", "JOINTS", "NOTE", "gaz_excitation", "panda_real_scenarios", "pick_place"]

if vendor_available():
    from bench.robots.arm.check import arm_model
    from bench.robots.arm.gamma import default_gamma_inv
    from bench.robots.arm.params import ArmParams
    from bench.robots.arm.robot import ArmRobot
    from bench.robots.base import register_robot
    from bench.robots.panda_files import JOINTS as VENDOR_JOINTS
    from bench.robots.panda_files import model_files as vendor_files
    from bench.robots.panda_real_data import equivalent_coulomb
    from bench.robots.perturbation import KEYS, PlantLayout
    from bench.robots.puma560 import OMEGA as _OMEGA
    from benchcore.params import param
    from dynamics.base_model import BaseParameterModel

    @dataclass(frozen=True)
    class PandaRealParams(ArmParams):
        """panda-real's configuration keys (``panda_real.controller_model`` ...)."""

        owner: ClassVar[str] = "panda_real"
        model_armature: bool = param(False, doc="controller model has the rotor-inertia "
                                                "columns (neither model has rotor inertia)")
        controller_model: str = param("vendor", kind="str", choices=("vendor", "true"),
                                      doc="what θ̂(0) and computed torque's model are: the "
                                          "vendor URDF's base parameters or the plant's (true)")
        friction: bool = param(True, doc="the plant has Table I's sigmoid joint friction")

    @register_robot("panda_real")
    class PandaReal(ArmRobot):
        """panda-real (Gaz et al. 2019) as the plant, the vendor URDF as the model."""

        Params = PandaRealParams
        model_file = PANDA_REAL_DIR / "panda_real.xml"
        scene_file = PANDA_REAL_DIR / "scene.xml"
        joints = JOINTS
        omega_design = _OMEGA[0.001]
        listing_rank = 3  # after the Panda

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            if self.params.payload > 0.0:
                raise ConfigError("panda_real.payload: panda-real has no payload (the vendor "
                                  "model's hand is its mismatch); use the panda robot")

        @classmethod
        def declarations(cls) -> tuple[Declaration, ...]:
            """The chapter's note and :func:`panda_real_scenarios`."""
            return (NOTE, *panda_real_scenarios())

        def plant_layout(self) -> PlantLayout:
            """Nothing to perturb: the plant is the published identification (every
            ``plant.*`` key refused)."""
            return PlantLayout(reasons=dict.fromkeys(
                KEYS, "panda-real is the published identification (Gaz et al. 2019); its "
                      "mismatch is the vendor model's"))

        @property
        def has_friction(self) -> bool:
            return bool(self.params.friction) or super().has_friction

        @property
        def estimate_friction(self) -> bool:
            """Friction columns only when asked (``estimate_friction``; default none: the
            vendor model has no friction), whatever the plant's friction."""
            return bool(self.params.estimate_friction)

        def plant(self) -> PandaRealPlant:
            return PandaRealPlant(self.name, self.info, self.physics_dt, self.edit(),
                                  friction=bool(self.params.friction))

        def model(self) -> BaseParameterModel:
            """The vendor URDF's base-parameter model (the ``panda`` robot's parse)."""
            urdf, _ = vendor_files()
            return arm_model(urdf.resolve(), self.info.gravity, VENDOR_JOINTS,
                             bool(self.params.model_armature), self.estimate_friction,
                             "pinocchio")

        def true_model(self) -> BaseParameterModel:
            """panda-real's own base-parameter model (its frames are the vendor's)."""
            i = self.info
            return arm_model(i.model_file, i.gravity, i.joints, False, False, "mujoco")

        def standard_parameters(self, plant: bool = True) -> Array:
            """π in the vendor model's columns: the plant's (the table's inertials, the
            friction columns' φ1/2 plus ``coulomb`` and ``viscous``) or, with ``plant=False``,
            the vendor URDF's (no friction)."""
            model, n = self.model(), self.info.n
            if not plant:
                return model.standard_parameters(armature=0.0, viscous=0.0, coulomb=0.0)
            cou = self._coulomb + (equivalent_coulomb() if self.params.friction else 0.0)
            pi = model.standard_parameters(armature=0.0, viscous=self._viscous.tolist(),
                                           coulomb=cou.tolist()).copy()
            pi[: 10 * n] = self.true_model().standard_parameters()[: 10 * n]
            return pi

        def theta_nominal(self) -> Array:
            """θ̂(0)'s basis: the vendor's base parameters, or the truth
            (``controller_model = "true"``)."""
            if self.params.controller_model == "true":
                return self.theta_true()
            return self.model().K @ self.standard_parameters(plant=False)

        def start_q(self) -> Array:
            """The trajectory's q_d(0) [rad]."""
            return self.reference(np.zeros(1))[0][0]

        def H0(self) -> Array:
            """M(q_d(0)) of the vendor model (the design's inertia, the same for every run)."""
            import pinocchio as pin

            pm = self.model().pmodel
            H = pin.crba(pm, pm.createData(), self.model().to_pin_q(self.start_q()))
            return np.triu(H) + np.triu(H, 1).T

        def gamma_inv(self, p: int) -> Array:
            """:func:`~bench.robots.arm.gamma.default_gamma_inv` on the vendor model over one
            period of the **exciting** trajectory (Table II, with H at its start), whatever
            the run's trajectory: the pick-and-place path does not move joints 3 and 5, so a
            rule averaged over it would give the parameters it does not excite a gain
            ~1e12 times the others' (Jacobi's D_ii → 0); designed on the excitation they
            adapt at the excitation's rate, slowly where the path excites them little."""
            key = (self.estimate_friction, bool(self.params.model_armature))
            g = _GAMMA.get(key)
            if g is None:
                import pinocchio as pin

                model = self.model()
                q0 = model.to_pin_q(gaz_excitation(np.zeros(1))[0][0])
                H = pin.crba(model.pmodel, model.pmodel.createData(), q0)
                g = _GAMMA[key] = default_gamma_inv(
                    gaz_excitation, GAZ_PERIOD, model, np.triu(H) + np.triu(H, 1).T,
                    float(self.omega_design))
            if p != len(g):
                raise ConfigError(f"robot panda_real: Γ⁻¹ for {p} parameters asked, the model "
                                  f"has {len(g)}")
            return g.copy()

    _GAMMA: dict[tuple[Any, ...], Array] = {}
    _TRAJ: dict[str, Trajectory] = {"gaz_excitation": gaz_excitation, "pick_place": pick_place}
    PandaReal.trajectories = _TRAJ

    __all__ += ["PandaReal", "PandaRealParams", "PandaRealPlant"]
