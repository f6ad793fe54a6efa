"""The suite's shared pool (bench/pipeline/workers.py).

- a task of the queue runs on a worker and gives its result; a lower priority value goes first;
- a run another thread's task computes is not submitted twice: the second asks again once the
  first is done, and then finds the run in the cache (computed once, two rows);
- the robustness study's scheduler maps a function over tasks, each result once;
- abandoned (Ctrl-C), every waiting future fails at once and nothing more is accepted;
- jobs on the shared pool give the rows of a serial run; studies side by side give the results
  of one study after the other, and the first study to fail stops the others with its error.
"""

from __future__ import annotations

import os
import re
import signal
import threading
import time
from concurrent.futures import CancelledError

import pytest

import bench.pipeline.suite as suite
from bench.experiments.scenarios import get_scenario
from bench.pipeline.lock import FolderLock
from bench.pipeline.pool import run_jobs
from bench.pipeline.workers import FILLER, STUDY, Workers
from bench.studies.registry import Job, Study
from benchcore.jsonio import dumps_strict

pytestmark = pytest.mark.usefixtures("fixed_version")

SC = get_scenario("rt-equivalent-8ms")
JOBS = [Job(SC.run_id(c), {"duration": 0.3}) for c in ("kelly", "pd", "slotine_li")]


def _stamp(path: str, delay: float) -> float:
    """In a worker: append this call to ``path`` (in order of start), sleep, return the time it
    ended."""
    with open(path, "a") as f:
        f.write(f"{delay}\n")
    time.sleep(delay)
    return time.time()


def _strip(rows):
    return dumps_strict([{k: v for k, v in r.items() if k not in ("wall_time_s", "cached")}
                         for r in rows])


def test_priority_first_then_order(tmp_path):
    log = str(tmp_path / "log")
    with Workers(2) as w:
        # both workers (and the one task kept waiting in the pool) busy, then the queue
        first = [w.submit(_stamp, log, 0.6) for _ in range(3)]
        late = [w.submit(_stamp, log, 0.01, priority=FILLER) for _ in range(2)]
        early = w.submit(_stamp, log, 0.02, priority=STUDY)
        assert all(f.result(timeout=60) > 0 for f in first + late + [early])
    order = open(log).read().split()
    assert order[:3] == ["0.6"] * 3 and order[3] == "0.02", order


def test_a_run_in_progress_is_not_submitted_twice(tmp_path):
    log = str(tmp_path / "log")
    with Workers(2) as w:
        f, busy = w.submit_runs(["a", "b"], _stamp, log, 0.5)
        assert f is not None and busy == []
        g, busy = w.submit_runs(["b", "c"], _stamp, log, 0.0)
        assert g is None and busy == [f]
        f.result(timeout=60)
        time.sleep(0.05)  # the release runs in the pool's thread
        g, busy = w.submit_runs(["b", "c"], _stamp, log, 0.0)
        assert g is not None and busy == []
        g.result(timeout=60)


def test_scheduler_maps_every_task_once():
    with Workers(2) as w:
        got = dict(w.scheduler().map_unordered(abs, [-3, 4, -5]))
    assert got == {0: 3, 1: 4, 2: 5}


def test_abandon_fails_waiting_futures_at_once(tmp_path):
    log = str(tmp_path / "log")
    w = Workers(2)
    futs = [w.submit(_stamp, log, 30.0) for _ in range(4)]
    time.sleep(0.5)
    t0 = time.monotonic()
    w.abandon()
    for f in futs:
        with pytest.raises(CancelledError):
            f.result(timeout=10)
    assert time.monotonic() - t0 < 10
    with pytest.raises(CancelledError):
        w.submit(_stamp, log, 0.0)
    assert len(open(log).read().split()) <= 2  # no task but the two running started


def test_shared_pool_rows_equal_serial(tmp_path):
    serial = run_jobs(JOBS, tmp_path / "a", 1, quiet=True)
    with Workers(2) as w:
        shared = run_jobs(JOBS, tmp_path / "b", 2, quiet=True, workers=w, batch=16)
    assert _strip(serial) == _strip(shared)


