"""Strict JSON, file modes, the folder lock, the stored episode and the refusals of
``run_suite`` (bench/results.py, bench/pipeline.py).

- every JSON file parses with a strict parser; non-finite floats are the strings "inf", "-inf",
  "nan", and a run's metrics read back as floats again;
- files get ``0o666 & ~umask`` (not mkstemp's 0600), and are fsynced before the rename;
- a second writer of a results folder is refused at once (one line naming the holder's pid);
- a stored episode reads back with every field, and the same metrics (``load_episode``);
- a bad ``--out``, ``--only``, ``--jobs``, scenario or controller filter is refused before any
  work, and so is a selection of no run; Ctrl-C ends with one line and status 130.
"""

from __future__ import annotations

import fcntl
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bench.experiments.episode
import bench.pipeline
import bench.results
from bench.errors import ConfigError, OutOfRangeError, UnknownNameError
from bench.experiments.scenarios import get_scenario
from bench.paths import PathError
from bench.pipeline import Job, all_jobs, folder_lock, run_jobs, run_suite, study_rows
from bench.results import (
    ResultsError,
    dumps_strict,
    loads_strict,
    metrics_row,
    read_run,
    write_json,
)

SCEN = ["rt-equivalent-8ms"]
CTRL = ["kelly", "slotine_li"]
ROOT = Path(__file__).resolve().parents[1]
JOB = Job(get_scenario("rt-equivalent-8ms").run_id("kelly"), {"duration": 0.5})


@pytest.fixture(autouse=True)
def fixed_version(monkeypatch):
    monkeypatch.setattr(bench.pipeline, "code_version", lambda: "test-version")
    monkeypatch.setattr(bench.pipeline, "metrics_version", lambda: "test-metrics")


# =================================================================================================
# strict JSON
# =================================================================================================
def test_write_json_is_strict(tmp_path):
    obj = {"a": math.inf, "b": [math.nan, -math.inf, np.float64(np.inf), 1.5],
           "c": np.array([1.0, np.nan]), "d": (np.float32(-np.inf), np.int64(3)),
           "e": np.bool_(True), 7: {"nested": [[math.nan]]}, "f": None, "g": "text"}
    write_json(tmp_path / "x.json", obj)
    text = (tmp_path / "x.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert loads_strict(text) == {
        "a": "inf", "b": ["nan", "-inf", "inf", 1.5], "c": [1.0, "nan"], "d": ["-inf", 3],
        "e": True, "7": {"nested": [["nan"]]}, "f": None, "g": "text"}
    with pytest.raises(ValueError, match="not JSON"):
        loads_strict('{"x": NaN}')
    with pytest.raises(TypeError):  # not sanitisable: raised, never written
        dumps_strict({"x": {1, 2}})


def test_claims_json_with_nan_is_strict(tmp_path):
    """claims.json of a benchmark with no data: every measured value is nan (used to be a
    bare NaN in the file)."""
    from bench.evaluation.claims import evaluate_claims

    claims = evaluate_claims([], {})
    assert any(math.isnan(c["value"]) for cl in claims for c in cl["checks"])
    write_json(tmp_path / "claims.json", claims)
    back = loads_strict((tmp_path / "claims.json").read_text())
    assert [c["id"] for c in back] == [c["id"] for c in claims]
    assert {c["value"] for cl in back for c in cl["checks"]} == {"nan"}


def test_metrics_round_trip_non_finite(tmp_path):
    """A metric that is inf (e.g. J_e after an overflow) is "inf" in the files and a float
    inf again in the row read back from the cache; fresh and cached rows are equal."""
    from bench.evaluation.metrics import compute
    from bench.experiments.scenarios import get_scenario

    ep = bench.experiments.episode.run_episode(get_scenario(JOB.scenario).effective(JOB.overrides, "kelly"),
                                   "kelly")

    met = compute(ep, JOB.scenario, "kelly").to_dict()
    met.update(run_id=JOB.run_id, group=JOB.group, chapter="3", versions={"numpy": "x"},
               J_e=math.inf, diverged_at=math.nan)
    row = bench.results.write_run(tmp_path, JOB.run, ep, key="k", version="v",
                                  versions={"numpy": "x"}, metrics_version="m",
                                  controller="kelly", config=ep.config, metrics=met)
    side = loads_strict((tmp_path / f"{JOB.run_id}.json").read_text())
    assert side["metrics"]["J_e"] == "inf" and side["metrics"]["diverged_at"] == "nan"
    found = read_run(tmp_path, JOB.run_id, key="k", controller="kelly")
    assert found.status == "ok" and found.metrics is not None
    assert found.metrics["J_e"] == math.inf and math.isnan(found.metrics["diverged_at"])
    assert dumps_strict(found.metrics) == dumps_strict(row) == dumps_strict(metrics_row(met))
    assert read_run(tmp_path, JOB.run_id, key="other", controller="kelly").status == "stale"


