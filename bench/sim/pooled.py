"""A batch's physics on MuJoCo's thread pool: :class:`PooledLanes`, one ``mujoco.batch.Batch``.

:class:`~bench.sim.lanes.ManyLanes` steps B ``MjData`` one after the other from Python (one
``mj_step`` call, one record copy and one input write per episode and sample).
:class:`PooledLanes` holds the B simulations in one ``mujoco.batch.Batch`` (MuJoCo ≥ 4.0) and
does each of these once per sample for the whole batch: the input is written into the
batch's ``(B, nu)`` ``ctrl`` rows, one ``Batch.step`` advances every running episode on
``threads`` threads (the GIL released), and the positions and velocities are recorded from
its ``(B, nq)`` and ``(B, nv)`` rows into the stacked records.

**Bit for bit as alone.** Each episode starts exactly as :func:`~bench.sim.lanes.start_episode`
starts it alone (in its own ``MjData``: reset, initial state, disturbance, ``mj_forward``); its
integration state (``mjSTATE_INTEGRATION``: everything ``mj_step`` reads of ``MjData``,
controls and applied forces included) is then copied into its row of the batch. MuJoCo steps a
row as ``mj_step`` steps an ``MjData`` holding that state, at any thread count, so every
record equals the single loop's; tests/test_sim_pooled.py checks it with 1 and 2 threads.
Episodes on different models of one layout (a perturbation's masses, payloads, friction: one
model each, :mod:`bench.robots.perturbation`) run on their own models through
``Batch.set_models``; the batch never copies a model, so it always steps the episodes' own.

**Warnings.** MuJoCo prints a warning kind only the first time an ``MjData`` raises it, and
the batch's threads may print several episodes' messages in any order. So after a step that
warned, the messages of that call are dropped and each episode whose warning counters rose
(in lane order) replays its step alone in its own ``MjData``, from its state before the step
(kept each sample: one copy of the ``(B, nstate)`` rows): its messages, its counters
(:func:`~bench.sim.divergence.warning_reason`) and its state are the single loop's. An engine
error (``mujoco.batch.SimulationError``: those episodes kept their state) is replayed the same
way, so that it raises the ``mujoco.FatalError`` the single loop raises.

Where it applies (:func:`why_not_pooled`): every plant direct (``q = qpos[i]``, ``ctrl = u``,
MuJoCo's q̈ not read), stepped by plain ``mj_step`` (no force law of its own, no model update
between periods, no applied-input read), its encoders measuring ``q``; otherwise the batch
keeps :class:`~bench.sim.lanes.ManyLanes`. Under RK4 with exactly integrated activations (the
DC motor's current, :mod:`bench.sim.activation`) the batch steps one physics step per call
and rescales the activation increments of the running rows after each, as the single loop
does after each ``mj_step``; the batch's models must then agree on which activations.
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence

import mujoco
import mujoco.batch
import numpy as np
from numpy.typing import NDArray

from bench.errors import OutOfRangeError
from bench.sim.activation import rk4_scale
from bench.sim.divergence import batch_stepping, engine_error
from bench.sim.lanes import ManyLanes, _reads_q
from bench.sim.plant import Plant
from bench.sim.setup import Setup
from controllers.base import Array

#: the batch's threads by default. Measured on the 2-core machine while other jobs loaded it:
#: at load average ≈ 5, one 1-ms ``Batch.step`` of 32 RT-robot episodes cost 3.2–4.8 µs per
#: episode-step on 1 thread against 7.2–11.8 µs on 2 (a second thread waits for a busy core);
#: in ``make perf`` at load ≈ 17, whole 1-s batches of 32 per episode over the floor: ideal
#: Kelly 1.74 (1 thread) / 2.04 (2), Slotine-Li 1.34 / 1.79, Kalman + Kelly 2.16 / 1.97. So 1;
#: ``simulate_batch(setups, threads=2)`` on an idle machine
THREADS = 1

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def why_not_pooled(lanes: ManyLanes) -> str | None:
    """Why the batch ``lanes`` cannot step on a ``mujoco.batch.Batch``, or ``None``."""
    if lanes.direct is None:
        return "a plant reads more than its qpos and qvel (or MuJoCo's q̈ is read)"
    for s in lanes.setups:
        p = s.plant
        if type(p).physics is not Plant.physics or p.has_update or p.reads_applied:
            return f"{p.robot}: a physics step of its own"
        if p.model.nu != p.n:
            return f"{p.robot}: ctrl is not the controller's input"
        if s.sensing is not None and not _reads_q(p):
            return f"{p.robot}: the encoders measure other positions than q"
    return None


def pooled_lanes(setups: Sequence[Setup], warned: list[str], threads: int | None) -> ManyLanes:
    """The lanes of a batch: :class:`PooledLanes` on ``threads`` threads where they apply
    (:func:`why_not_pooled`, and the models share one layout), else
    :class:`~bench.sim.lanes.ManyLanes`; ``threads=None``: ``ManyLanes`` always.

    Raises:
        OutOfRangeError: ``threads`` < 1.
    """
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise OutOfRangeError("threads", threads, "an integer >= 1 (or None: no thread pool)")
    lanes = ManyLanes(setups, warned)
    if threads is None or why_not_pooled(lanes) is not None:
        return lanes
    models = [s.plant.model for s in setups]
    agree, scale = _stacked_scale(models)
    if not agree:
        return lanes
    pool = mujoco.batch.Batch(models[0], len(models), nthread=threads)
    try:  # refuses models whose MjData layout differs (a payload's extra body)
        pool.set_models(models[0] if all(m is models[0] for m in models) else models)
    except (mujoco.FatalError, ValueError):
        return lanes
    return PooledLanes.over(lanes, pool, scale)


#: the batch's RK4 activation correction: act indices, and factors per episode ``(B, k)``
Scale = tuple[NDArray[np.intp], Array]


def _stacked_scale(models: list[mujoco.MjModel]) -> tuple[bool, Scale | None]:
    """The RK4 activation correction of the batch (:func:`bench.sim.activation.rk4_scale`)
    stacked over its models: ``(True, None)`` when no model needs one, ``(True, (act
    indices, (B, k) factors))`` when all need it for the same activations, ``(False, None)``
    when they disagree (the batch then keeps the MjData loop)."""
    scales = [rk4_scale(m) for m in models]
    if all(sc is None for sc in scales):
        return True, None
    got = [sc for sc in scales if sc is not None]
    if len(got) < len(scales) or any(not np.array_equal(sc[0], got[0][0]) for sc in got):
        return False, None
    return True, (got[0][0], np.stack([sc[1] for sc in got]))


class PooledLanes(ManyLanes):
    """B episodes in lockstep whose physics is one ``mujoco.batch.Batch`` (module docstring):
    :meth:`over` a batch's :class:`~bench.sim.lanes.ManyLanes` (not yet started) for which
    :func:`why_not_pooled` is ``None``."""

    pool: mujoco.batch.Batch
    models: list[mujoco.MjModel]
    substeps: int
    scale: Scale | None = None
    ids: Array | None = None

    @classmethod
    def over(cls, lanes: ManyLanes, pool: mujoco.batch.Batch,
             scale: Scale | None = None) -> PooledLanes:
        """The lanes of ``lanes`` (their records, references and ``MjData``, taken over) on
        ``pool``, a batch of ``len(lanes.setups)`` simulations on the episodes' models;
        ``scale``: their stacked RK4 activation correction (:func:`_stacked_scale`)."""
        run = cls.__new__(cls)
        run.__dict__.update(lanes.__dict__)
        run.pool = pool
        run.models = [s.plant.model for s in lanes.setups]
        run.substeps = lanes.setups[0].substeps
        run.scale = scale
        return run

    def start(self) -> list[Array]:
        x0 = super().start()  # every episode started as alone, in its own MjData
        pool = self.pool
        pool.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)  # warning counters at zero
        state = self._state = pool.state
        for b, (m, d) in enumerate(zip(self.models, self.datas, strict=True)):
            mujoco.mj_getState(m, d, state[b], _STATE)
        self._prev = np.empty_like(state)
        self._counts = pool.warning[..., 1]  # (B, mjNWARNING): each kind's count
        self._qpos, self._qvel = pool.bind("qpos"), pool.bind("qvel")
        self._ctrl = pool.bind("ctrl")
        self._activation = pool.bind("act") if self.scale is not None else None
        return x0

    def _bind(self) -> None:
        super()._bind()
        act = self.act
        self.ids = None if len(act) == len(self.setups) else np.asarray(act, dtype=np.intp)

    def read(self, k: int, acc: bool) -> tuple[Array, Array, Array | None]:
        """Step 1 of sample ``k``: the running rows of the batch into the stacked records; the
        stacked true ``(q, q̇)`` (views of the records, as :class:`ManyLanes`)."""
        ids, rows = self.ids, self.rows
        if ids is None:
            self.QPOS[:, k], self.QVEL[:, k] = self._qpos, self._qvel  # type: ignore[index]
        else:
            self.QPOS[ids, k], self.QVEL[ids, k] = self._qpos[ids], self._qvel[ids]  # type: ignore[index]
        qi, vi = self.direct  # type: ignore[misc]
        return self.QPOS_ro[rows, k][:, qi], self.QVEL_ro[rows, k][:, vi], None  # type: ignore[index]

    def hold(self, u: Array) -> None:
        """Step 5: the running episodes' inputs into their ``ctrl`` rows (no MuJoCo call)."""
        if self.ids is None:
            self._ctrl[:] = u
        else:
            self._ctrl[self.ids] = u

    def step(self) -> None:
        """Step 6: one ``Batch.step`` of the running episodes; a warning or an engine error
        is replayed per episode (module docstring)."""
        warned, ids = self.warned, self.ids
        n0 = len(warned)
        np.copyto(self._prev, self._state)
        failed: list[int] = []
        stepping = batch_stepping(warned) if self.pool.nthread > 1 \
            else contextlib.nullcontext()  # its workers' messages (bench.sim.divergence)
        with stepping:
            if self.scale is None:
                try:
                    self.pool.step(ids, nstep=self.substeps)
                except mujoco.batch.SimulationError as exc:  # the others ran to completion
                    failed = [int(b) for b in exc.ids]
            else:
                failed = self._corrected_steps(ids)
        if len(warned) != n0:
            del warned[n0:]
            counts = self._counts[self.act]
            for j in map(int, np.flatnonzero(counts.any(axis=1))):
                if int(self.act[j]) not in failed:
                    self._replay(int(self.act[j]), j)
        for b in failed:  # they kept their state: each fails as alone, and ends at this sample
            j = int(np.flatnonzero(self.act == b)[0])
            n1 = len(warned)
            try:
                self._replay(b)
            except mujoco.FatalError as err:
                warned.append(engine_error(err))
            if len(warned) != n1:
                self._warned_by(j, n1)

    def _corrected_steps(self, ids: Array | None) -> list[int]:
        """Step 6 under RK4 with exactly integrated activations: ``substeps`` calls of one
        ``Batch.step`` each, after each the running rows' activation increments rescaled as
        :class:`bench.sim.activation.CorrectedSteps` does for one episode (the same
        elementwise arithmetic, so the same bits); the episodes whose step failed, which
        kept their state and take no further step."""
        assert self.scale is not None and self._activation is not None
        adr, fac = self.scale
        act = self._activation
        run = np.arange(len(self.setups)) if ids is None else np.asarray(ids, dtype=np.intp)
        failed: list[int] = []
        cell, f = np.ix_(run, adr), fac[run]  # the running rows change only on a failure
        for _ in range(self.substeps):
            if run.size == 0:
                break
            a0 = act[cell]
            try:
                self.pool.step(run, nstep=1)
            except mujoco.batch.SimulationError as exc:  # the others ran to completion
                bad = [int(b) for b in exc.ids]
                failed += bad
                ok = ~np.isin(run, bad)
                run, a0, f = run[ok], a0[ok], f[ok]
                cell = np.ix_(run, adr)
            act[cell] = a0 + (act[cell] - a0) * f
        return failed

    def _replay(self, b: int, j: int | None = None) -> None:
        """Step episode ``b`` (running episode ``j``) alone in its own ``MjData`` from its
        state before the step; its messages go to it, its state back to its row."""
        m, d = self.models[b], self.datas[b]
        mujoco.mj_setState(m, d, self._prev[b], _STATE)
        for w in d.warning:
            w.number, w.lastinfo = 0, 0
        n0 = len(self.warned)
        self.setups[b].plant.physics(d, self.substeps)()  # the corrected steps where needed
        mujoco.mj_getState(m, d, self._state[b], _STATE)
        if j is not None and len(self.warned) != n0:
            self._warned_by(j, n0)
