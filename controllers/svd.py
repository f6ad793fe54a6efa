"""The truncated SVD pseudo-inverse step of Tar's "non-orthodox" tuning (§4.4, §4.5.1–4.5.2).

The non-orthodox rules have the form :math:`\\dot{\\hat p} = \\gamma\\,\\Xi^+ b` with
:math:`b = \\Xi (p - \\hat p)` measurable (eqs. 4.5.9, 4.5.18–4.5.19). With the SVD
:math:`\\Xi = U\\Sigma V^T`, the pseudo-inverse used here is

.. math::

    \\Xi^+ = \\sum_{\\sigma_i > \\sigma_{\\min}} \\sigma_i^{-1} v_i u_i^T, \\qquad
    \\sigma_{\\min} = \\max(\\epsilon_{\\mathrm{rel}}\\,\\sigma_{\\max}, \\epsilon_{\\mathrm{abs}}).

Small singular values are *truncated*, not damped: a direction :math:`v_i` with
:math:`\\sigma_i \\le \\sigma_{\\min}` is not inverted and the estimate does not move along it in
this step. With exact data :math:`\\Xi^+ b = \\Xi^+\\Xi(p - \\hat p)` is the orthogonal
projection of the estimation error onto the retained right singular vectors, so a step
never exceeds the error itself, whatever :math:`\\sigma_i`; truncation bounds the amplification
(:math:`\\le 1/\\sigma_{\\min}`) of errors in :math:`b` (noise, a delayed acceleration).
:math:`\\epsilon_{\\mathrm{rel}}` is ``svd_threshold``, :math:`\\epsilon_{\\mathrm{abs}}` is
``svd_atol`` (default 0) of :class:`SVDTuning`. The singular values carry the units of the columns of
:math:`\\Xi` (N, N m per unit of each parameter), so both thresholds depend on the parameter
units. An absolute floor matters when :math:`b` is inconsistent with :math:`\\Xi` near rest
(:math:`\\sigma_{\\max} \\to 0`). A sampled loop always has such an inconsistency: the q̈ it
can measure at sample k (the harness's, MuJoCo's ``qacc`` after ``mj_forward`` at the sample)
is the one the input held over the period that just ended produced,
:math:`H\\ddot q + h = \\tau_{k-1}`, while :math:`b` is formed with the law's quantities at
sample k, so it is off by :math:`O(\\tau_k - \\tau_{k-1})`, one control period's change of the
input. On the RT-robot's §3.2 run at 1 kHz the estimates then wander by up to 100 % (63–102 %
after 2 s) with :math:`\\epsilon_{\\mathrm{abs}} = 0` and stay within 4.2 % with
:math:`\\epsilon_{\\mathrm{abs}} = 3` (tests/test_controllers_tar.py); with the q̈ of the
new input :math:`\\tau_k`, which no sampled loop measures, 2 % with either. The pseudo-inverse is
``scipy.linalg.pinv`` with this level as its absolute tolerance (:func:`pinv_step`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from benchcore.params import Params, param
from controllers.base import Array


@dataclass(frozen=True)
class SVDTuning(Params):
    """Parameters of the non-orthodox rule :math:`\\dot{\\hat p} = \\gamma\\,\\Xi^+ b`."""

    svd_gamma: float = param(50.0, unit="1/s", lo=0.0, hi=1e6, tune=(0.1, 10.0),
                             doc="tuning gain γ")
    svd_threshold: float = param(1e-3, lo=0.0, hi=1.0,
                                 doc="relative truncation threshold ε_rel of Ξ⁺")
    svd_atol: float = param(0.0, unit="units of σ", lo=0.0, hi=1e9,
                            doc="absolute truncation threshold ε_abs of Ξ⁺")

    def step(self, A: Array, b: Array) -> Array:
        """:math:`\\gamma A^+ b` with this tuning's truncation."""
        return self.svd_gamma * pinv_step(A, b, self.svd_threshold, self.svd_atol)


def cutoff(A: Array, threshold: float, atol: float = 0.0) -> float:
    """The truncation level :math:`\\sigma_{\\min} = \\max(\\epsilon_{\\mathrm{rel}}\\,\\sigma_{\\max},
    \\epsilon_{\\mathrm{abs}})` of ``A`` (units of σ)."""
    # the largest singular value (np.linalg.norm(A, 2) computes the same, at twice the cost)
    s_max = float(np.linalg.svd(A, compute_uv=False)[0]) if A.size else 0.0
    return max(threshold * s_max, atol)


def pinv_step(A: Array, b: Array, threshold: float, atol: float = 0.0) -> Array:
    """Return :math:`A^+ b` with singular values up to ``max(threshold·σ_max, atol)`` dropped.

    ``scipy.linalg.pinv`` keeps the singular values above ``atol + rtol·σ_max``; it is given
    the module's level :func:`cutoff` as ``atol`` and ``rtol = 0``, so the rule is the
    module's. A singular value exactly at the level is dropped (scipy's strict inequality),
    so a zero singular value is never inverted, even with both thresholds 0.

    Args:
        A: matrix (n × p), e.g. :math:`\\Xi(q, \\dot q, \\ddot q)` [N or N m per parameter unit].
        b: right-hand side (n,) [N or N m].
        threshold: relative truncation threshold :math:`\\epsilon_{\\mathrm{rel}}` [-].
        atol: absolute truncation threshold :math:`\\epsilon_{\\mathrm{abs}}` (units of σ).

    Returns:
        The minimum-norm least-squares solution restricted to the retained singular
        directions (p,); zero when every singular value is truncated.
    """
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return np.zeros(A.shape[1])
    return np.asarray(scipy.linalg.pinv(A, atol=cutoff(A, threshold, atol), rtol=0.0) @ b)