# =================================================================================================
# file modes, fsync
# =================================================================================================
@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_respect_the_umask(tmp_path, umask, mode):
    code = ("import os, sys; os.umask(int(sys.argv[2], 8)); from pathlib import Path; "
            "import bench.results as r; d = Path(sys.argv[1]); "
            "r.write_json(d / 'a.json', {'x': float('inf')}); "
            "r.atomic_write_bytes(d / 'sub' / 'b.bin', b'123')")
    subprocess.run([sys.executable, "-c", code, str(tmp_path), oct(umask)], check=True, cwd=ROOT,
                   env={**os.environ, "PYTHONPATH": str(ROOT)})
    for p in (tmp_path / "a.json", tmp_path / "sub" / "b.bin"):
        assert p.stat().st_mode & 0o777 == mode, (p, oct(p.stat().st_mode))


def test_atomic_write_fsyncs_before_rename(tmp_path, monkeypatch):
    events: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(bench.results.os, "fsync", lambda fd: (events.append("fsync"),
                                                               real_fsync(fd))[1])
    monkeypatch.setattr(bench.results.os, "replace", lambda a, b: (events.append("replace"),
                                                                   real_replace(a, b))[1])
    bench.results.atomic_write_text(tmp_path / "f.txt", "x")
    assert events == ["fsync", "replace"]
    assert (tmp_path / "f.txt").read_text() == "x"


def test_run_files_mode(tmp_path):
    umask = os.umask(0)
    os.umask(umask)
    run_jobs([JOB], tmp_path, 1, quiet=True)
    for p in (tmp_path / "runs").iterdir():
        assert p.stat().st_mode & 0o777 == 0o666 & ~umask, p


# =================================================================================================
# the lock
# =================================================================================================
def _hold(folder: Path, pid: int = 4242) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / ".lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    os.write(fd, f"{pid}\n".encode())
    return fd


def test_second_bench_on_one_folder_is_refused(tmp_path, monkeypatch):
    out = tmp_path / "out"
    fd = _hold(out)
    calls: list[str] = []
    monkeypatch.setattr(bench.experiments.episode, "run_episode", lambda *a: calls.append("run"))
    try:
        msg = (rf"results folder {out} is in use by another bench process \(pid 4242\); "
               r"wait for it or use another --out")
        with pytest.raises(ConfigError, match=msg):
            run_suite(str(out), 1, True, scenarios=SCEN, controllers=CTRL)
        with pytest.raises(ConfigError, match=msg):  # the tune path (run_jobs) too
            run_jobs([JOB], out, 1, quiet=True)
    finally:
        os.close(fd)
    assert calls == [] and sorted(p.name for p in out.iterdir()) == [".lock"]


def test_lock_is_released_and_reentrant(tmp_path):
    out = tmp_path / "out"
    with folder_lock(out):
        assert (out / ".lock").read_text().strip() == str(os.getpid())
        run_jobs([JOB], out, 1, quiet=True)  # the same process: run_suite -> studies -> run_jobs
    os.close(_hold(out))  # released: another process could take it now


def test_a_killed_holder_does_not_block(tmp_path):
    """flock dies with its process: a stale .lock (pid of a killed bench) is taken over."""
    out = tmp_path / "out"
    out.mkdir()
    (out / ".lock").write_text("999999\n")
    assert run_suite(str(out), 1, True, scenarios=SCEN, controllers=["kelly"]) == 0
    assert (out / ".lock").read_text().strip() == str(os.getpid())


# =================================================================================================
# refusals before any work
# =================================================================================================
@pytest.mark.parametrize("out", ["", "   "])
def test_empty_out_refused(tmp_path, monkeypatch, out):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(PathError, match="--out: empty path"):
        run_suite(out, 1, True, scenarios=SCEN, controllers=CTRL)
    assert list(tmp_path.iterdir()) == []


