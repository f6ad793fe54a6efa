"""bench.sim.pooled: a batch stepped on MuJoCo's thread pool gives each episode its single record.

The equivalence tests of tests/test_sim_batch.py, run through :class:`PooledLanes` on 1 and 2
threads (and through the MjData loop, ``threads=None``): every recorded array of every episode
equals, bit for bit, the one of the same episode run alone, including episodes on perturbed
models (one model each, ``Batch.set_models``), episodes that diverge on a MuJoCo warning
(replayed alone, so their messages and reasons are the single run's) and episodes of different
lengths. The tests also check that the pooled path is the one taken, and that what it does not
cover keeps the MjData loop.
"""

from __future__ import annotations

from typing import Any

import pytest

import bench.sim.pooled as pooled
from bench.errors import OutOfRangeError
from bench.experiments.episode import episode_setup, run_episode
from bench.sim.batch import simulate_batch, why_not
from bench.sim.lanes import ManyLanes
from bench.sim.pooled import PooledLanes, pooled_lanes
from tests.test_sim_batch import KALMAN, _assert_same, _cfg

THREADS = [1, 2]
#: the scene file's integrator, for the RT motor's runs to take the pooled path
EULER = {"integrator": "euler"}


@pytest.fixture
def pools(monkeypatch: pytest.MonkeyPatch) -> list[PooledLanes]:
    """The PooledLanes the batches of a test started."""
    seen: list[PooledLanes] = []
    start = PooledLanes.start

    def spy(self: PooledLanes) -> Any:
        seen.append(self)
        return start(self)

    monkeypatch.setattr(PooledLanes, "start", spy)
    return seen


def _check(scenario: str, controller: str, overs: list[dict[str, Any]],
           threads: int | None) -> list[Any]:
    cfgs = [_cfg(scenario, controller, o) for o in overs]
    alone = [run_episode(c, controller) for c in cfgs]
    setups = [episode_setup(c, controller) for c in cfgs]
    assert why_not(setups) is None
    batched = simulate_batch(setups, threads)
    for i, (a, b) in enumerate(zip(alone, batched, strict=True)):
        _assert_same(a, b, f"{scenario}/{controller} episode {i} threads={threads}")
    return batched


@pytest.mark.parametrize("threads", THREADS)
@pytest.mark.parametrize(("scenario", "controller", "overs"), [
    ("rt-equivalent", "slotine_li", [{"duration": 0.3, "theta0_fraction": f}
                                     for f in (0.6, 0.8, 1.0)]),
    ("rt-equivalent", "kelly", [{"duration": 0.3, **KALMAN, "theta0_fraction": f}
                                for f in (0.6, 1.0)]),
    # friction columns; a constant disturbance (qfrc_applied, part of the state row) in one
    # (semi-implicit Euler; the RK4 runs with the corrected current are below)
    ("rt-motor-friction", "kelly", [{"duration": 0.3, **EULER},
                                    {"duration": 0.3, **EULER,
                                     "rt_robot.disturbance": [5.0, 2.0]}]),
    # RK4 with the DC motor's exactly integrated current, corrected after every physics step
    # (bench/sim/activation.py): one physics step per sample at the default, eight at 8 ms,
    # with episodes of different lengths and one that diverges
    ("rt-motor", "kelly", [{"duration": 0.3, "theta0_fraction": f} for f in (0.6, 1.0)]),
    ("rt-motor-friction", "slotine_li",
     [{"duration": d, "control_period": 0.008, "physics_dt": 0.001, "theta0_fraction": f}
      for d, f in ((0.4, 0.6), (0.3, 1.0))]
     + [{"duration": 0.4, "control_period": 0.008, "physics_dt": 0.001,
         "slotine_li.gamma_inv": 1e9}]),
    # encoder noise; episodes of different lengths (the running rows shrink)
    ("rt-equivalent", "kelly", [{"duration": d, **KALMAN, "encoder.noise": 1e-4, "seed": s}
                                for s, d in ((1, 0.3), (2, 0.2), (3, 0.25))]),
    # six joints
    ("puma-nominal", "slotine_li", [{"duration": 0.2, "theta0_fraction": f}
                                    for f in (0.8, 1.0)]),
])
def test_pooled_batch_equals_single_runs(scenario, controller, overs, threads, pools):
    _check(scenario, controller, overs, threads)
    assert len(pools) == 1 and pools[0].pool.nthread == threads


