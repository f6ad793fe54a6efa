"""Studies take a runner (no pipeline): the jobs they hand it, and the chapter filter.

A fake runner records the jobs and returns made-up rows, so nothing is simulated: what a study
asks for (run identities, overrides, labels, chapters) is checked directly.
"""

from __future__ import annotations

import math

import pytest

from bench.experiments.runid import RunId
from bench.studies import registry
from bench.studies.registry import Job, run_studies
from bench.studies.tuning import chattering_study, tune_table
from tests.fakes import FakeRunner


def test_job_defaults_and_identity():
    j = Job(RunId("rt-equivalent", "kelly", "B1-lambda", (("lambda", 10.0),)), {"lambda": 10.0})
    assert j.run_id == "B1-lambda__rt-equivalent__lambda=10.0__kelly"
    assert (j.scenario, j.controller, j.group) == ("rt-equivalent", "kelly", "B1-lambda")
    assert j.label == "kelly lambda=10.0" and j.chapter == ""
    with pytest.raises(TypeError, match="RunId"):
        Job("rt-equivalent__kelly")  # type: ignore[arg-type]


def test_tune_table_through_a_runner():
    je = {5.0: 3.0, 10.0: 1.0, 20.0: 2.0}
    run = FakeRunner(lambda j: {"J_e": je[j.overrides["lambda"]], "rms_error": [0.1, 0.2],
                                "diverged": False})
    res = tune_table("xy-exp-rigid-circle", "kelly", "lambda", [5.0, 10.0, 20.0], run,
                     extra={"duration": 2.5}, chapter="5")
    assert res["best"] == 10.0 and [r["J_e"] for r in res["rows"]] == [3.0, 1.0, 2.0]
    assert [j.run for j in run.jobs] == [
        RunId("xy-exp-rigid-circle", "kelly", "tune", (("lambda", v),)) for v in je]
    assert [j.overrides for j in run.jobs] == [{"duration": 2.5, "lambda": v} for v in je]
    assert [j.label for j in run.jobs] == ["lambda=5.0", "lambda=10.0", "lambda=20.0"]
    assert {j.chapter for j in run.jobs} == {"5"}


def test_tune_table_refuses_a_folder(tmp_path):
    with pytest.raises(TypeError, match="runner"):
        tune_table("xy-exp-rigid-circle", "kelly", "lambda", [5.0], tmp_path)  # type: ignore[arg-type]


def test_chattering_study_through_a_runner(tmp_path):
    """Each (table, controller) asks for every frequency; the limit is below the first
    chattering one."""
    run = FakeRunner(lambda j: {"chatter": [0.5 if dict(j.run.point)["f"] >= 4.0 else 0.0],
                                "diverged": False})
    res = chattering_study(tmp_path, run)
    assert res["flex/kelly"]["limit_hz"] == 3.5 and res["rigid/slotine_li"]["limit_hz"] == 3.5
    first = run.jobs[0]
    assert first.run == RunId("xy-exp-flex-diagonal", "kelly", "chatter", (("f", 2.0),))
    assert first.run_id == "chatter__xy-exp-flex-diagonal__f=2.0__kelly"
    assert math.isclose(first.overrides["omega0"][0], 2.0 * 2 * math.pi)
    # the four (table, controller) searches and the rigid variants of C25, C47 (two each)
    assert len(run.jobs) == (4 + 2 * 2) * 9 and {j.chapter for j in run.jobs} == {"5"}


def test_run_studies_selects_the_declared_chapters(monkeypatch, tmp_path):
    called: list[str] = []

    def make(name: str):
        def fn(folder, runner):
            called.append(name)
            return {"table": name}
        return fn

    monkeypatch.setattr(registry, "STUDIES", {})
    registry.study("A", "5")(make("A"))
    registry.study("B", "tar")(make("B"))
    out = run_studies(tmp_path, FakeRunner(dict), ["tar"])
    assert out == {"B": {"table": "B"}} and called == ["B"]
    assert set(run_studies(tmp_path, FakeRunner(dict), None)) == {"A", "B"}
