"""What an episode needs before its first sample: the plant, sensing, reference and timing.

A :class:`LoopSetup` holds everything of one episode but its control law (the Gymnasium
environment drives one with an external input, :mod:`bench.gym`); a :class:`Setup` adds the
law (:func:`bench.sim.loop.simulate`, :func:`bench.sim.batch.simulate_batch`). Both are built
off the clock (:mod:`bench.experiments.episode`); the loop reads them and changes nothing in
them but the plant's and the observer's state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from bench.sim.plant import Plant
from bench.sim.sensing import Sensing
from controllers.base import Array, Controller


@dataclass
class LoopSetup:
    """Everything one episode needs but its control law, built before it starts.

    Attributes:
        plant: the plant (its model and coordinate maps).
        sensing: encoders + observer, or ``None`` for ideal sensing (true state).
        acceleration: the q̈ a law gets: ``"engine"`` (MuJoCo's at the sample: the state of
            sample k under the input held over the period that just ended, by ``mj_forward``,
            :meth:`bench.sim.plant.Plant.sample`), ``"observer"`` (the observer's estimate)
            or ``"none"``.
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
        q0_offset: the plant's initial position minus the reference's start (controller
            coordinates), or ``None`` (the plant starts on the reference).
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
    q0_offset: Array | None = field(default=None, kw_only=True)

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
    their list views), 6 signal rows, the controller's whole state (the estimates
    :attr:`~bench.sim.episode.Episode.theta` are a view of the recorded
    :attr:`~bench.sim.episode.Episode.state`), qpos and qvel."""
    m, n = plant.model, plant.n
    state = 1 if ctrl is None else ctrl.p + ctrl.n_extra()
    return 8 * (1 + 9 * n + state + m.nq + m.nv) + 3 * 120 + 40
