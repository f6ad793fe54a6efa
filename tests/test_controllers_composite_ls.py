"""Composite adaptation with the least-squares gain (controllers/composite_ls.py) on the RT
oracle: V = ½sᵀHs + ½θ̃ᵀP⁻¹θ̃ never grows, P stays symmetric positive definite with tr P ≤ k0."""

from __future__ import annotations

import numpy as np
import pytest

from benchcore.errors import ControllerError
from tests.oracles import rt_robot as A
from tests.oracles.laws import make
from tests.oracles.lyapunov_runs import kinetic_s
from tests.test_controllers_tar import TH0, rich

DT = 1e-3


def test_lyapunov_function_with_the_adapted_gain() -> None:
    c = make("composite_ls", A.RT, TH0, lambda0=2.0)
    out = A.rk4_closed_loop(c, rich, 2.0, DT, *rich(0.0)[:2])
    P = c.gain(out["x"])
    np.testing.assert_allclose(P[0], np.diag(c.gamma_inv))
    assert np.max(np.abs(P - np.swapaxes(P, 1, 2))) < 1e-9 * np.max(np.abs(P))
    assert np.min(np.linalg.eigvalsh(P)) > 0
    tr = np.trace(P, axis1=1, axis2=2)
    assert np.max(tr) <= c.k0[0] * (1 + 1e-12) and tr[-1] < 0.5 * tr[0]  # the gain fell
    Ws, _ = kinetic_s(out, rich, c.Lam)
    pt = out["x"][:, :3] - A.THETA
    V = Ws + 0.5 * np.einsum("ki,kij,kj->k", pt, np.linalg.inv(P), pt)
    assert np.max(np.diff(V)) < 1e-9 * V[0]
    assert np.max(np.abs(pt[-1]) / A.THETA) < 1e-2  # measured 1.3e-4 at 2 s


def test_a_bound_below_the_initial_gain_is_refused() -> None:
    with pytest.raises(ControllerError, match="k0"):
        make("composite_ls", A.RT, TH0, k0=10.0)  # tr Γ⁻¹ = 300


# --- the robust modifications in their least-squares forms (module docstring, docs/robust.md)
def _ls(**robust: object):
    """The RT robot's composite_ls with its run's gains and the options ``robust``."""
    from tests.test_controllers_robust import _law

    return _law("composite_ls", **robust)


def _ls_state(c, rng: np.random.Generator):
    """A state with a full symmetric positive definite gain P (not the diagonal P(0)) and
    filters that are not zero, so that each form is checked with P's off-diagonal terms."""
    from tests.test_controllers_robust import _state

    q, qd, qdd, rq, rqd, rqdd, x = _state(c, rng)
    p = c.p
    M = rng.normal(size=(p, p))
    P = 10.0 * (M @ M.T + p * np.eye(p))
    x[p + (x.size - p - p * p):] = P.ravel()
    x[:p] = c.theta0 * rng.uniform(0.5, 1.5, p)
    return (q, qd, qdd, rq, rqd, rqdd), x, P


def _split(c, xdot):
    return xdot[: c.p], xdot[-c.p * c.p:].reshape(c.p, c.p)


def test_leakage_takes_the_gain_P() -> None:
    """σ- and e-modification add −P diag(σ + ν‖s‖)(θ̂ − θ_c) to θ̂̇ (P full) and leave Ṗ."""
    sigma, nu = np.array([0.3, 0.1, 0.7]), 2.0
    off, on = _ls(), _ls(sigma_mod=tuple(sigma), e_mod=nu, leak_to="theta0")
    assert on.robust_on and not off.robust_on
    rng = np.random.default_rng(3)
    for _ in range(4):
        args, x, P = _ls_state(on, rng)
        q, qd, _, rq, rqd, _ = args
        s = qd - (rqd + on.Lam * (rq - q))
        f_off, P_off = _split(off, off.law(0.0, *args, x)[1])
        f_on, P_on = _split(on, on.law(0.0, *args, x)[1])
        want = -P @ ((sigma + nu * np.linalg.norm(s)) * (x[: on.p] - on.theta0))
        assert np.linalg.norm(want) > 1e-3 * np.linalg.norm(f_off)  # not a vanishing check
        np.testing.assert_allclose(f_on - f_off, want, rtol=1e-9,
                                   atol=1e-12 * np.abs(f_off).max())
        np.testing.assert_allclose(P_on, P_off, rtol=1e-12, atol=1e-12 * np.abs(P_off).max())
        # the diagonal form with G = P(0) would differ: P is not diagonal here
        assert not np.allclose(want, -np.diag(P) * (sigma + nu * np.linalg.norm(s))
                               * (x[: on.p] - on.theta0), rtol=1e-3)


