"""Every study of a leaderboard in one map: the same stores and tables as one study after the
other, a partly finished leaderboard resumed, an interrupt leaving every store valid."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

from bench.leaderboard.build import build
from bench.leaderboard.gather import run_all, study_args, study_task
from bench.mc.schedulers import Serial
from bench.mc.store import read_rows

KW = {"n": 2, "seed": 3, "controllers": ["pd", "slotine_li"], "robots": ["rt"],
      "conditions": ["nominal", "delay"], "overrides": {"duration": 1.5}, "n_resamples": 50}
STUDIES = ("cells/rt__nominal", "cells/rt__delay")


def _tables(folder: Path) -> tuple[str, str]:
    return (folder / "leaderboard.csv").read_text(), (folder / "scores.csv").read_text()


def _store(folder: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """A study's rows and its summary but for the wall time."""
    summary = json.loads((folder / "summary.json").read_text())
    summary.pop("wall_time_s")
    return pq.read_table(folder / "episodes.parquet").to_pylist(), summary


def test_one_map_gives_the_per_study_stores_and_tables(tmp_path: Path) -> None:
    build(tmp_path / "per", jobs=1, gather=False, **KW)
    res = build(tmp_path / "one", jobs=2, **KW)
    assert _tables(tmp_path / "per") == _tables(tmp_path / "one")
    for s in STUDIES:
        assert _store(tmp_path / "per" / s) == _store(tmp_path / "one" / s)
    assert set(res["phases_s"]) == {"peak_torque", "tuning_and_default_cells", "tuned_cells"}


def test_tuning_studies_run_whole_in_the_workers_with_the_same_records(tmp_path: Path) -> None:
    """The tuned policy: rounds of one trial per study through a pool runner, one study after
    the other (per-study path) against each study whole in a worker (HeldRunner), on a robot
    whose friction cell has two more model parameters (its gamma_inv scaled)."""
    from bench.cli.leaderboard import HeldRunner
    from bench.pipeline.lock import FolderLock
    from bench.pipeline.pool import job_runner

    kw = {**KW, "controllers": ["pd", "slotine_li"], "conditions": ["nominal", "friction"],
          "tune_trials": 2}
    res = {}
    for name, gather in (("per", False), ("one", True)):
        d = tmp_path / name
        with FolderLock(d) as lock:
            runner = HeldRunner(d, lock) if gather else job_runner(d, 2, True, lock=lock)
            res[name] = build(d, jobs=2, runner=runner, gather=gather, **kw)
    assert _tables(tmp_path / "per") == _tables(tmp_path / "one")
    a, b = (r["tuning"]["studies"] for r in (res["per"], res["one"]))
    assert a == b and {s["law"] for s in a if s["tuned"]} >= {"pd", "slotine_li"}
    fr = next(c for c in res["one"]["cells"] if c["cell"] == "rt__friction")
    assert "slotine_li.gamma_inv" in fr["scaled"]["slotine_li"]


def test_a_partly_finished_leaderboard_resumes_what_is_missing(tmp_path: Path) -> None:
    build(tmp_path, jobs=1, **KW)
    full = _tables(tmp_path)
    nominal, delay = (tmp_path / s for s in STUDIES)
    # the delay cell lost its store, the nominal one its episode 1 (as a killed run leaves it)
    (delay / "episodes.parquet").unlink()
    t = pq.read_table(nominal / "episodes.parquet")
    pq.write_table(t.filter(pc.equal(t["episode"], 0)), nominal / "episodes.parquet")
    build(tmp_path, jobs=2, **KW)
    assert _tables(tmp_path) == full
    a, b = (json.loads((d / "summary.json").read_text()) for d in (nominal, delay))
    assert (a["computed"], a["reused"]) == (3, 3)  # episode 1 of 3 laws
    assert (b["computed"], b["reused"]) == (6, 0)
    build(tmp_path, jobs=1, **KW)  # nothing left: every row verified and reused
    assert json.loads((nominal / "summary.json").read_text())["computed"] == 0


