"""Running jobs (bench/pipeline/pool.py).

- run in worker processes, the rows equal those of a serial run (the wall time aside), and a
  second run reuses every run;
- the run files get the permissions of a plain ``open``;
- a tally, when given, counts every finished run (computed or reused); without one nothing is
  counted anywhere (no state of the module);
- run without a held lock, the jobs' folder is cleared of the temporaries a killed writer left.
"""

from __future__ import annotations

import os

import pytest

import bench.pipeline.pool
from bench.experiments.scenarios import get_scenario
from bench.pipeline.jobs import all_jobs
from bench.pipeline.pool import Tally, job_runner, run_jobs
from bench.studies.registry import Job
from benchcore.jsonio import dumps_strict

pytestmark = pytest.mark.usefixtures("fixed_version")

SCEN = ["rt-equivalent-8ms"]
JOB = Job(get_scenario("rt-equivalent-8ms").run_id("kelly"), {"duration": 0.5})


def test_run_files_mode(tmp_path):
    umask = os.umask(0)
    os.umask(umask)
    run_jobs([JOB], tmp_path, 1, quiet=True)
    for p in (tmp_path / "runs").iterdir():
        assert p.stat().st_mode & 0o777 == 0o666 & ~umask, p


def test_parallel_equals_serial(tmp_path):
    js = all_jobs(scenarios=SCEN, controllers=["kelly", "slotine_li", "pd"])
    serial = run_jobs(js, tmp_path / "a", 1, quiet=True)
    parallel = run_jobs(js, tmp_path / "b", 2, quiet=True)

    def strip(rows):
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]

    assert dumps_strict(strip(serial)) == dumps_strict(strip(parallel))
    assert all(r["cached"] for r in run_jobs(js, tmp_path / "b", 2, quiet=True))


def test_tally_counts_the_finished_runs(tmp_path):
    other = Job(get_scenario("rt-equivalent-8ms").run_id("pd"), {"duration": 0.5})
    tally = Tally()
    run_jobs([JOB], tmp_path, 1, quiet=True, tally=tally)
    run_jobs([JOB, other], tmp_path, 1, quiet=True, tally=tally)  # one reused, one computed
    assert tally.ids == {JOB.run_id, other.run_id}
    assert tally.stored(tmp_path, [JOB.run_id, "never-run"]) == 1
    assert tally.others([JOB.run_id]) == 1
    assert Tally().stored(tmp_path, [JOB.run_id, other.run_id]) == 2  # files from before
    assert not [k for k, v in vars(bench.pipeline.pool).items()
                if isinstance(v, set | dict | list | Tally) and not k.startswith("__")]


def test_temporaries_removed_unless_the_lock_is_handed_down(tmp_path):
    from bench.pipeline.lock import FolderLock

    stale = tmp_path / "runs" / ".x.npz.abc.tmp"
    stale.parent.mkdir(parents=True)
    stale.write_text("half")
    with FolderLock(tmp_path) as lock:  # a holder's own temporaries are its business
        job_runner(tmp_path, 1, True, lock=lock)([JOB])
        assert stale.exists()
    job_runner(tmp_path, 1, True)([JOB])  # the lock taken: a killed writer's leftovers go
    assert not stale.exists()


# the batched tasks -------------------------------------------------------------------------------
#: rt-equivalent with kelly: the scenario's own run, three lambdas (stackable: one law, one
#: model, one control period) and the fine step (another control period: refused by why_not,
#: so its group runs one by one); slotine_li's two theta0 fractions; the plant's friction
_BATCH_D = {"duration": 0.3}


def _batch_jobs() -> list[Job]:
    from bench.experiments.scenarios import SWEEPS

    sc = get_scenario("rt-equivalent")
    js = [Job(sc.run_id("kelly"), _BATCH_D), Job(sc.run_id("slotine_li"), _BATCH_D)]
    for name in ("B1-lambda", "B1-theta0"):
        sw = SWEEPS[name]
        js += [Job(sw.run_id(v, c), {**_BATCH_D, **sw.extra, sw.key: v})
               for v in sw.values for c in sw.controllers]
    sw = SWEEPS["T1-fine-step"]
    js += [Job(sw.run_id(v, "slotine_li"), {**_BATCH_D, **sw.extra, sw.key: v})
           for v in sw.values] + [Job(sc.run_id("slotine_li_svd"), _BATCH_D)]
    return js


def test_tasks_group_jobs_of_one_scenario_and_controller():
    from bench.pipeline.pool import tasks

    js = _batch_jobs()
    assert tasks(js, 1, 2) == [[j] for j in js]
    got = tasks(js, 16, 1)
    assert sorted(j.run_id for t in got for j in t) == sorted(j.run_id for j in js)
    for t in got:
        assert len({(j.scenario, j.controller) for j in t}) == 1
    sizes = {(t[0].scenario, t[0].controller): len(t) for t in got}
    assert sizes == {("rt-equivalent", "kelly"): 1 + 3 + 3,
                     ("rt-equivalent", "slotine_li"): 1 + 3 + 1,
                     ("rt-equivalent", "slotine_li_svd"): 1}
    assert [len(t) for t in tasks(js, 3, 1)] == [3, 2, 2, 3, 2, 1]  # nearly equal pieces <= 3
    # one group and two workers: two tasks, so that both work
    kelly = [j for j in js if j.controller == "kelly"]
    assert [len(t) for t in tasks(kelly, 16, 2)] == [4, 3]


def test_batched_runs_equal_one_at_a_time(tmp_path, monkeypatch):
    """The stored arrays, sidecars and rows of batch = 16 are those of batch = 1 (the wall
    time and the hashes covering it aside), serially and in two workers; the batched loop
    really ran the stackable groups, each configuration once."""
    import numpy as np

    import bench.sim.batch
    from tests.results_compare import WALL, no_wall

    js = _batch_jobs()
    one = run_jobs(js, tmp_path / "one", 1, quiet=True)
    sizes: list[int] = []
    real = bench.sim.batch.simulate_batch

    def spy(setups):
        sizes.append(len(setups))
        return real(setups)

    monkeypatch.setattr(bench.sim.batch, "simulate_batch", spy)
    serial = run_jobs(js, tmp_path / "serial", 1, quiet=True, batch=16)
    # kelly: 1 + 3 + 3 runs, of which the scenario's own, lambda = 25 and theta0 = 0 are one
    # configuration, simulated once; slotine_li: 1 + 3 (the fine step alone), of which the
    # scenario's own and theta0 = 0 are one
    assert sorted(sizes) == [3, 5]
    monkeypatch.setattr(bench.sim.batch, "simulate_batch", real)
    two = run_jobs(js, tmp_path / "two", 2, quiet=True, batch=16)
    for rows in (serial, two):
        assert dumps_strict(no_wall(rows)) == dumps_strict(no_wall(one))
        assert not any(r["cached"] for r in rows)
    import json
    for name in ("serial", "two"):
        for j in js:
            a, b = tmp_path / "one" / "runs", tmp_path / name / "runs"
            ja, jb = (json.loads((f / f"{j.run_id}.json").read_text()) for f in (a, b))
            assert no_wall(ja) == no_wall(jb), j.run_id
            with np.load(a / f"{j.run_id}.npz") as za, np.load(b / f"{j.run_id}.npz") as zb:
                assert sorted(za.files) == sorted(zb.files)
                for k in za.files:
                    if k not in WALL:
                        assert np.array_equal(za[k], zb[k], equal_nan=za[k].dtype.kind == "f"), \
                            (name, j.run_id, k)
    assert all(r["cached"] for r in run_jobs(js, tmp_path / "two", 2, quiet=True, batch=16))