def test_dead_zone_stops_the_update_and_the_gain_s_information_term() -> None:
    off = _ls()
    rng = np.random.default_rng(4)
    args, x, P = _ls_state(off, rng)
    q, qd, _, rq, rqd, _ = args
    s = qd - (rqd + off.Lam * (rq - q))
    f_off, P_off = _split(off, off.law(0.0, *args, x)[1])
    forget = off.forgetting(P)[0] * P  # λ(t) P: not scaled by the dead zone
    info = forget - P_off  # P WᵀRW P
    assert np.abs(info).max() > 1e-6 * np.abs(P).max() and np.any(f_off != 0)
    inside = _ls(dead_zone=tuple(3.0 * (np.abs(s) + 1e-3)))
    f_in, P_in = _split(inside, inside.law(0.0, *args, x)[1])
    np.testing.assert_array_equal(f_in, np.zeros(off.p))
    np.testing.assert_allclose(P_in, forget, rtol=1e-12, atol=1e-12 * np.abs(P).max())
    D = 0.25 * (np.abs(s) + 1e-3)
    dz = _ls(dead_zone=tuple(D))
    k = 1.0 - 1.0 / np.linalg.norm(s / D)
    assert 0 < k < 1
    f_dz, P_dz = _split(dz, dz.law(0.0, *args, x)[1])
    np.testing.assert_allclose(f_dz, k * f_off, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(P_dz, forget - k * info, rtol=1e-9,
                               atol=1e-12 * np.abs(P).max())


def test_projection_in_the_metric_of_P() -> None:
    """On an upper face with the update pointing out: v = f − P e_i f_i / P_ii (v_i = 0 exactly),
    Ṗ = 0, and θ̃ᵀP⁻¹v ≤ θ̃ᵀP⁻¹f for every θ in the box (V cannot grow by projecting)."""
    off = _ls()
    rng = np.random.default_rng(5)
    args, x, P = _ls_state(off, rng)
    f = _split(off, off.law(0.0, *args, x)[1])[0]
    i = int(np.argmax(np.abs(f)))
    theta = x[: off.p]
    lo, hi = theta - 1e3, theta + 1e3
    if f[i] > 0:
        hi[i] = theta[i]
    else:
        lo[i] = theta[i]
    import dataclasses

    def boxed(lo, hi):  # the law with θ̂(0) = this state's θ̂ (the box must contain θ̂(0))
        prm = dataclasses.replace(off.params, projection="box", proj_lo=tuple(lo),
                                  proj_hi=tuple(hi))
        return type(off)(off.model, prm, theta0=theta.copy())

    on = boxed(lo, hi)
    v, P_dot = _split(on, on.law(0.0, *args, x)[1])
    assert v[i] == 0.0
    np.testing.assert_allclose(v, f - P[:, i] * f[i] / P[i, i], rtol=1e-10,
                               atol=1e-12 * np.abs(f).max())
    np.testing.assert_array_equal(P_dot, np.zeros_like(P))
    Pinv = np.linalg.inv(P)
    for _ in range(50):  # θ anywhere in the box: θ̃ = θ̂ − θ has θ̃_i of the outward sign
        th = rng.uniform(np.maximum(lo, theta - 10), np.minimum(hi, theta + 10))
        e = theta - th
        assert e @ Pinv @ v <= e @ Pinv @ f + 1e-9 * abs(e @ Pinv @ f)
    # the componentwise zeroing of the diagonal forms would not be this update
    assert not np.allclose(v, np.where(np.arange(off.p) == i, 0.0, f))
    # inside the box (no face reached) the law is the unprojected one, bit for bit
    wide = boxed(theta - 1e3, theta + 1e3)
    np.testing.assert_array_equal(wide.law(0.0, *args, x)[1], off.law(0.0, *args, x)[1])


def test_lyapunov_function_with_leakage_toward_the_true_parameters() -> None:
    """With the leakage: V̇ = −sᵀK_d s − ½εᵀRε − ½λθ̃ᵀP⁻¹θ̃ − θ̃ᵀΣ(θ̂ − θ_c) (docs/robust.md).
    Centred on the true θ (θ_c = θ, the estimates starting at TH0 ≠ θ) the last term is
    −θ̃ᵀΣθ̃ ≤ 0: V never grows on the nominal plant, a check of the P-form of the leakage (the
    diagonal form −σΓ⁻¹θ̃ with P ≠ Γ⁻¹ would leave a cross term of either sign)."""
    c = make("composite_ls", A.RT, A.THETA, lambda0=2.0, sigma_mod=0.5, leak_to="theta0")
    assert c.robust_on
    # θ_c = θ (the law's θ0), the estimates start at TH0
    x0 = c.initial_state(*rich(0.0)[:2], *rich(0.0)[:2])
    x0[:3] = TH0
    out = A.rk4_closed_loop(c, rich, 1.0, DT, *rich(0.0)[:2], x0=x0)
    P = c.gain(out["x"])
    Ws, _ = kinetic_s(out, rich, c.Lam)
    pt = out["x"][:, :3] - A.THETA
    V = Ws + 0.5 * np.einsum("ki,kij,kj->k", pt, np.linalg.inv(P), pt)
    assert np.max(np.diff(V)) < 1e-9 * V[0]
    assert V[-1] < 0.5 * V[0]