@pytest.mark.parametrize("threads", THREADS)
def test_perturbed_models_run_on_their_own_models(threads, pools):
    """Masses, friction and damping scaled per episode: one compiled model each, stepped
    by the batch on those models (never on a copy of the first)."""
    overs = [{"duration": 0.3, **EULER}, {"duration": 0.3, **EULER, "plant.mass": 1.3},
             {"duration": 0.3, **EULER, "plant.friction": 0.5, "plant.damping": 2.0}]
    _check("rt-motor-friction", "slotine_li", overs, threads)
    (lanes,) = pools
    assert len({id(m) for m in lanes.models}) == 3
    assert lanes.pool.models is not None and len(lanes.pool.models) == 3


def test_a_payload_changes_the_layout_and_keeps_the_mjdata_loop(pools):
    """A payload is a body of its own: its model's MjData differs from the others', which the
    batch refuses (``set_models``); the batch then steps its MjData one by one, as before."""
    overs = [{"duration": 0.2}, {"duration": 0.2, "plant.payload": 0.4}]
    _check("rt-motor-friction", "slotine_li", overs, 2)
    assert pools == []


@pytest.mark.parametrize("threads", [None, *THREADS])
def test_warnings_and_divergence_as_alone(threads, pools):
    """tests/test_sim_batch.py's diverging batch: a MuJoCo warning ends two episodes at
    10 ms (replayed alone: their messages and reasons), a tracking bound one at 0.207 s."""
    wild = {"kelly.gamma_inv": 1e9}
    eu = {"duration": 0.4, "integrator": "euler"}
    eps = _check("rt-equivalent", "kelly", [
        {**eu}, {**eu, **wild}, {**eu, "divergence_bound": 1e9, **wild},
        {**eu, "divergence_bound": 0.02}, {**eu, "theta0_fraction": 0.5}], threads)
    assert [len(e.t) for e in eps] == [400, 11, 11, 208, 400]
    assert eps[2].diverged["reason"].startswith("MuJoCo warning mjWARN_BADQACC")
    assert eps[1].mujoco_warnings and eps[2].mujoco_warnings
    assert not eps[0].mujoco_warnings and not eps[4].mujoco_warnings
    assert len(pools) == (0 if threads is None else 1)


def test_what_the_pool_does_not_cover_keeps_the_mjdata_loop():
    """Torque limits (the applied input is read from MuJoCo), the XY-table's computed
    coordinates, a law reading MuJoCo's q̈: ManyLanes, and still the single records."""
    cases = [("puma-nominal", "slotine_li", {"duration": 0.1, "puma560.torque_limits": 20.0}),
             ("xy-exp-rigid-diagonal", "slotine_li", {"duration": 0.1}),
             ("rt-equivalent", "aid", {"duration": 0.1})]
    for sc, c, o in cases:
        setups = [episode_setup(_cfg(sc, c, o), c) for _ in range(2)]
        lanes = pooled_lanes(setups, [], 2)
        assert type(lanes) is ManyLanes, (sc, c)
        assert pooled.why_not_pooled(lanes) is not None
    _check("puma-nominal", "slotine_li", [cases[0][2], {**cases[0][2], "theta0_fraction": 0.8}],
           2)


def test_rk4_and_semi_implicit_motors_in_one_batch_keep_the_mjdata_loop(pools):
    """Episodes whose models disagree on the RK4 activation correction (one RK4, one Euler)
    cannot share the batch's stepping; they keep the MjData loop and their single records."""
    o = {"duration": 0.1}
    setups = [episode_setup(_cfg("rt-motor", "kelly", c), "kelly") for c in (o, {**o, **EULER})]
    assert type(pooled_lanes(setups, [], 2)) is ManyLanes


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_threads_must_be_a_positive_integer(bad):
    setups = [episode_setup(_cfg("rt-equivalent", "kelly", {"duration": 0.05}), "kelly")
              for _ in range(2)]
    with pytest.raises(OutOfRangeError, match="threads"):
        simulate_batch(setups, bad)
