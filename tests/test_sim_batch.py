"""bench.sim.batch: episodes of one law stepped together give each episode its single record.

Every recorded array of every episode of a batch equals, bit for bit (and in layout), the one
of the same episode run alone by :func:`bench.experiments.episode.run_episode`, for the laws
of both sources with ideal sensing and with encoders + Kalman observer; an episode that diverges
(tracking error, a MuJoCo warning, a law that cannot be evaluated) ends as alone while the
others go on; what cannot be stacked runs one by one. The record includes the law's whole
state (estimates and filter or integrator states, as the law used them). The products of
:mod:`benchcore.stacked` are checked against the single episode's numpy routine on random
data first.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bench.experiments.episode import episode_setup, run_episode
from bench.experiments.scenarios import get_scenario
from bench.mc.study import episode_specs
from bench.mc.tasks import run_one, run_task
from bench.sim.batch import simulate_batch, simulate_many, why_not
from bench.sim.batch_perf import measure_batch
from benchcore.stacked import NotStackable, PerEpisode, dot, mv, solve, stack, stack_laws, take, tr
from controllers.slotine_li import SlotineLi
from dynamics.model import PinocchioModel, ThetaDef

KALMAN = {"observer": "kalman", "kalman.gain": "dare", "input_delay": 1,
          "encoder.counts": 2000}
#: the fields of a record that must agree (the wall time does not; the config is compared
#: as a mapping)
SKIP = ("wall_time_s", "config")


#: the RT robot's scenarios at 1 ms: the sample counts and divergence times below were measured
#: there, and the batch's identity with single runs does not depend on the rate (the chapter-3
#: scenarios sample at 0.25 ms since docs/convergence.md's control-sampling study)
AT_1MS = {"control_period": 1e-3, "physics_dt": 1e-3}


def _cfg(scenario: str, controller: str, over: dict[str, Any]) -> Any:
    pin = AT_1MS if scenario.startswith("rt-") else {}
    return get_scenario(scenario).effective({**pin, **over}, controller)


def _assert_same(alone: Any, batched: Any, label: str) -> None:
    """Every field of two records equal; arrays bit for bit, with shape and strides."""
    assert dict(alone.config) == dict(batched.config), label
    for f in dataclasses.fields(alone):
        if f.name in SKIP:
            continue
        a, b = getattr(alone, f.name), getattr(batched, f.name)
        if isinstance(a, np.ndarray):
            assert a.shape == b.shape and a.strides == b.strides, (label, f.name)
            assert np.array_equal(a, b, equal_nan=True), (label, f.name)
        else:
            assert a == b, (label, f.name)


def _check_batch(scenario: str, controller: str, overs: list[dict[str, Any]]) -> list[Any]:
    """Run ``overs`` alone and as one batch; assert the records agree; return the batch's."""
    cfgs = [_cfg(scenario, controller, o) for o in overs]
    alone = [run_episode(c, controller) for c in cfgs]
    setups = [episode_setup(c, controller) for c in cfgs]
    assert why_not(setups) is None
    batched = simulate_batch(setups)
    for i, (a, b) in enumerate(zip(alone, batched, strict=True)):
        _assert_same(a, b, f"{scenario}/{controller} episode {i}")
    return batched


# --- the products of benchcore.stacked -----------------------------------------------------
@pytest.mark.parametrize(("n", "p"), [(1, 4), (2, 3), (2, 5), (6, 36), (7, 43)])
def test_products_keep_the_single_routine(n, p):
    """dot, mv and solve on a batch give each episode the bits of the single call, for
    matrices in C order and with negative row strides (the RT robot's permuted regressor)."""
    rng = np.random.default_rng(n * 100 + p)
    B = 9
    for order in (slice(None), slice(None, None, -1)):
        A = (rng.standard_normal((B, n, p)) * 10.0 ** rng.uniform(-4, 4, (B, n, p)))[:, order]
        x = rng.standard_normal((B, p + 2))[:, :p]  # a strided slice, as x[..., :p]
        v = rng.standard_normal((B, n))[:, order]  # a vector with a negative stride too
        got = dot(A, x), dot(v, A), mv(A, x), mv(tr(A), v)
        for b in range(B):
            want = A[b].dot(x[b]), v[b].dot(A[b]), A[b] @ x[b], A[b].T @ v[b]
            for g, w in zip(got, want, strict=True):
                assert np.array_equal(g[b], w)
    H = rng.standard_normal((B, n, n)) + 3 * np.eye(n)
    r = rng.standard_normal((B, n))
    s = solve(H, r)
    for b in range(B):
        assert np.array_equal(s[b], np.linalg.solve(H[b], r[b]))


