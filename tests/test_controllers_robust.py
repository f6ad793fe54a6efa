"""controllers/robust.py: the robust modifications of every adaptive law against their closed
forms (docs/robust.md), off by default and then not touching the law at all.

- σ-modification: at zero tracking error (no regressor term) the law's derivative is exactly
  :math:`-\\sigma G\\hat\\theta`, the loop's Euler step gives :math:`(1 - T_s\\sigma G)^k
  \\hat\\theta_0` and the continuous law integrates to :math:`e^{-\\sigma G t}\\hat\\theta_0`;
- e-modification: the change of the derivative is :math:`-\\nu\\|\\varepsilon\\|G\\hat\\theta`,
  proportional to the law's own error;
- dead zone: no adaptation while :math:`\\|D^{-1}\\varepsilon\\| \\le 1`, the law's term times
  :math:`1 - 1/\\|D^{-1}\\varepsilon\\|` outside;
- projection: θ̂ never leaves the box; the record equals the unprojected one, bit for bit, up to
  the sample where the unprojected estimates leave it, and for a box never reached;
- bad input: one line naming the key;
- every registered adaptive law takes the options (its ``Params`` includes :class:`Robust`)
  and is checked here; ``composite_ls`` takes their least-squares forms (the gain P(t) in
  place of G, Ṗ's information term in the dead zone, the projection in P's metric), checked
  against those forms.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bench.experiments.episode import episode_setup, run_episode
from bench.experiments.scenarios import get_scenario
from bench.sim.batch import simulate_batch, why_not
from benchcore.errors import AdaptiveBenchError, ControllerError, ParameterError
from controllers.registry import CONTROLLERS
from controllers.robust import Robust, modify, nonnegative

#: every adaptive law of the package that takes the options, with its adaptation error ε
#: (module docstrings); the new laws of docs/laws.md after the first seven
LAWS = ["kelly", "slotine_li", "slotine_li_int", "aid", "aid_svd", "slotine_li_svd",
        "slotine_li_int_svd", "craig_hsu_sastry", "desired_compensation", "passivity",
        "composite", "concurrent"]
#: the adaptive laws whose options take the least-squares forms (a state gain P(t))
LEAST_SQUARES = ["composite_ls"]
BASE = {"duration": 0.5, "theta0_fraction": 0.5}


def _cfg(controller: str, over: dict[str, Any], scenario: str = "rt-equivalent") -> Any:
    return get_scenario(scenario).effective({**BASE, **over}, controller)


def _law(controller: str, **robust: Any) -> Any:
    """The RT robot's law with its run's gains, rebuilt with the robust options ``robust``."""
    ctrl = episode_setup(_cfg(controller, {}), controller).controller
    params = dataclasses.replace(ctrl.params, **robust)
    return type(ctrl)(ctrl.model, params, theta0=ctrl.theta0)


def _state(ctrl: Any, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    n = ctrl.n
    q, qd, qdd = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    rq, rqd, rqdd = q + 0.1 * rng.normal(size=n), qd + rng.normal(size=n), rng.normal(size=n)
    x = ctrl.initial_state(q, qd, rq, rqd)
    x[ctrl.p:] += 0.1 * rng.normal(size=x.size - ctrl.p)
    return q, qd, qdd, rq, rqd, rqdd, x


@pytest.mark.parametrize("controller", LAWS + LEAST_SQUARES)
def test_off_by_default_the_law_is_untouched(controller):
    """With every option at its default no modification is on: the law runs its original
    code (the saved episodes are reproduced bit for bit: docs/robust.md)."""
    ctrl = episode_setup(_cfg(controller, {}), controller).controller
    assert isinstance(ctrl.params, Robust)
    assert not ctrl.robust_on and not ctrl.constrains


@pytest.mark.parametrize("controller", LAWS)
def test_sigma_modification_decays_in_closed_form(controller):
    sigma = 0.3
    ctrl = _law(controller, sigma_mod=sigma)
    rate = ctrl._rb_sigma_G  # σ G [1/s]
    G = ctrl.params.svd_gamma if "svd" in controller else ctrl.per_param("gamma_inv")
    np.testing.assert_allclose(rate, sigma * G, rtol=1e-15)  # G: Γ⁻¹, or γ of the SVD rules
    assert np.all(rate > 0)
    n, p = ctrl.n, ctrl.p
    q = np.array([0.3, -0.2])[:n]
    zero = np.zeros(n)
    x0 = ctrl.initial_state(q, zero, q, zero)  # no tracking error: the law's own term is 0
    qdd = zero.copy()

    def f(t: float, x: np.ndarray) -> np.ndarray:
        return ctrl.law(t, q, zero, qdd, q, zero, zero, x)[1]

    xdot = f(0.0, x0)
    np.testing.assert_array_equal(xdot[:p], -rate * ctrl.theta0)
    T = 0.2
    sol = solve_ivp(f, (0.0, T), x0, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(sol.y[:p, -1], ctrl.theta0 * np.exp(-rate * T), rtol=1e-8)
    # the sampled loop's forward Euler: (1 - Ts σ G)^k
    from bench.sim.law import SampledLaw
    law, Ts = SampledLaw(ctrl, 1e-3), 1e-3
    law.start(x0)
    for _ in range(100):
        law(0.0, q, zero, qdd, q, zero, zero)
    np.testing.assert_allclose(law.x[:p], ctrl.theta0 * (1 - Ts * rate) ** 100,
                               rtol=1e-12)


@pytest.mark.parametrize("controller", LAWS)
def test_e_modification_is_proportional_to_the_error(controller):
    nu = 2.0
    off, on = _law(controller), _law(controller, e_mod=nu, leak_to="theta0")
    G = on._rb_nu_G / nu
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd, qdd, rq, rqd, rqdd, x = _state(on, rng)
        x[: on.p] = on.theta0 * rng.uniform(0.5, 1.5, on.p)
        f_off = off.law(0.0, q, qd, qdd, rq, rqd, rqdd, x)[1][: on.p]
        f_on = on.law(0.0, q, qd, qdd, rq, rqd, rqdd, x)[1][: on.p]
        eps = _error(on, q, qd, rq, rqd, rqdd, x)
        want = -nu * np.linalg.norm(eps) * G * (x[: on.p] - on.theta0)
        np.testing.assert_allclose(f_on - f_off, want, rtol=1e-9, atol=1e-12 * np.abs(f_off).max())
    # the increment doubles with the error (function level)
    theta = np.array([1.0, -2.0, 3.0])[: on.p]
    eps = rng.normal(size=on.n)
    d1 = modify(on, np.zeros(on.p), theta, eps)
    d2 = modify(on, np.zeros(on.p), theta, 2 * eps)
    np.testing.assert_allclose(d2, 2 * d1, rtol=1e-14)


def _error(ctrl: Any, q, qd, rq, rqd, rqdd, x) -> np.ndarray:
    """The law's adaptation error ε recomputed from its equations (module docstrings)."""
    name = ctrl.name
    e, ed = rq - q, rqd - qd
    if name == "kelly":
        return x[ctrl.p:] - ed  # v = w − q̇e
    if name == "slotine_li":
        return qd - (rqd + ctrl.Lam * e)  # s
    if name == "slotine_li_svd":
        return rqd + ctrl.Lam * e - qd  # r
    if name.startswith("slotine_li_int"):
        return ctrl.metric(q, qd, rq, rqd, rqdd, x)[0]  # S
    if name == "craig_hsu_sastry":
        return ed + ctrl.psi * e  # E1 = ė + Ψe
    if name == "desired_compensation":
        return ed + ctrl.Lam * e  # r = ė + Λe
    if name in ("passivity", "composite", "concurrent"):
        return qd - rqd - ctrl.Lam * e  # s = q̇ − q̇_r, q̇_r = q̇_d + Λ(q_d − q)
    return ctrl.B.T @ ctrl.P @ np.concatenate([e, ed])  # AID: BᵀPx


