"""The sample step, written once for one episode and for B episodes in lockstep.

A :class:`Stepper` runs steps 1–2 (:meth:`~Stepper.observe`: read, measure and estimate) and
5–7 (:meth:`~Stepper.apply`: hold, step the physics, check) of every control sample, and
records what happened; steps 3–4 (law and advance) are the controller's business
(:class:`~bench.sim.law.SampledLaw`), and :func:`bench.sim.loop.drive` alternates the two. What
the step does to the plants goes through its :class:`~bench.sim.lanes.Lanes`: one episode
(:class:`~bench.sim.lanes.OneLane`, signals are vectors) or a batch
(:class:`~bench.sim.lanes.ManyLanes`, signals are stacked ``(B, n)``). The records are laid
out by episode slot either way (``X[k, b]``); a single episode is slot 0, indexed with the
integer 0 so that its rows are the vectors its law works on.

The divergence check (step 7) is exact per episode (:mod:`bench.sim.divergence`): an episode
that diverges, or whose law cannot be evaluated (:meth:`~Stepper.fail`), ends at that sample
with its time and reason, whatever ``check_every``; in a batch the others go on without it
(:meth:`~Stepper.compact`).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import mujoco
import numpy as np

from bench.errors import ConfigError
from bench.sim.divergence import (
    CHECK_EVERY,
    WarningTrap,
    check_memory,
    engine_error,
    first_bad,
    warning_reason,
)
from bench.sim.episode import Episode
from bench.sim.lanes import Lanes, OneLane
from bench.sim.law import View, read_only
from bench.sim.sensing import DelayLine
from bench.sim.setup import LoopSetup, bytes_per_sample
from controllers.base import Array, Controller

#: the record of a run without a built-in law (an external policy's input)
EXTERNAL = "external"


class Stepper:
    """Episodes of :class:`~bench.sim.setup.LoopSetup` s, sample by sample (steps 1–2, 5–7).

    :meth:`reset` starts them, then per sample :meth:`observe` and :meth:`apply` (or
    :meth:`fail`) until :attr:`ended`; :meth:`finish` (:meth:`episode` in a batch) returns
    the record. The constructor runs one episode; :meth:`of` runs the episodes of any
    :class:`~bench.sim.lanes.Lanes`.

    Args:
        setup: the episode.
        controller: the law whose state the record keeps (its initial state at :meth:`reset`,
            its whole state in the record); ``None``: an external input, no state recorded.
        check_every: samples between two divergence checks (1: every sample).
        data: the ``MjData`` to run in (``None``: the plant's shared one, see
            :meth:`~bench.sim.plant.Plant.data`).
        needs_acceleration: whether MuJoCo's q̈ is read for the law (``None``: if
            ``controller`` uses it; an external input gets it).

    Raises:
        ConfigError: the observer looks further ahead than the input delay, or the records
            would not fit in memory.
    """

    def __init__(self, setup: LoopSetup, controller: Controller | None,
                 check_every: int = CHECK_EVERY, data: mujoco.MjData | None = None,
                 needs_acceleration: bool | None = None) -> None:
        self.needs_acceleration = (controller is None or controller.needs_acceleration) \
            if needs_acceleration is None else needs_acceleration
        self._begin(OneLane(setup, controller, data, self.needs_acceleration), check_every)

    @classmethod
    def of(cls, lanes: Lanes, warned: list[str], check_every: int = CHECK_EVERY) -> Stepper:
        """A stepper of ``lanes`` whose MuJoCo warnings go to ``warned`` (a batch's trap)."""
        run = cls.__new__(cls)
        run.needs_acceleration = lanes.read_acc
        run._begin(lanes, check_every)
        run.warned = warned
        return run

    def _begin(self, lanes: Lanes, check_every: int) -> None:
        for s, ctrl in zip(lanes.setups, lanes.controllers, strict=True):
            a, delay = s.ahead, s.input_delay
            if a > delay:
                raise ConfigError(f"the observer predicts {a} sample(s) ahead: it needs "
                                  f"input_delay >= {a} (got {delay})")
            if check_every < 1:
                raise ConfigError(f"check_every must be >= 1 (got {check_every})")
            check_memory(s.n_samples, bytes_per_sample(s.plant, ctrl))
        self.lanes, self.check_every = lanes, check_every
        self.setup, self.controller = lanes.setups[0], lanes.controllers[0]
        #: MuJoCo's warnings of this run (see :meth:`trapped`)
        self.warned: list[str] = []
        #: the next sample, the samples known not to have diverged, and the end of the run
        self.k = self.k_checked = 0
        self.ended = True
        self.x0 = self.q0 = self.qd0 = np.zeros(0)
        self.N = [s.n_samples for s in lanes.setups]
        self.k_ends, self.divergences = list(self.N), [None] * len(self.N)

    def __getstate__(self) -> dict[str, Any]:
        """A copy (``copy.deepcopy``, ``pickle``; the Gymnasium environment mid-episode) holds
        the records without the law's views of them, which :meth:`__setstate__` rebuilds (a
        view copied would be an array of its own)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_QH_ro", "_QDH_ro")}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if state.get("_sensed"):
            self._QH_ro, self._QDH_ro = read_only(self._QH), read_only(self._QDH)  # type: ignore[arg-type]

    @property
    def k_end(self) -> int:
        """The end of the (first) episode's record."""
        return self.k_ends[0]

    @property
    def diverged(self) -> dict[str, Any] | None:
        """How the (first) episode diverged: ``{"time": t, "reason": text}``, or ``None``."""
        return self.divergences[0]

    # --- start -------------------------------------------------------------------------------
    def reset(self) -> None:
        """Start the episodes (:meth:`Lanes.start <bench.sim.lanes.Lanes.start>`: the plants at
        the reference's start, the initial controller state :attr:`x0`, the observers), and
        allocate the records."""
        lanes, s = self.lanes, self.setup
        x0 = lanes.start()
        shape, n = lanes.shape, s.plant.n
        self.x0 = np.stack(x0) if shape else x0[0]
        #: the plant's initial state (controller coordinates), as the observer starts from it
        self.q0, self.qd0 = lanes.q0, lanes.qd0
        N, slots = max(self.N), shape or (1,)
        # records by slot; X[k] is the controller state before sample k's update, U[k] the
        # applied input, TAU[k] the law's output; one more row of estimates: an observation
        # after the last sample
        self._X = np.zeros((N + 1, *slots, self.x0.shape[-1]))
        self._X[0, lanes.rows] = self.x0
        self._U = np.zeros((N, *slots, n))
        self._delay, self._acc = s.input_delay, s.acceleration
        self._TAU = self._U if self._delay == 0 else np.zeros((N, *slots, n))
        self._sensed = s.sensing is not None
        self._QH = np.zeros((N + 1, *slots, n)) if self._sensed else None
        self._QDH = np.zeros((N + 1, *slots, n)) if self._sensed else None
        if self._sensed:
            self._QH_ro, self._QDH_ro = read_only(self._QH), read_only(self._QDH)  # type: ignore[arg-type]
        self._line = DelayLine(self._delay, initial=np.zeros((*shape, n)))
        self._u_prev = np.zeros((*shape, n))
        self._read, self._read_acc = lanes.read, lanes.read_acc
        self._hold, self._step = lanes.hold, lanes.step
        if self._sensed:
            self._estimate = lanes.estimate
        self._push, self._t_list = self._line.push, lanes.t_list
        self.k = self.k_checked = 0
        self.k_ends, self.divergences = list(self.N), [None] * len(self.N)
        self._lane_ended = [False] * len(self.N)
        self.ended = False
        self._bind()

    def _bind(self) -> None:
        """What the step binds of the running episodes."""
        lanes = self.lanes
        self._rows = lanes.rows
        self._Rq_rows, self._Rqd_rows, self._Rqdd_rows = lanes.references(self._rows)
        self._N_min = min(self.N[b] for b in lanes.act)
        # the sample before which the next check runs
        self._next_check = min(self.k_checked + self.check_every, self._N_min)

    # --- one sample --------------------------------------------------------------------------
    def observe(self) -> View:
        """Steps 1–2 of sample :attr:`k`: read the plants, measure and estimate.

        Sample ``n_samples`` (after the last) can be observed when the reference has a row
        for it (the state the last input led to; it is not part of the record).
        """
        k = self.k
        q, qd, qdd = self._read(k, self._read_acc)  # 1. read
        if self._sensed:  # 2. observe
            # u(k): the input applied over [t_k, t_k+1), known in advance with a delay
            qh, qdh = self._estimate(q, self._line.peek() if self._delay >= 1 else self._u_prev)
            acc = self._acc
            qddh = qdd if acc == "engine" else (
                self.lanes.acceleration() if acc == "observer" else None)
            rows = self._rows
            self._QH[k, rows], self._QDH[k, rows] = qh, qdh  # type: ignore[index]
            # the law reads the recorded estimates (read-only views, bench/sim/law.py)
            qh, qdh = self._QH_ro[k, rows], self._QDH_ro[k, rows]  # type: ignore[index]
            if qddh is not None:
                qddh = read_only(np.array(qddh))
        else:
            qh, qdh, qddh = q, qd, qdd
        return (self._t_list[k], qh, qdh, qddh, self._Rq_rows[k], self._Rqd_rows[k],
                self._Rqdd_rows[k])

    def apply(self, tau: Array, x: Array) -> bool:
        """Steps 5–7 of sample :attr:`k`: hold ``tau``, step the physics, check.

        Args:
            tau: the law's input of this sample (controller coordinates).
            x: the controller state after this sample's update (step 4), for the record and
                the check (:attr:`x0`'s shape; a zero for an external input).

        Returns:
            True when an episode has ended (diverged, or this was its last sample); the run
            has ended when :attr:`ended`, else :meth:`compact` drops the episodes that did.
        """
        k, rows = self.k, self._rows
        self._X[k + 1, rows] = x
        if self._delay == 0:  # 5. hold
            u = tau
        else:
            self._TAU[k, rows] = tau
            u = self._push(tau)
        self._U[k, rows] = u
        self._u_prev = u
        try:
            self._hold(u)
            self._step()  # 6. step
        except mujoco.FatalError as exc:  # one episode's (a batch's lanes catch their own)
            self.warned.append(engine_error(exc))  # ends it at this sample (step 7)
        k += 1
        self.k = k
        if self.warned or k >= self._next_check:  # 7. check
            return self._check(k)
        return False

    def fail(self, exc: BaseException, j: int = 0) -> None:
        """End the running episode ``j`` (its row) at sample :attr:`k` whose law raised
        ``exc`` (a singular estimated inertia, ...): recorded like a divergence, with time and
        reason, never raised. An earlier unchecked divergence is reported instead."""
        lanes, k = self.lanes, self.k
        b = int(lanes.act[j])
        hit = self._first_bad(b, self.k_checked, k)
        if hit is None:
            hit = (k, f"controller failed: {exc}")
            u = self._u_prev[j] if lanes.shape else self._u_prev
            self._U[k, b], self._X[k + 1, b] = u, self._X[k, b]
        self._end(b, hit)

    def compact(self) -> Array:
        """Go on without the episodes that ended; returns the rows kept (for the law)."""
        act = self.lanes.act
        keep = np.array([j for j, b in enumerate(act) if not self._lane_ended[b]], dtype=int)
        self.lanes.keep(keep, act[keep])
        self._line.take(keep)
        self._u_prev = self._u_prev[keep]
        self._bind()
        return keep

    def _first_bad(self, b: int, k0: int, k1: int) -> tuple[int, str] | None:
        s = self.lanes.setups[b]
        return first_bad(self._X[:, b], self._TAU[:, b], s.plant.recorded_q(k0, k1),
                         s.reference[0], k0, k1, s.divergence_bound)

    def _check(self, k1: int) -> bool:
        """Step 7 after sample ``k1 - 1``: every episode over the samples ``[k_checked, k1)``
        at the end of a block, else those that warned or end here; True when one ended."""
        lanes, k0 = self.lanes, self.k_checked
        block = k1 - k0 >= self.check_every
        fine = block and len(lanes.act) > 1 and \
            lanes.none_diverged(self._X, self._TAU, self._rows, k0, k1)
        ended = False
        for b in map(int, lanes.act):
            msgs = self.warned if lanes.msgs is None else lanes.msgs[b]
            last = k1 == self.N[b]
            if not (block or msgs or last):
                continue
            hit = None if fine else self._first_bad(b, k0, k1)
            if hit is None and msgs:
                hit = (k1 - 1, warning_reason(lanes.datas[b], msgs))
            if hit is not None:
                self._end(b, hit)
                ended = True
            elif last:
                self._lane_ended[b] = ended = True
        if block:
            self.k_checked = k1
            self._next_check = min(k1 + self.check_every, self._N_min)
        self.ended = all(self._lane_ended)
        return ended

    def _end(self, b: int, hit: tuple[int, str]) -> None:
        self.k_ends[b] = hit[0] + 1
        self.divergences[b] = {"time": float(self.lanes.setups[b].t[hit[0]]),  # type: ignore[call-overload]
                               "reason": hit[1]}
        self._lane_ended[b] = True
        self.ended = all(self._lane_ended)

    # --- around it ---------------------------------------------------------------------------
    @contextmanager
    def trapped(self) -> Iterator[None]:
        """Run the enclosed calls as :func:`~bench.sim.loop.simulate` runs the loop: MuJoCo's
        warnings go to :attr:`warned` (:class:`~bench.sim.divergence.WarningTrap`), numpy's
        floating-point warnings are off (non-finite values are the divergence check's
        business)."""
        with WarningTrap() as msgs, np.errstate(all="ignore"):
            msgs.extend(self.warned)
            self.warned = msgs
            yield

    def true_q(self, k: int) -> Array:
        """The plant's true position at the recorded (or observed) sample ``k``."""
        return self.setup.plant.recorded_q(k, k + 1)[0]

    def finish(self, wall0: float | None = None) -> Episode:
        """The record of the samples ``0 .. k_end-1`` (``wall0``: the wall clock at the start
        [s], for the record's wall time)."""
        return self.episode(0, wall0=time.perf_counter() if wall0 is None else wall0)

    def episode(self, b: int, wall_time_s: float | None = None, wall0: float = 0.0) -> Episode:
        """The record of episode ``b``'s samples ``0 .. k_end-1``, laid out as alone (a
        batch's are C-ordered copies); ``wall_time_s`` (``None``: the time since ``wall0``)."""
        lanes, k_end = self.lanes, self.k_ends[b]
        s, law = lanes.setups[b], lanes.controllers[b]
        own = np.copy if lanes.shape else np.asarray
        plant = s.plant
        qpos, qvel, Q, QD = plant.records(k_end)
        N = s.n_samples
        t = s.t[:N][:k_end]
        Rq, Rqd, _ = s.reference
        X = own(self._X[:k_end, b])
        p = 0 if law is None else law.p
        U = own(self._U[:k_end, b])
        limits = plant.input_limits
        return Episode(
            config=s.config,
            controller=EXTERNAL if law is None else law.name,
            coords=plant.report_names,
            units=plant.report_units,
            input_units=plant.input_units,
            theta_names=() if law is None else law.model.theta_names,
            theta_units=() if law is None else law.model.theta_units,
            theta_true=s.theta_true,
            t=t,
            q=Q,
            qd=QD,
            q_hat=Q.copy() if self._QH is None else own(self._QH[:k_end, b]),
            qd_hat=QD.copy() if self._QDH is None else own(self._QDH[:k_end, b]),
            ref_q=Rq[:N][:k_end],
            ref_qd=Rqd[:N][:k_end],
            u=U,
            u_applied=plant.applied(k_end, U),
            u_limits=np.tile([-np.inf, np.inf], (plant.n, 1)) if limits is None else limits.copy(),
            theta=X[:, :p],
            state=X if law is not None else X[:, :0],
            report=plant.report_coords(qpos, qvel),
            report_d=s.report_reference(t, Rq[:N][:k_end]),
            qpos=qpos,
            diverged=self.divergences[b],
            wall_time_s=time.perf_counter() - wall0 if wall_time_s is None else wall_time_s,
            mujoco_warnings=list(self.warned if lanes.msgs is None else lanes.msgs[b]),
            law_output=getattr(getattr(law, "printed", None), "text", ""),
        )
