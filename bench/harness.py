"""The closed loop: MuJoCo physics, sampled controller, sensing and observer.

One control sample n at :math:`t_n = n T_s`:

1. read the plant; with ideal sensing the controller sees the true ``(q, q̇, q̈)``; otherwise the
   encoders measure the positions and the observer returns its estimate, for
   :math:`t_{n+a}` where ``a`` is the observer's look-ahead (1 for the Kalman predictor, §5.2);
2. evaluate the control law at the reference of :math:`t_{n+a}`;
3. advance the controller state by forward Euler, :math:`x_c \\leftarrow x_c + T_s\\dot x_c`
   (the digital controller's update; its filters and estimates run at the control rate);
4. push the input through the delay line (``input_delay`` samples: 1 applies the input
   computed from sample n from sample n + 1) and hold it (zero-order hold) for the
   ``T_s / Δt`` physics steps of ``mj_step(m, d, nstep)``.

A run that produces a non-finite number, a MuJoCo instability warning or an error beyond the
divergence bound stops there and is recorded as diverged with its time and reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from bench.config import validate
from bench.errors import AdaptiveBenchError, ConfigError
from bench.gains import make_gains
from bench.observers import FilteredDifference, KalmanGain, KalmanObserver
from bench.robots import get_robot
from bench.sensing import DelayLine, Encoder, PositionSensor
from bench.timing import substeps
from controllers.base import Array, Controller
from controllers.registry import get as get_controller


@dataclass
class Episode:
    """Time series and bookkeeping of one run (all arrays sampled at the control instants).

    Attributes:
        t: sample times [s] (T,).
        q, qd: true controller coordinates and velocities (T × n).
        q_hat, qd_hat: what the controller saw (T × n).
        ref_q, ref_qd: desired controller coordinates (T × n).
        u: controller output applied (T × n) (after the delay line).
        theta: parameter estimates (T × p), report order, physical sign.
        report, report_d: actual and desired report coordinates (T × k).
        qpos: engine positions (T × nq) for videos.
        diverged: ``None`` or ``{"time": t, "reason": text}``.
    """

    config: dict[str, Any]
    controller: str
    coords: tuple[str, ...]
    units: tuple[str, ...]
    theta_names: tuple[str, ...]
    theta_units: tuple[str, ...]
    theta_true: Array
    t: Array
    q: Array
    qd: Array
    q_hat: Array
    qd_hat: Array
    ref_q: Array
    ref_qd: Array
    u: Array
    theta: Array
    report: Array
    report_d: Array
    qpos: Array
    diverged: dict[str, Any] | None = None
    wall_time_s: float = 0.0
    extras: dict[str, Array] = field(default_factory=dict)

    @property
    def error(self) -> Array:
        """Tracking error in report coordinates, desired − actual (T × k)."""
        return self.report_d - self.report


def make_controller(name: str, cfg: dict[str, Any]) -> Controller:
    """Build the controller ``name`` for a validated configuration."""
    robot = get_robot(cfg["robot"])
    model = robot.model(cfg)
    cls = get_controller(name)
    frac = cfg["ct_theta_fraction"] if not cls.adaptive else cfg["theta0_fraction"]
    theta0 = frac * robot.theta_nominal(cfg)
    return cls(model, make_gains(cfg, robot, model), theta0, adapt=cfg["adapt"])


class _Sensing:
    """Encoders + observer + look-ahead, built from the configuration."""

    def __init__(self, cfg: dict[str, Any], robot: Any, model: Any, n: int) -> None:
        self.kind = cfg["observer"]
        ts = cfg["control_period"]
        self.sensor = PositionSensor.uniform(
            Encoder(
                counts_per_rev=cfg["encoder_counts"] or None,
                scale=1.0,
                noise_std=cfg["encoder_noise"],
                seed=cfg["seed"],
            ),
            n,
        )
        scales = robot.encoder_scales(cfg)
        if scales is not None:
            self.sensor = PositionSensor(
                [
                    Encoder(cfg["encoder_counts"] or None, float(s), cfg["encoder_noise"], cfg["seed"])
                    for s in scales
                ]
            )
        self.ahead = 0
        self.obs: Any = None
        if self.kind == "kalman":
            p1, p2 = robot.observer_model(cfg)
            if cfg["kalman_gain"] == "report":
                if n != 2:
                    raise ConfigError("the report's Kalman gains exist for the two XY axes only")
                k = np.stack([KalmanGain.report(ax, ts) for ax in ("x", "y")])
            else:
                k = np.stack(
                    [
                        KalmanGain.optimal(p1[i], ts, cfg["kalman_q"], cfg["kalman_r"], cfg["kalman_bd"])
                        for i in range(n)
                    ]
                )
            self.obs = KalmanObserver(ts, p1, p2, k, bd=cfg["kalman_bd"])
            self.ahead = 1
        elif self.kind == "filtered_difference":
            self.obs = FilteredDifference(ts, cfg["diff_cutoff"])


_HUGE = 1e100


def _reason(d: mujoco.MjData, x: Array, tau: Array, bad_qacc: int, bound: float) -> str:
    if not (np.isfinite(d.qpos).all() and np.isfinite(x).all() and np.isfinite(tau).all()):
        return "non-finite state, estimate or input"
    if d.warning[bad_qacc].number > 0:
        return "MuJoCo reported an unstable acceleration (mjWARN_BADQACC)"
    if abs(d.qpos.sum() + x.sum() + tau.sum()) >= _HUGE:
        return "state, estimate or input beyond 1e100"
    return f"tracking error beyond {bound:g} (controller units)"


def run_episode(cfg_in: dict[str, Any], controller: str) -> Episode:
    """Run one closed-loop episode.

    Args:
        cfg_in: configuration (validated here; see :mod:`bench.config`).
        controller: registered controller name.

    Returns:
        The recorded :class:`Episode` (diverged runs end early, never raise).
    """
    wall0 = time.perf_counter()
    cfg = validate(cfg_in)
    robot = get_robot(cfg["robot"])
    robot.check(cfg)
    ts, dt = cfg["control_period"], cfg["physics_dt"]
    nstep = substeps(ts, dt)
    ctrl = make_controller(controller, cfg)
    plant = robot.plant(cfg)
    m = plant.model
    d = mujoco.MjData(m)
    n, p = plant.n, ctrl.p
    N = max(1, round(cfg["duration"] / ts))
    sensing = _Sensing(cfg, robot, ctrl.model, n)
    delay = cfg["input_delay"]
    a = sensing.ahead
    t_all = np.arange(N + a) * ts
    Rq, Rqd, Rqdd = robot.reference(cfg, t_all)
    plant.reset(d, Rq[0], Rqd[0])
    if cfg["disturbance"] is not None:
        plant.disturb(d, np.broadcast_to(np.asarray(cfg["disturbance"], dtype=float), (n,)))
    q0, qd0, _ = plant.read(d)
    x = ctrl.initial_state(q0.copy(), qd0.copy(), Rq[a], Rqd[a])
    if sensing.obs is not None:
        sensing.obs.reset(q0.copy(), qd0.copy())
    line = DelayLine(delay, initial=np.zeros(n))
    if sensing.ahead > delay:
        raise ConfigError(
            f"observer '{cfg['observer']}' predicts {sensing.ahead} sample(s) ahead: it needs "
            f"input_delay >= {sensing.ahead} (got {delay})"
        )
    bound = cfg["divergence_bound"] or robot.divergence_bound(cfg)
    use_acc = cfg["acceleration"]

    # preallocated records
    Q, QD, QH, QDH, U = (np.zeros((N, n)) for _ in range(5))
    TH = np.zeros((N, p))
    QPOS, QVEL = np.zeros((N, m.nq)), np.zeros((N, m.nv))
    diverged: dict[str, Any] | None = None
    u_prev = np.zeros(n)
    bad_qacc = mujoco.mjtWarning.mjWARN_BADQACC
    k_end = N
    with np.errstate(all="ignore"):
        for k in range(N):
            q, qd, qdd = plant.read(d)
            QPOS[k], QVEL[k] = d.qpos, d.qvel
            Q[k], QD[k] = q, qd
            if sensing.obs is None:
                qh, qdh, qddh = q, qd, (qdd if use_acc == "engine" else None)
            else:
                y = sensing.sensor.measure(plant.positions(d))
                # u(n): the input applied over [t_n, t_n+1), known in advance with a delay
                u_now = line.peek() if delay >= 1 else u_prev
                qh, qdh = sensing.obs.update(y, u_now)
                qddh = qdd if use_acc == "engine" else (
                    sensing.obs.acceleration() if use_acc == "observer" else None
                )
            QH[k], QDH[k] = qh, qdh
            TH[k] = x[:p]
            try:
                tau, xdot = ctrl.law(
                    t_all[k + a], qh, qdh, qddh, Rq[k + a], Rqd[k + a], Rqdd[k + a], x
                )
            except (AdaptiveBenchError, np.linalg.LinAlgError, FloatingPointError) as exc:
                # a law that cannot be evaluated (e.g. a singular estimated inertia) ends the
                # run like a divergence: recorded with time and reason, never raised
                diverged = {"time": float(t_all[k]), "reason": f"controller failed: {exc}"}
                k_end = k + 1
                U[k] = u_prev
                break
            x = x + ts * xdot
            u_prev = line.push(tau)
            U[k] = u_prev
            plant.write(d, u_prev)
            if plant.has_update:
                plant.update(d)
            mujoco.mj_step(m, d, nstep)
            # one cheap test per sample; the reason is worked out only when it fails
            if not (abs(d.qpos.sum() + x.sum() + tau.sum()) < _HUGE
                    and d.warning[bad_qacc].number == 0 and abs(Rq[k] - q).max() <= bound):
                reason = _reason(d, x, tau, bad_qacc, bound)
                diverged = {"time": float(t_all[k]), "reason": reason}
                k_end = k + 1
                break
    sl = slice(0, k_end)
    t = t_all[:N][sl]
    report = plant.report_coords(QPOS[sl], QVEL[sl])
    report_d = robot.reference_report(cfg, t, Rq[:N][sl])
    return Episode(
        config=cfg,
        controller=controller,
        coords=plant.report_names,
        units=plant.report_units,
        theta_names=ctrl.model.theta_names,
        theta_units=ctrl.model.theta_units,
        theta_true=robot.theta_true(cfg),
        t=t,
        q=Q[sl],
        qd=QD[sl],
        q_hat=QH[sl],
        qd_hat=QDH[sl],
        ref_q=Rq[:N][sl],
        ref_qd=Rqd[:N][sl],
        u=U[sl],
        theta=TH[sl],
        report=report,
        report_d=report_d,
        qpos=QPOS[sl],
        diverged=diverged,
        wall_time_s=time.perf_counter() - wall0,
    )