def test_out_not_a_folder_or_not_writable_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(PathError, match="exists and is not a folder"):
        run_suite(str(f), 1, True, scenarios=SCEN)
    with pytest.raises(PathError, match="exists and is not a folder"):
        run_suite(str(f / "sub"), 1, True, scenarios=SCEN)
    with pytest.raises(PathError, match="--out: cannot write in"):
        run_suite("/proc/adaptive-bench-results", 1, True, scenarios=SCEN)


def test_unknown_chapter_refused(tmp_path):
    with pytest.raises(UnknownNameError, match=r"unknown chapter .9.; valid: 3, 4, 5, arms, tar"):
        run_suite(str(tmp_path / "out"), 1, True, only=["9"])
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("jobs", [0, -3, True, 1.5])
def test_bad_jobs_refused(tmp_path, jobs):
    with pytest.raises(OutOfRangeError, match=r"--jobs=.* is out of range; allowed: an integer >= 1"):
        run_suite(str(tmp_path / "out"), jobs, True, scenarios=SCEN)
    with pytest.raises(OutOfRangeError, match="--jobs"):
        run_jobs([JOB], tmp_path / "out2", jobs, quiet=True)
    assert list(tmp_path.iterdir()) == []


def test_filters():
    assert [j.run_id for j in all_jobs(scenarios=["rt-motor"], controllers=["kelly"])] == [
        "rt-motor__kelly"]
    sw = all_jobs(scenarios=["B1-theta0"])  # a sweep name selects the sweep's runs
    assert {j.group for j in sw} == {"B1-theta0"} and len(sw) == 6
    js = all_jobs(only=["3"], controllers=["kelly"])
    assert {j.controller for j in js} == {"kelly"} and "B1-lambda" in {j.group for j in js}
    assert {j.chapter for j in js} == {"3"}
    # --only follows the declared chapters: Tar's sweeps are "tar", though on rt-equivalent
    tar = all_jobs(only=["tar"])
    assert {j.group for j in tar} == {"T-svd-gamma", "T-svd-threshold", "T-exact-theta0",
                                      "T11-disturbance-adapt"}
    assert not {j.group for j in all_jobs(only=["3"])} & {j.group for j in tar}
    assert len(all_jobs()) == sum(len(all_jobs(only=[c])) for c in ("3", "4", "5", "tar", "arms"))
    assert all_jobs(scenarios=[], controllers=[]) == all_jobs()
    with pytest.raises(UnknownNameError, match=r"unknown scenario or sweep 'rt-nope'; valid: .*"
                       r"B1-lambda.*rt-equivalent"):
        all_jobs(scenarios=["rt-nope"])
    with pytest.raises(UnknownNameError, match=r"unknown controller 'kely'; valid: aid, .*kelly"):
        all_jobs(controllers=["kely"])
    with pytest.raises(ConfigError, match=r"no run matches --scenario B1-lambda and "
                       r"--controller pd"):
        all_jobs(scenarios=["B1-lambda"], controllers=["pd"])
    with pytest.raises(ConfigError, match=r"no run matches --only 4 and --scenario rt-motor"):
        all_jobs(only=["4"], scenarios=["rt-motor"])


def test_unknown_filter_refused_by_run_suite(tmp_path):
    with pytest.raises(UnknownNameError, match="unknown scenario or sweep 'nope'"):
        run_suite(str(tmp_path / "out"), 1, True, scenarios=["nope"])
    with pytest.raises(UnknownNameError, match="unknown controller 'nope'"):
        run_suite(str(tmp_path / "out"), 1, True, scenarios=SCEN, controllers=["nope"])
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("argv", "words"), [
    (["--out", ""], ("--out", "empty")),
    (["--only", "9"], ("9", "tar")),
    (["--jobs", "0"], ("jobs", "1")),
    (["--jobs", "-3"], ("jobs", "1")),
])
def test_cli_refusals_are_one_line(tmp_path, monkeypatch, capsys, argv, words):
    """Through the command line (whether argparse or run_suite refuses): status 2, one line
    on stderr naming the option, nothing written."""
    from bench.cli.main import main

    monkeypatch.chdir(tmp_path)
    try:
        status = main(["bench", "--quiet", *argv])
    except SystemExit as exc:  # argparse's refusal
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and all(w in err for w in words), err
    assert list(tmp_path.iterdir()) == []


