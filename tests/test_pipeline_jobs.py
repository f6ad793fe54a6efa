"""The job list (bench/pipeline/jobs.py): ``--only``, ``--scenario``, ``--controller``.

- the filters select by the chapters, scenarios, sweeps and controllers as declared;
- an unknown name is refused naming the valid ones, a selection of no run is refused;
- a process count must be an integer >= 1.
"""

from __future__ import annotations

import pytest

from bench.errors import ConfigError, OutOfRangeError, UnknownNameError
from bench.pipeline.jobs import all_jobs, chapters, check_jobs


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
                                      "T11-disturbance-adapt", "T1-fine-step",
                                      "T-svd-gamma-fine-step"}
    assert not {j.group for j in all_jobs(only=["3"])} & {j.group for j in tar}
    assert len(all_jobs()) == sum(len(all_jobs(only=[c])) for c in chapters())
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


def test_chapters_include_the_studies():
    """Importing the job list registers the studies, whose chapters count ("arms", "tar"); the
    panda-real chapter comes with the optional Panda (the extra 'arms')."""
    from bench.robots import panda_files

    real = ["panda-real"] if panda_files.available() else []
    assert sorted(chapters()) == sorted(["3", "4", "5", "arms", "tar", *real])
    with pytest.raises(UnknownNameError, match=r"unknown chapter .9.; valid: 3, 4, 5, arms, "):
        all_jobs(only=["9"])


@pytest.mark.parametrize("jobs", [0, -3, True, 1.5])
def test_bad_jobs_refused(jobs):
    with pytest.raises(OutOfRangeError, match=r"--jobs=.* is out of range; allowed: an integer >= 1"):
        check_jobs(jobs)
    assert check_jobs(3) == 3


def test_a_scenario_runs_with_its_own_controllers(monkeypatch):
    """A scenario that declares its controllers runs with those only; the others with every
    registered law."""
    import controllers
    from bench.experiments import scenarios as reg

    base = reg.get_scenario("rt-equivalent")
    own = reg.Scenario("x-own", base.section, (), "test", dict(base.config), {}, "3",
                       ("kelly", "pd"))
    monkeypatch.setitem(reg.SCENARIOS, "x-own", own)
    jobs = all_jobs(scenarios=["x-own", "rt-equivalent"])
    by: dict[str, list[str]] = {}
    for j in jobs:
        by.setdefault(str(j.run_id).split("__")[0], []).append(j.controller)
    assert by["x-own"] == ["kelly", "pd"]
    assert by["rt-equivalent"] == list(controllers.CONTROLLERS)
    assert [j.controller for j in all_jobs(scenarios=["x-own"], controllers=["pd"])] == ["pd"]
