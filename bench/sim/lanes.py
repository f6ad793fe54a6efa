"""The plant side of the loop: one episode, or B episodes in lockstep (one lane each).

The sample step (:class:`bench.sim.stepper.Stepper`) is written once; what it does to the
plants goes through a :class:`Lanes` object: start the episodes (step 0), **read** their
true states (step 1), **measure and estimate** them (step 2), and **step the physics** with
the held input (step 6). :class:`OneLane` is a single episode (vectors, its own
:class:`~bench.sim.sensing.Sensing` chain, every MuJoCo warning its own);
:class:`ManyLanes` is a batch: one ``MjData`` per episode, the true states stacked
``(B, n)``, the encoders quantising the stacked positions and one observer stacked over the
episodes, each MuJoCo warning assigned to the episode whose call raised it.

Like the loop, the lanes do no I/O and never index the engine's arrays (the plants do).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import mujoco
import numpy as np

from bench.sim.divergence import engine_error, first_bad
from bench.sim.law import read_only
from bench.sim.plant import POOLS, JointPlant, Plant
from bench.sim.sensing import PositionSensor
from bench.sim.setup import LoopSetup, Setup, gives_acceleration
from benchcore.stacked import stack, take
from controllers.base import Array, Controller
from controllers.guard import check_initial_state


def start_episode(s: LoopSetup, ctrl: Controller | None, d: mujoco.MjData, rows: int,
                  records: tuple[Array, Array] | None = None) -> tuple[Array, Array, Array]:
    """Put the plant at the reference's start (offset by the setup's ``q0_offset``), start
    the observer, allocate ``rows`` rows of the plant's records (``records``: into these
    arrays) and build :math:`x_c(0)`.

    Returns:
        ``(q0, q̇0, x0)``: the plant's initial state (controller coordinates, copies) and the
        controller state :math:`x_c(0)` (for an external input one zero: the divergence
        check's reductions need a column).
    """
    plant, sensing, a = s.plant, s.sensing, s.ahead
    Rq, Rqd, _ = s.reference
    plant.reset(d, Rq[0] if s.q0_offset is None else Rq[0] + s.q0_offset, Rqd[0])
    if s.disturbance is not None:
        plant.disturb(d, s.disturbance)
    q0, qd0, _ = plant.read(d)
    q0, qd0 = q0.copy(), qd0.copy()
    x0 = np.zeros(1) if ctrl is None else check_initial_state(
        ctrl.initial_state(q0.copy(), qd0.copy(), Rq[a], Rqd[a]), ctrl.p, ctrl.n_extra(),
        str(getattr(ctrl, "label", None) or ctrl.name))
    if sensing is not None:
        sensing.sensor.reset()  # the noise streams start again
        sensing.reset(q0, qd0)
    plant.begin(d, rows, records)
    return q0, qd0, x0


class Lanes:
    """The plants of a loop: what the sample step does to them (see the module docstring).

    Attributes:
        shape: the leading shape of the stacked signals, ``()`` for one episode, ``(B,)``
            for a batch.
        setups: the episodes; ``controllers``: their laws (``None``: an external input).
        datas: one ``MjData`` per episode (from :meth:`start` on).
        msgs: each episode's MuJoCo warnings, or ``None`` when every warning of the run is
            the one episode's (the stepper's :attr:`~bench.sim.stepper.Stepper.warned`).
        read_acc: whether MuJoCo's q̈ is read.
        t_list: the times of the law's reference rows, :math:`t_{k+a}` [s].
        q0, qd0: one episode's initial plant state (controller coordinates; empty in a
            batch).
    """

    shape: tuple[int, ...] = ()
    msgs: list[list[str]] | None = None
    #: the running episodes' slots in the stacked records (0: the one episode's)
    rows: Any = 0
    #: step 1, ``read(k, acceleration)``: record the engine state of sample k, return the
    #: true ``(q, q̇, q̈ or None)``
    read: Callable[[int, bool], tuple[Array, Array, Array | None]]
    #: step 2, ``estimate(q, u)``: the measured positions' estimate ``(q̂, q̂̇)``, ``u`` the
    #: input held over the period (with sensing)
    estimate: Callable[[Array, Array], tuple[Array, Array]]
    #: the observer's acceleration estimate of the last :attr:`estimate` (with sensing)
    acceleration: Callable[[], Array]
    #: step 5, ``hold(u)``: hold the input ``u`` over the next period
    hold: Callable[[Array], None]
    #: step 6, ``step()``: step the physics over the period
    step: Callable[[], None]

    def __init__(self, setups: Sequence[LoopSetup], controllers: Sequence[Controller | None],
                 datas: list[mujoco.MjData], read_acc: bool) -> None:
        self.setups, self.controllers = list(setups), list(controllers)
        #: the running episodes (lane numbers, in lane order)
        self.act: Any = np.arange(len(self.setups))
        self.datas, self.read_acc = datas, read_acc
        self.t_list: list[float] = []
        self.q0 = self.qd0 = np.zeros(0)

    def start(self) -> list[Array]:
        """Start every episode (:func:`start_episode`); their :math:`x_c(0)`."""
        raise NotImplementedError

    def references(self, rows: Any) -> list[list[Array]]:
        """The law's reference ``(q_d, q̇_d, q̈_d)`` of :math:`t_{k+a}` as lists of rows (list
        indexing is the cheapest), of the running episodes ``rows``."""
        raise NotImplementedError

    def none_diverged(self, X: Array, TAU: Array, rows: Any, k0: int, k1: int) -> bool:
        """Whether surely no running episode diverged in ``[k0, k1)`` (False: look per
        episode)."""
        return False

    def keep(self, keep: Array, act: Array) -> None:
        """Go on with the running episodes ``act`` only, rows ``keep`` of the stacked ones."""


class OneLane(Lanes):
    """One episode: its plant's own calls, its own sensing chain.

    Args:
        setup: the episode.
        controller: its law, or ``None`` for an external input.
        data: the ``MjData`` to run in (``None``: the plant's shared one).
        needs_acceleration: whether the law reads MuJoCo's q̈.
    """

    def __init__(self, setup: LoopSetup, controller: Controller | None,
                 data: mujoco.MjData | None, needs_acceleration: bool) -> None:
        # MuJoCo's q̈ is read for a law that uses it: what gives_acceleration says without observer
        super().__init__([setup], [controller], [],
                         gives_acceleration(setup.acceleration, True, needs_acceleration))
        self._data = data

    def start(self) -> list[Array]:
        s = self.setups[0]
        plant, sensing = s.plant, s.sensing
        d = plant.data() if self._data is None else self._data
        self.datas = [d]
        # one more row: an observation after the last sample
        self.q0, self.qd0, x0 = start_episode(s, self.controllers[0], d, s.n_samples + 1)
        # what the loop binds once (attribute lookups are the cheapest)
        self.read = plant.sample
        self.hold = plant.apply
        self.step = plant.stepper(s.substeps)
        if sensing is not None:
            self._observe, self._measured = sensing.observe, plant.measured_positions
            self.acceleration = sensing.acceleration
        self.t_list = s.t[s.ahead:].tolist()
        return [x0]

    def references(self, rows: Any) -> list[list[Array]]:
        return [list(read_only(r[self.setups[0].ahead:])) for r in self.setups[0].reference]

    def estimate(self, Q: Array, u: Array) -> tuple[Array, Array]:
        """Step 2: the encoders measure the plant's positions, the observer estimates."""
        return self._observe(self._measured(), u)  # type: ignore[no-any-return]


def _datas(plants: Sequence[Plant]) -> list[mujoco.MjData]:
    """One ``MjData`` per plant, reset to the model's defaults (as :meth:`Plant.data`): kept
    per model for the batches of a thread (:class:`~bench.sim.plant.DataPools`; a batch
    owns them until the thread's next)."""
    pool = POOLS.datas
    out: list[mujoco.MjData] = []
    used: dict[int, int] = {}
    for p in plants:
        m, key = p.model, id(p.model)
        hit = pool.get(key)
        if hit is None or hit[0] is not m:
            if len(pool) > 32:
                pool.clear()
            hit = pool[key] = (m, [])
        i = used[key] = used.get(key, -1) + 1
        if i == len(hit[1]):
            hit[1].append(mujoco.MjData(m))
        d = hit[1][i]
        mujoco.mj_resetData(m, d)
        out.append(d)
    return out


def _reads_q(plant: Plant) -> bool:
    """Whether the plant's encoders measure its controller coordinates ``q`` as read."""
    cls = type(plant)
    return isinstance(plant, JointPlant) and cls.positions is Plant.positions and \
        cls.read is JointPlant.read


def _same_index(a: Any, b: Any) -> bool:
    if isinstance(a, slice) or isinstance(b, slice):
        return a == b
    return bool(np.array_equal(a, b))


class ManyLanes(Lanes):
    """B episodes of one law in lockstep (:mod:`bench.sim.batch`): lane ``b`` is episode
    ``b``; the stacked objects hold the rows of the running episodes (in lane order).

    Args:
        setups: the episodes (stackable, :func:`bench.sim.batch.why_not`).
        warned: the list MuJoCo's warnings of the whole batch go to.
    """

    def __init__(self, setups: Sequence[Setup], warned: list[str]) -> None:
        s0, plants = setups[0], [s.plant for s in setups]
        ctrls = [s.controller for s in setups]
        super().__init__(setups, ctrls, _datas(plants),
                         s0.acceleration == "engine" and ctrls[0].needs_acceleration)
        self.shape, self.warned = (len(setups),), warned
        self.msgs = []
        B, N, n = len(setups), max(s.n_samples for s in setups), s0.plant.n
        # direct plants of one layout record into stacked arrays (slot b: plant b's records,
        # contiguous as its own), and the batch reads q, q̇ of them all at once
        m0, d0 = plants[0].model, plants[0].direct
        self.direct = d0 if d0 is not None and not self.read_acc and all(
            p.direct is not None and _same_index(p.direct[0], d0[0]) and
            _same_index(p.direct[1], d0[1]) and p.model.nq == m0.nq and p.model.nv == m0.nv
            for p in plants) else None
        self.QPOS = np.zeros((B, N, m0.nq)) if self.direct is not None else None
        self.QVEL = np.zeros((B, N, m0.nv)) if self.direct is not None else None
        # what the law reads of them: views that refuse writes (bench/sim/law.py)
        self.QPOS_ro = None if self.QPOS is None else read_only(self.QPOS)
        self.QVEL_ro = None if self.QVEL is None else read_only(self.QVEL)
        a = s0.ahead
        self.R = [np.zeros((N, B, n)) for _ in range(3)]  # the reference of t_{k+a}
        self.R0 = np.zeros((N, B, n))  # q_d(t_k), for the divergence check
        for b, s in enumerate(setups):
            Nb = s.n_samples
            for R, r in zip(self.R, s.reference, strict=True):
                R[:Nb, b] = r[a:a + Nb]
            self.R0[:Nb, b] = s.reference[0][:Nb]
        self.t_list = max(setups, key=lambda s: s.n_samples).t[a:a + N].tolist()
        self.obs: Any = None

    def start(self) -> list[Array]:
        x0, warned = [], self.warned
        for b, (s, d) in enumerate(zip(self.setups, self.datas, strict=True)):  # as alone
            n0, Nb = len(warned), s.n_samples
            records = None if self.QPOS is None else \
                (self.QPOS[b, :Nb], self.QVEL[b, :Nb])  # type: ignore[index]
            x0.append(start_episode(s, self.controllers[b], d, Nb, records)[2])
            self.msgs.append(warned[n0:])  # type: ignore[union-attr]
        if self.setups[0].sensing is not None:
            self.obs = stack([s.sensing.observer for s in self.setups])  # type: ignore[union-attr]
        self.act = np.arange(len(self.setups))
        self._bind()
        return x0

    def references(self, rows: Any) -> list[list[Array]]:
        return [list(read_only(R)[:, rows]) for R in self.R]

    def keep(self, keep: Array, act: Array) -> None:
        if self.obs is not None:
            self.obs = take(self.obs, keep)
        self.act = act
        self._bind()

    def _bind(self) -> None:
        """Bind the per-episode callables of the running episodes :attr:`act`."""
        act = self.act
        sel = [self.setups[b] for b in act]
        self.rows: Any = slice(None) if len(act) == len(self.setups) else act
        self.samples = [s.plant.sample for s in sel]
        self.records = [s.plant.record for s in sel]
        self.applies = [s.plant.apply for s in sel]
        self.steps = [s.plant.stepper(s.substeps) for s in sel]
        self.positions = None if all(_reads_q(s.plant) for s in sel) else \
            [s.plant.measured_positions for s in sel]
        self.min_bound = min((s.divergence_bound for s in sel), default=0.0)
        if self.obs is not None:
            sensors = [s.sensing.sensor for s in sel]  # type: ignore[union-attr]
            plain = all(isinstance(p, PositionSensor) and
                        all(e.noise_std == 0.0 for e in p.encoders) for p in sensors)
            self.noisy = None if plain else [p.measure for p in sensors]
            quanta = [[e.quantum for e in p.encoders] for p in sensors] if plain else [[]]
            self.quantised = np.array([[qu is not None for qu in r] for r in quanta])
            self.quanta = np.array([[1.0 if qu is None else qu for qu in r] for r in quanta])
            self.every_axis_quantised = bool(self.quantised.all())

    def _warned_by(self, j: int, n0: int) -> None:
        """The messages from ``n0`` on were raised by running episode ``j``."""
        self.msgs[self.act[j]].extend(self.warned[n0:])  # type: ignore[index]

    def read(self, k: int, acc: bool) -> tuple[Array, Array, Array | None]:
        """Step 1 of sample ``k``: record every plant; the stacked true ``(q, q̇, q̈)``."""
        if self.direct is not None:  # no MuJoCo call, hence no warning
            for record in self.records:
                record(k)
            rows, qi, vi = self.rows, self.direct[0], self.direct[1]
            return self.QPOS_ro[rows, k][:, qi], self.QVEL_ro[rows, k][:, vi], None  # type: ignore[index]
        warned = self.warned
        n0 = len(warned)
        reads = []
        for j, sample in enumerate(self.samples):
            reads.append(sample(k, acc))
            if len(warned) != n0:
                self._warned_by(j, n0)
                n0 = len(warned)
        return np.array([r[0] for r in reads]), np.array([r[1] for r in reads]), \
            np.array([r[2] for r in reads]) if acc else None

    def estimate(self, Q: Array, u: Array) -> tuple[Array, Array]:
        """Step 2: the encoders' measurement of the stacked positions
        (``PositionSensor.measure``), the stacked observer's estimate."""
        P = Q if self.positions is None else np.array([f() for f in self.positions])
        if self.noisy is not None:  # per episode (the noise streams are the episodes')
            Y = np.array([m(p) for m, p in zip(self.noisy, P, strict=True)])
        elif self.every_axis_quantised:
            Y = np.round(P / self.quanta) * self.quanta
        else:
            Y = np.where(self.quantised, np.round(P / self.quanta) * self.quanta, P)
        return self.obs.advance(Y, u)  # type: ignore[no-any-return]

    def acceleration(self) -> Array:
        """The stacked observer's acceleration estimate."""
        return self.obs.acceleration()  # type: ignore[no-any-return]

    def hold(self, u: Array) -> None:
        """Step 5 of every running episode: hold its row of ``u`` (each MuJoCo warning goes to
        the episode whose call raised it, as in :meth:`step`)."""
        warned = self.warned
        n0 = len(warned)
        for j, (apply, uj) in enumerate(zip(self.applies, u, strict=True)):
            try:
                apply(uj)
            except mujoco.FatalError as exc:  # this episode ends at this sample
                warned.append(engine_error(exc))
            if len(warned) != n0:
                self._warned_by(j, n0)
                n0 = len(warned)

    def step(self) -> None:
        """Step 6 of every running episode: step its physics (a MuJoCo error of one episode's
        step, :func:`~bench.sim.divergence.engine_error`, ends that episode at this sample)."""
        warned = self.warned
        n0 = len(warned)
        for j, step in enumerate(self.steps):
            try:
                step()
            except mujoco.FatalError as exc:  # this episode ends at this sample
                warned.append(engine_error(exc))
            if len(warned) != n0:
                self._warned_by(j, n0)
                n0 = len(warned)

    def none_diverged(self, X: Array, TAU: Array, rows: Any, k0: int, k1: int) -> bool:
        """One call of :func:`~bench.sim.divergence.first_bad` on the records of all running
        episodes side by side: its row sums and maxima over the batch bound each episode's,
        so no hit for the batch (with the smallest bound) is no hit for any episode; a hit is
        looked up per episode."""
        if self.QPOS is None or self.direct is None:
            return False
        K = k1 - k0
        Xs = X[k0:k1 + 1, rows].reshape(K + 1, -1)
        Ts = TAU[k0:k1, rows].reshape(K, -1)
        Q = self.QPOS[rows, k0:k1][..., self.direct[0]].swapaxes(0, 1).reshape(K, -1)
        R = self.R0[k0:k1, rows].reshape(K, -1)
        return first_bad(Xs, Ts, Q, R, 0, K, self.min_bound) is None
