"""Identification of a robot's base parameters from a log: the whole chain and its result.

:func:`identify` reads nothing itself: it takes a :class:`~bench.identification.log.Log` (and
optionally a second one for validation, or a held-out fraction of the first), processes it
(:mod:`~bench.identification.processing`), estimates (:mod:`~bench.identification.estimate`,
and with ``consistent`` :mod:`~bench.identification.consistent`), and scores the prediction
on the held-out samples against the **unfiltered** torque, at every sample of the held-out
part (not decimated), so that its RMS is comparable with the torque sensor's noise
(:class:`Identification`).
:func:`identification_model` is the model a robot's controller uses, with friction columns.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.linalg

from bench.errors import ParameterError
from bench.identification.consistent import ConsistentFit, consistent_fit
from bench.identification.estimate import MIN_SPEED, Fit, fit, predict, regressor, rows_kept
from bench.identification.log import Array, Log
from bench.identification.processing import Processing, Samples, process
from dynamics.base_model import BaseParameterModel

#: the ``theta0`` file's format tag (``run --theta0-from``)
THETA0_FORMAT = "adaptive-bench theta0 v1"


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    Attributes:
        robot: the robot's registry name.
        fit: the least-squares estimate (:class:`~bench.identification.estimate.Fit`).
        consistent: the physically consistent estimate (None: not asked for).
        theta: the estimate reported (the consistent one when computed, else ``fit.theta``).
        validation_rms: per-joint RMS of measured (unfiltered) − predicted torque on the
            validation samples [N m, N] (None: no validation), over the rows the fit uses
            (a joint with a Coulomb column at rest is left out: the friction of a stuck joint
            is anything within ±its Coulomb level, a function of no measured signal);
            validation_rms_all: the same over every row.
        validation: the validation samples and the prediction there (for the figure).
        processing: the options used; samples: number of regression samples.
    """

    robot: str
    fit: Fit
    consistent: ConsistentFit | None
    theta: Array
    validation_rms: Array | None
    processing: Processing
    samples: int
    validation: tuple[Samples, Array] | None = field(default=None, repr=False)
    coords: tuple[str, ...] = ()
    validation_rms_all: Array | None = None

    def to_json(self) -> dict[str, Any]:
        """The result as JSON-ready data (also a ``theta0`` file for ``run --theta0-from``:
        ``format``, ``robot``, ``theta_names``, ``theta``)."""
        f = self.fit
        out: dict[str, Any] = {
            "format": THETA0_FORMAT, "robot": self.robot, "theta_names": list(f.names),
            "theta_units": list(f.units), "theta": [float(x) for x in self.theta],
            "estimator": f.method + ("+consistent" if self.consistent is not None else ""),
            "theta_ls": [float(x) for x in f.theta],
            "se": [float(x) if np.isfinite(x) else None for x in f.se],
            "condition_number": f.cond, "condition_number_scaled": f.cond_scaled,
            "unidentified": list(f.unidentified), "residual_sigma": f.sigma.tolist(),
            "newey_west_lag": f.lag, "samples": self.samples, "coords": list(self.coords),
            "processing": {k: getattr(self.processing, k) for k in (
                "rate", "cutoff", "order", "window", "polyorder", "decimated_rate")},
        }
        if self.validation_rms is not None:
            out["validation_rms"] = self.validation_rms.tolist()
        if self.validation_rms_all is not None:
            out["validation_rms_all_rows"] = self.validation_rms_all.tolist()
        if self.consistent is not None:
            out["consistent"] = {"status": self.consistent.status,
                                 "solver": self.consistent.solver,
                                 "standard_parameters": self.consistent.pi.tolist()}
        return out

    def table(self) -> str:
        """A text table: each parameter, its estimate, standard error and relative error."""
        f = self.fit
        w = max(len(n) for n in f.names)
        lines = [f"identified {self.robot}: {len(f.names)} base parameters from {self.samples} "
                 f"samples ({f.method.upper()}{', consistent' if self.consistent else ''}); "
                 f"cond(A) = {f.cond:.4g}, with unit columns {f.cond_scaled:.4g}"]
        for nm, u, th, ls, se in zip(f.names, f.units, self.theta, f.theta, f.se, strict=True):
            lines.append(f"  {nm:{w}s}  {th:+.6g}  (LS {ls:+.6g} ± {se:.3g}) [{u}]")
        lines.append("not identified by this log: " + (", ".join(f.unidentified) or "none"))
        lines.append("residual σ per joint [N m]: " + " ".join(f"{s:.4g}" for s in f.sigma))
        if self.validation_rms is not None and self.validation_rms_all is not None:
            lines.append("validation torque RMS per joint [N m]: "
                         + " ".join(f"{s:.4g}" for s in self.validation_rms)
                         + " (moving joints); every row: "
                         + " ".join(f"{s:.4g}" for s in self.validation_rms_all))
        return "\n".join(lines)


