"""Controller gains from the configuration (report §3.3, §4.2, §5.3).

Either the gains are given directly (``kv``, ``kp``, ``lambda``, ``kd``, ``Lambda``) or they are
designed from an eigenfrequency ω0 and damping β per axis, as in §5.3 (eqs. 5.3–5.6):

.. math::

    K_v = 2\\beta\\omega_0, \\quad K_p = \\omega_0^2 \\quad \\text{(Kelly, } \\hat H = H\\text{)},
    \\qquad K_d = \\Delta_d = 2\\beta\\omega_0 H(q_0), \\quad
    \\Lambda = K_d^{-1}\\Delta_p = \\frac{\\omega_0}{2\\beta} \\quad \\text{(Slotine-Li)}

The Slotine-Li design is van Gerwen's convention quoted in §4.2 (:math:`K_d = \\Delta_d`,
:math:`\\Lambda = K_d^{-1}\\Delta_p`); for β < 1 the exact matching of (3.15)–(3.16) has no
real solution.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bench.errors import OutOfRangeError
from controllers.base import Gains, diag
from controllers.model import RegressorModel


def make_gains(cfg: dict[str, Any], robot: Any, model: RegressorModel) -> Gains:
    """Build :class:`~controllers.base.Gains` for a validated configuration."""
    n, p = model.n, model.p
    H0 = robot.H0(cfg)
    if cfg["omega0"] is not None:
        w0 = diag(cfg["omega0"], n)
        beta = diag(cfg["beta"] if cfg["beta"] is not None else 1.0, n)
        kv, kp = 2.0 * beta * w0, w0**2
        kd = 2.0 * beta * w0 * np.diag(H0)
        Lam = w0 / (2.0 * beta)
    else:
        kv, kp = diag(cfg["kv"], n), diag(cfg["kp"], n)
        kd, Lam = diag(cfg["kd"], n), diag(cfg["Lambda"], n)
    gi = cfg["gamma_inv"]
    if gi is None:
        gamma_inv = robot.gamma_inv(cfg, p)
    else:
        gamma_inv = np.asarray(gi, dtype=float)
        if gamma_inv.ndim == 0:
            gamma_inv = np.full(p, float(gamma_inv))
        elif gamma_inv.shape != (p,):
            raise OutOfRangeError("gamma_inv", gi, f"a scalar or a list of {p} values")
    return Gains(
        kv=kv,
        kp=kp,
        lam=float(cfg["lambda"]),
        kd=kd,
        Lam=Lam,
        gamma_inv=gamma_inv,
        H0=H0,
        svd_gamma=float(cfg["svd_gamma"]),
        svd_threshold=float(cfg["svd_threshold"]),
        extra={k: float(v) for k, v in (("svd_atol", cfg["svd_atol"]), ("aid_Q", cfg["aid_q"]),
                                        ("ki_lambda", cfg["ki_lambda"])) if v is not None},
    )
