"""A plant: a MuJoCo model plus the map to the controller's coordinates.

Plants know nothing of controllers. The harness reads the true state through :meth:`Plant.read`
(controller coordinates, report order), writes the controller output through
:meth:`Plant.write`, and converts recorded engine trajectories to the report's error
coordinates with :meth:`Plant.report_coords` after the run (vectorised, off the hot path).
"""

from __future__ import annotations

import copy
import threading
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from bench.errors import ConfigError
from bench.sim.activation import corrected_steps, early_under_rk4, rk4_scale
from bench.sim.law import read_only
from bench.sim.models import INTEGRATORS, shared_model, with_integrator
from benchcore.indexing import as_slice

Array = NDArray[np.float64]



class DataPools(threading.local):
    """The reusable ``MjData`` of this thread, by model (the model is kept to check
    identity): ``data``, one per model (:meth:`Plant.data`); ``datas``, a list per model for a
    batch (:func:`bench.sim.lanes._datas`). Per thread, so that episodes run on several
    threads (``--scheduler threads``) never step one ``MjData`` at once."""

    def __init__(self) -> None:
        self.data: dict[int, tuple[mujoco.MjModel, mujoco.MjData]] = {}
        self.datas: dict[int, tuple[mujoco.MjModel, list[mujoco.MjData]]] = {}


#: this thread's reusable MjData
POOLS = DataPools()


