"""The filtered torque prediction of the composite and concurrent-learning laws.

The model is linear in θ, :math:`Y(q, \\dot q, \\dot q, \\ddot q)\\theta = \\tau` on the nominal
plant. Passing both sides through the same first-order filter
:math:`w_f(s) = \\lambda_f / (s + \\lambda_f)` (zero initial state) keeps the equality,

.. math::

    \\dot W = \\lambda_f\\,(Y(q, \\dot q, \\dot q, \\ddot q) - W), \\quad
    \\dot\\tau_f = \\lambda_f\\,(\\tau - \\tau_f), \\quad W(0) = 0,\\ \\tau_f(0) = 0
    \\quad\\Rightarrow\\quad W\\theta = \\tau_f,

so the prediction error :math:`\\varepsilon = W\\hat\\theta - \\tau_f = W\\tilde\\theta`
(:math:`\\tilde\\theta = \\hat\\theta - \\theta`) measures the estimation error through the
filtered data. Slotine and Li (1989) write the same filtered signal without :math:`\\ddot q`,
integrating :math:`w_f * (H\\ddot q)` by parts, which needs :math:`\\dot H\\dot q`; the
controller models here (:class:`~dynamics.model.RegressorModel`) give :math:`Y` and
:math:`H` but no :math:`\\dot H`, so this realisation reads the measured acceleration instead
(docs/laws.md). The harness's q̈ at sample k (MuJoCo's ``qacc`` after ``mj_forward`` at the
sample) is the one the input of the period that just ended produced, so the filter pairs it
with :math:`\\tau_k` although it belongs to :math:`\\tau_{k-1}`: with that
:math:`O(\\tau_k - \\tau_{k-1})` mismatch, or an unmodelled plant, :math:`W\\theta - \\tau_f`
is not zero, and the departure is the prediction error's bias. :math:`\\tau` is the commanded
input; a plant that saturates it breaks the equality too.

The filter state is :math:`n p + n` numbers after the estimates: :math:`W` row by row, then
:math:`\\tau_f`.
"""

from __future__ import annotations

import numpy as np

from controllers.base import Array


def size(n: int, p: int) -> int:
    """Number of filter states of an ``n``-axis, ``p``-parameter model."""
    return n * p + n


def unpack(z: Array, n: int, p: int) -> tuple[Array, Array]:
    """:math:`(W, \\tau_f)` from the filter state ``z`` (leading batch axes kept)."""
    lead = z.shape[:-1]
    return z[..., : n * p].reshape(*lead, n, p), z[..., n * p : n * p + n]


def derivative(W: Array, tau_f: Array, Y: Array, tau: Array, lam_f: Array) -> Array:
    """:math:`(\\dot W, \\dot\\tau_f)` packed as the filter state.

    Args:
        W, tau_f: the filtered regressor (n × p) and torque (n).
        Y: :math:`Y(q, \\dot q, \\dot q, \\ddot q)` (n × p).
        tau: the commanded input (n).
        lam_f: the filter pole :math:`\\lambda_f` [1/s] (a one-entry array).
    """
    lead = W.shape[:-2]
    dW = lam_f[..., None] * (Y - W)
    return np.concatenate([dW.reshape(*lead, -1), lam_f * (tau - tau_f)], axis=-1)
