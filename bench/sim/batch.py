"""Episodes of one law stepped together: B MuJoCo datas in lockstep, one stacked law.

:func:`simulate_batch` runs the episodes of several :class:`~bench.sim.setup.Setup` whose
controllers are one law (gains, estimates, disturbances, encoders, plants may differ) sample by
sample, all at once, in the order of :mod:`bench.sim.loop`:

1. **read** every plant (one ``MjData`` per episode), the true states stacked ``(B, n)``;
2. **observe**: the encoders quantise the stacked positions, one observer stacked over the
   episodes (:meth:`~bench.sim.observers.KalmanObserver.advance`) estimates them all;
3. **law**: one evaluation of the law on the stacked arrays (:mod:`benchcore.stacked`); the
   model calls Pinocchio per episode;
4. **advance** the stacked controller state by forward Euler;
5. **hold**: one delay line of stacked inputs;
6. **step** the physics of every episode: one ``mujoco.batch.Batch`` call on MuJoCo's thread
   pool where it applies (:mod:`bench.sim.pooled`), else one ``mj_step`` call per episode;
7. **check** every episode as the single loop does (:mod:`bench.sim.divergence`); MuJoCo's
   warnings are assigned to the episode whose call raised them.

Each episode gets exactly the record it gets alone through :func:`~bench.sim.loop.simulate`
(arrays bit for bit, divergence time and reason): elementwise arithmetic is exact per element
and every product keeps the single episode's numpy routine (:mod:`benchcore.stacked`);
tests/test_sim_batch.py checks it. An episode that diverges, or whose law cannot be evaluated,
ends there and is recorded like the single run; the others go on without it (the stacked
objects drop its row). Setups that cannot be stacked (:func:`why_not`) run one by one
(:func:`simulate_many`).

The step is the single loop's own: one :class:`~bench.sim.stepper.Stepper` over the
episodes' :class:`~bench.sim.lanes.ManyLanes`, driven by :func:`bench.sim.loop.drive` with
the stacked law (:class:`~bench.sim.law.SampledLaw`); this module decides what can be stacked
and evaluates the law episode by episode when the stacked one raises.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from functools import partial

import numpy as np

from bench.errors import ConfigError
from bench.sim.divergence import WarningTrap, check_memory
from bench.sim.episode import Episode
from bench.sim.law import LAW_FAILURES, SampledLaw, View
from bench.sim.loop import drive, simulate
from bench.sim.pooled import THREADS, pooled_lanes
from bench.sim.sensing import Sensing
from bench.sim.setup import Setup, bytes_per_sample
from bench.sim.stepper import Stepper
from benchcore.stacked import NotStackable, stack, stack_laws
from controllers.base import Array


def why_not(setups: Sequence[Setup]) -> str | None:
    """Why ``setups`` cannot run as one batch, or ``None`` when they can.

    A batch needs one law on one model that evaluates batches, stackable gains and observers
    (:func:`benchcore.stacked.stack`), the same control period, physics steps, input delay,
    acceleration source and kind of sensing, and sample times that agree.
    """
    if not setups:
        return "no episodes"
    s0 = setups[0]
    for s in setups[1:]:
        for key in ("control_period", "substeps", "input_delay", "acceleration", "ahead"):
            if getattr(s, key) != getattr(s0, key):
                return f"{key} differs between the episodes"
        if (s.sensing is None) != (s0.sensing is None):
            return "ideal sensing and encoders in one batch"
        if s.plant.n != s0.plant.n:
            return "plants with different coordinates"
    longest = max(setups, key=lambda s: s.n_samples)
    a = s0.ahead
    for s in setups:
        if not np.array_equal(s.t[a:a + s.n_samples], longest.t[a:a + s.n_samples]):
            return "the sample times differ"
    try:
        stack_laws([s.controller for s in setups])
        if s0.sensing is not None:
            if any(type(s.sensing) is not Sensing for s in setups):
                return "a sensing chain of its own (the batch measures and observes itself)"
            observers = [s.sensing.observer for s in setups]  # type: ignore[union-attr]
            if not callable(getattr(observers[0], "advance", None)):
                return f"the observer {type(observers[0]).__name__} has no stacked form"
            stack(observers)
    except NotStackable as exc:
        return str(exc)
    try:  # the records of the whole batch are held at once
        check_memory(sum(s.n_samples for s in setups),
                     max(bytes_per_sample(s.plant, s.controller) for s in setups))
    except ConfigError:
        return "the batch's records would not fit in memory"
    return None


def simulate_many(setups: Sequence[Setup], threads: int | None = THREADS) -> list[Episode]:
    """The episodes of ``setups`` (in order): as one batch when :func:`why_not` allows it
    (on ``threads`` threads, :func:`simulate_batch`), else one by one through
    :func:`~bench.sim.loop.simulate`; the records are the same."""
    if len(setups) > 1 and why_not(setups) is None:
        return simulate_batch(setups, threads)
    return [simulate(s) for s in setups]


def simulate_batch(setups: Sequence[Setup], threads: int | None = THREADS) -> list[Episode]:
    """Run the episodes of ``setups`` together (a diverged episode ends early; none raises).

    Args:
        setups: the episodes.
        threads: the threads of MuJoCo's pool that steps the physics where it applies
            (:func:`bench.sim.pooled.pooled_lanes`); ``None``: one ``mj_step`` call per
            episode from Python. The records are the same either way.

    Raises:
        OutOfRangeError: ``threads`` < 1.
        NotStackable: the setups cannot run as one batch (:func:`why_not`).
        ConfigError: what the single loop refuses before its first sample (the first
            setup's, in order).
    """
    why = why_not(setups)
    if why is not None:
        raise NotStackable(why)
    wall0 = time.perf_counter()
    with WarningTrap() as warned, np.errstate(all="ignore"):
        run = Stepper.of(pooled_lanes(setups, warned, threads), warned)
        run.reset()
        law = SampledLaw(stack_laws([s.controller for s in setups]), setups[0].control_period)
        law.start(run.x0)
        drive(run, law, partial(_one_by_one, run, law))
        wall = (time.perf_counter() - wall0) / len(setups)
        return [run.episode(b, wall) for b in range(len(setups))]


def _one_by_one(run: Stepper, law: SampledLaw, view: View, exc: BaseException) -> Array | None:
    """The sample's law per episode (the stacked one raised ``exc``): an episode whose law
    raises ends there as the single loop ends it; the others' inputs are stacked, their state
    advances. ``None`` when none goes on."""
    t, qh, qdh, qddh, rq, rqd, rqdd = view
    taus, xdots = [], []
    for j, b in enumerate(run.lanes.act):
        try:
            tau, xdot = run.lanes.controllers[b].law(  # type: ignore[union-attr]
                t, qh[j], qdh[j], None if qddh is None else qddh[j], rq[j], rqd[j], rqdd[j],
                law.x[j])
        except LAW_FAILURES as e:
            run.fail(e, j)
            continue
        taus.append(tau)
        xdots.append(xdot)
    if run.ended:
        return None
    law.take(run.compact())
    law.advance(np.array(xdots))
    return np.array(taus)