class Plant(ABC):
    """Base class of the plants: a MuJoCo model and the map to controller coordinates.

    The loop talks to a plant only through :meth:`reset`, :meth:`sample` (record the engine
    state of a control sample and return the controller's view of it), :meth:`apply` (hold an
    input over the next control period) and :meth:`records` (the recorded trajectory); it never
    indexes the engine's arrays.

    Attributes:
        robot: robot name, e.g. ``"rt_robot"``.
        variant: variant name, e.g. ``"motor"``.
        scene: the scene file loaded.
        model: the compiled MuJoCo model.
        coords: controller coordinate names (report order).
        report_names: names of the report's error coordinates (e.g. ``("r", "phi")``).
        report_units: their SI units.
        input_units: the SI units of the controller's inputs τ (one per input).
    """

    robot: str = ""
    variant: str = ""
    coords: tuple[str, ...] = ()
    report_names: tuple[str, ...] = ()
    report_units: tuple[str, ...] = ()
    input_units: tuple[str, ...] = ()

    #: True when :meth:`update` must be called before every control period
    has_update: bool = False
    #: ``(qpos index, qvel index)`` when the controller coordinates are plain engine
    #: coordinates, ``q = qpos[i]``, ``q̇ = qvel[j]`` and the input is ``ctrl = u``: then
    #: :meth:`sample` returns views of the records and :meth:`apply` writes ``ctrl`` directly;
    #: None when :meth:`read` and :meth:`write` compute them
    direct: tuple[slice | NDArray[np.intp], slice | NDArray[np.intp]] | None = None
    #: the limits ``(lo, hi)`` per input (n × 2, ``±inf``: none) the plant applies to the
    #: commanded input; None: none (the seed robots, whose sources state none)
    input_limits: Array | None = None
    #: whether the input the plant applies can differ from the commanded one (limits, or
    #: actuator dynamics): then :meth:`stepper` reads MuJoCo's ``qfrc_actuator`` of the
    #: controller's dofs after every control period (:meth:`applied`); False: the applied
    #: input is the commanded one by construction, and nothing is read
    reads_applied: bool = False

    def __init__(
        self,
        scene: Path,
        physics_dt: float,
        edit: Callable[[mujoco.MjSpec], None] | None = None,
        private: bool = False,
        fixed_friction: bool = False,
    ) -> None:
        """Load the scene; ``private=True`` gives the plant its own copy of the model (for a
        plant that changes model parameters while it runs, see :meth:`update`);
        ``fixed_friction``: the friction's time constant is the scene's
        (:func:`~bench.sim.models.load_model`)."""
        self.scene = scene
        m = shared_model(scene, physics_dt, edit, fixed_friction)
        self.model = copy.copy(m) if private else m
        self._private = private

    #: views of the episode's arrays (of ``MjData`` or of the records), rebuilt on a copy
    _VIEWS = ("_qpos_live", "_qvel_live", "_ctrl_live", "_qpos_ro", "_qvel_ro", "_q_ro",
              "_qd_ro")

    def __getstate__(self) -> dict[str, object]:
        """A copy (``copy.deepcopy``, ``pickle``) holds the state without its views: a view
        copied would be an array of its own, no longer the copied ``MjData``'s (the copy
        would step without its input, and record stale states)."""
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        if "_qpos" in state:
            self._bind_views()

    def _bind_views(self) -> None:
        """The views of the episode's ``MjData`` and records (:meth:`begin`, a copy)."""
        d = self._d
        self._qpos_ro, self._qvel_ro = read_only(self._qpos), read_only(self._qvel)
        if self._q is not None:
            self._q_ro, self._qd_ro = read_only(self._q), read_only(self._qd)  # type: ignore[arg-type]
        self._qpos_live, self._qvel_live, self._ctrl_live = d.qpos, d.qvel, d.ctrl

    def data(self) -> mujoco.MjData:
        """An ``MjData`` for this plant's model, reset to the model's defaults.

        Allocating one costs ≈ 0.6 ms (MuJoCo's default arena), more than the rest of an
        episode's setup, so plants that share a model reuse one; :func:`mujoco.mj_resetData`
        returns it to the state of a fresh allocation. The caller owns it until its next
        call (episodes run one after the other in a thread).
        """
        key, pool = id(self.model), POOLS.data
        hit = pool.get(key)
        if hit is None or hit[0] is not self.model:
            hit = (self.model, mujoco.MjData(self.model))
            if len(pool) > 32:
                pool.clear()
            pool[key] = hit
        mujoco.mj_resetData(self.model, hit[1])
        return hit[1]

    def use_integrator(self, name: str | None) -> None:
        """Step the plant with MuJoCo's integrator ``name`` (a key of :data:`INTEGRATORS`;
        ``None``: the scene file's, as loaded).

        A shared model is read-only, so another integrator gets the plant a copy of the
        model, shared in turn by the plants of that model and integrator
        (:func:`~bench.sim.models.with_integrator`; a private model is changed in place). Call
        this before the episode's first :meth:`data`. Under ``rk4`` the copy also computes
        every force from the current activation (``actearly`` cleared,
        :mod:`bench.sim.activation`).

        Raises:
            ConfigError: an unknown integrator.
        """
        if name is None:
            return
        if name not in INTEGRATORS:
            raise ConfigError(f"integrator={name!r}: expected one of {', '.join(INTEGRATORS)}")
        want = INTEGRATORS[name]
        # under RK4 a force from the next activation (actearly) is a one-step lead: cleared
        early = early_under_rk4(self.model) if name == "rk4" else None
        if self.model.opt.integrator != want or (early is not None and early.any()):
            if not getattr(self, "_private", False):
                self.model = with_integrator(self.model, name)
                return
            self.model.opt.integrator = want
            if early is not None:
                self.model.actuator_actearly[early] = 0

    def physics(self, d: mujoco.MjData, nstep: int) -> Callable[[], None]:
        """The physics of one control period in ``d``: ``mj_step(m, d, nstep)``; under RK4
        with exactly integrated activations (a ``dcmotor``'s current, ``filterexact``), one
        step at a time with their RK4 update (:mod:`bench.sim.activation`). A plant with
        a force law MuJoCo lacks (panda-real's sigmoid friction, :mod:`bench.robots.panda_real`)
        overrides it to set that force before every physics step; :meth:`stepper` calls it."""
        scale = rk4_scale(self.model)
        if scale is not None:
            return corrected_steps(self.model, d, nstep, scale)
        return partial(mujoco.mj_step, self.model, d, nstep)

    def update(self, d: mujoco.MjData) -> None:
        """Refresh state-dependent model parameters (e.g. position-dependent friction)."""
        return None

    @property
    def n(self) -> int:
        """Number of controller coordinates."""
        return len(self.coords)

    # --- the loop's interface ---------------------------------------------------------------
    def begin(self, d: mujoco.MjData, n_samples: int,
              records: tuple[Array, Array] | None = None) -> None:
        """Allocate the records of an episode of ``n_samples`` control samples (``records``:
        record ``qpos`` and ``qvel`` into these ``n_samples × nq`` and ``× nv`` arrays
        instead, e.g. a batch's rows of its stacked records, :mod:`bench.sim.batch`)."""
        m = self.model
        self._d = d
        if records is None:
            records = (np.zeros((n_samples, m.nq)), np.zeros((n_samples, m.nv)))
        self._qpos, self._qvel = records
        self._q = self._qd = None
        # rows of periods the physics did not step (an episode's failing sample) stay nan
        self._applied = np.full((n_samples, self.n), np.nan) if self.reads_applied else None
        self._n_applied = 0
        if self.direct is None:
            self._q, self._qd = np.zeros((n_samples, self.n)), np.zeros((n_samples, self.n))
        # what the law reads are views of the records that refuse writes (bench/sim/law.py)
        self._bind_views()

    def sample(self, k: int, acceleration: bool) -> tuple[Array, Array, Array | None]:
        """Record the engine state of sample ``k``; return the true ``(q, q̇, q̈)``.

        ``q̈`` (at the sample, recomputed by ``mj_forward``) only when ``acceleration``, else
        None. For a direct plant ``q`` and ``q̇`` are views of the records (they never change
        afterwards); every array returned is read-only (the law's inputs, ``bench/sim/law.py``).
        """
        self._qpos[k], self._qvel[k] = self._qpos_live, self._qvel_live
        if acceleration:
            # q̈ at the sample (its left limit under the input held over the period that just
            # ended), not the last physics step's, which lags by one step and makes a law that
            # reads it converge only at first order in physics_dt (docs/convergence.md, "Tar");
            # mj_forward writes no state the next mj_step reads
            mujoco.mj_forward(self.model, self._d)
        direct = self.direct
        if direct is not None:
            qdd = read_only(self._d.qacc[direct[1]].copy()) if acceleration else None
            return self._qpos_ro[k][direct[0]], self._qvel_ro[k][direct[1]], qdd
        q, qd, qdd = self.read(self._d)
        self._q[k], self._qd[k] = q, qd  # type: ignore[index]
        return self._q_ro[k], self._qd_ro[k], (read_only(np.array(qdd)) if acceleration
                                               else None)

    def record(self, k: int) -> None:
        """Record the engine state of sample ``k`` without reading it (:meth:`sample` does
        both; a batch of direct plants reads its stacked records, :mod:`bench.sim.batch`)."""
        self._qpos[k], self._qvel[k] = self._qpos_live, self._qvel_live

    def apply(self, u: Array) -> None:
        """Hold the input ``u`` (controller coordinates) over the next control period."""
        if self.direct is not None:
            self._ctrl_live[:] = u
        else:
            self.write(self._d, u)
        if self.has_update:
            self.update(self._d)

    def stepper(self, substeps: int) -> Callable[[], None]:
        """Step 6 of the loop: ``substeps`` physics steps of the episode's data (after
        :meth:`begin`); for a plant that :attr:`reads_applied`, each call then records the
        generalised actuator force of the controller's dofs, MuJoCo's ``qfrc_actuator`` (that
        of the period's last physics step), as the period's applied input."""
        step = self.physics(self._d, substeps)
        if not self.reads_applied:
            return step  # the single loop's 8-ms path stays one C call
        return _StepAndRead(self, step, self._applied_dofs())

    def _applied_dofs(self) -> slice | NDArray[np.intp]:
        """The dofs whose actuator force is the applied input (a plant that reads it)."""
        if self.direct is None:
            raise NotImplementedError(f"{self.robot}: reads_applied needs a direct plant")
        return self.direct[1]

    def applied(self, k_end: int, u: Array) -> Array:
        """The input the plant applied over the periods ``0 .. k_end-1``, given the commanded
        ``u`` of those periods: ``u`` itself when it is so by construction (not
        :attr:`reads_applied`), else the recorded actuator forces (nan for a period the
        physics did not step)."""
        if self._applied is None:
            return u
        return self._applied[:k_end]

    def recorded_q(self, k0: int, k1: int) -> Array:
        """True positions ``q`` of the recorded samples ``k0 .. k1-1``."""
        if self.direct is not None:
            return self._qpos[k0:k1][:, self.direct[0]]
        return self._q[k0:k1]  # type: ignore[index]

    def records(self, k_end: int) -> tuple[Array, Array, Array, Array]:
        """``(qpos, qvel, q, q̇)`` of the samples ``0 .. k_end-1`` (engine and controller)."""
        qpos, qvel = self._qpos[:k_end], self._qvel[:k_end]
        if self.direct is not None:
            return qpos, qvel, qpos[:, self.direct[0]], qvel[:, self.direct[1]]
        return qpos, qvel, self._q[:k_end], self._qd[:k_end]  # type: ignore[index]

    # --- what each plant defines ----------------------------------------------------------------
    @abstractmethod
    def reset(self, d: mujoco.MjData, q0: Array, qd0: Array) -> None:
        """Put the plant at rest state ``(q0, qd0)`` given in controller coordinates."""

    @abstractmethod
    def read(self, d: mujoco.MjData) -> tuple[Array, Array, Array]:
        """True ``(q, q̇, q̈)`` in controller coordinates (``d.qacc`` as the data holds it)."""

    @abstractmethod
    def write(self, d: mujoco.MjData, u: Array) -> None:
        """Apply the controller output ``u`` (controller coordinates) as ``d.ctrl``."""

    def disturb(self, d: mujoco.MjData, f: Array) -> None:
        """Apply a constant external generalised force ``f`` (controller coordinates)."""
        raise NotImplementedError(f"{self.robot} has no disturbance input")

    def positions(self, d: mujoco.MjData) -> Array:
        """Positions seen by the encoders (controller coordinates); default: true q."""
        return self.read(d)[0]

    def measured_positions(self) -> Array:
        """:meth:`positions` of the episode's current state (for the encoders)."""
        return self.positions(self._d)

    @abstractmethod
    def report_coords(self, qpos: Array, qvel: Array) -> Array:
        """The report's error coordinates from recorded engine states (T × nq) -> (T × k)."""