def test_stack_and_take():
    """Arrays stack on a leading axis, parameters become per-episode, others must agree."""
    class Obj:
        def __init__(self, g: float, tag: str = "a") -> None:
            self.g, self.tag, self.k = np.array([g, 2 * g]), tag, 3

    s = stack([Obj(1.0), Obj(2.0), Obj(3.0)])
    assert s.g.shape == (3, 2) and s.g[2, 1] == 6.0 and s.k == 3
    t = take(s, np.array([0, 2]))
    assert t.g.tolist() == [[1.0, 2.0], [3.0, 6.0]]
    with pytest.raises(NotStackable, match="tag"):
        stack([Obj(1.0), Obj(2.0, "b")])
    with pytest.raises(NotStackable, match="one class"):
        stack([Obj(1.0), SlotineLi.__new__(SlotineLi)])
    per = PerEpisode([SlotineLi.Params(), SlotineLi.Params(Lambda=5.0)])
    with pytest.raises(NotStackable, match="Lambda"):
        _ = per.Lambda
    assert per.take(np.array([1])).items[0].Lambda == 5.0


# --- bit-identity ------------------------------------------------------------------------------
LAWS = ["kelly", "slotine_li", "computed_torque", "aid", "aid_svd", "slotine_li_svd",
        "slotine_li_int", "slotine_li_int_svd",
        # the classic laws (docs/laws.md)
        "pd_gravity", "pid", "craig_hsu_sastry", "desired_compensation", "passivity",
        "composite", "composite_ls", "concurrent"]
#: the laws that do not adapt: their episodes differ by a gain, not by θ̂(0)
FIXED = ("computed_torque", "pd_gravity", "pid")


def _variations(controller: str) -> list[dict[str, Any]]:
    """Three episodes of one configuration that differ as the draws of a study do."""
    if controller in FIXED:
        return [{f"{controller}.kv": [20.0 * f, 20.0 * f]} for f in (0.5, 1.0, 1.5)]
    return [{"theta0_fraction": f} for f in (0.6, 0.8, 1.0)]


@pytest.mark.parametrize("sensing", ["ideal", "kalman"])
@pytest.mark.parametrize("controller", LAWS)
def test_batch_equals_single_runs(controller, sensing):
    extra = {"duration": 0.3, **(KALMAN if sensing == "kalman" else {})}
    eps = _check_batch("rt-equivalent", controller, [{**o, **extra} for o in _variations(
        controller)])
    assert all(e.diverged is None and len(e.t) == 300 for e in eps)


@pytest.mark.parametrize(("scenario", "controller", "overs"), [
    # XY-table experiment: computed coordinates (not engine joints), report gains, 8 ms
    ("xy-exp-rigid-diagonal", "slotine_li", [{"duration": 0.4},
                                             {"duration": 0.4, "encoder.counts": 4000}]),
    # friction columns in the regressor; a constant disturbance in one episode only
    ("rt-motor-friction", "kelly", [{"duration": 0.3},
                                    {"duration": 0.3, "rt_robot.disturbance": [5.0, 2.0]}]),
    # encoder noise: each episode's own noise stream
    ("rt-equivalent", "kelly", [{"duration": 0.3, **KALMAN, "encoder.noise": 1e-4, "seed": s}
                                for s in (1, 2)]),
    # the filtered difference, episodes of different lengths
    ("rt-equivalent", "slotine_li", [{"duration": d, "observer": "filtered_difference"}
                                     for d in (0.2, 0.3)]),
    # torque limits: each plant records the torque it applied (MuJoCo's actuator force)
    ("puma-nominal", "slotine_li", [{"duration": 0.2, "puma560.torque_limits": v}
                                    for v in (20.0, [60.0, 90.0, 40.0, 5.0, 5.0, 5.0])]),
])
def test_batch_equals_single_runs_elsewhere(scenario, controller, overs):
    _check_batch(scenario, controller, overs)


# --- divergence inside a batch -------------------------------------------------------------------
def test_an_episode_that_diverges_stops_the_others_go_on():
    """Γ⁻¹ = 1e9 diverges at 10 ms (tracking error, MuJoCo warned on the way); with a wide
    bound the MuJoCo warning itself ends the run; a bound of 0.02 ends a run at 0.207 s (its
    error stays within the others' bounds). The other episodes run their 0.4 s."""
    # the scene's Euler, whose warnings and times these are (chapter 3 runs RK4, which
    # warns mjWARN_BADQVEL and reaches the 0.02 bound at 0.204 s)
    wild = {"kelly.gamma_inv": 1e9}
    eu = {"duration": 0.4, "integrator": "euler"}
    eps = _check_batch("rt-equivalent", "kelly", [
        {**eu}, {**eu, **wild}, {**eu, "divergence_bound": 1e9, **wild},
        {**eu, "divergence_bound": 0.02}, {**eu, "theta0_fraction": 0.5}])
    assert [len(e.t) for e in eps] == [400, 11, 11, 208, 400]
    assert eps[1].diverged["reason"].startswith("tracking error") and eps[1].mujoco_warnings
    assert eps[2].diverged["reason"].startswith("MuJoCo warning mjWARN_BADQACC")
    assert eps[3].diverged["reason"] == "tracking error beyond 0.02 (controller units)"
    assert eps[0].diverged is None and eps[4].diverged is None