def test_two_threads_one_run_computed_once(tmp_path):
    rows: dict[int, list] = {}
    with FolderLock(tmp_path) as lock, Workers(2, lock) as w:
        def go(i):
            rows[i] = run_jobs(JOBS[:1], tmp_path, 2, quiet=True, lock=lock, workers=w)

        ts = [threading.Thread(target=go, args=(i,)) for i in range(2)]
        for t in ts:
            t.start()
        for t in ts:
            t.join(120)
    assert sorted(r[0]["cached"] for r in rows.values()) == [False, True]
    assert _strip(rows[0]) == _strip(rows[1])


def _fake_studies(monkeypatch, fail: bool = False):
    def one(i):
        def fn(folder, runner):
            if fail and i == 1:
                raise ValueError("study 1 failed")
            rows = runner(JOBS[i:i + 2])
            return {"runs": [r["run_id"] for r in rows], "rms": [r.get("rms_error") for r in rows]}
        return fn

    fake = {f"s{i}": Study(f"s{i}", "3", one(i)) for i in range(2)}
    monkeypatch.setattr(suite, "STUDIES", fake)


def test_studies_side_by_side_equal_one_after_the_other(tmp_path, monkeypatch):
    _fake_studies(monkeypatch)
    serial, extra = suite.run_all_studies(tmp_path / "a", 1, True, also=lambda: 7)
    assert extra == 7
    (tmp_path / "b").mkdir()
    with FolderLock(tmp_path / "b") as lock, Workers(2, lock) as w:
        shared, extra = suite.run_all_studies(tmp_path / "b", 2, True, lock=lock, workers=w,
                                              also=lambda: 7)
    assert extra == 7 and list(shared) == ["s0", "s1"]
    assert dumps_strict(serial) == dumps_strict(shared)


def test_a_failing_study_stops_the_others(tmp_path, monkeypatch):
    _fake_studies(monkeypatch, fail=True)
    with FolderLock(tmp_path) as lock, pytest.raises(ValueError, match="study 1 failed"):
        w = Workers(2, lock)
        suite.run_all_studies(tmp_path, 2, True, lock=lock, workers=w)
    with pytest.raises(CancelledError):
        w.submit(abs, 1)


@pytest.fixture
def ctrl_c_raises():
    """Python's KeyboardInterrupt handler for SIGINT during the test: a pytest started as a
    background job inherits SIGINT ignored, and Python then installs none (see
    ``default_sigint`` in tests/conftest.py); without it the signal below would be lost."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_ctrl_c_while_studies_run_side_by_side(tmp_path, monkeypatch, capsys, ctrl_c_raises):
    """Ctrl-C (in the main thread, as the signal arrives) while a study and the robustness
    study run in their threads: status 130 at once, the one line, the lock released."""
    import bench.mc.claims.study

    def study_fn(folder, runner):
        runner(JOBS[1:2])
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C: handled in the main thread
        end = time.monotonic() + 30
        while time.monotonic() < end:  # runs again: refused once the workers are stopped
            runner(JOBS[2:3])
            time.sleep(0.05)
        return {}

    def robustness(*args, **kwargs):
        time.sleep(30)
        return {}

    monkeypatch.setattr(suite, "all_jobs", lambda *a, **k: JOBS[:1])
    monkeypatch.setattr(suite, "STUDIES", {"s": Study("s", "3", study_fn)})
    monkeypatch.setattr(bench.mc.claims.study, "run_robustness", robustness)
    out = tmp_path / "out"
    t0 = time.monotonic()
    assert suite.run_suite(str(out), 2, True) == suite.INTERRUPTED
    assert time.monotonic() - t0 < 25
    err = capsys.readouterr().err
    assert re.match(r"interrupted: all 1 runs and [12] study runs are stored in "
                    + re.escape(f"{out}/runs"), err), err
    assert err.count("\n") == 1 and "rerun the same command to resume" in err, err
    with FolderLock(out):
        pass