@pytest.mark.parametrize("controller", LAWS)
def test_dead_zone_stops_adaptation_inside(controller):
    off = _law(controller)
    rng = np.random.default_rng(2)
    q, qd, qdd, rq, rqd, rqdd, x = _state(off, rng)
    eps = _error(off, q, qd, rq, rqd, rqdd, x)
    rho0 = np.abs(eps) + 1e-3  # a dead zone D with ‖D⁻¹ε‖ = ‖ε / (|ε| + 1e-3)‖ / k
    f_off = off.law(0.0, q, qd, qdd, rq, rqd, rqdd, x)[1][: off.p]
    assert np.any(f_off != 0)
    for k in (1.0, 3.0):  # inside: no adaptation at all
        inside = _law(controller, dead_zone=tuple(k * rho0 * np.sqrt(off.n)))
        np.testing.assert_array_equal(inside.law(0.0, q, qd, qdd, rq, rqd, rqdd, x)[1][: off.p],
                                      np.zeros(off.p))
    D = 0.25 * rho0
    dz = _law(controller, dead_zone=tuple(D))
    rho = np.linalg.norm(eps / D)
    assert rho > 1
    np.testing.assert_allclose(dz.law(0.0, q, qd, qdd, rq, rqd, rqdd, x)[1][: off.p],
                               (1 - 1 / rho) * f_off, rtol=1e-12, atol=1e-15)
    # the rest of the state (filters, integrators) is not touched
    np.testing.assert_array_equal(dz.law(0.0, q, qd, qdd, rq, rqd, rqdd, x)[1][off.p:],
                                  off.law(0.0, q, qd, qdd, rq, rqd, rqdd, x)[1][off.p:])


@pytest.mark.parametrize("controller", ["kelly", "slotine_li", "aid_svd", "slotine_li_int",
                                        *LAWS[7:], *LEAST_SQUARES])
