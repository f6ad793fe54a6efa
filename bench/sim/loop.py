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
6. **step** the physics ``T_s / Δt`` times (``mj_step(m, d, nstep)``, the plant's
   :meth:`~bench.sim.plant.Plant.stepper`);
7. **check**: a run that produces a non-finite number, a MuJoCo warning or error (a stack
   overflow in a step, ``mujoco.FatalError``) or a tracking error beyond the
   divergence bound stops there, recorded as diverged with its time and reason
   (:mod:`bench.sim.divergence`).

Steps 1–2 and 5–7 are :class:`~bench.sim.stepper.Stepper`'s (once, for one episode and for
the episodes of a batch, :mod:`bench.sim.batch`), steps 3–4 the controller's
(:class:`~bench.sim.law.SampledLaw`); :func:`drive` alternates them and :func:`simulate` runs
one episode so. The Gymnasium environment (:mod:`bench.gym`) drives the same
:class:`~bench.sim.stepper.Stepper` one sample per ``step`` with the input of an external
policy. The record keeps the law's whole state at every sample
(:attr:`~bench.sim.episode.Episode.state`).

Everything is built before the loop (:class:`~bench.sim.setup.Setup`); the loop does no I/O
and never indexes the engine's arrays (the plant does, :class:`~bench.sim.plant.Plant`).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from bench.sim.episode import Episode
from bench.sim.law import LAW_FAILURES, SampledLaw, View
from bench.sim.setup import Setup
from bench.sim.stepper import Stepper
from controllers.base import Array

#: a batch's answer to a law that raised: the input of the episodes that go on, or ``None``
OnFailure = Callable[[View, BaseException], Array | None]


def drive(run: Stepper, law: SampledLaw, on_failure: OnFailure | None = None) -> None:
    """Run the samples of a started ``run`` with ``law`` (started from its :attr:`x0`) until
    every episode has ended.

    Args:
        run: the episodes.
        law: their law (stacked for a batch).
        on_failure: what a batch does when its stacked law raises (it evaluates the law
            episode by episode, ends those that fail and keeps the rest); ``None``: the run
            ends there (:meth:`~bench.sim.stepper.Stepper.fail`).
    """
    observe, apply, control = run.observe, run.apply, law.__call__
    while True:
        view = observe()  # 1.-2.
        try:
            tau = control(*view)  # 3.-4.
        except LAW_FAILURES as exc:
            if on_failure is None:
                run.fail(exc)
                return
            got = on_failure(view, exc)
            if got is None:
                return
            tau = got
        if apply(tau, law.x):  # 5.-7.
            if run.ended:
                return
            law.take(run.compact())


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
        drive(run, law)
        return run.finish(wall0)