# =================================================================================================
# Ctrl-C, parallel runs, study runs
# =================================================================================================
def test_ctrl_c_in_process(tmp_path, monkeypatch, capsys):
    real, n = bench.experiments.episode.run_episode, []

    def run_episode(cfg, controller):
        if len(n) == 1:
            raise KeyboardInterrupt
        n.append(controller)
        return real(cfg, controller)

    monkeypatch.setattr(bench.experiments.episode, "run_episode", run_episode)
    out = tmp_path / "out"
    assert run_suite(str(out), 1, True, scenarios=SCEN, controllers=CTRL) == 130
    cap = capsys.readouterr()
    assert cap.err == (f"interrupted: 1 of 2 runs are stored in {out}/runs; rerun the same "
                       "command to resume\n")
    assert cap.out == "" and not (out / "metrics.json").exists()
    os.close(_hold(out))  # the lock is released


def test_parallel_equals_serial(tmp_path):
    js = all_jobs(scenarios=SCEN, controllers=["kelly", "slotine_li", "pd"])
    serial = run_jobs(js, tmp_path / "a", 1, quiet=True)
    parallel = run_jobs(js, tmp_path / "b", 2, quiet=True)

    def strip(rows):
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]

    assert dumps_strict(strip(serial)) == dumps_strict(strip(parallel))
    assert all(r["cached"] for r in run_jobs(js, tmp_path / "b", 2, quiet=True))


def test_study_rows_are_verified(tmp_path):
    row = run_jobs([JOB], tmp_path, 1, quiet=True)[0]
    studies = {"X": {"runs": [JOB.run_id]}}
    got = study_rows(tmp_path, studies, [])
    assert dumps_strict(got) == dumps_strict([{k: v for k, v in row.items() if k != "cached"}])
    npz = tmp_path / "runs" / f"{JOB.run_id}.npz"
    npz.write_bytes(npz.read_bytes()[:100])
    with pytest.raises(ResultsError, match="npz hash mismatch"):
        study_rows(tmp_path, studies, [])
    (tmp_path / "runs" / f"{JOB.run_id}.json").unlink()
    npz.unlink()
    with pytest.raises(ResultsError, match="missing"):
        study_rows(tmp_path, studies, [])


def test_suite_outputs_are_strict_json(tmp_path):
    out = tmp_path / "out"
    assert run_suite(str(out), 1, True, scenarios=SCEN, controllers=CTRL) == 0
    files = [out / n for n in ("metrics.json", "claims.json", "studies.json")]
    files += sorted((out / "runs").glob("*.json"))
    for p in files:
        loads_strict(p.read_bytes().decode("utf-8"))
    assert "nan" in json.dumps(loads_strict((out / "claims.json").read_text()))
    assert set(loads_strict((out / "studies.json").read_text())) == {"T3-T4"}


# =================================================================================================
# the stored episode
# =================================================================================================
@pytest.mark.parametrize(("scenario", "controller", "duration"), [
    ("rt-equivalent-8ms", "kelly", 0.5),
    ("rt-equivalent-8ms", "slotine_li", 1.5),  # diverges (time and reason stored)
    ("xy-exp-rigid-diagonal", "kelly", 0.5),  # observer, 4 report coordinates, linear units
])
def test_episode_round_trip(tmp_path, scenario, controller, duration):
    """save_episode stores every field of the Episode; load_episode gives it back, and the
    metrics of the loaded episode equal those of the original (what a metrics-only change
    recomputes from)."""
    import dataclasses

    from bench.evaluation.metrics import compute
    from bench.results import load_episode, save_episode

    cfg = get_scenario(scenario).effective({"duration": duration}, controller)
    ep = bench.experiments.episode.run_episode(cfg, controller)
    if controller == "slotine_li":
        assert ep.diverged is not None
    save_episode(tmp_path / "ep.npz", ep)
    back = load_episode(tmp_path / "ep.npz")
    assert compute(back, scenario, "x") == compute(ep, scenario, "x")
    for f in dataclasses.fields(ep):
        a, b = getattr(ep, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), f.name
        elif f.name == "config":
            assert json.dumps(dict(a), sort_keys=True) == json.dumps(b, sort_keys=True)
        else:
            assert tuple(a) == tuple(b) if isinstance(a, tuple | list) else a == b, f.name
    assert back.wall_time_s == ep.wall_time_s and back.diverged == ep.diverged


def test_load_episode_refuses_another_layout(tmp_path):
    from bench.results import load_episode

    np.savez(tmp_path / "old.npz", t=np.zeros(3), q=np.zeros((3, 2)))
    with pytest.raises(ResultsError, match="not a stored episode"):
        load_episode(tmp_path / "old.npz")
