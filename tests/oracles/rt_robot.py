"""Analytic reference of the RT robot (report 91.044, chapter 3), written from the report alone.

Coordinates and inputs in the report's order: :math:`q = (r, \\varphi)` [m, rad],
:math:`\\tau = (F, M)` [N, N m]. Horizontal plane, no gravity (errata E10).

Parameters (§3.1, the physical values chosen in errata E10, derived here and not imported
from the code under test): :math:`\\theta_1 = m + m_1`, :math:`\\theta_2 = m\\ell/2`,
:math:`\\theta_3 = I + m\\ell^2/3`, with m = 10 kg, ℓ = 1 m, m1 = 5 kg, I = 5 kg m², i.e.
θ = (15 kg, 5 kg m, 25/3 kg m²).

Rigid body (eqs. 3.1–3.2, errata E1: :math:`H_{22} = \\theta_3 - 2\\theta_2 r + \\theta_1 r^2`):

.. math::

    H = \\begin{bmatrix}\\theta_1 & 0\\\\ 0 & \\theta_3 - 2\\theta_2 r + \\theta_1 r^2\\end{bmatrix},
    \\qquad
    C = \\begin{bmatrix}0 & -a\\dot\\varphi\\\\ a\\dot\\varphi & a\\dot r\\end{bmatrix},
    \\quad a = \\theta_1 r - \\theta_2

(the Christoffel C of App. A, :math:`\\dot H - 2C` skew-symmetric), so that
:math:`C\\dot q = (-a\\dot\\varphi^2,\\ 2a\\dot r\\dot\\varphi)`, exactly eqs. 3.1–3.2.

Motor (eq. 3.15) on each joint, :math:`\\omega` the joint velocity:
:math:`\\dot T_e = -(r_a/l_a) T_e - (k_e k_t/l_a)\\,\\omega + (k_t/l_a)\\,u_r`.

Friction on the translation (eqs. 3.16–3.18):
:math:`f_w = (-\\theta_4\\,\\mathrm{sign}(\\dot r) - \\theta_5\\dot r,\\ 0)`.

Pieces: the dynamics (:func:`H`, :func:`C`, :func:`bias`, :func:`regressor`,
:func:`forward_dynamics`), the ODE right-hand sides (:func:`rhs_rigid`, :func:`rhs_motor`) and
their tight integration (:func:`integrate`), the §3.2 trajectory (:func:`reference`),
:class:`RTRobotModel` (the hand-written regressor as a controller model, :data:`RT`) and two
closed loops: :func:`closed_loop` (scipy, continuous time, with motor and friction) and
:func:`rk4_closed_loop` (RK4, continuous or sampled like the harness).

Nothing here imports the code under test except the controller interface
(:class:`~dynamics.model.RegressorModel`, which :class:`RTRobotModel` implements) and the
closed loops, which call a controller's ``law``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from controllers.base import Controller
from dynamics.model import RegressorModel

Array = NDArray[np.float64]
Reference = Callable[[float], tuple[Array, Array, Array]]

#: physical values of errata E10: bar mass m [kg], bar length ℓ [m], load m1 [kg], disk I [kg m²]
M_BAR, L_BAR, M_LOAD, I_DISK = 10.0, 1.0, 5.0, 5.0
#: θ1 = m + m1 [kg], θ2 = m ℓ/2 [kg m], θ3 = I + m ℓ²/3 [kg m²] (§3.1): (15, 5, 25/3)
THETA = np.array([M_BAR + M_LOAD, M_BAR * L_BAR / 2.0, I_DISK + M_BAR * L_BAR**2 / 3.0])
#: θ4 Coulomb [N], θ5 viscous [N s/m] (§3.4.3)
THETA_FRICTION = np.array([10.0, 5.0])
#: motor constants of §3.4.2 [Ohm, H, V s, N m/A]
RA, LA, KE, KT = 25.0, 1.0, 1.0, 1.0


# --- rigid body --------------------------------------------------------------------------
def H(q: Array, theta: Array = THETA) -> Array:
    """Inertia matrix of eq. 3.2 (errata E1)."""
    t1, t2, t3 = theta[:3]
    r = q[0]
    return np.array([[t1, 0.0], [0.0, t3 - 2.0 * t2 * r + t1 * r * r]])


def C(q: Array, qd: Array, theta: Array = THETA) -> Array:
    """Christoffel matrix of App. A."""
    a = theta[0] * q[0] - theta[1]
    return np.array([[0.0, -a * qd[1]], [a * qd[1], a * qd[0]]])


def bias(q: Array, qd: Array, theta: Array = THETA) -> Array:
    """:math:`C(q,\\dot q)\\dot q` written out from eqs. 3.1–3.2 (not through :func:`C`)."""
    a = theta[0] * q[0] - theta[1]
    return np.array([-a * qd[1] ** 2, 2.0 * a * qd[0] * qd[1]])


def regressor(q: Array, qd: Array, qdr: Array, qddr: Array) -> Array:
    """:math:`Y` with :math:`Y\\theta = H\\ddot q_r + C(q,\\dot q)\\dot q_r` (2 × 3).

    H and C are linear in θ, so column j is the expression evaluated at θ = e_j.
    """
    cols = [H(q, e) @ qddr + C(q, qd, e) @ qdr for e in np.eye(3)]
    return np.column_stack(cols)


def friction_force(qd: Array, theta_f: Array = THETA_FRICTION) -> Array:
    """:math:`f_w` of eq. 3.18 (Coulomb + viscous on r, nothing on φ)."""
    return np.array([-theta_f[0] * np.sign(qd[0]) - theta_f[1] * qd[0], 0.0])


def forward_dynamics(q: Array, qd: Array, tau: Array, theta: Array = THETA,
                     f_ext: Array | None = None) -> Array:
    """:math:`\\ddot q = H^{-1}(\\tau + f_{ext} - C\\dot q)` [m/s², rad/s²].

    ``f_ext``: friction :math:`f_w` or any other external generalised force (F, M).
    """
    f = np.asarray(tau, dtype=float) - bias(q, qd, theta)
    if f_ext is not None:
        f = f + f_ext
    return np.linalg.solve(H(q, theta), f)


# --- the controller-side model ------------------------------------------------------------
class RTRobotModel(RegressorModel):
    """Hand-written regressor :math:`Y(q,\\dot q,\\dot q_r,\\ddot q_r)\\theta = H\\ddot q_r
    + C\\dot q_r` of the RT-robot, as a controller model (no friction columns)."""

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
        return H(q, theta)

    def C(self, q: Array, qd: Array, theta: Array) -> Array:
        """Christoffel matrix :math:`C(q, \\dot q)`."""
        return C(q, qd, theta)


RT = RTRobotModel()


# --- ODE right-hand sides (solve_ivp) ----------------------------------------------------
def rhs_rigid(tau_fn: Callable[[float], Array], theta: Array = THETA
              ) -> Callable[[float, Array], Array]:
    """Eqs. 3.1–3.2 as a first-order ODE in ``x = (r, φ, ṙ, φ̇)`` under ``τ = tau_fn(t)``."""

    def f(t: float, x: Array) -> Array:
        q, qd = x[:2], x[2:4]
        return np.concatenate([qd, forward_dynamics(q, qd, tau_fn(t), theta)])

    return f


def rhs_motor(u_fn: Callable[[float], Array], friction: bool = False,
              theta: Array = THETA) -> Callable[[float, Array], Array]:
    """Rigid body + motor (3.15) [+ friction (3.16–3.18)]: ``x = (q, q̇, T_e)`` (6 states).

    ``u_fn(t)`` is the motor input voltage :math:`u_r` in report order.
    """

    def f(t: float, x: Array) -> Array:
        q, qd, te = x[:2], x[2:4], x[4:6]
        fw = friction_force(qd) if friction else None
        qdd = forward_dynamics(q, qd, te, theta, fw)
        te_dot = -(RA / LA) * te - (KE * KT / LA) * qd + (KT / LA) * u_fn(t)
        return np.concatenate([qd, qdd, te_dot])

    return f


def integrate(f: Callable[[float, Array], Array], x0: Array, t_eval: Array,
              breaks: tuple[float, ...] = (), rtol: float = 1e-11, atol: float = 1e-13
              ) -> Array:
    """Tight DOP853 integration of ``f`` on ``t_eval`` (T × len(x0)).

    ``breaks`` are times where the right-hand side is not smooth (the reference's jerk jumps
    at 1 s and 2 s, a held input): the integration restarts there so that the error stays at
    the tolerance level.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    edges = [t_eval[0], *[b for b in breaks if t_eval[0] < b < t_eval[-1]], t_eval[-1]]
    out = np.empty((len(t_eval), len(x0)))
    x = np.asarray(x0, dtype=float)
    for a, b in itertools.pairwise(edges):
        last = b == edges[-1]
        sel = (t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))
        sol = solve_ivp(f, (a, b), x, method="DOP853", t_eval=t_eval[sel], rtol=rtol,
                        atol=atol, dense_output=True)
        assert sol.success, sol.message
        out[sel] = sol.y.T
        x = sol.sol(b)
    return out


