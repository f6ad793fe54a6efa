"""The perturbed runs of the claims' robustness study (bench/mc/claims/runs.py): one draw per
episode from (seed, episode), paired across the claim's runs, relative to each run's own
nominal value, applied only where read (on the tiny real study of ``tests/conftest.py``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

RUNS = ["rt-equivalent__kelly", "rt-equivalent__slotine_li",
        "B2-theta0__rt-motor__theta0_fraction=0.0__kelly",
        "B2-theta0__rt-motor__theta0_fraction=1.0__kelly"]


def _rows(folder: Path, name: str = "runs.parquet") -> list[dict[str, Any]]:
    return pq.read_table(folder / name).to_pylist()


def _factors(seed: int, i: int) -> tuple[list[float], float, float, int]:
    """The draw of episode i as a reference: plant.mass (2 entries), theta0_fraction and
    kelly.kv factors, then the run seed, from SeedSequence([seed, i]) in spec order."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
    mass = [1 + rng.uniform(-0.1, 0.1) for _ in range(2)]
    theta0, kv = 1 + rng.uniform(-0.2, 0.2), 1 + rng.uniform(-0.1, 0.1)
    return mass, theta0, kv, int(rng.integers(2**31 - 1))


def test_episode_draws_are_paired_across_the_claims_runs(tiny_robustness: dict[str, Any]) -> None:
    rows = _rows(tiny_robustness["folder"])
    assert len(rows) == 3 * len(RUNS)
    for i in range(3):
        mass, theta0, kv, eseed = _factors(11, i)
        ep = {r["run_id"]: r for r in rows if r["episode"] == i}
        assert sorted(ep) == sorted(RUNS)
        for r in ep.values():  # the same plant for every run of the episode
            assert [r["plant.mass[0]"], r["plant.mass[1]"]] == pytest.approx(mass, rel=1e-15)
            assert r["episode_seed"] == eseed
        # relative: each run's own nominal times the same factor
        assert ep[RUNS[0]]["theta0_fraction"] == 0.0  # rt-equivalent starts at 0 %
        assert ep[RUNS[2]]["theta0_fraction"] == 0.0
        assert ep[RUNS[3]]["theta0_fraction"] == pytest.approx(theta0, rel=1e-15)
        assert ep[RUNS[0]]["kelly.kv"] == pytest.approx(20.0 * kv, rel=1e-15)
        assert ep[RUNS[1]].get("kelly.kv") is None  # Slotine-Li does not read it
    # the draws reach the plant: the estimates are judged against the perturbed θ
    thetas = {tuple(r[k] for k in r if k.startswith("theta_true[")) for r in rows
              if r["run_id"] == RUNS[0]}
    assert len(thetas) == 3


def test_a_task_runs_batched_with_the_rows_of_one_by_one() -> None:
    """A task (episodes of one run id, perturbed differently) is stepped by the batched loop;
    its rows are those of :func:`run_case` one by one (the wall time aside), also when a
    draw changes the control period (that episode runs alone)."""
    import bench.sim.batch
    from bench.experiments.scenarios import get_scenario
    from bench.mc.claims.runs import run_case, run_task

    rid = get_scenario("rt-equivalent").run_id("kelly")
    draws = [{"theta0_fraction": 0.1 * i, "kelly.kv": 18.0 + i} for i in range(3)]
    draws.append({"theta0_fraction": 0.0, "control_period": 0.002})
    task = [{"group": "g", "episode": i, "run": rid.to_dict(), "run_id": str(rid),
             "overrides": {"duration": 0.3, **d}, "draw": d, "episode_seed": 7 + i,
             "key": "k", "choice": []} for i, d in enumerate(draws)]
    sizes: list[int] = []
    real = bench.sim.batch.simulate_batch

    def spy(setups):
        sizes.append(len(setups))
        return real(setups)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(bench.sim.batch, "simulate_batch", spy)
        got = run_task(task)
    assert sizes == [3]

    def strip(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if "wall_time" not in k} for r in rows]

    want = [run_case(s) for s in task]
    assert len({r["metrics_json"] for r in want}) == 4  # the draws matter
    assert strip(got) == strip(want)
