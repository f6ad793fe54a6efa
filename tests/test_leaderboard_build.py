"""The leaderboard end to end on a small cell set: determinism, a user's law, the page."""

from __future__ import annotations

import csv
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from bench.cli.main import main
from bench.errors import ConfigError
from bench.experiments.scenarios import get_scenario
from bench.leaderboard.build import build
from bench.leaderboard.conditions import CONDITIONS, ROBOTS, cells
from bench.leaderboard.page import SORT_JS

KW = {"n": 3, "seed": 7, "controllers": ["pd", "slotine_li"], "robots": ["rt"],
      "conditions": ["nominal", "delay"], "overrides": {"duration": 1.5}, "n_resamples": 100}


def _tables(folder: Path) -> tuple[str, str]:
    return (folder / "leaderboard.csv").read_text(), (folder / "scores.csv").read_text()


def test_same_seed_same_tables_with_one_or_two_workers(tmp_path: Path) -> None:
    a = build(tmp_path / "a", jobs=1, **KW)
    build(tmp_path / "b", jobs=2, **KW)
    assert _tables(tmp_path / "a") == _tables(tmp_path / "b")
    assert {s["controller"] for s in a["scores"]} == {"slotine_li", "computed_torque", "pd"}
    rows = list(csv.DictReader(open(tmp_path / "a" / "leaderboard.csv")))
    # 2 cells x 3 laws (the reference always runs) x 2 coordinates (r [m], phi [rad]), tidy:
    # one row per coordinate with its unit, never their sum
    assert len(rows) == 12 and {r["condition"] for r in rows} == {"nominal", "delay"}
    assert {r["controller"] for r in rows} == {"computed_torque", "pd", "slotine_li"}
    assert {(r["coordinate"], r["unit"]) for r in rows} == {("r", "m"), ("phi", "rad")}


