"""panda-real's published numbers: Gaz et al. (2019)'s identified Panda, read from its table.

The table is ``mjcf/panda_real/gaz2019.toml`` (the paper's Tables I, II, IV, VIII, IX with its
conventions; ``mjcf/panda_real/README.md`` gives the source of every number). This module reads
it once (:func:`table`) and gives what the plant, the scenarios and the identification study
use of it:

- :func:`friction_torque`: the sigmoid joint friction of Table I, per joint,

  .. math::

      \\tau_{f,j}(\\dot q_j) = \\frac{\\varphi_{1,j}}{1 + e^{-\\varphi_{2,j}(\\dot q_j +
      \\varphi_{3,j})}} - \\frac{\\varphi_{1,j}}{1 + e^{-\\varphi_{2,j}\\varphi_{3,j}}}
      \\qquad [\\mathrm{N\\,m}],

  the torque the joint *needs* to overcome friction (it is added to the inverse dynamics,
  :math:`\\tau = M\\ddot q + C\\dot q + g + \\tau_f`), zero at rest by construction;
- :data:`gaz_excitation`: the exciting trajectory of Table II, a finite Fourier series per
  joint (Swevers' form),

  .. math::

      q_j(t) = q_{0,j} + \\sum_{l=1}^{5} \\frac{a_{lj}}{l\\omega_f}\\sin(l\\omega_f t)
      - \\frac{b_{lj}}{l\\omega_f}\\cos(l\\omega_f t),

  :math:`\\omega_f = 0.15\\pi` rad/s (period 13.33 s; the robot ran 21 s of it), with its
  analytic velocity and acceleration; it starts moving (:math:`\\dot q(0) = \\sum_l a_{lj}
  \\ne 0`): a run starts the plant on the reference's state;
- :data:`pick_place`: a joint-space pick-and-place cycle (chosen, not from the paper):
  rest-to-rest quintic (minimum-jerk) segments between :data:`PICK_PLACE_WAYPOINTS`.
"""

from __future__ import annotations

import math
import tomllib
from functools import cache
from typing import Any

import numpy as np

from bench.robots.trajectories import Array, trajectory
from bench.sim.models import MJCF_DIR

#: the folder of the model and its table
PANDA_REAL_DIR = MJCF_DIR / "panda_real"
#: the table of published numbers
TABLE = PANDA_REAL_DIR / "gaz2019.toml"
N_JOINTS = 7


@cache
def table() -> dict[str, Any]:
    """The parsed ``gaz2019.toml`` (read once)."""
    with TABLE.open("rb") as fh:
        return tomllib.load(fh)


def friction_params() -> tuple[Array, Array, Array]:
    """``(φ1 [N m], φ2 [s/rad], φ3 [rad/s])`` of Table I, one entry per joint."""
    f = table()["friction"]
    return (np.array(f["phi1"], dtype=float), np.array(f["phi2"], dtype=float),
            np.array(f["phi3"], dtype=float))


def friction_torque(qd: Array) -> Array:
    """Table I's sigmoid friction torque (module docstring) at joint velocities ``qd``
    [rad/s], shape (..., 7) -> (..., 7) [N m]."""
    p1, p2, p3 = friction_params()
    return sigmoid_friction(np.asarray(qd, dtype=float), p1, p2, p3)


def sigmoid_friction(v: Array, p1: Array, p2: Array, p3: Array) -> Array:
    """:func:`friction_torque` with the parameters given: the logistic written as
    :math:`(1 + \tanh(x/2))/2`, which never overflows (``exp`` does beyond |x| ≈ 709)."""
    return 0.5 * p1 * (np.tanh(0.5 * p2 * (v + p3)) - np.tanh(0.5 * p2 * p3))  # type: ignore[no-any-return]


def friction_levels() -> tuple[Array, Array]:
    """The sigmoid's saturation levels ``(forward, backward)`` [N m]: φ1(1 − σ0) and −φ1σ0,
    σ0 = 1/(1 + e^{−φ2φ3}) (the limits of :func:`friction_torque` as q̇ → ±∞)."""
    p1, p2, p3 = friction_params()
    s0 = 1.0 / (1.0 + np.exp(-p2 * p3))
    return p1 * (1.0 - s0), -p1 * s0


def equivalent_coulomb() -> Array:
    """The symmetric Coulomb level closest to the sigmoid, φ1/2 [N m] (the mean of the two
    saturation levels): the friction part of θ when the controller's model has viscous +
    Coulomb columns (its viscous part is 0: the fitted law has no term growing with speed)."""
    return friction_params()[0] / 2.0


def _fourier() -> tuple[float, Array, Array, Array]:
    e = table()["excitation"]
    return (float(e["wf"]), np.array(e["a"], dtype=float), np.array(e["b"], dtype=float),
            np.array(e["q0"], dtype=float))


@trajectory("gaz_excitation", "Gaz et al. 2019, Table II (ω_f = 0.15π rad/s, 5 harmonics)")
def gaz_excitation(t: Array) -> tuple[Array, Array, Array]:
    """The exciting trajectory of Gaz et al. (2019), Table II (a Fourier series per joint)."""
    wf, a, b, q0 = _fourier()
    lw = wf * np.arange(1, a.shape[0] + 1)[:, None]  # (L, 1): l ω_f
    S, C = np.sin(lw * t[None, :]), np.cos(lw * t[None, :])  # (L, T)
    q = q0[None, :] + S.T @ (a / lw) - C.T @ (b / lw)
    qd = C.T @ a + S.T @ b
    qdd = -S.T @ (a * lw) + C.T @ (b * lw)
    return q, qd, qdd


