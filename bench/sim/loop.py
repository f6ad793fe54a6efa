"""The closed loop: MuJoCo physics, a sampled controller, sensing and an observer.

One control sample k at :math:`t_k = k T_s`, in this order:

1. **read** the plant: record the engine state, the true ``(q, q̇, q̈)``;
2. **observe**: with ideal sensing the controller sees the true state; otherwise the encoders
   measure the positions and the observer returns its estimate for :math:`t_{k+a}`, ``a``
   its look-ahead (1 for the Kalman predictor, §5.2);
3. **law**: evaluate the control law at the reference of :math:`t_{k+a}`;
4. **advance** the controller state by forward Euler, :math:`x_c \\leftarrow x_c + T_s\\dot x_c`
   (the digital controller's update; its filters and estimates run at the control rate);
5. **hold**: push the input through the delay line (``input_delay`` samples: 1 applies the
   input computed from sample k from sample k + 1) and hold it (zero-order hold);
6. **step** the physics ``T_s / Δt`` times (``mj_step(m, d, nstep)``);
7. **check**: a run that produces a non-finite number, a MuJoCo warning or an error beyond the
   divergence bound stops there, recorded as diverged with its time and reason
   (:mod:`bench.sim.divergence`).

The steps are the methods of one :class:`Stepper`: :meth:`~Stepper.observe` (1–2),
:meth:`~Stepper.apply` (5–7, recording the state that step 4 gave) and
:meth:`~Stepper.fail` (a law that cannot be evaluated); steps 3–4 are the controller's
business, :class:`SampledLaw`. :func:`simulate` is the loop over them; the Gymnasium
environment (:mod:`bench.gym`) drives the same :class:`Stepper` one sample per ``step`` with
the input of an external policy.

Everything is built before the loop (:class:`Setup`); the loop does no I/O and never indexes
the engine's arrays (the plant does, :class:`~bench.sim.plant.Plant`).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from bench.errors import AdaptiveBenchError, ConfigError
from bench.sim.divergence import (
    CHECK_EVERY,
    WarningTrap,
    check_memory,
    first_bad,
    warning_reason,
)
from bench.sim.episode import Episode
from bench.sim.plant import Plant
from bench.sim.sensing import DelayLine, Sensing
from controllers.base import Array, Controller

#: what a control law sees at sample k: ``(t, q̂, q̂̇, q̈̂ or None, q_d, q̇_d, q̈_d)``, the time
#: and the reference rows of :math:`t_{k+a}`
View = tuple[float, Array, Array, Array | None, Array, Array, Array]
#: what ends a run as "controller failed" when a law raises it (e.g. a singular Ĥ)
LAW_FAILURES = (AdaptiveBenchError, np.linalg.LinAlgError, FloatingPointError)
#: the record of a run without a built-in law (an external policy's input)
EXTERNAL = "external"


@dataclass
class LoopSetup:
    """Everything one episode needs but its control law, built before it starts.

    Attributes:
        plant: the plant (its model and coordinate maps).
        sensing: encoders + observer, or ``None`` for ideal sensing (true state).
        acceleration: the q̈ a law gets: ``"engine"`` (MuJoCo's, one physics step old),
            ``"observer"`` (the observer's estimate) or ``"none"``.
        reference: desired ``(q, q̇, q̈)`` on the grid ``t`` (``n_samples + a`` rows, or one
            more for an observation after the last sample).
        t: the sample times :math:`k T_s` of those rows [s].
        n_samples: control samples of the episode.
        control_period: :math:`T_s` [s].
        substeps: physics steps per control period.
        input_delay: samples between computing and applying an input.
        divergence_bound: the tracking error that ends a run [controller units].
        disturbance: a constant external generalised force, or ``None``.
        theta_true: the plant's true θ (for the record).
        report_reference: desired report coordinates on the recorded grid (T × k).
        config: the run's configuration (for the record).
    """

    plant: Plant
    sensing: Sensing | None
    acceleration: str
    reference: tuple[Array, Array, Array]
    t: Array
    n_samples: int
    control_period: float
    substeps: int
    input_delay: int
    divergence_bound: float
    disturbance: Array | None
    theta_true: Array
    report_reference: Any
    config: dict[str, Any]

    @property
    def ahead(self) -> int:
        """Samples the controller's estimate lies ahead of the measurement."""
        return 0 if self.sensing is None else self.sensing.ahead


@dataclass
class Setup(LoopSetup):
    """A :class:`LoopSetup` with its control law.

    Attributes:
        controller: the control law with its initial estimates.
    """

    controller: Controller


def gives_acceleration(acceleration: str, ideal: bool, needs: bool) -> bool:
    """Whether a law gets an acceleration at all (else ``None``): MuJoCo's, read for a law that
    ``needs`` it, or the observer's (``ideal``: no observer)."""
    return (acceleration == "engine" and needs) or (not ideal and acceleration == "observer")


def bytes_per_sample(plant: Plant, ctrl: Controller | None) -> int:
    """Memory an episode records per control sample [bytes]: the time, 3 reference rows (and
    their list views), 6 signal rows, the controller state, qpos and qvel."""
    m, n = plant.model, plant.n
    state = 1 if ctrl is None else ctrl.p + ctrl.n_extra()
    return 8 * (1 + 9 * n + state + m.nq + m.nv) + 3 * 120 + 40


class SampledLaw:
    """A continuous-time law run as a digital controller: steps 3 (law) and 4 (advance).

    .. math:: (\\tau_k, \\dot x_c) = \\text{law}(t, \\hat q, \\dot{\\hat q}, \\ddot{\\hat q},
        q_d, \\dot q_d, \\ddot q_d, x_{c,k}), \\qquad x_{c,k+1} = x_{c,k} + T_s \\dot x_c

    Args:
        controller: the law.
        control_period: :math:`T_s` [s].
    """

    def __init__(self, controller: Controller, control_period: float) -> None:
        self.controller, self.control_period = controller, control_period
        self._law = controller.law
        self.x = np.zeros(0)
        self._ts = np.zeros(0)

    def start(self, x0: Array) -> None:
        """Start from the state :math:`x_c(0)` (:attr:`Stepper.x0`)."""
        self.x = x0
        self._ts = np.full(x0.size, self.control_period)  # array * array is cheaper

    def __call__(self, t: float, q: Array, qd: Array, qdd: Array | None, ref_q: Array,
                 ref_qd: Array, ref_qdd: Array) -> Array:
        """The input τ of one sample; the state :attr:`x` advances by one period.

        Raises:
            AdaptiveBenchError, LinAlgError, FloatingPointError: the law cannot be evaluated
                (the state is then not advanced; see :meth:`Stepper.fail`).
        """
        tau, xdot = self._law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, self.x)
        self.x = self.x + self._ts * xdot
        return tau


class Stepper:
    """One episode of a :class:`LoopSetup`, sample by sample (steps 1–2 and 5–7).

    :meth:`reset` starts it, then per sample :meth:`observe` and :meth:`apply` (or
    :meth:`fail`) until :attr:`ended`; :meth:`finish` returns the record. A run that diverges
    ends at the diverged sample, whatever ``check_every``: the check is exact.

    Args:
        setup: the episode.
        controller: the law whose state the record keeps (its initial state at :meth:`reset`,
            its estimates in the record); ``None``: an external input, no estimates recorded.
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
        a, delay = setup.ahead, setup.input_delay
        if a > delay:
            raise ConfigError(f"the observer predicts {a} sample(s) ahead: it needs "
                              f"input_delay >= {a} (got {delay})")
        if check_every < 1:
            raise ConfigError(f"check_every must be >= 1 (got {check_every})")
        check_memory(setup.n_samples, bytes_per_sample(setup.plant, controller))
        self.setup, self.controller, self.check_every = setup, controller, check_every
        self._data = data
        self.needs_acceleration = (controller is None or controller.needs_acceleration) \
            if needs_acceleration is None else needs_acceleration
        #: MuJoCo's warnings of this run (see :meth:`trapped`)
        self.warned: list[str] = []
        #: the next sample, the end of the record, and how the run diverged (see :meth:`reset`)
        self.k = self.k_checked = self.k_end = 0
        self.diverged: dict[str, Any] | None = None
        self.ended = True
        self.x0 = self.q0 = self.qd0 = np.zeros(0)

    # --- start -------------------------------------------------------------------------------
    def reset(self) -> None:
        """Put the plant at the reference's start, build the initial controller state
        :attr:`x0` and the observer's, and allocate the records."""
        s, ctrl = self.setup, self.controller
        plant, sensing = s.plant, s.sensing
        N, a, n = s.n_samples, s.ahead, plant.n
        Rq, Rqd, Rqdd = s.reference
        d = plant.data() if self._data is None else self._data
        plant.reset(d, Rq[0], Rqd[0])
        if s.disturbance is not None:
            plant.disturb(d, s.disturbance)
        q0, qd0, _ = plant.read(d)
        #: the plant's initial state (controller coordinates), as the observer starts from it
        self.q0, self.qd0 = q0.copy(), qd0.copy()
        #: the controller state :math:`x_c(0)` (for an external input one zero: the
        #: divergence check's reductions need a column)
        self.x0 = np.zeros(1) if ctrl is None else \
            ctrl.initial_state(q0.copy(), qd0.copy(), Rq[a], Rqd[a])
        if sensing is not None:
            sensing.sensor.reset()  # the noise streams start again
            sensing.reset(q0, qd0)
        plant.begin(d, N + 1)  # one more row: an observation after the last sample
        # records; X[k] is the controller state before sample k's update, U[k] the applied input
        self._U = np.zeros((N, n))
        self._TAU = self._U if s.input_delay == 0 else np.zeros((N, n))  # the law's output
        self._QH: Array | None = None if sensing is None else np.zeros((N + 1, n))
        self._QDH: Array | None = None if sensing is None else np.zeros((N + 1, n))
        self._X = np.zeros((N + 1, self.x0.size))
        self._X[0] = self.x0
        self._line = DelayLine(s.input_delay, initial=np.zeros(n))
        self._u_prev = np.zeros(n)
        # what the loop binds once (attribute and list lookups are the cheapest)
        self._d, self._m, self._N, self._nstep = d, plant.model, N, s.substeps
        self._sample, self._apply, self._measured = plant.sample, plant.apply, \
            plant.measured_positions
        self._push, self._step = self._line.push, mujoco.mj_step
        self._sensing, self._acc, self._delay = sensing, s.acceleration, s.input_delay
        # MuJoCo's q̈ is read for a law that uses it: what gives_acceleration says without observer
        self._read_acc = gives_acceleration(s.acceleration, True, self.needs_acceleration)
        # the reference of t_{k+a} as lists of rows (list indexing is cheaper than array's)
        self._t_list = s.t[a:].tolist()
        self._Rq_rows, self._Rqd_rows, self._Rqdd_rows = list(Rq[a:]), list(Rqd[a:]), \
            list(Rqdd[a:])
        self.k = 0  # the next sample
        self.k_checked = 0  # samples [0, k_checked) are known not to have diverged
        self.k_end = N
        self._next_check = min(self.check_every, N)  # the sample before which the next check runs
        self.diverged = None
        self.ended = False

    # --- one sample --------------------------------------------------------------------------
    def observe(self) -> View:
        """Steps 1–2 of sample :attr:`k`: read the plant, measure and estimate.

        Sample ``n_samples`` (after the last) can be observed when the reference has a row
        for it (the state the last input led to; it is not part of the record).
        """
        k = self.k
        q, qd, qdd = self._sample(k, self._read_acc)  # 1. read
        sensing = self._sensing
        if sensing is None:  # 2. observe
            qh, qdh, qddh = q, qd, qdd
        else:
            # u(k): the input applied over [t_k, t_k+1), known in advance with a delay
            qh, qdh = sensing.observe(self._measured(),
                                      self._line.peek() if self._delay >= 1 else self._u_prev)
            acc = self._acc
            qddh = qdd if acc == "engine" else (
                sensing.acceleration() if acc == "observer" else None)
            self._QH[k], self._QDH[k] = qh, qdh  # type: ignore[index]
        return (self._t_list[k], qh, qdh, qddh, self._Rq_rows[k], self._Rqd_rows[k],
                self._Rqdd_rows[k])

    def apply(self, tau: Array, x: Array) -> bool:
        """Steps 5–7 of sample :attr:`k`: hold ``tau``, step the physics, check.

        Args:
            tau: the law's input of this sample (controller coordinates).
            x: the controller state after this sample's update (step 4), for the record and
                the check (:attr:`x0`'s shape; a zero for an external input).

        Returns:
            True when the run has ended (diverged, or this was its last sample).
        """
        k = self.k
        self._X[k + 1] = x
        if self._delay == 0:  # 5. hold
            u = self._U[k] = tau
        else:
            self._TAU[k] = tau
            u = self._U[k] = self._push(tau)
        self._u_prev = u
        self._apply(u)
        self._step(self._m, self._d, self._nstep)  # 6. step
        k += 1
        self.k = k
        if self.warned or k >= self._next_check:  # 7. check
            return self._check(k)
        return False

    def fail(self, exc: BaseException) -> None:
        """End the run at sample :attr:`k` whose law raised ``exc`` (a singular estimated
        inertia, ...): recorded like a divergence, with time and reason, never raised. An
        earlier unchecked divergence is reported instead."""
        k, s = self.k, self.setup
        hit = first_bad(self._X, self._TAU, s.plant.recorded_q(self.k_checked, k),
                        s.reference[0], self.k_checked, k, s.divergence_bound)
        if hit is None:
            hit = (k, f"controller failed: {exc}")
            self._U[k], self._X[k + 1] = self._u_prev, self._X[k]
        self._end(hit)

    def _check(self, k1: int) -> bool:
        """Check the samples ``[k_checked, k1)``; True when the run has ended."""
        s = self.setup
        hit = first_bad(self._X, self._TAU, s.plant.recorded_q(self.k_checked, k1),
                        s.reference[0], self.k_checked, k1, s.divergence_bound)
        if hit is None and self.warned:
            hit = (k1 - 1, warning_reason(self._d, self.warned))
        if hit is not None:
            self._end(hit)
            return True
        self.k_checked = k1
        self._next_check = min(k1 + self.check_every, self._N)
        self.ended = k1 == self._N
        return self.ended

    def _end(self, hit: tuple[int, str]) -> None:
        self.k_end = hit[0] + 1
        self.diverged = {"time": float(self.setup.t[hit[0]]), "reason": hit[1]}
        self.ended = True

    # --- around it ---------------------------------------------------------------------------
    @contextmanager
    def trapped(self) -> Iterator[None]:
        """Run the enclosed calls as :func:`simulate` runs the loop: MuJoCo's warnings go to
        :attr:`warned` (:class:`~bench.sim.divergence.WarningTrap`), numpy's floating-point
        warnings are off (non-finite values are the divergence check's business)."""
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
        wall0 = time.perf_counter() if wall0 is None else wall0
        return _record(self.setup, self.controller, self._X, self._U, self._QH, self._QDH,
                       self.k_end, self.diverged, self.warned, wall0)


def simulate(s: Setup) -> Episode:
    """Run one closed-loop episode (a diverged run ends early; it never raises).

    MuJoCo's warnings are collected during the run (not printed) and end it as diverged.
    """
    wall0 = time.perf_counter()
    run = Stepper(s, s.controller)
    with run.trapped():
        run.reset()
        law = SampledLaw(s.controller, s.control_period)
        law.start(run.x0)
        observe, apply, control = run.observe, run.apply, law.__call__
        for _ in range(s.n_samples):
            view = observe()  # 1.-2.
            try:
                tau = control(*view)  # 3.-4.
            except LAW_FAILURES as exc:
                run.fail(exc)
                break
            if apply(tau, law.x):  # 5.-7.
                break
        return run.finish(wall0)


def _episode(s: Setup, X: Array, U: Array, QH: Array | None, QDH: Array | None, k_end: int,
             diverged: dict[str, Any] | None, warned: list[str], wall0: float) -> Episode:
    """The record of the samples ``0 .. k_end-1`` of a run of the setup's controller."""
    return _record(s, s.controller, X, U, QH, QDH, k_end, diverged, warned, wall0)


def _record(s: LoopSetup, law: Controller | None, X: Array, U: Array, QH: Array | None,
            QDH: Array | None, k_end: int, diverged: dict[str, Any] | None, warned: list[str],
            wall0: float) -> Episode:
    """The record of the samples ``0 .. k_end-1``; ``X`` holds the estimates of ``law``
    (``None``: an external input, no estimates)."""
    plant = s.plant
    qpos, qvel, Q, QD = plant.records(k_end)
    N = s.n_samples
    t = s.t[:N][:k_end]
    Rq, Rqd, _ = s.reference
    p = 0 if law is None else law.p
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
        q_hat=Q.copy() if QH is None else QH[:k_end],
        qd_hat=QD.copy() if QDH is None else QDH[:k_end],
        ref_q=Rq[:N][:k_end],
        ref_qd=Rqd[:N][:k_end],
        u=U[:k_end],
        theta=X[:k_end, :p],
        report=plant.report_coords(qpos, qvel),
        report_d=s.report_reference(t, Rq[:N][:k_end]),
        qpos=qpos,
        diverged=diverged,
        wall_time_s=time.perf_counter() - wall0,
        mujoco_warnings=list(warned),
    )