def test_a_law_that_fails_ends_its_episode_only():
    """Adaptive inverse dynamics from zero estimates: Ĥ = 0 is singular at the first sample
    (the batched solve raises for the whole batch; the batch goes on episode by episode)."""
    eps = _check_batch("rt-equivalent", "aid", [
        {"duration": 0.3, "theta0_fraction": 0.8}, {"duration": 0.3, "theta0_fraction": 0.0},
        {"duration": 0.3, "theta0_fraction": 1.0}])
    assert [len(e.t) for e in eps] == [300, 1, 300]
    assert "controller failed" in eps[1].diverged["reason"]


@pytest.mark.parametrize("controller", ["kelly", "slotine_li_int"])
def test_the_batch_records_each_laws_whole_state(controller):
    """Kelly's filter state w and the integrator of the integrating law, per episode as alone,
    through episodes of different lengths and one that diverges (Γ⁻¹ = 1e9)."""
    gain = f"{controller}.gamma_inv"
    eps = _check_batch("rt-equivalent", controller, [
        {"duration": 0.3, **KALMAN}, {"duration": 0.2, **KALMAN},
        {"duration": 0.3, **KALMAN, gain: 1e9}])
    for e in eps:
        p = len(e.theta_names)
        assert e.state.shape == (len(e.t), p + 2)
        assert np.array_equal(e.theta, e.state[:, :p], equal_nan=True)
    assert [len(e.t) for e in eps][:2] == [300, 200] and eps[2].diverged is not None


def test_a_batch_of_one():
    cfg = _cfg("rt-equivalent", "slotine_li", {"duration": 0.3, **KALMAN})
    (ep,) = simulate_batch([episode_setup(cfg, "slotine_li")])
    _assert_same(run_episode(cfg, "slotine_li"), ep, "batch of one")


# --- what cannot be stacked --------------------------------------------------------------------
class NotBroadcasting(SlotineLi):
    """Slotine-Li whose author did not check that its law broadcasts."""

    batched = False


def test_unsupported_batches_say_why_and_run_one_by_one():
    base = _cfg("rt-equivalent", "slotine_li", {"duration": 0.2})
    slow = _cfg("rt-equivalent", "slotine_li", {"duration": 0.2, "control_period": 0.002})
    sensed = _cfg("rt-equivalent", "slotine_li", {"duration": 0.2,
                                                  "observer": "filtered_difference"})
    kelly = _cfg("rt-equivalent", "kelly", {"duration": 0.2})
    cases = [
        ([episode_setup(base, "slotine_li"), episode_setup(slow, "slotine_li")],
         "control_period differs"),
        ([episode_setup(base, "slotine_li"), episode_setup(sensed, "slotine_li")],
         "ideal sensing and encoders"),
        ([episode_setup(base, "slotine_li"), episode_setup(kelly, "kelly")], "one class"),
    ]
    own = [episode_setup(base, "slotine_li") for _ in range(2)]
    for s in own:
        s.controller = NotBroadcasting(s.controller.model, s.controller.params,
                                       s.controller.theta0)
    cases.append((own, "does not broadcast"))
    # a one-joint model: Pinocchio's regressor is 1-D, the single laws work on vectors
    cart = PinocchioModel(Path(__file__).with_name("plugin_cart") / "cart.xml", ("x",), ("x",),
                          (ThetaDef("m", "kg", (("cart", "m", 1.0),)),))
    assert not cart.batched
    with pytest.raises(NotStackable, match="does not evaluate batches"):
        stack_laws([SlotineLi(cart, SlotineLi.Params(kd=5.0, Lambda=10.0, gamma_inv=1.0))
                    for _ in range(2)])
    for setups, why in cases:
        assert why in (why_not(setups) or ""), why
        with pytest.raises(NotStackable):
            simulate_batch(setups)
    # one by one, each as alone
    setups = [episode_setup(base, "slotine_li"), episode_setup(slow, "slotine_li")]
    for cfg, ep in zip((base, slow), simulate_many(setups), strict=True):
        _assert_same(run_episode(cfg, "slotine_li"), ep, "fallback")


def test_run_task_batched_or_not_gives_the_rows_of_run_one():
    """A task of one configuration runs batched, one whose draws change the control period
    runs one by one; both give :func:`run_one`'s rows."""
    for pert in (["theta0_fraction=abs-uniform:0:1", "slotine_li.kd=uniform:0.3"],
                 ["control_period=choice:[0.001,0.002]"]):
        task = episode_specs("rt-equivalent", ["slotine_li"], range(3), 5, pert,
                             {"duration": 0.3})
        assert run_task(task) == [run_one(s) for s in task]


def test_measure_batch_reports_every_size():
    """The measurement runs (its numbers are ``make perf``'s business, not a test's)."""
    cfg = _cfg("rt-equivalent", "kelly", {"duration": 0.05})
    r = measure_batch(lambda: episode_setup(cfg, "kelly"), lambda ep: (lambda: None),
                      sizes=(1, 2), repeat=1)
    assert set(r["batched_ratio"]) == {1, 2} and r["n_samples"] == 50 and not r["diverged"]
