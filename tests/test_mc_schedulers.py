"""Schedulers of Monte Carlo studies (bench.mc.schedulers) and ``python -m bench mc`` on them.

The same ``episodes.parquet`` (bit for bit) from serial, local processes, a Dask LocalCluster
and a Dask scheduler + worker started as subprocesses (``dask scheduler``, ``dask worker``);
a worker killed mid-study; an interrupted study resumed; the ``[mc]`` table of ``--config``;
one-line refusals.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest

from bench.cli.main import main
from bench.mc.schedulers import Dask, Processes, Serial, Threads, get_scheduler
from bench.mc.study import run_study
from bench.mc.tasks import run_task

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")
SC = "rt-equivalent-8ms"
CTRL = ["kelly", "computed_torque"]
PERT = ["kelly.gamma_inv=uniform:0.5", "theta0_fraction=abs-uniform:0:1"]
BASE = {"duration": 1.1}
N, SEED = 5, 11
#: the same study on the command line
ARGV = ["mc", SC, "--controller", CTRL[0], "--controller", CTRL[1], "--episodes", str(N),
        "--seed", str(SEED), "--perturb", PERT[0], "--perturb", PERT[1], "--set", "duration=1.1"]


@pytest.fixture(autouse=True)
def _fixed_key(monkeypatch: pytest.MonkeyPatch) -> None:
    """A fixed code version in the study key: a source edited while the tests run must not
    turn a resumed study into another one."""
    import bench.results.key

    monkeypatch.setattr(bench.results.key, "code_version", lambda: "test-version")


def _study(out: Path, scheduler: Any = None, jobs: int = 1, batch: int | None = 1) -> Path:
    return run_study(SC, CTRL, N, SEED, PERT, out, jobs=jobs, scheduler=scheduler,
                     overrides=BASE, n_resamples=50, batch=batch)


def _table(out: Path) -> Any:
    return pq.read_table(out / "episodes.parquet")


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """The study run serially in this process."""
    import bench.results.key

    mp = pytest.MonkeyPatch()
    mp.setattr(bench.results.key, "code_version", lambda: "test-version")
    try:
        return _table(_study(tmp_path_factory.mktemp("ref"), Serial()))
    finally:
        mp.undo()


@pytest.fixture(scope="module")
def dask_local() -> Any:
    """A LocalCluster of 2 worker processes shared by the tests of this module."""
    sched = get_scheduler("dask-local", 2)
    yield sched
    sched.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """End a subprocess this module started, with its children (its own process group)."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)