#: the excitation's period 2π/ω_f [s] (13.33 s)
GAZ_PERIOD = 2.0 * math.pi / 0.471238898038469
#: the duration the paper's robot ran it [s]
GAZ_DURATION = 21.0

#: the pick-and-place cycle (chosen): (joint waypoint [rad], duration of the segment to it [s]);
#: ready -> pick (left, reaching down) -> dwell -> lift -> place (right) -> dwell -> ready
_READY = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)
_PICK = (0.5, 0.3, 0.0, -2.0, 0.0, 2.3, 1.285)
_LIFT = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, math.pi / 4)
_PLACE = (-0.5, 0.3, 0.0, -2.0, 0.0, 2.3, 0.285)
PICK_PLACE_WAYPOINTS: tuple[tuple[tuple[float, ...], float], ...] = (
    (_PICK, 1.5), (_PICK, 0.5), (_LIFT, 1.5), (_PLACE, 1.5), (_PLACE, 0.5), (_READY, 1.5))
#: the cycle's start and duration [s] (7 s)
PICK_PLACE_START = _READY
PICK_PLACE_DURATION = sum(d for _, d in PICK_PLACE_WAYPOINTS)


@trajectory("pick_place", "chosen: joint-space pick-and-place, quintic rest-to-rest segments")
def pick_place(t: Array) -> tuple[Array, Array, Array]:
    """A pick-and-place cycle: quintic rest-to-rest segments ready → pick → lift → place → ready."""
    t = np.asarray(t, dtype=float)
    q = np.tile(np.array(PICK_PLACE_START), (len(t), 1))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    start, t0 = np.array(PICK_PLACE_START), 0.0
    for way, dur in PICK_PLACE_WAYPOINTS:
        end = np.array(way)
        s = np.clip((t - t0) / dur, 0.0, 1.0)[:, None]
        inside = ((t >= t0) & (t < t0 + dur))[:, None]
        h = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)  # minimum jerk, h(0) = 0, h(1) = 1
        hd = 30.0 * s**2 * (1.0 - s) ** 2 / dur
        hdd = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / dur**2
        after = (t >= t0)[:, None]
        q = np.where(after, start + h * (end - start), q)
        qd = np.where(inside, hd * (end - start), qd)
        qdd = np.where(inside, hdd * (end - start), qdd)
        start, t0 = end, t0 + dur
    return q, qd, qdd


def _num(v: float) -> str:
    """Full precision (``repr``); below 1e-12 (cos(π/2)·d) written as 0."""
    return "0" if abs(float(v)) < 1e-12 else repr(float(v))


def _next_origin(i: int) -> tuple[float, float, float]:
    """The origin of frame i + 2 (the flange after link 7) in frame i + 1 [m] (drawn only)."""
    tab = table()
    if i + 1 == N_JOINTS:
        return (0.0, 0.0, float(tab["flange"]["d"]))
    a, d, alpha = (float(x) for x in tab["dh"]["rows"][i + 1])
    return (a, -math.sin(alpha) * d, math.cos(alpha) * d)


def mjcf_bodies() -> list[str]:
    """The ``<body>`` tree of ``panda_real.xml`` from the table (how the file was written;
    ``tests/test_robots_panda_real.py`` checks the file against an independent build)."""
    tab, lim = table(), table()["limits"]
    out, ind = [], "    "
    for i in range(N_JOINTS):
        a, d, alpha = (float(x) for x in tab["dh"]["rows"][i])
        pos = (a, -math.sin(alpha) * d, math.cos(alpha) * d)  # Rx(α) Tx(a) · (0, 0, d)
        quat = (math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0)  # Rx(α)
        xx, xy, xz, yy, yz, zz = tab["links"]["inertia"][i]
        c = tab["links"]["com"][i]
        out += [f'{ind}<body name="link{i + 1}" pos="{" ".join(map(_num, pos))}" '
                f'quat="{" ".join(map(_num, quat))}">',
                f'{ind}  <joint name="joint{i + 1}" range="{_num(lim["lower"][i])} '
                f'{_num(lim["upper"][i])}" actuatorfrcrange="{-lim["effort"][i]:g} '
                f'{lim["effort"][i]:g}"/>',
                f'{ind}  <inertial pos="{" ".join(map(_num, c))}" '
                f'mass="{_num(tab["links"]["mass"][i])}" '
                f'fullinertia="{" ".join(map(_num, (xx, yy, zz, xy, xz, yz)))}"/>',
                f'{ind}  <geom name="link{i + 1}" type="sphere" size="0.06"/>']
        nxt = _next_origin(i)
        if math.hypot(*nxt) > 1e-9:
            out.append(f'{ind}  <geom name="link{i + 1}_arm" type="capsule" size="0.045" '
                       f'fromto="0 0 0 {" ".join(map(_num, nxt))}"/>')
        ind += "  "
    out.append(f'{ind}<site name="ee" pos="0 0 {_num(tab["flange"]["d"])}"/>')
    for _ in range(N_JOINTS):
        ind = ind[:-2]
        out.append(f"{ind}</body>")
    return out


__all__ = [
    "GAZ_DURATION",
    "GAZ_PERIOD",
    "N_JOINTS",
    "PANDA_REAL_DIR",
    "PICK_PLACE_DURATION",
    "PICK_PLACE_START",
    "PICK_PLACE_WAYPOINTS",
    "TABLE",
    "equivalent_coulomb",
    "friction_levels",
    "friction_params",
    "friction_torque",
    "gaz_excitation",
    "mjcf_bodies",
    "pick_place",
    "sigmoid_friction",
    "table",
]
