"""Analytic test plant: the RT-robot of report 91.044 (eqs. 3.1–3.2), written by hand.

Coordinates :math:`q = (r, \\varphi)` [m, rad], horizontal plane (no gravity), no friction,
parameters :math:`\\theta = (\\theta_1, \\theta_2, \\theta_3) = (15\\,\\mathrm{kg},
5\\,\\mathrm{kg\\,m}, 25/3\\,\\mathrm{kg\\,m^2})`, :math:`a = \\theta_1 r - \\theta_2`:

.. math::

    H = \\begin{bmatrix}\\theta_1 & 0\\\\
        0 & \\theta_3 - 2\\theta_2 r + \\theta_1 r^2\\end{bmatrix},
    \\qquad
    C = \\begin{bmatrix}0 & -a\\dot\\varphi\\\\ a\\dot\\varphi & a\\dot r\\end{bmatrix}
    \\quad (\\text{Christoffel}, \\dot H - 2C \\text{ skew}).

Reusable pieces: :class:`RTRobotModel` (a :class:`~controllers.model.RegressorModel`),
:func:`rt_forward_dynamics`, :func:`rt_reference` (§3.2 trajectory) and
:func:`simulate_closed_loop` (RK4, continuous or sampled controller).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from controllers.base import Array, Controller
from controllers.model import RegressorModel

#: true RT-robot parameters θ1 [kg], θ2 [kg m], θ3 [kg m²] (report §3.1)
RT_THETA = np.array([15.0, 5.0, 25.0 / 3.0])

Reference = Callable[[float], tuple[Array, Array, Array]]


class RTRobotModel(RegressorModel):
    """Hand-written regressor :math:`Y(q,\\dot q,\\dot q_r,\\ddot q_r)\\theta = H\\ddot q_r
    + C\\dot q_r` of the RT-robot."""

    coords = ("r", "phi")
    theta_names = ("theta1", "theta2", "theta3")
    theta_units = ("kg", "kg m", "kg m^2")
    friction = ()

    def Y(self, q, qd, qdr, qddr):
        r, (rd, phid) = q[0], qd
        w = phid * qdr[0] + rd * qdr[1]  # φ̇ q̇r1 + ṙ q̇r2
        return np.array(
            [
                [qddr[0] - r * phid * qdr[1], phid * qdr[1], 0.0],
                [r * r * qddr[1] + r * w, -2.0 * r * qddr[1] - w, qddr[1]],
            ]
        )

    def H(self, q, theta):
        t1, t2, t3 = theta[:3]
        return np.diag([t1, t3 - 2.0 * t2 * q[0] + t1 * q[0] ** 2])

    def C(self, q: Array, qd: Array, theta: Array) -> Array:
        """Christoffel matrix :math:`C(q, \\dot q)`."""
        a = theta[0] * q[0] - theta[1]
        return np.array([[0.0, -a * qd[1]], [a * qd[1], a * qd[0]]])


RT = RTRobotModel()


def rt_forward_dynamics(q: Array, qd: Array, tau: Array, theta: Array = RT_THETA,
                        disturbance: Array | None = None) -> Array:
    """:math:`\\ddot q = H^{-1}(\\tau + d - C\\dot q)` [m/s², rad/s²]."""
    f = tau - RT.C(q, qd, theta) @ qd
    if disturbance is not None:
        f = f + disturbance
    return np.linalg.solve(RT.H(q, theta), f)


def rt_reference(t: float) -> tuple[Array, Array, Array]:
    """The §3.2 trajectory (r_d up, down, up; φ_d = π/2 t − ¼ sin 2πt), periodic in r for t > 3.

    Returns:
        ``(q_d, qd_d, qdd_d)`` at time ``t`` [s].
    """
    s, c = np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)
    u = t if t <= 1.0 else 1.0 + (t - 1.0) % 2.0  # phase: [0,1] up, then [1,2] down, [2,3] up
    sg = 1.0 if (u <= 1.0 or u >= 2.0) else -1.0
    r = 0.75 * (u - 2.0) + 0.25 if u >= 2.0 else (0.75 * u + 0.25 if u <= 1.0 else
                                                  -0.75 * (u - 2.0) + 0.25)
    r -= sg * 3.0 / (8 * np.pi) * s
    rd, rdd = sg * 0.75 * (1.0 - c), sg * 1.5 * np.pi * s
    phi, phid, phidd = np.pi / 2 * t - 0.25 * s, np.pi / 2 * (1.0 - c), np.pi**2 * s
    return np.array([r, phi]), np.array([rd, phid]), np.array([rdd, phidd])


def setpoint(q0: Array) -> Reference:
    """A constant nominal trajectory :math:`q_N = q_0`."""
    z = np.zeros(len(q0))
    return lambda t: (np.asarray(q0, dtype=float), z, z)


def simulate_closed_loop(ctrl: Controller, ref: Reference, t_end: float, dt: float,
                         q0: Array, qd0: Array, x0: Array | None = None, *,
                         theta: Array = RT_THETA, disturbance: Array | None = None,
                         sampled: bool = False, delayed_acc: bool = False) -> dict[str, Array]:
    """Run the controller on the analytic RT-robot.

    ``sampled=False``: one RK4 on ``[q, q̇, x_c]`` (continuous controller). The law is called
    twice per stage: τ does not depend on q̈, so the first call gives τ, the forward dynamics
    give the exact q̈, and the second call gives :math:`\\dot x_c` with it. ``sampled=True``:
    the harness's scheme — τ held over dt, :math:`x_c` by forward Euler, plant by one RK4 step;
    q̈ passed to the law is the exact acceleration at the sample under the new τ, or with
    ``delayed_acc`` the one of the previous sample (state and τ one period old, as MuJoCo's
    ``qacc`` read after ``mj_step``; zero at the first sample).

    Returns:
        dict of arrays ``t, q, qd, qdd, x, tau`` on the grid ``k dt`` (tau, qdd at the samples).
    """
    n = len(q0)
    x = ctrl.initial_state(q0, qd0, *ref(0.0)[:2]) if x0 is None else np.array(x0, dtype=float)

    last = [np.zeros(n)]  # acceleration of the previous sample (delayed_acc)

    def control(t, q, qd, xc):
        rq, rqd, rqdd = ref(t)
        tau, _ = ctrl.law(t, q, qd, np.zeros(n), rq, rqd, rqdd, xc)
        qdd = rt_forward_dynamics(q, qd, tau, theta, disturbance)
        _, xdot = ctrl.law(t, q, qd, last[0] if delayed_acc else qdd, rq, rqd, rqdd, xc)
        if delayed_acc:
            last[0] = qdd
        return tau, qdd, xdot

    def f_cont(t, z):
        q, qd, xc = z[:n], z[n : 2 * n], z[2 * n :]
        _, qdd, xdot = control(t, q, qd, xc)
        return np.concatenate([qd, qdd, xdot])

    def rk4(f, t, z):
        k1 = f(t, z)
        k2 = f(t + dt / 2, z + dt / 2 * k1)
        k3 = f(t + dt / 2, z + dt / 2 * k2)
        k4 = f(t + dt, z + dt * k3)
        return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    if delayed_acc and not sampled:
        raise ValueError("delayed_acc needs sampled=True")
    N = round(t_end / dt)
    out = {k: [] for k in ("t", "q", "qd", "qdd", "x", "tau")}
    z = np.concatenate([q0, qd0, x]).astype(float)
    for k in range(N + 1):
        t = k * dt
        q, qd, xc = z[:n], z[n : 2 * n], z[2 * n :]
        tau, qdd, xdot = control(t, q, qd, xc)
        for key, val in zip(out, (t, q, qd, qdd, xc, tau), strict=True):
            out[key].append(np.copy(val))
        if k == N:
            break
        if sampled:
            def f_plant(s, y, tau=tau):
                return np.concatenate(
                    [y[n:], rt_forward_dynamics(y[:n], y[n:], tau, theta, disturbance)])
            z = np.concatenate([rk4(f_plant, t, z[: 2 * n]), xc + dt * xdot])
        else:
            z = rk4(f_cont, t, z)
    return {k: np.array(v) for k, v in out.items()}