class _StepAndRead:
    """Step 6 of a plant that reads its applied input (:meth:`Plant.stepper`); an object
    rather than a closure, so that a copy of a running episode steps its own plant."""

    def __init__(self, plant: Plant, step: Callable[[], None],
                 dofs: slice | NDArray[np.intp]) -> None:
        self.plant, self.step, self.dofs = plant, step, dofs

    def __call__(self) -> None:
        p = self.plant
        self.step()
        p._applied[p._n_applied] = p._d.qfrc_actuator[self.dofs]  # type: ignore[index]
        p._n_applied += 1


class JointPlant(Plant):
    """A plant whose controller coordinates are engine joints: ``q = qpos[i]``,
    ``q̇ = qvel[j]``, ``ctrl = τ`` with the actuators declared in coordinate order.

    A subclass calls :meth:`bind` with the joints' ``qpos`` and ``dof`` addresses (in
    controller order) after loading its model.
    """

    def bind(self, qpos_adr: Sequence[int], dof_adr: Sequence[int]) -> None:
        """Set the joints the controller coordinates are (a direct plant)."""
        self._qi = np.array(qpos_adr)
        self._vi = np.array(dof_adr)
        self.direct = (as_slice(self._qi), as_slice(self._vi))

    def reset(self, d: mujoco.MjData, q0: Array, qd0: Array) -> None:
        mujoco.mj_resetData(self.model, d)
        d.qpos[self._qi] = q0
        d.qvel[self._vi] = qd0
        mujoco.mj_forward(self.model, d)

    def read(self, d: mujoco.MjData) -> tuple[Array, Array, Array]:
        return d.qpos[self._qi], d.qvel[self._vi], d.qacc[self._vi]

    def write(self, d: mujoco.MjData, u: Array) -> None:
        d.ctrl[:] = u  # the actuators are declared in controller order

    def disturb(self, d: mujoco.MjData, f: Array) -> None:
        d.qfrc_applied[self._vi] = f  # a constant external generalised force

    def report_coords(self, qpos: Array, qvel: Array) -> Array:
        return qpos[:, self._qi]