@pytest.fixture(scope="module")
def tcp_address(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """``tcp://127.0.0.1:P`` of a ``dask scheduler`` subprocess with one ``dask worker``
    (one process, one thread), both ended at the end of the module."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path_factory.mktemp("dask-logs")
    procs: list[subprocess.Popen[bytes]] = []

    def spawn(args: list[str], log: str) -> None:
        with open(logs / log, "wb") as fh:
            procs.append(subprocess.Popen([str(DASK), *args], cwd=ROOT, stdout=fh,
                                          stderr=subprocess.STDOUT, start_new_session=True))

    try:
        spawn(["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard",
               "--dashboard-address", "127.0.0.1:0"], "scheduler.log")
        deadline = time.monotonic() + 60
        while True:  # the scheduler's port answers
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline or procs[0].poll() is not None:
                    raise RuntimeError((logs / "scheduler.log").read_text()) from None
                time.sleep(0.2)
        spawn(["worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
              "worker.log")
        from distributed import Client

        with Client(address, timeout=10, set_as_default=False) as client:
            client.wait_for_workers(1, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            _stop(p)


class _WithFn:
    """Another scheduler with its task function replaced (a study calls ``run_task``)."""

    def __init__(self, inner: Any, fn: Any) -> None:
        self.inner, self.fn, self.description = inner, fn, inner.description

    def map_unordered(self, fn: Any, tasks: Any) -> Any:
        return self.inner.map_unordered(self.fn, tasks)

    def close(self) -> None:
        return None


class _Interrupting:
    """Another scheduler that raises KeyboardInterrupt after ``k`` results (Ctrl-C), and
    records the (episode, controller) pairs it was given."""

    def __init__(self, inner: Any, k: int | None) -> None:
        self.inner, self.k, self.description = inner, k, inner.description
        self.seen: list[tuple[int, str]] = []

    def map_unordered(self, fn: Any, tasks: Any) -> Any:
        for t in tasks:
            self.seen.extend((s["episode"], s["controller"]) for s in t)
        it = self.inner.map_unordered(fn, tasks)
        try:
            for n, item in enumerate(it):
                if n == self.k:
                    raise KeyboardInterrupt
                yield item
        finally:
            it.close()  # cancels the tasks still pending

    def close(self) -> None:
        return None


def _kill_worker_once(marker: str, task: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``run_task``, except that the first call anywhere ends its own worker process after
    one episode (the marker file makes it happen once)."""
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return run_task(task)
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    run_task(task[:1])
    os._exit(3)


# --- the same rows everywhere ----------------------------------------------------------------
def test_processes_equal_serial(reference, tmp_path):
    sched = Processes(2)
    try:
        a = _table(_study(tmp_path / "p", sched, jobs=2))
        b = _table(_study(tmp_path / "pb", sched, jobs=2, batch=None))  # other tasks
    finally:
        sched.close()
    assert reference.num_rows == 2 * N
    assert a.equals(reference) and b.equals(reference)
    assert a.schema.metadata[b"study_key"] == reference.schema.metadata[b"study_key"]


@pytest.mark.parametrize("jobs", [1, 2])
def test_threads_equal_serial(reference, tmp_path, jobs):
    sched = get_scheduler("threads", jobs)
    assert isinstance(sched, Threads) and sched.workers == jobs
    try:
        a = _table(_study(tmp_path / "t", sched, jobs=jobs))
        b = _table(_study(tmp_path / "tb", sched, jobs=jobs, batch=None))  # batched tasks
    finally:
        sched.close()
    assert a.equals(reference) and b.equals(reference)


def test_threads_step_batches_at_once_as_alone():
    """Two threads stepping batches at once (pooled and per-MjData lanes, a perturbed plant
    each) give each episode's record of a serial run: no MjData or warning hook shared."""
    from bench.mc.study import episode_specs
    from bench.mc.tasks import make_tasks

    specs = episode_specs("rt-equivalent-8ms", ["kelly"], range(8), 3,
                          ["plant.mass=uniform:0.1"], {"duration": 0.6}) + \
        episode_specs("rt-motor", ["slotine_li"], range(8), 3,
                      ["theta0_fraction=abs-uniform:0.5:1.0"], {"duration": 0.3})
    tasks = make_tasks(specs, 2)
    serial = sorted(Serial().map_unordered(run_task, tasks), key=lambda x: x[0])
    sched = Threads(2)
    try:
        threaded = sorted(sched.map_unordered(run_task, tasks), key=lambda x: x[0])
    finally:
        sched.close()
    assert threaded == serial


def test_dask_local_equals_serial(reference, dask_local, tmp_path):
    assert dask_local.workers == 2
    assert dask_local.dashboard.startswith("http://")
    assert dask_local.dashboard in dask_local.description
    assert _table(_study(tmp_path / "d", dask_local, jobs=2)).equals(reference)
    assert _table(_study(tmp_path / "db", dask_local, jobs=2, batch=3)).equals(reference)


def test_tcp_scheduler_equals_serial(reference, tcp_address, tmp_path):
    sched = get_scheduler(tcp_address, 1)
    try:
        assert isinstance(sched, Dask) and sched.workers == 1
        assert tcp_address in sched.description
        assert _table(_study(tmp_path / "t", sched)).equals(reference)
    finally:
        sched.close()
        sched.close()  # idempotent


def test_cli_on_tcp_scheduler(reference, tcp_address, tmp_path, capsys):
    out = tmp_path / "cli"
    assert main([*ARGV, "--scheduler", tcp_address, "--out", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)
    assert s["computed"] == 2 * N and s["reused"] == 0
    assert _table(out).equals(reference)
    assert cap.err.count("Dask dashboard: http://") == 1


# --- faults --------------------------------------------------------------------------------
def test_killed_worker_does_not_lose_the_study(reference, dask_local, tmp_path):
    marker = tmp_path / "killed"
    sched = _WithFn(dask_local, functools.partial(_kill_worker_once, str(marker)))
    out = _study(tmp_path / "k", sched, jobs=2, batch=2)
    pid = int(marker.read_text())  # the worker process that ended itself
    assert pid != os.getpid()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert _table(out).equals(reference)
    assert json.loads((out / "summary.json").read_text())["computed"] == 2 * N


def test_interrupted_study_resumes_missing_only(reference, dask_local, tmp_path):
    out, k = tmp_path / "i", 4
    with pytest.raises(KeyboardInterrupt):
        _study(out, _Interrupting(dask_local, k), jobs=2)  # batch 1: a task is one row
    done = _table(out).to_pylist()  # the checkpoint of the interrupt
    assert len(done) == k
    again = _Interrupting(dask_local, None)  # the cluster still runs after the cancel
    _study(out, again, jobs=2)
    missing = {(i, c) for i in range(N) for c in CTRL} - {(r["episode"], r["controller"])
                                                            for r in done}
    assert sorted(again.seen) == sorted(missing)
    assert _table(out).equals(reference)
    s = json.loads((out / "summary.json").read_text())
    assert s["computed"] == 2 * N - k and s["reused"] == k


def test_interrupted_study_on_threads_resumes_missing_only(reference, tmp_path):
    """Ctrl-C on the thread pool: the tasks not started are cancelled, the pool goes on."""
    sched, out, k = Threads(2), tmp_path / "i", 3
    try:
        with pytest.raises(KeyboardInterrupt):
            _study(out, _Interrupting(sched, k), jobs=2)  # batch 1: a task is one row
        done = _table(out).to_pylist()
        assert len(done) == k
        again = _Interrupting(sched, None)
        _study(out, again, jobs=2)
    finally:
        sched.close()
    missing = {(i, c) for i in range(N) for c in CTRL} - {(r["episode"], r["controller"])
                                                            for r in done}
    assert sorted(again.seen) == sorted(missing)
    assert _table(out).equals(reference)


# --- the [mc] table ------------------------------------------------------------------------
def _config(tmp_path: Path, text: str) -> str:
    p = tmp_path / "study.toml"
    p.write_text(text)
    return str(p)


STUDY_TOML = f"""duration = 1.1
[mc]
scenario = "{SC}"
controllers = {json.dumps(CTRL)}
episodes = 3
seed = {SEED}
perturb = {json.dumps(PERT)}
scheduler = "processes"
jobs = 2
out = "from-file"
"""


def test_mc_table_is_the_study(reference, tmp_path, capsys):
    cfg = _config(tmp_path, STUDY_TOML)
    assert main(["mc", "--config", cfg, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["n_episodes"] == 3 and s["controllers"] == CTRL and s["overrides"] == BASE
    t = _table(tmp_path / "from-file")  # `out` is relative to the file
    assert t.equals(reference.slice(0, 2 * 3))  # rows in (episode, controller) order
    # flags override the file: more episodes (the 3 are reused), another folder, serial
    out = tmp_path / "flag"
    assert main(["mc", "--config", cfg, "--episodes", str(N), "--scheduler", "serial",
                 "--out", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["computed"] == 2 * N
    assert _table(out).equals(reference)


def _one_line_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own refusal
        rc = exc.code  # type: ignore[assignment]
    assert rc == 2
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and not cap.out, cap.err
    return lines[0]


def test_bad_scheduler_is_one_line(tmp_path, capsys):
    base = ["mc", SC, "--controller", "kelly", "--episodes", "2", "--out", str(tmp_path / "s")]
    err = _one_line_error([*base, "--scheduler", "nope"], capsys)
    assert "unknown scheduler 'nope'" in err
    for valid in ("processes", "serial", "dask-local", "tcp://HOST:PORT"):
        assert valid in err
    closed = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    err = _one_line_error([*base, "--scheduler", closed], capsys)
    assert closed in err and "cannot reach" in err
    assert "refused" in err  # answered at once, not retried until the timeout
    err = _one_line_error([*base, "--scheduler", "tcp://127.0.0.1"], capsys)
    assert "tcp://HOST:PORT" in err
    assert not (tmp_path / "s" / "episodes.parquet").exists()


@pytest.mark.parametrize(("text", "expect"), [
    ("[mc]\nscenario = 'rt-motor'\nnope = 1\n", "unknown [mc] key 'nope'; valid: controllers"),
    ("[mc]\nepisodes = 0\n", "[mc] episodes = 0: expected an integer >= 1"),
    ("[mc]\nepisodes = true\n", "[mc] episodes = True"),
    ("[mc]\ncontrollers = 'kelly'\n", "[mc] controllers = 'kelly': expected a list"),
    ("[mc]\nperturb = [1]\n", "[mc] perturb = [1]"),
    ("[mc]\njobs = 1.5\n", "[mc] jobs = 1.5"),
    ("mc = 3\n", "'mc' must be a table"),
    ("nope = 1\n[mc]\n", "unknown configuration key 'nope'"),
    ("[mc]\nscenario = 'rt-motor'\n", "give --controller NAME (or controllers in the [mc]"),
    ("[mc]\nscenario = 'nope'\ncontrollers = ['kelly']\nepisodes = 1\nout = 'o'\n",
     "unknown scenario 'nope'"),
    ("[mc]\nscenario = 'rt-motor'\ncontrollers = ['kelly', 'kelly']\nepisodes = 1\n"
     "out = 'o'\n", "controllers must be distinct"),
])
def test_mc_table_errors_are_one_line(tmp_path, capsys, text, expect):
    err = _one_line_error(["mc", "--config", _config(tmp_path, text)], capsys)
    assert expect in err


# --- throughput (make perf) ----------------------------------------------------------------
def test_throughput_arithmetic_and_a_tiny_run():
    from bench.errors import OutOfRangeError
    from bench.mc.throughput import Throughput, measure_throughput

    t = Throughput(runs=60, jobs=2, wall_s={"processes ×1": 12.0, "processes ×2": 6.5,
                                            "dask-local ×2": 7.8})
    assert t.rate["processes ×1"] == pytest.approx(5.0)
    assert t.speedup == pytest.approx(12.0 / 6.5)
    assert t.dask_overhead_pct == pytest.approx(20.0)
    assert t.to_dict()["episodes_per_s"]["dask-local ×2"] == pytest.approx(60 / 7.8)
    with pytest.raises(OutOfRangeError):
        Throughput(runs=1, jobs=2, wall_s={"processes ×1": 0.0})
    assert t.speedup_threads is None and t.dask_warm_overhead_pct is None  # not run
    t = Throughput(runs=60, jobs=2, wall_s={"processes ×1": 12.0, "threads ×2": 8.0})
    assert t.speedup_threads == pytest.approx(1.5)  # over the tasks in this process
    assert t.to_dict()["dask_overhead_pct"] is None  # no Dask run: nothing to compare
    got = measure_throughput(SC, ["kelly"], episodes=2, overrides={"duration": 0.2},
                             fixed_cost=False)
    assert got.runs == 2 and got.dask_fixed_s is None
    assert sorted(got.wall_s) == ["dask-local ×2", "dask-local ×2 warm", "processes ×1",
                                  "processes ×2", "threads ×2"]
    assert got.speedup_threads is not None and got.dask_warm_overhead_pct is not None
    with pytest.raises(OutOfRangeError):
        measure_throughput(SC, ["kelly"], episodes=2, schedulers=("fibres",))