def test_a_users_law_enters_by_file_on_the_same_seeds(tmp_path: Path, capsys) -> None:
    base = tmp_path / "base"
    build(base, jobs=1, **KW)
    argv = ["leaderboard", "--out", str(tmp_path / "mine"), "--episodes", "3", "--seed", "7",
            "--law", "pd", "--law", "slotine_li", "--robot", "rt", "--condition", "nominal",
            "--condition", "delay", "--duration", "1.5", "--quiet",
            "--controller", "examples/my_controller.py:MyController"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert re.search(r"^default\s+\d+\s+my_controller \*", out, re.M)
    res = json.loads((tmp_path / "mine" / "leaderboard.json").read_text())
    assert res["external"] == ["my_controller"]
    assert "my_controller" in {s["controller"] for s in res["scores"]}
    # the built-in laws' episodes are those of the run without the user's law
    old = {(r["cell"], r["controller"], r["coordinate"]): r["median"]
           for r in json.loads((base / "leaderboard.json").read_text())["table"]}
    for r in res["table"]:
        if r["controller"] != "my_controller":
            assert r["median"] == old[(r["cell"], r["controller"], r["coordinate"])]


class _Check(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.rows: dict[str, list[int]] = {}
        self.table = ""
        self.hrefs: list[str] = []

    def handle_starttag(self, tag, attrs):
        if tag in ("meta", "img"):  # void elements
            if tag == "img":
                self.hrefs.append(dict(attrs)["src"])
            return
        self.stack.append(tag)
        if tag == "table":
            self.table = dict(attrs)["class"]
            self.rows[self.table] = []
        if tag == "tr":
            self.rows[self.table].append(0)
        if tag in ("td", "th"):
            self.rows[self.table][-1] += 1
        if tag == "a":
            self.hrefs.append(dict(attrs)["href"])

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, (self.stack, tag)
        self.stack.pop()


def test_the_page_is_well_formed_and_sortable(tmp_path: Path) -> None:
    build(tmp_path, jobs=1, **KW)
    page = (tmp_path / "index.html").read_text()
    p = _Check()
    p.feed(page)
    assert not p.stack  # every tag closed, in order
    for table, counts in p.rows.items():
        assert len(set(counts)) == 1, table  # every row as wide as the header
    assert len(p.rows["cells"]) == 1 + 12 and len(p.rows["ranking"]) == 1 + 3
    assert SORT_JS.strip() in page and "addEventListener(\"click\"" in page
    assert "scores.png" in p.hrefs  # the figure
    for h in p.hrefs:  # each cell links to its runs' statistics
        assert (tmp_path / h).is_file()
    assert "## Conditions" in (tmp_path / "leaderboard.md").read_text()


@pytest.mark.parametrize("robot", [r.name for r in ROBOTS])
def test_every_declared_cell_resolves_for_every_law(robot: str) -> None:
    import controllers
    from controllers.registry import CONTROLLERS, origin

    laws = [n for n in CONTROLLERS if origin(n) is None]
    todo, skipped = cells([robot])
    assert len(todo) + len(skipped) == len(CONDITIONS)
    for cell in todo:
        for law in laws:
            controllers.get(law)
            get_scenario(cell.scenario).effective(cell.overrides, law)


def test_the_tuned_policy_has_an_equal_budget_on_a_disjoint_episode(tmp_path: Path) -> None:
    """Every law gets the same number of trials on the tuning episode (seed + 1), which is
    none of the evaluation episodes; the tuned cells run the default cells' episodes; the
    best trial is never worse than the defaults (trial 0) on the tuning episode; both
    policies are in every table."""
    import pyarrow.parquet as pq

    from bench.leaderboard.tuned import problem, tuning_seed
    from bench.pipeline.lock import FolderLock
    from bench.pipeline.pool import job_runner

    kw = {**KW, "n": 2, "controllers": ["pd"], "conditions": ["nominal"]}
    with pytest.raises(ConfigError, match="needs a runner"):
        build(tmp_path, jobs=1, tune_trials=2, **kw)
    with FolderLock(tmp_path) as lock:
        res = build(tmp_path, jobs=1, tune_trials=2,
                    runner=job_runner(tmp_path, 1, True, lock=lock), **kw)
    t = res["tuning"]
    assert res["policies_built"] == ["default", "tuned"]
    assert t["seed"] == tuning_seed(KW["seed"]) != KW["seed"] and t["trials"] == 2
    assert {s["law"] for s in t["studies"]} == {"pd", "computed_torque"}
    for st in t["studies"]:
        assert st["tuned"] and st["trials"] == 2 and sum(st["counts"].values()) == 2
        assert st["best_value"] <= st["default_value"]
        assert set(st["overrides"]) == {f"{st['law']}.kp", f"{st['law']}.kv"}
    # the tuning episode's plant is none of the evaluation episodes' plants
    robot = next(r for r in ROBOTS if r.name == "rt")
    tuned_plant = problem(robot, "pd", KW["seed"], 2, KW["overrides"]).extra
    default = pq.read_table(tmp_path / "cells" / "rt__nominal" / "episodes.parquet").to_pylist()
    mass = [k for k in tuned_plant if k.startswith("plant.mass")]
    assert mass
    from bench.mc.study import episode_specs

    ev = episode_specs(robot.scenario, ["pd"], range(2), KW["seed"], list(robot.perturb),
                       {**robot.overrides, **KW["overrides"]})
    for e in ev:
        assert all(e["overrides"][k] != tuned_plant[k] for k in mass)
    tuned = pq.read_table(tmp_path / "cells-tuned" / "rt__nominal" / "pd" /
                          "episodes.parquet").to_pylist()
    assert sorted(r["episode_seed"] for r in tuned) == sorted(
        r["episode_seed"] for r in default if r["controller"] == "pd")
    rows = list(csv.DictReader(open(tmp_path / "leaderboard.csv")))
    assert {(r["policy"], r["controller"]) for r in rows} == {
        (p, c) for p in ("default", "tuned") for c in ("pd", "computed_torque")}
    sc = list(csv.DictReader(open(tmp_path / "scores.csv")))
    assert len(sc) == 4 and {r["policy"] for r in sc} == {"default", "tuned"}
    assert "## Tuning" in (tmp_path / "leaderboard.md").read_text()
    # tuned gains differ from the defaults (else the policy would be the default one again)
    pd_t = next(s for s in t["studies"] if s["law"] == "pd")
    if pd_t["best_trial"] != 0:
        cfg = get_scenario(robot.scenario).effective({}, "pd")
        assert pd_t["overrides"]["pd.kp"] != cfg["pd.kp"]