def test_projection_keeps_the_box_and_the_law_inside_it(controller):
    free = run_episode(_cfg(controller, {}), controller)
    th = free.theta
    moved = np.abs(th[-1] - th[0])
    i = int(np.argmax(moved / np.abs(th[0])))  # the estimate that moves most
    lo, hi = th[0] - 1e6, th[0] + 1e6
    if th[-1, i] > th[0, i]:
        hi[i] = th[0, i] + 0.5 * (th[:, i].max() - th[0, i])
    else:
        lo[i] = th[0, i] - 0.5 * (th[0, i] - th[:, i].min())
    box = {f"{controller}.projection": "box", f"{controller}.proj_lo": lo.tolist(),
           f"{controller}.proj_hi": hi.tolist()}
    proj = run_episode(_cfg(controller, box), controller)
    assert proj.diverged is None and len(proj.t) == len(free.t)
    assert np.all(proj.theta >= lo) and np.all(proj.theta <= hi)
    assert np.any(proj.theta[:, i] == (hi[i] if th[-1, i] > th[0, i] else lo[i]))
    out = np.flatnonzero((th < lo).any(axis=1) | (th > hi).any(axis=1))
    k = int(out[0])  # the first record outside the box: identical up to the one before
    for f in ("theta", "state", "u", "q", "qd"):
        np.testing.assert_array_equal(getattr(proj, f)[:k], getattr(free, f)[:k], err_msg=f)
    # a box never reached: the whole record bit for bit
    wide = {f"{controller}.projection": "box", f"{controller}.proj_lo": (th[0] - 1e6).tolist(),
            f"{controller}.proj_hi": (th[0] + 1e6).tolist()}
    same = run_episode(_cfg(controller, wide), controller)
    for f in ("theta", "state", "u", "q", "qd", "qpos"):
        np.testing.assert_array_equal(getattr(same, f), getattr(free, f), err_msg=f)


def test_physical_set_of_the_rt_robot():
    """θ1 = m_bar and θ3 = Izz_disk + Izz_bar are non-negative for any body, θ2 = −mx_bar
    is not; a negative initial mass is refused with the key named."""
    ctrl = _law("slotine_li")
    assert nonnegative(ctrl.model).tolist() == [True, False, True]
    phys = _law("slotine_li", projection="physical")
    assert phys._rb_lo.tolist() == [0.0, -np.inf, 0.0]
    with pytest.raises(ControllerError, match=r"slotine_li.projection = physical.*theta0\[0\]"):
        type(ctrl)(ctrl.model, phys.params, theta0=np.array([-1.0, 0.0, 1.0]))


@pytest.mark.parametrize(("over", "match"), [
    ({"proj_lo": (0.0, 0.0, 0.0)}, r"slotine_li.proj_lo/proj_hi are set but "),
    ({"projection": "box"}, r"slotine_li.projection = box needs"),
    ({"dead_zone": (0.1, 0.0)}, r"slotine_li.dead_zone=.*every axis > 0"),
    ({"sigma_mod": -1.0}, r"slotine_li.sigma_mod"),
    ({"projection": "sphere"}, r"projection"),
])
def test_bad_options_name_the_key(over, match):
    with pytest.raises(AdaptiveBenchError, match=match):
        _law("slotine_li", **over)


def test_bounds_in_the_wrong_order_are_refused():
    with pytest.raises(ParameterError, match=r"slotine_li.proj_lo > slotine_li.proj_hi"):
        _law("slotine_li", projection="box", proj_lo=(0.0, 0.0, 2.0), proj_hi=(1e3, 1e3, 1.0))


@pytest.mark.parametrize("controller", LAWS + LEAST_SQUARES)
def test_a_batch_with_the_options_on_equals_its_single_runs(controller):
    """The modifications on stacked arrays give each episode its single record, bit for bit."""
    c = controller
    over = {f"{c}.sigma_mod": 0.05, f"{c}.e_mod": 0.5, f"{c}.dead_zone": 1e-3,
            f"{c}.projection": "physical", f"{c}.proj_hi": 1e3, "duration": 0.3}
    cfgs = [_cfg(c, {**over, "theta0_fraction": f}) for f in (0.6, 0.9)]
    alone = [run_episode(cf, c) for cf in cfgs]
    setups = [episode_setup(cf, c) for cf in cfgs]
    assert why_not(setups) is None
    for a, b in zip(alone, simulate_batch(setups), strict=True):
        for f in ("theta", "state", "u", "q", "qd"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


def test_every_registered_adaptive_law_takes_the_options():
    """A law added later cannot forget them: every adaptive law of the package includes the
    group in its ``Params`` and is one of the laws checked above."""
    own = {name: cls for name, cls in CONTROLLERS.items()
           if cls.__module__.startswith("controllers.") and cls.adaptive}
    for name, cls in own.items():
        assert issubclass(cls.Params, Robust), f"{name}.Params lacks controllers.robust.Robust"
    assert set(own) == set(LAWS) | set(LEAST_SQUARES)