# --- the §3.2 reference, written from the report ------------------------------------------
def reference(t: float) -> tuple[Array, Array, Array]:
    """§3.2 desired trajectory ``(q_d, q̇_d, q̈_d)`` at time ``t`` [s].

    r_d goes up (0–1 s), down (1–2 s), up (2–3 s); φ_d = π/2 t − ¼ sin 2πt. Beyond 3 s r_d
    repeats down and up (period 2 s), φ_d continues (used for runs longer than §3.2's).
    """
    w = 2.0 * np.pi
    s, c = np.sin(w * t), np.cos(w * t)
    u = t if t <= 3.0 else 1.0 + (t - 1.0) % 2.0  # phase of r: u = t on [0, 3]
    if u < 1.0:
        r = 0.75 * u - 3.0 / (8.0 * np.pi) * s + 0.25
        sg = 1.0
    elif u < 2.0:
        r = -0.75 * (u - 2.0) + 3.0 / (8.0 * np.pi) * s + 0.25
        sg = -1.0
    else:
        r = 0.75 * (u - 2.0) - 3.0 / (8.0 * np.pi) * s + 0.25
        sg = 1.0
    rd = sg * (0.75 - 0.75 * c)
    rdd = sg * 1.5 * np.pi * s
    phi = np.pi / 2.0 * t - 0.25 * s
    phid = np.pi / 2.0 - np.pi / 2.0 * c
    phidd = np.pi**2 * s
    return np.array([r, phi]), np.array([rd, phid]), np.array([rdd, phidd])


