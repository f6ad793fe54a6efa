"""One episode from its specification: the controller and the sensing chain built from a
:class:`~bench.experiments.spec.RunSpec` (its robot is the one the resolution built), then run
by :func:`bench.sim.loop.simulate`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from bench.errors import ConfigError
from bench.experiments.resolve import resolve
from bench.experiments.spec import RunSpec
from bench.sim.divergence import check_memory
from bench.sim.episode import Episode
from bench.sim.kalman import KalmanGain
from bench.sim.loop import simulate
from bench.sim.observers import FilteredDifference, KalmanObserver
from bench.sim.sensing import Encoder, PositionSensor, Sensing
from bench.sim.setup import LoopSetup, Setup, bytes_per_sample
from bench.sim.timing import substeps
from benchcore.errors import ControllerError
from controllers.base import Controller
from controllers.guard import LawOutputError, guarded
from controllers.registry import get as get_controller
from controllers.registry import origin


def make_controller(name: str, spec: RunSpec) -> Controller:
    """Build the controller ``name`` of a run resolved for it.

    A controller from outside the package (:func:`controllers.registry.origin`) is built by
    :func:`controllers.guard.guarded`: a failing constructor is one line naming it, and
    its law's first output is checked (shapes, real numbers).

    Raises:
        ConfigError: ``spec`` was resolved for every controller, or for another.
    """
    law = spec.law(get_controller(name).name)
    model = spec.robot.built.model()
    ref = origin(law.name)
    if ref is None:
        return law.cls(model, law.params, law.theta0.copy(), adapt=law.adapt)
    return guarded(f"{law.name} ({ref})",
                   lambda: law.cls(model, law.params, law.theta0.copy(), adapt=law.adapt))


def make_sensing(spec: RunSpec) -> Sensing | None:
    """Encoders + observer for a run (``None``: ideal sensing)."""
    sens, robot = spec.sensing, spec.robot.built
    if sens.encoder is None:
        return None
    if sens.observer == "kalman" and spec.timing.input_delay < 1:
        raise ConfigError("observer 'kalman' predicts 1 sample ahead: it needs input_delay >= 1 "
                          f"(got {spec.timing.input_delay})")
    ts, n, enc = spec.timing.control_period, robot.model().n, sens.encoder
    scales = robot.encoder_scales()
    sensor = PositionSensor([
        Encoder(enc.counts or None, float(s), enc.noise, spec.seed)
        for s in (scales if scales is not None else np.ones(n))
    ])
    if sens.kalman is not None:
        kal = sens.kalman
        bd: Any = kal.bd  # "zoh" or "report" (its declared choices)
        p1, p2 = robot.observer_model()
        if kal.gain == "report":
            k = robot.kalman_gains(ts)
            if k is None:
                raise ConfigError(
                    f"kalman.gain='report' is the XY-table's gain of App. F; it does not "
                    f"apply to robot {spec.robot.name}: set kalman.gain=dare")
        else:
            k = np.stack([KalmanGain.optimal(p1[i], ts, kal.q, kal.r, bd) for i in range(n)])
        return Sensing(sensor, KalmanObserver(ts, p1, p2, k, bd=bd), 1)
    assert sens.filtered_difference is not None
    return Sensing(sensor, FilteredDifference(ts, sens.filtered_difference.cutoff), 0)


def check_buildable(spec: RunSpec, controller: str) -> None:
    """Build what a run needs (controller, plant, sensing) without running it.

    Raises:
        ConfigError: what the run would refuse before its first sample.
    """
    make_controller(controller, spec)
    make_sensing(spec)


def loop_setup(spec: RunSpec, ctrl: Controller | None = None, extra_rows: int = 0) -> LoopSetup:
    """The loop's setup of a resolved run (a fresh plant and sensing chain): a
    :class:`~bench.sim.setup.Setup` with ``ctrl``, a :class:`~bench.sim.setup.LoopSetup` (no law:
    an external policy supplies the input, :mod:`bench.gym`) without.

    Args:
        spec: the run.
        ctrl: the control law (:func:`make_controller`), or ``None``.
        extra_rows: reference rows beyond ``n_samples + a`` (the environment observes the
            state after the last input).

    Raises:
        ConfigError: an episode too large for memory (before the reference grid is built).
    """
    robot, tm = spec.robot.built, spec.timing
    plant = robot.plant()
    plant.use_integrator(tm.integrator)
    sensing = make_sensing(spec)
    ts = tm.control_period
    N = max(1, round(tm.duration / ts))
    check_memory(N, bytes_per_sample(plant, ctrl))  # before the reference grid is built
    a = 0 if sensing is None else sensing.ahead
    t: Any = np.arange(N + a + extra_rows) * ts
    common: dict[str, Any] = dict(
        plant=plant, sensing=sensing, acceleration=spec.sensing.acceleration,
        reference=robot.reference(t), t=t, n_samples=N, control_period=ts,
        substeps=substeps(ts, tm.physics_dt), input_delay=tm.input_delay,
        divergence_bound=spec.divergence_bound, disturbance=robot.disturbance(),
        theta_true=robot.theta_true(), report_reference=robot.reference_report,
        config=spec.record(),
        q0_offset=(None if spec["q0_offset"] is None else
                   np.broadcast_to(np.asarray(spec["q0_offset"], dtype=float),
                                   (robot.model().n,)).copy()),
    )
    return LoopSetup(**common) if ctrl is None else Setup(controller=ctrl, **common)


def episode_setup(spec: RunSpec | Mapping[str, Any], controller: str) -> Setup:
    """The :class:`~bench.sim.setup.Setup` of one episode of ``controller`` (``spec`` as
    :func:`run_episode` takes it)."""
    if not isinstance(spec, RunSpec):
        spec = resolve([(dict(spec), True)], controller)
    setup = loop_setup(spec, make_controller(controller, spec))
    assert isinstance(setup, Setup)
    return setup


def run_episode(spec: RunSpec | Mapping[str, Any], controller: str) -> Episode:
    """Run one closed-loop episode of controller ``controller``.

    Args:
        spec: the run resolved for this controller (e.g. by
            :meth:`~bench.experiments.scenarios.Scenario.effective`), or a plain mapping of
            keys, which is resolved here with every key taken as set by the user.
        controller: registered controller name.

    Returns:
        The recorded :class:`~bench.sim.episode.Episode` (a diverged run ends early).
    """
    wall0 = time.perf_counter()
    setup = episode_setup(spec, controller)
    try:
        ep = simulate(setup)
    except LawOutputError as exc:  # an external law failed or gave unusable output (guard.py)
        raise ControllerError(str(exc)) from None
    ep.wall_time_s = time.perf_counter() - wall0
    return ep


def run_episodes(specs: Sequence[RunSpec], controller: str) -> list[Episode]:
    """The episodes of ``controller`` on ``specs`` (resolved for it), in order: those of one
    control period, physics step count, input delay, acceleration source and kind of sensing
    stepped together by the batched loop (:func:`bench.sim.batch.simulate_batch`) when it can
    stack them (:func:`bench.sim.batch.why_not`), the others one by one
    (:func:`run_episode`). The batched loop gives every episode exactly the record of the
    single loop (tests/test_sim_batch.py); only the wall time differs (a batch's, shared
    equally by its episodes). A controller from outside the package
    (:func:`controllers.registry.origin`) always runs one by one, guarded.

    Raises:
        What :func:`run_episode` raises, for the first spec that raises it.
    """
    from bench.sim.batch import simulate_batch, why_not

    done: dict[int, Episode] = {}
    if len(specs) > 1 and origin(get_controller(controller).name) is None:
        try:
            setups = [loop_setup(s, make_controller(controller, s)) for s in specs]
        except ConfigError:  # refused before its first sample: each raises it as alone
            setups = []
        parts: dict[tuple[Any, ...], list[int]] = {}  # what why_not needs equal
        for k, st in enumerate(setups):
            parts.setdefault((st.control_period, st.substeps, st.input_delay, st.acceleration,
                              st.ahead, st.sensing is None, st.plant.n), []).append(k)
        for part in parts.values():
            group = [setups[k] for k in part]
            if len(group) > 1 and why_not(group) is None:  # type: ignore[arg-type]
                try:
                    done.update(zip(part, simulate_batch(group), strict=True))  # type: ignore[arg-type]
                except ConfigError:  # refused before the first sample: each raises its own
                    pass
    return [done[k] if k in done else run_episode(s, controller) for k, s in enumerate(specs)]