def identification_model(robot: str, friction: bool = True,
                         armature: bool | None = None) -> BaseParameterModel:
    """The base-parameter model of a registered arm as its controller builds it, with viscous
    + Coulomb columns on every joint when ``friction`` (so that the estimate can be a run's
    ``theta0`` when the run estimates friction) and rotor-inertia columns as the robot's
    ``model_armature`` (``armature``: override)."""
    from bench.robots import get_robot
    from bench.robots.arm.check import arm_model
    from bench.robots.arm.robot import ArmRobot

    cls = get_robot(robot)
    if not issubclass(cls, ArmRobot):
        raise ParameterError(f"robot {robot!r} is not an arm from a model file: identification "
                             "needs its base-parameter model")
    info = cls.inspect()
    params: Any = cls.Params()
    arm = bool(params.model_armature) if armature is None else bool(armature)
    return arm_model(info.model_file, info.gravity, info.joints, arm, friction,
                     cls.model_source)


def identify(model: BaseParameterModel, log: Log, *, robot: str = "robot",
             processing: Processing | None = None, method: Literal["ols", "wls"] = "wls",
             consistent: bool = False, validate: float | None = None,
             validation_log: Log | None = None, sigmoid: float | None = None,
             min_speed: float = MIN_SPEED) -> Identification:
    """Identify the base parameters of ``model`` from ``log`` (module docstring).

    Args:
        model: the base-parameter model (:func:`identification_model`).
        log: the log; ``validate``: hold out its last fraction for validation, or
            ``validation_log``: validate on a second log (not both).
        processing: the processing options (default :class:`Processing`).
        method: ``"ols"`` or ``"wls"``; consistent: also the LMI-constrained estimate
            (reported as ``theta``).
        sigmoid: velocity scale of sigmoid friction columns [rad/s] (None: none; not with
            ``consistent``).
        min_speed: see :func:`~bench.identification.estimate.fit` (its ``guard``: half the
            Savitzky-Golay window plus ``1 / cutoff``).

    Raises:
        LogError: a log with other joints than the model, or too short.
        ParameterError: incompatible options.
    """
    opts = processing or Processing()
    log.check_joints(model.n, robot)
    if validate is not None and validation_log is not None:
        raise ParameterError("give --validate FRACTION or a validation log, not both")
    if sigmoid is not None and consistent:
        raise ParameterError("the consistent estimate has no sigmoid columns: use one of "
                             "--consistent and --sigmoid")
    val_log = validation_log
    if validate is not None:
        log, val_log = log.split(validate)
    if val_log is not None:
        val_log.check_joints(model.n, robot)
    s = process(log, opts)
    guard = 0.5 * opts.window + (1.0 / opts.cutoff if opts.cutoff else 0.0)
    A3 = regressor(model, s.q, s.dq, s.ddq, sigmoid)
    f = fit(model, s, method, sigmoid, cutoff=opts.cutoff, min_speed=min_speed,
            filtered_torque=opts.filter_torque, guard=guard, A3=A3)
    cf = None
    theta = f.theta
    if consistent:
        keep = rows_kept(model, s.dq, min_speed, round(guard * s.rate))
        A3 = A3 * keep[:, :, None]
        w = 1.0 / f.sigma if method == "wls" else np.ones(model.n)
        R = scipy.linalg.qr((A3 * w[None, :, None]).reshape(-1, model.p), mode="r")[0]
        cf = consistent_fit(model, R[: model.p], f.theta)
        theta = cf.theta
    rms, val, rms_all = None, None, None
    if val_log is not None:
        # every sample of the held-out part (no decimation): the RMS against the unfiltered
        # torque then rests on all of its samples
        sv = process(val_log, dataclasses.replace(opts, decimated_rate=None))
        pred = predict(model, sv, theta, sigmoid)
        keep = rows_kept(model, sv.dq, min_speed, round(guard * sv.rate))
        err2 = (sv.tau_raw - pred) ** 2
        rms = np.sqrt((err2 * keep).sum(0) / np.maximum(keep.sum(0), 1))
        rms_all = np.sqrt(err2.mean(0))
        val = (sv, pred)
    return Identification(robot, f, cf, np.asarray(theta, dtype=float), rms, opts, len(s.t),
                          val, tuple(model.coords), rms_all)
