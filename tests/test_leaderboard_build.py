"""The leaderboard end to end on a small cell set: determinism, a user's law, the page."""

from __future__ import annotations

import csv
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from bench.cli.main import main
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
    assert re.search(r"^\s*\d+\s+my_controller \*", out, re.M)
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
        if tag in ("meta",):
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