def _tasks(folder: Path) -> list[Any]:
    from bench.leaderboard.conditions import cells

    todo, _ = cells(["rt"], ["nominal", "delay", "sensors"], KW["overrides"])
    return [(study_task, study_args(c.scenario, ["computed_torque", "pd"], 2, KW["seed"],
                                    list(c.perturb), folder / c.name, c.overrides, 2))
            for c in todo]


def test_an_interrupt_leaves_every_store_valid_and_a_rerun_completes_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Interrupted in the second of three studies (inside it: run_study checkpoints what
    finished), the first is complete, the second's store valid, the third not begun; a rerun
    computes only what is missing and gives the uninterrupted stores."""
    from bench.mc import study
    from bench.mc.study import KEYS, study_key

    tasks = _tasks(tmp_path / "cut")
    assert all(t[1]["jobs"] == 2 for t in tasks)  # 4 specs a study: tasks of one episode
    real, seen = study.run_task, []

    def cut(task):  # Ctrl-C in the 6th task of episodes: the second study's second
        seen.append(1)
        if len(seen) == 6:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(study, "run_task", cut)
    with pytest.raises(KeyboardInterrupt):
        run_all(Serial(), tasks)
    monkeypatch.setattr(study, "run_task", real)
    first, second, third = (t[1] for t in tasks)
    assert (first["out_dir"] / "summary.json").is_file()
    assert not (second["out_dir"] / "summary.json").exists()
    assert not (third["out_dir"] / "episodes.parquet").exists()
    key = study_key(second["scenario"], second["controllers"], KW["seed"],
                    second["perturbations"], second["overrides"])
    got = read_rows(second["out_dir"] / "episodes.parquet", key, KEYS)
    assert got.damaged == 0 and len(got.rows) == 1  # the one task that finished
    run_all(Serial(), tasks)
    whole = _tasks(tmp_path / "whole")
    run_all(Serial(), whole)
    for (_, a), (_, b) in zip(tasks, whole, strict=True):
        x, y = _store(a["out_dir"]), _store(b["out_dir"])
        assert x[0] == y[0] and x[1]["stats"] == y[1]["stats"]  # rows, digests, statistics
    assert json.loads((second["out_dir"] / "summary.json").read_text())["reused"] == 1


def test_a_per_parameter_gain_is_scaled_where_the_parameter_count_differs() -> None:
    """The RT robot's nominal model has 3 parameters, its friction cell's 5: a tuned gamma_inv
    of 3 values becomes the tuned factor times the cell's own 5 values; a scalar gain and a
    list that fits are the tuned values themselves."""
    from bench.experiments.scenarios import get_scenario
    from bench.leaderboard.tuned import cell_overrides

    rec = {"law": "slotine_li", "tuned": True,
           "overrides": {"slotine_li.gamma_inv": [50.0, 50.0, 50.0],
                         "slotine_li.kd": [195.0, 86.6], "slotine_li.Lambda": 13.0},
           "factors": {"slotine_li.gamma_inv": 0.5, "slotine_li.kd": 1.3,
                       "slotine_li.Lambda": 1.3}}
    ov = {"duration": 1.5}
    same, scaled = cell_overrides(rec, "rt-equivalent", ov)
    assert same == rec["overrides"] and scaled == []
    fr, scaled = cell_overrides(rec, "rt-motor-friction", ov)
    d = get_scenario("rt-motor-friction").effective(ov, "slotine_li")["slotine_li.gamma_inv"]
    assert len(d) == 5 and fr["slotine_li.gamma_inv"] == [0.5 * x for x in d]
    assert fr["slotine_li.kd"] == [195.0, 86.6] and fr["slotine_li.Lambda"] == 13.0
    assert scaled == ["slotine_li.gamma_inv"]
    get_scenario("rt-motor-friction").effective({**ov, **fr}, "slotine_li")  # accepted
    off = {"law": "pd", "tuned": False, "overrides": {}}
    assert cell_overrides(off, "rt-motor-friction", ov) == ({}, [])