#: times where the reference's third derivative jumps [s]
REFERENCE_BREAKS = (1.0, 2.0)


def setpoint(q0: Array) -> Reference:
    """A constant nominal trajectory :math:`q_N = q_0`."""
    z = np.zeros(len(q0))
    return lambda t: (np.asarray(q0, dtype=float), z, z)


# --- continuous-time closed loop (scipy) --------------------------------------------------
def closed_loop(ctrl, t_eval: Array, q0: Array, qd0: Array, *, motor: bool = False,
                friction: bool = False, rtol: float = 1e-9, atol: float = 1e-11
                ) -> dict[str, Array]:
    """Plant + controller in continuous time: ``z = (q, q̇, [T_e], x_c)`` by solve_ivp.

    The controller's ``law`` is called inside the right-hand side with the controller state
    as part of the ODE state (no sampling, no hold), on the §3.2 :func:`reference`. Without
    motor dynamics its output is the force/torque; with them it is the motor voltage
    :math:`u_r` of eq. 3.15.

    Returns:
        ``t``, ``q``, ``qd``, ``x`` (controller states) on ``t_eval``, and ``error``
        (:math:`q_d - q`, report coordinates).
    """
    n = 2
    m = 2 if motor else 0
    rq0, rqd0, _ = reference(float(t_eval[0]))
    x0 = ctrl.initial_state(np.asarray(q0, float), np.asarray(qd0, float), rq0, rqd0)

    def f(t: float, z: Array) -> Array:
        q, qd = z[:n], z[n : 2 * n]
        xc = z[2 * n + m :]
        rq, rqd, rqdd = reference(t)
        tau, xdot = ctrl.law(t, q, qd, None, rq, rqd, rqdd, xc)
        fw = friction_force(qd) if friction else None
        if motor:
            te = z[2 * n : 2 * n + m]
            qdd = forward_dynamics(q, qd, te, THETA, fw)
            te_dot = -(RA / LA) * te - (KE * KT / LA) * qd + (KT / LA) * tau
            return np.concatenate([qd, qdd, te_dot, xdot])
        qdd = forward_dynamics(q, qd, tau, THETA, fw)
        return np.concatenate([qd, qdd, xdot])

    z0 = np.concatenate([q0, qd0, np.zeros(m), x0]).astype(float)
    Z = integrate(f, z0, t_eval, REFERENCE_BREAKS, rtol=rtol, atol=atol)
    ref = np.array([reference(float(t))[0] for t in t_eval])
    return {
        "t": np.asarray(t_eval, dtype=float),
        "q": Z[:, :n],
        "qd": Z[:, n : 2 * n],
        "x": Z[:, 2 * n + m :],
        "error": ref - Z[:, :n],
    }


