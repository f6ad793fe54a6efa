"""Slotine and Li's composite adaptive control (1989): tracking error and filtered torque
prediction error in one rule.

The control is Slotine-Li's (:mod:`controllers.slotine_li`, eqs. 2.6–2.7 of report 91.044);
the rule adds the prediction error of the filtered model (:mod:`controllers.prediction`):

.. math::

    \\dot q_r &= \\dot q_d + \\Lambda q_e, \\qquad s = \\dot q - \\dot q_r \\\\
    \\tau &= Y(q, \\dot q, \\dot q_r, \\ddot q_r)\\hat\\theta - K_d s \\\\
    \\varepsilon &= W\\hat\\theta - \\tau_f = W\\tilde\\theta \\\\
    \\dot{\\hat\\theta} &= -\\Gamma^{-1}\\big(Y^T s + W^T R\\,\\varepsilon\\big),
    \\qquad R = \\kappa K_d^{-1}

Slotine and Li allow any uniformly positive definite weight :math:`R(t)`; taking
:math:`R = \\kappa K_d^{-1}` gives :math:`W^T R\\varepsilon` the units of :math:`Y^T s`
(:math:`K_d^{-1}\\varepsilon` is a velocity), so the weight κ is a pure number that means the same
on every robot. On the nominal plant (:math:`H\\dot s + Cs + K_d s = -Y\\tilde\\theta`,
:math:`\\dot H - 2C` skew),

.. math::

    V = \\tfrac12 s^T H s + \\tfrac12\\tilde\\theta^T\\Gamma\\tilde\\theta, \\qquad
    \\dot V = -s^T K_d s - \\kappa\\,\\varepsilon^T K_d^{-1}\\varepsilon \\le 0:

the prediction term adds a second negative term, so the estimates are driven by both the
tracking and the prediction error, and converge wherever :math:`W` is exciting. Gains:
:math:`K_d` = ``kd`` (> 0), Λ = ``Lambda``, :math:`\\Gamma^{-1}` = ``gamma_inv``, κ =
``kappa``, the filter pole :math:`\\lambda_f` = ``lambda_f`` [1/s]. The filter reads the
measured acceleration (:mod:`controllers.prediction`); adaptation off needs none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from benchcore.errors import ControllerError
from benchcore.params import Params, param
from benchcore.stacked import dot
from controllers import prediction
from controllers.base import Array, Controller
from controllers.gains import Adaptation, SlidingGains
from controllers.registry import register
from controllers.robust import Robust


@dataclass(frozen=True)
class CompositeGains(SlidingGains, Adaptation, Robust):
    """The gains every composite rule shares: :math:`K_d`, Λ, Γ⁻¹, κ, :math:`\\lambda_f`; the
    robust modifications of :mod:`controllers.robust` (ε = s, G = Γ⁻¹; the rule with gain
    adaptation takes their least-squares forms, :mod:`controllers.composite_ls`)."""

    kappa: float = param(0.1, lo=0.0, hi=1e6, tune=(0.1, 10.0),
                         doc="weight κ of the prediction error, R = κ K_d⁻¹")
    lambda_f: float = param(20.0, unit="1/s", lo=1e-6, hi=1e5, tune=(0.1, 10.0),
                            doc="pole λ_f of the torque and regressor filter")


@dataclass(frozen=True)
class CompositeParams(CompositeGains):
    """Gains of the composite law."""

    owner: ClassVar[str] = "composite"


@register("composite")
class Composite(Controller):
    """Composite adaptive control: Slotine-Li plus the filtered torque prediction error."""

    display_name = "Composite"
    Params: ClassVar[type[Params]] = CompositeParams
    batched = True  # the law broadcasts (benchcore.stacked)
    needs_acceleration = True
    #: the rule applies the robust modifications itself (composite_ls: its gain P(t))
    robust_in_rule = False

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        self.kd, self.Lam = self.axis("kd"), self.axis("Lambda")
        if np.any(self.kd <= 0.0):
            raise ControllerError(f"{self.name}.kd must be > 0 on every axis (R = κ K_d⁻¹), "
                                  f"got {self.kd.tolist()}")
        self.gamma_inv = self.per_param("gamma_inv") if self.adapt else np.zeros(self.p)
        self.kappa_kd = float(self.params.kappa) / self.kd  # R = κ K_d⁻¹ (diagonal)
        self.lam_f = np.array([float(self.params.lambda_f)])
        self.robust_setup(self.gamma_inv)

    def n_extra(self) -> int:
        return prediction.size(self.n, self.p)

    def prediction_error(self, x: Array) -> Array:
        """:math:`\\varepsilon = W\\hat\\theta - \\tau_f` from the state [N, N m]."""
        p = self.p
        W, tau_f = prediction.unpack(x[..., p : p + prediction.size(self.n, p)], self.n, p)
        return dot(W, x[..., :p]) - tau_f

    def law(self, t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x):
        p = self.p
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
        W, tau_f = prediction.unpack(x[..., p : p + prediction.size(self.n, p)], self.n, p)
        eps = dot(W, theta) - tau_f
        z_dot = prediction.derivative(W, tau_f, self.model.Y(q, qd, qd, qdd), tau, self.lam_f)
        theta_dot, extra_dot = self._rule(x, Y, s, W, eps)
        if self.robust_on and not self.robust_in_rule:  # controllers.robust, ε = s (the
            # whole rule, prediction term too)
            theta_dot = self.robust_update(theta_dot, theta, s)
        return tau, np.concatenate([theta_dot, z_dot, *extra_dot], axis=-1)

    def _rule(self, x: Array, Y: Array, s: Array, W: Array, eps: Array
              ) -> tuple[Array, tuple[Array, ...]]:
        """:math:`\\dot{\\hat\\theta} = -\\Gamma^{-1}(Y^T s + W^T R\\varepsilon)`, no other state."""
        return -self.gamma_inv * (dot(s, Y) + dot(self.kappa_kd * eps, W)), ()
