"""Concurrent-learning adaptation (Chowdhary and Johnson 2010): Slotine-Li's rule plus a term
on recorded data, with its rank condition monitored.

The control is Slotine-Li's (:mod:`controllers.slotine_li`). Concurrent learning adds to the
instantaneous rule the prediction errors of stored data points :math:`(W_j, \\tau_{f,j})`,
:math:`\\sum_j W_j^T R(W_j\\hat\\theta - \\tau_{f,j})`; the data here are the filtered regressor
and torque of :mod:`controllers.prediction`, and the points are recorded continuously over a
window :math:`[0, T_r]` as the time averages

.. math::

    \\Sigma(t) = \\frac{1}{T_r}\\int_0^{\\min(t, T_r)} W^T R W\\,dt, \\qquad
    b(t) = \\frac{1}{T_r}\\int_0^{\\min(t, T_r)} W^T R\\,\\tau_f\\,dt, \\qquad R = K_d^{-1}

(the limit of a dense history stack; a sum over points would make the state jump, which a
continuous-time law cannot). With :math:`W\\theta = \\tau_f` on the nominal plant,
:math:`\\Sigma\\hat\\theta - b = \\Sigma\\tilde\\theta`, and the rule

.. math::

    \\dot{\\hat\\theta} = -\\Gamma^{-1}\\big(Y^T s + \\kappa_c(\\Sigma\\hat\\theta - b)\\big)

gives, with :math:`V = \\tfrac12 s^T H s + \\tfrac12\\tilde\\theta^T\\Gamma\\tilde\\theta`,
:math:`\\dot V = -s^T K_d s - \\kappa_c\\tilde\\theta^T\\Sigma\\tilde\\theta \\le 0`.
Chowdhary and Johnson's **rank condition** is that the recorded data span the parameter
space: :math:`\\operatorname{rank}\\Sigma = p`, i.e. :math:`\\lambda_{\\min}(\\Sigma) > 0`. Then,
after the window, :math:`\\dot V \\le -\\kappa_c\\lambda_{\\min}(\\Sigma)\\|\\tilde\\theta\\|^2` and the
estimates converge exponentially without persistent excitation from then on. Whether the
window met the condition is read from the state: :meth:`Concurrent.rank_condition`
(``rank``, :math:`\\lambda_{\\min}`, :math:`\\lambda_{\\max}` of Σ); Σ is part of the
recorded controller state, so a saved run (``--save``) holds it at every sample, and the
run's metrics report it (``rank_condition``, :mod:`bench.evaluation.rank_condition`).

Gains: :math:`K_d` = ``kd`` (> 0), Λ = ``Lambda``, :math:`\\Gamma^{-1}` = ``gamma_inv``,
:math:`\\kappa_c` = ``kappa_c``, :math:`T_r` = ``record_s`` [s], :math:`\\lambda_f` =
``lambda_f`` [1/s]. The filter reads the measured acceleration; adaptation off needs none.
The state holds :math:`\\hat\\theta`, the filter (:math:`np + n`), Σ (:math:`p^2`) and b (p).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from benchcore.errors import ControllerError
from benchcore.params import Params, param
from benchcore.stacked import dot, mv
from controllers import prediction
from controllers.base import Array, Controller
from controllers.gains import Adaptation, SlidingGains
from controllers.registry import register
from controllers.robust import Robust

#: relative level below which an eigenvalue of Σ counts as zero (rank of the recorded data)
RANK_TOL = 1e-9


def recorded_data(x: Array, n: int, p: int) -> tuple[Array, Array]:
    """The recorded data :math:`(\\Sigma, b)` in the state ``x`` of an ``n``-axis,
    ``p``-parameter law (leading axes kept: one state, a batch or a record's samples)."""
    a, lead = p + prediction.size(n, p), x.shape[:-1]
    return x[..., a : a + p * p].reshape(*lead, p, p), x[..., a + p * p :]


def rank_of(S: Array) -> tuple[Array, Array, Array]:
    """``(rank, λ_min, λ_max)`` of each matrix Σ in ``S`` (…, p, p): eigenvalues of its
    symmetric part below :data:`RANK_TOL` × λ_max count as zero (rank 0 for Σ = 0)."""
    ev = np.linalg.eigvalsh(0.5 * (S + np.swapaxes(S, -1, -2)))
    top = ev[..., -1]
    rank = np.sum(ev > RANK_TOL * top[..., None], axis=-1)
    return np.asarray(np.where(top > 0.0, rank, 0)), np.asarray(ev[..., 0]), np.asarray(top)


@dataclass(frozen=True)
class ConcurrentParams(SlidingGains, Adaptation, Robust):
    """Gains of concurrent learning: :math:`K_d`, Λ, Γ⁻¹, :math:`\\kappa_c`, :math:`T_r`,
    :math:`\\lambda_f`; the robust modifications of :mod:`controllers.robust` (ε = s,
    G = Γ⁻¹)."""

    owner: ClassVar[str] = "concurrent"
    kappa_c: float = param(1.0, lo=0.0, hi=1e6, tune=(0.1, 10.0),
                           doc="weight κ_c of the recorded-data term")
    record_s: float = param(2.0, unit="s", lo=1e-6, hi=1e6,
                            doc="recording window T_r of the data Σ, b")
    lambda_f: float = param(20.0, unit="1/s", lo=1e-6, hi=1e5, tune=(0.1, 10.0),
                            doc="pole λ_f of the torque and regressor filter")


@register("concurrent")
class Concurrent(Controller):
    """Slotine-Li with a concurrent-learning term on data recorded over :math:`[0, T_r]`."""

    display_name = "Concurrent learning"
    Params: ClassVar[type[Params]] = ConcurrentParams
    batched = True  # the law broadcasts (benchcore.stacked)
    needs_acceleration = True

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        self.kd, self.Lam = self.axis("kd"), self.axis("Lambda")
        if np.any(self.kd <= 0.0):
            raise ControllerError(f"{self.name}.kd must be > 0 on every axis (R = K_d⁻¹), "
                                  f"got {self.kd.tolist()}")
        self.gamma_inv = self.per_param("gamma_inv") if self.adapt else np.zeros(self.p)
        self.r_rec = 1.0 / (self.kd * float(self.params.record_s))  # R / T_r (diagonal)
        self.kappa_c = np.array([float(self.params.kappa_c)])
        self.record_s = float(self.params.record_s)
        self.lam_f = np.array([float(self.params.lambda_f)])
        self.robust_setup(self.gamma_inv)

    def n_extra(self) -> int:
        return prediction.size(self.n, self.p) + self.p * self.p + self.p

    def data(self, x: Array) -> tuple[Array, Array]:
        """The recorded data :math:`(\\Sigma, b)` held in the state."""
        return recorded_data(x, self.n, self.p)

    def rank_condition(self, x: Array) -> tuple[int, float, float]:
        """``(rank, λ_min, λ_max)`` of Σ in the state ``x`` of one episode: the rank condition
        holds when ``rank`` equals p (eigenvalues below :data:`RANK_TOL` × λ_max count as
        zero)."""
        rank, lo, hi = rank_of(self.data(np.asarray(x, dtype=float))[0])
        return int(rank), float(lo), float(hi)

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        p, n = self.p, self.n
        qe, qde = ref_q - q, ref_qd - qd
        qdr, qddr = ref_qd + self.Lam * qe, ref_qdd + self.Lam * qde
        s = qd - qdr
        Y = self.model.Y(q, qd, qdr, qddr)
        theta = x[..., :p]  # (a leading batch axis: benchcore.stacked)
        tau = dot(Y, theta) - self.kd * s
        if not self.adapt:
            return tau, np.zeros_like(x)
        if qdd is None:
            raise ControllerError(f"{self.name}: the torque filter needs the measured "
                                  f"acceleration")
        W, tau_f = prediction.unpack(x[..., p : p + prediction.size(n, p)], n, p)
        z_dot = prediction.derivative(W, tau_f, self.model.Y(q, qd, qd, qdd), tau, self.lam_f)
        S, b = self.data(x)
        theta_dot = -self.gamma_inv * (dot(s, Y) + self.kappa_c * (mv(S, theta) - b))
        if self.robust_on:  # controllers.robust, ε = s (the data term too)
            theta_dot = self.robust_update(theta_dot, theta, s)
        if t < self.record_s:  # record: Σ̇ = Wᵀ R W / T_r = Σ_i (R_i/T_r) w_iᵀ w_i, ḃ = Wᵀ R τ_f / T_r
            S_dot = np.zeros_like(S)
            for i in range(n):
                w = W[..., i, :]
                S_dot = S_dot + self.r_rec[..., i : i + 1, None] * (w[..., :, None]
                                                                     * w[..., None, :])
            b_dot = dot(self.r_rec * tau_f, W)
        else:
            S_dot, b_dot = np.zeros_like(S), np.zeros_like(b)
        return tau, np.concatenate([theta_dot, z_dot, S_dot.reshape(*S.shape[:-2], -1), b_dot],
                                   axis=-1)