# --- closed loop on a fixed grid (RK4) ----------------------------------------------------
def rk4_closed_loop(ctrl: Controller, ref: Reference, t_end: float, dt: float,
                    q0: Array, qd0: Array, x0: Array | None = None, *,
                    theta: Array = THETA, disturbance: Array | None = None,
                    sampled: bool = False, delayed_acc: bool = False,
                    held_acc: bool = False) -> dict[str, Array]:
    """Run the controller on the analytic RT-robot with a fixed step ``dt``.

    ``sampled=False``: one RK4 on ``[q, q̇, x_c]`` (continuous controller). The law is called
    twice per stage: τ does not depend on q̈, so the first call gives τ, the forward dynamics
    give the exact q̈, and the second call gives :math:`\\dot x_c` with it. ``sampled=True``:
    the harness's scheme — τ held over dt, :math:`x_c` by forward Euler, plant by one RK4 step;
    q̈ passed to the law is the exact acceleration at the sample under the new τ, or with
    ``delayed_acc`` the one of the previous sample (state and τ one period old, as MuJoCo's
    ``qacc`` read after ``mj_step``, what the harness passed before it called ``mj_forward`` at
    the sample; zero at the first sample), or with ``held_acc`` the one of the sample's state
    under the τ held over the period that just ended (the harness's now: MuJoCo's ``qacc``
    after ``mj_forward`` at the sample, :math:`H(q_k)\\ddot q + h = \\tau_{k-1}`; τ = 0 before
    the first sample). ``disturbance``: a constant external generalised force (F, M),
    unmodelled.

    Returns:
        dict of arrays ``t, q, qd, qdd, x, tau`` on the grid ``k dt`` (tau, qdd at the samples).
    """
    n = len(q0)
    x = ctrl.initial_state(q0, qd0, *ref(0.0)[:2]) if x0 is None else np.array(x0, dtype=float)

    last = [np.zeros(n)]  # acceleration of the previous sample (delayed_acc)
    held = [np.zeros(n)]  # the input held over the period before the sample (held_acc)

    def control(t, q, qd, xc):
        rq, rqd, rqdd = ref(t)
        tau, _ = ctrl.law(t, q, qd, np.zeros(n), rq, rqd, rqdd, xc)
        qdd = forward_dynamics(q, qd, tau, theta, disturbance)
        seen = qdd
        if delayed_acc:
            seen, last[0] = last[0], qdd
        elif held_acc:
            seen, held[0] = forward_dynamics(q, qd, held[0], theta, disturbance), tau
        _, xdot = ctrl.law(t, q, qd, seen, rq, rqd, rqdd, xc)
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

    if (delayed_acc or held_acc) and not sampled:
        raise ValueError("delayed_acc and held_acc need sampled=True")
    if delayed_acc and held_acc:
        raise ValueError("delayed_acc or held_acc, not both")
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
                    [y[n:], forward_dynamics(y[:n], y[n:], tau, theta, disturbance)])
            z = np.concatenate([rk4(f_plant, t, z[: 2 * n]), xc + dt * xdot])
        else:
            z = rk4(f_cont, t, z)
    return {k: np.array(v) for k, v in out.items()}
