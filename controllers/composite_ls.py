"""Composite adaptive control with gain adaptation (Slotine and Li 1989): the adaptation
gain :math:`P(t)` of a least-squares rule with bounded-gain forgetting.

The control and the prediction error are :mod:`controllers.composite`'s; the constant
:math:`\\Gamma^{-1}` becomes the state :math:`P(t) = P^T > 0` (:math:`P(0) = \\Gamma^{-1}`):

.. math::

    \\dot{\\hat\\theta} &= -P\\big(Y^T s + W^T R\\,\\varepsilon\\big), \\qquad R = \\kappa K_d^{-1} \\\\
    \\dot P &= \\lambda(t)\\,P - P W^T R W P, \\qquad
    \\lambda(t) = \\lambda_0\\Big(1 - \\frac{\\operatorname{tr} P}{k_0}\\Big)

(the equivalent :math:`\\frac{d}{dt}P^{-1} = -\\lambda P^{-1} + W^T R W`: information gathered
through the filtered data, forgotten at the rate λ). The forgetting factor vanishes when the
gain reaches its bound: :math:`\\operatorname{tr} P \\le k_0` for all t if it holds at 0 (at
:math:`\\operatorname{tr} P = k_0`, :math:`\\frac{d}{dt}\\operatorname{tr} P =
-\\operatorname{tr}(PW^TRWP) \\le 0`), so :math:`\\lambda \\ge 0` and :math:`\\|P\\|_2 \\le
\\operatorname{tr} P \\le k_0`. Slotine and Li state the rule with a norm of :math:`P`; the
trace is used here (for :math:`P > 0` it bounds every eigenvalue, and it is linear). On the
nominal plant,

.. math::

    V = \\tfrac12 s^T H s + \\tfrac12\\tilde\\theta^T P^{-1}\\tilde\\theta, \\qquad
    \\dot V = -s^T K_d s - \\tfrac12\\varepsilon^T R\\,\\varepsilon
              - \\tfrac12\\lambda\\,\\tilde\\theta^T P^{-1}\\tilde\\theta \\le 0.

Gains: those of the composite law, :math:`\\lambda_0` = ``lambda0`` [1/s], :math:`k_0` =
``k0`` (``None``: :math:`\\operatorname{tr}\\Gamma^{-1}`, the gain never exceeds its start).
The state holds :math:`p^2` more numbers (:math:`P`, row by row).

The robust modifications of :mod:`controllers.robust` (ε = s, as the composite law) take the
least-squares form, with the matrix gain :math:`P` in place of the diagonal :math:`G`
(docs/robust.md derives each fact from the V above):

.. math::

    \\dot{\\hat\\theta} &= \\mathrm{Pr}_P\\Big[-\\kappa_D P\\big(Y^T s + W^T R\\,\\varepsilon\\big)
        - (\\sigma + \\nu\\|s\\|)\\odot P(\\hat\\theta - \\theta_c)\\Big] \\\\
    \\dot P &= \\lambda(t)\\,P - \\kappa_D\\,P W^T R W P \\quad
        (\\dot P = 0 \\text{ while } \\mathrm{Pr}_P \\text{ acts})

- leakage: :math:`-P\\,\\mathrm{diag}(\\sigma + \\nu\\|s\\|)(\\hat\\theta - \\theta_c)` adds
  :math:`-\\tilde\\theta^T\\mathrm{diag}(\\sigma + \\nu\\|s\\|)(\\hat\\theta - \\theta_c)` to
  :math:`\\dot V`, the term of the constant-gain laws (the :math:`P^{-1}` of V cancels P);
- dead zone: :math:`\\kappa_D = \\max(0, 1 - 1/\\|D^{-1}s\\|)` scales the update of θ̂ **and**
  the information term of :math:`\\dot P` (no learning inside the zone, so noise does not shrink
  the gain); with both scaled, :math:`\\dot V` keeps :math:`-\\tfrac12\\kappa_D\\varepsilon^TR
  \\varepsilon`, while scaling θ̂ alone would leave :math:`+\\tfrac12(1-2\\kappa_D)\\varepsilon^T
  R\\varepsilon`;
- projection: :math:`\\mathrm{Pr}_P` removes the outward components in the metric of
  :math:`P^{-1}`: with A the components on the box's boundary pointing out,
  :math:`v = f - P_{:A}P_{AA}^{-1}f_A` (:math:`v_A = 0`; for one active face
  :math:`\\tilde\\theta^TP^{-1}v \\le \\tilde\\theta^TP^{-1}f`), and :math:`\\dot P` is held at
  0 while A is not empty (the gain is not changed by data the projection discards); the loop
  then clips θ̂ into the box as for every law.

With every option off none of this runs (``robust_on`` is False): the law is the one above,
bit for bit.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from benchcore.errors import ControllerError
from benchcore.params import Params, param, vector
from benchcore.stacked import dot, mv, solve
from controllers import prediction, robust
from controllers.base import Array
from controllers.composite import Composite, CompositeGains
from controllers.registry import register


@dataclass(frozen=True)
class CompositeLSParams(CompositeGains):
    """Gains of the composite law with gain adaptation: those of the composite law,
    :math:`\\lambda_0`, :math:`k_0`."""

    owner: ClassVar[str] = "composite_ls"
    lambda0: float = param(1.0, unit="1/s", lo=0.0, hi=1e4, tune=(0.1, 10.0),
                           doc="maximum forgetting rate λ0 of the gain P")
    k0: float | None = param(None, unit="units of Γ⁻¹", lo=1e-12, hi=1e15,
                             doc="bound k0 on tr P (None: tr Γ⁻¹, the initial gain)")


@register("composite_ls")
class CompositeLS(Composite):
    """Composite adaptive control with a least-squares gain and bounded-gain forgetting."""

    display_name = "Composite + gain adaptation"
    Params: ClassVar[type[Params]] = CompositeLSParams
    batched = True  # the law broadcasts (benchcore.stacked)
    robust_in_rule = True  # the modifications take P(t): in _rule, not the diagonal forms

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        k0 = self.params.k0
        trace0 = float(np.sum(self.gamma_inv))
        self.k0 = np.array([trace0 if k0 is None else float(k0)])
        if trace0 > self.k0[0]:
            raise ControllerError(f"composite_ls.k0 = {self.k0[0]:g} is below tr Γ⁻¹ = "
                                  f"{trace0:g}: the gain would start beyond its bound")
        self.lambda0 = np.array([float(self.params.lambda0)])
        # the leakage rates without the diagonal gain (the rule multiplies by P itself)
        self._ls_sigma = vector(self.name, "sigma_mod", self.params.sigma_mod, self.p)
        self._ls_nu = np.array([float(self.params.e_mod)])

    def n_extra(self) -> int:
        return prediction.size(self.n, self.p) + self.p * self.p

    def initial_state(self, q: Array, qd: Array, ref_q: Array, ref_qd: Array) -> Array:
        z = np.zeros(prediction.size(self.n, self.p))
        return np.concatenate([self.theta0, z, np.diag(self.gamma_inv).ravel()])

    def gain(self, x: Array) -> Array:
        """The adaptation gain :math:`P` held in the state (p × p)."""
        p = self.p
        return x[..., p + prediction.size(self.n, p) :].reshape(*x.shape[:-1], p, p)

    def forgetting(self, P: Array) -> Array:
        """:math:`\\lambda(t) = \\lambda_0(1 - \\operatorname{tr}P / k_0)` [1/s] (a column)."""
        tr = P[..., 0, 0:1]
        for i in range(1, self.p):  # one summation order for one episode and a batch
            tr = tr + P[..., i, i : i + 1]
        return self.lambda0 * (1.0 - tr / self.k0)

    def _rule(self, x: Array, Y: Array, s: Array, W: Array, eps: Array
              ) -> tuple[Array, tuple[Array, ...]]:
        P = self.gain(x)
        theta_dot = -mv(P, dot(s, Y) + dot(self.kappa_kd * eps, W))
        P_dot = self.forgetting(P)[..., None] * P
        rb: Any = self  # the arrays controllers.robust.setup set
        k = robust.dead_zone_factor(self, s) if self.robust_on and rb._rb_dz else None
        if k is None:  # the law's own summation order (off: the unmodified law, bit for bit)
            for term in self._information(P, W):
                P_dot = P_dot - term
        else:  # the dead zone scales the update and the information term alike
            info = np.zeros_like(P)
            for term in self._information(P, W):
                info = info + term
            theta_dot, P_dot = k * theta_dot, P_dot - k[..., None] * info
        if self.robust_on:
            theta_dot, hold = self._robust(P, x[..., : self.p], s, theta_dot)
            P_dot = np.where(hold[..., None, None], 0.0, P_dot)  # Ṗ = 0 while Pr acts
        P_dot = P_dot.reshape(*P.shape[:-2], -1)
        if not self.adapt:
            return np.zeros_like(theta_dot), (np.zeros_like(P_dot),)
        return theta_dot, (P_dot,)

    def _information(self, P: Array, W: Array) -> Iterator[Array]:
        """The terms of :math:`P W^T R W P = \\sum_i R_i (P w_i)(P w_i)^T`, w_i the rows of W."""
        for i in range(self.n):
            u = mv(P, W[..., i, :])
            yield self.kappa_kd[..., i : i + 1, None] * (u[..., :, None] * u[..., None, :])

    def _robust(self, P: Array, theta: Array, s: Array, f: Array) -> tuple[Array, Array]:
        """The leakage and the projection in their least-squares forms (module docstring): the
        update, and whether the projection acts (per episode)."""
        rb: Any = self  # the arrays controllers.robust.setup set
        if rb._rb_leak:
            rate = self._ls_sigma
            if rb._rb_emod:
                rate = rate + self._ls_nu * robust._norm(s)
            f = f - mv(P, rate * (theta - rb._rb_center))
        hold = np.zeros(f.shape[:-1], dtype=bool)
        if rb._rb_proj:
            lo, hi = rb._rb_lo, rb._rb_hi
            out = ((theta >= hi) & (f > 0)) | ((theta <= lo) & (f < 0))
            hold = np.any(out, axis=-1)
            if np.any(hold):  # v = f − P_{:A} P_AA⁻¹ f_A: y solves (M P M + I − M) y = M f
                m = out.astype(float)
                A = m[..., :, None] * P * m[..., None, :] + np.eye(self.p) * (1.0 - m)[..., None]
                f = f - mv(P, solve(A, m * f))  # an episode with A empty: y = 0, f unchanged
                f = np.where(out, 0.0, f)
        return f, hold
