"""The report builder: the figure catalogue, and report.md / report.html from a tiny real run.

The tiny run drives the pipeline of ``make bench`` (``bench.pipeline.pool.run_jobs`` then
``bench.pipeline.outputs.write_outputs``, exactly what ``run_suite`` calls after its studies) on a few
0.3-s jobs of chapters 3 and 5, a sweep of each, and Tar's comparisons.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from bench.evaluation.claims import load_claims
from bench.experiments.runid import RunId
from bench.experiments.scenarios import SCENARIOS, SWEEPS, get_scenario
from bench.pipeline.outputs import write_outputs
from bench.pipeline.pool import job_runner, run_jobs
from bench.reporting.figures import catalogue, figure_specs, parse_run_id
from bench.reporting.numbers import sig
from bench.reporting.report_claims import left_out_line, sort_claims, split_not_run
from bench.results.tables import write_metrics
from bench.studies.registry import Job
from bench.studies.tar import t1_study

CLAIM_IDS = [c["id"] for c in load_claims()]


def _seq(prefix: str, a: int, b: int) -> list[str]:
    return [f"{prefix}.{i}" for i in range(a, b + 1)]


#: the figure lists of WFW 91.044, chapters 3-5 and appendices B, E, G, H
SEED_FIGURES = (_seq("3", 2, 22) + _seq("4", 3, 8) + _seq("5", 1, 24) + _seq("B", 1, 32)
                + _seq("E", 1, 4) + _seq("G", 1, 2) + _seq("H", 1, 12))


# =================================================================================================
# the catalogue (no run)
# =================================================================================================
def test_catalogue_has_every_seed_figure_with_a_caption():
    cat = {e.number: e for e in catalogue()}
    missing = [n for n in SEED_FIGURES if n not in cat]
    assert not missing, missing
    for n in SEED_FIGURES:
        assert cat[n].caption.strip(), n
    tar = [e for e in cat.values() if e.number.startswith("T.")]
    assert tar, "no Tar (T) comparison figure"
    for e in tar:
        assert e.caption.strip() and e.chapter == "tar" and len(e.runs) >= 2, e
        assert all(isinstance(r, RunId) for r in e.runs), e
        ctrls = {r.controller for r in e.runs}
        assert ctrls & {"slotine_li_svd", "aid_svd", "slotine_li_int", "slotine_li_int_svd"}, e


def test_catalogue_matches_the_registries():
    """Every figure a scenario or sweep declares is catalogued once, with that source."""
    cat = catalogue()
    numbers = [e.number for e in cat]
    assert len(numbers) == len(set(numbers))
    by_number = {e.number: e for e in cat}
    for reg in (*SCENARIOS.values(), *SWEEPS.values()):
        for n in reg.figures:
            assert by_number[n].source == reg.name, n


def test_catalogue_quantities():
    """A family: the error figures first, then one figure per estimate in order; the chapter-5
    errors are the motor axes (report coordinates 0, 1 of x_motor, y_motor, x, y)."""
    cat = {e.number: e for e in catalogue()}
    assert [cat[n].quantity for n in ("3.2", "3.3", "3.4", "3.5")] == [
        "desired:0", "desired:1", "desired_xy", "diagram"]
    for reg in (*SCENARIOS.values(), *SWEEPS.values()):
        if not reg.figures:
            continue
        qs = [cat[n].quantity for n in reg.figures]
        errs = [q for q in qs if q.startswith("error:")]
        thetas = [q for q in qs if q.startswith("theta:")]
        assert qs == errs + thetas, reg.name
        assert errs == [f"error:{i}" for i in range(len(errs))] and len(errs) == 2, reg.name
        assert thetas == [f"theta:{i}" for i in range(len(thetas))], reg.name
    assert cat["5.3"].quantity == "theta:0" and cat["H.12"].quantity == "theta:3"
    assert cat["3.22"].quantity == "theta:4" and cat["B.32"].quantity == "theta:4"
    # B.21-B.25: "both controllers" from 0 % initial estimates, not Kelly at 0 % vs 100 %
    for n in _seq("B", 21, 25):
        assert (cat[n].compare, cat[n].at) == ("controllers", 0.0), n
    for n in _seq("B", 1, 20) + _seq("E", 1, 4) + _seq("G", 1, 2):
        assert cat[n].compare == "values", n
    chapters = {e.number: e.chapter for e in cat.values()}
    assert {chapters[n] for n in [*_seq("4", 3, 8), "E.1", "E.2"]} == {"4"}
    assert {chapters[n] for n in _seq("5", 1, 24) + _seq("H", 1, 12) + ["E.3", "E.4", "G.1"]} == {"5"}


def test_specs_select_the_runs_present():
    xy, b2, e1 = get_scenario("xy-exp-rigid-diagonal"), SWEEPS["B2-theta0"], SWEEPS["E1-lambda"]
    rids = [xy.run_id("kelly"), xy.run_id("slotine_li"), b2.run_id(0.0, "kelly"),
            b2.run_id(0.0, "slotine_li"), b2.run_id(1.0, "kelly"), e1.run_id(5.0, "kelly"),
            e1.run_id(25.0, "kelly")]
    rows = [{"run_id": str(r), "controller": r.controller} for r in rids]
    specs = {s.number: s for s in figure_specs(rows)}
    assert sorted(specs, key=lambda n: (n[0], int(n.split(".")[1]))) == (
        _seq("5", 1, 6) + _seq("B", 21, 25) + ["E.1", "E.2"])
    assert [ln.run for ln in specs["5.4"].lines] == rids[:2]
    assert [ln.run for ln in specs["B.21"].lines] == rids[2:4]
    assert [ln.label for ln in specs["E.1"].lines] == ["λ = 5", "λ = 25"]
    assert specs["E.1"].lines[0].style != specs["E.1"].lines[1].style


# =================================================================================================
# a tiny real run
# =================================================================================================
_D = {"duration": 0.3}


def _jobs() -> list[Job]:
    js = [Job(get_scenario(sc).run_id(c), _D)
          for sc in ("rt-equivalent", "xy-exp-rigid-diagonal") for c in ("kelly", "slotine_li")]
    js += [Job(get_scenario("rt-disturbance").run_id(c), _D)
           for c in ("slotine_li", "slotine_li_int")]
    js += [Job(SWEEPS["B2-theta0"].run_id(v, c), {**_D, "theta0_fraction": v})
           for v in (0.0, 1.0) for c in ("kelly", "slotine_li")]
    js += [Job(SWEEPS["G1-lambda"].run_id(v, "kelly"), {**_D, "lambda": v}) for v in (10.0, 20.0)]
    return js


#: in catalogue order (figures.toml)
EXPECTED_FIGURES = (_seq("3", 2, 10) + _seq("5", 1, 6) + _seq("B", 21, 25) + ["G.1", "G.2"]
                    + ["T.1", "T.2", "T.3", "T.4"])
#: in report order (by section: chapter 3 with appendix B, chapter 5 with G, Tar)
REPORT_ORDER = (_seq("3", 2, 10) + _seq("B", 21, 25) + _seq("5", 1, 6) + ["G.1", "G.2"]
                + ["T.1", "T.2", "T.3", "T.4"])


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    rows = run_jobs(_jobs(), out, 1, quiet=True)
    assert not any(r.pop("cached") for r in rows)
    write_metrics(out, rows)
    # the real T1 study (four 3-s runs of its own, not in `rows`): its runs feed T.3 and T.4
    studies = {"T1-convergence": t1_study(out, job_runner(out, 1, True))}
    claims, figs = write_outputs(out, rows, studies, quiet=True)
    return out, rows, claims, figs


def _md_tables(md: str) -> list[list[list[str]]]:
    """The Markdown tables as lists of rows of cells (escaped pipes kept inside cells)."""
    tables, cur = [], None
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])]
            if all(re.fullmatch(r"-+", c) for c in cells):
                continue
            if cur is None:
                cur = []
                tables.append(cur)
            cur.append(cells)
        else:
            cur = None
    return tables


def test_outputs_written(tiny):
    out, _rows, claims, figs = tiny
    for name in ("report.md", "report.html", "claims.json", "studies.json", "metrics.json",
                 "metrics.csv"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert [f["number"] for f in figs] == EXPECTED_FIGURES
    assert [c["id"] for c in json.loads((out / "claims.json").read_text())] == CLAIM_IDS
    st = json.loads((out / "studies.json").read_text())
    assert "T3-T4" in st and st["T1-convergence"]["runs"] == [
        str(RunId("rt-equivalent", c, "T1"))
        for c in ("slotine_li", "slotine_li_svd", "aid", "aid_svd")]
    md = (out / "report.md").read_text()
    assert "### T1-convergence" in md and "### T3-T4" in md
    t1 = next(c for c in claims if c["id"] == "T1")  # measured on the study's real runs
    assert t1["checks"][0]["holds"] is not None
    assert not list(out.rglob("*.tmp"))


def test_outputs_in_two_workers_are_the_same_files(tiny, tmp_path):
    """The figures drawn in a pool of two workers (with the claims in the parent meanwhile)
    are the files of one process, byte for byte, in the same order, with the same claims,
    studies and report."""
    import shutil

    out, rows, _claims, _figs = tiny
    studies = {k: v for k, v in json.loads((out / "studies.json").read_text()).items()
               if k != "T3-T4"}
    got = {}
    for jobs in (1, 2):
        copy = tmp_path / f"jobs{jobs}"
        shutil.copytree(out, copy)
        shutil.rmtree(copy / "figures")
        got[jobs] = write_outputs(copy, rows, studies, quiet=True, jobs=jobs)
    # as text: a claim's NaN (a metric not measured) is not equal to another NaN object
    assert json.dumps(got[1]) == json.dumps(got[2])
    assert [f["number"] for f in got[2][1]] == EXPECTED_FIGURES
    a, b = tmp_path / "jobs1", tmp_path / "jobs2"
    names = sorted(f.name for f in (a / "figures").iterdir())
    assert names == sorted(f.name for f in (b / "figures").iterdir()) and names
    for n in names:
        assert (a / "figures" / n).read_bytes() == (b / "figures" / n).read_bytes(), n
    def text(f: Path) -> str:  # the report's "written <minute>" aside
        return re.sub(r"written \d{4}-\d\d-\d\d \d\d:\d\d", "written", f.read_text())

    for n in ("claims.json", "studies.json", "report.md", "report.html"):
        assert text(a / n) == text(b / n), n


def test_markdown_figures_exist(tiny):
    out, _, _, figs = tiny
    md = (out / "report.md").read_text()
    refs = re.findall(r"!\[([^\]]*)\]\(([^)]+)\)", md)
    assert [alt for alt, _ in refs] == [f"Fig. {n}" for n in REPORT_ORDER]
    for _, path in refs:
        p = out / path
        assert p.is_file() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    assert {out / p for _, p in refs} == set((out / "figures").glob("*.png"))
    for f in figs:  # captions next to the image: the source's wording and section
        assert f"**Fig. {f['number']}** — {f['caption']}" in md
    assert "**Fig. 5.3** — estimate θ1 (xy-exp-rigid-diagonal)" in md
    assert "**Fig. B.21** — error radius of both controllers (B2-theta0)" in md
    # each figure in its chapter's section; Tar's in the Tar section
    sections = re.split(r"^## ", md, flags=re.M)
    where = {n: next(s.split("\n", 1)[0] for s in sections if f"**Fig. {n}**" in s)
             for n in EXPECTED_FIGURES}
    assert {where[n][:9] for n in _seq("3", 2, 10) + _seq("B", 21, 25)} == {"Chapter 3"}
    assert {where[n][:9] for n in [*_seq("5", 1, 6), "G.1", "G.2"]} == {"Chapter 5"}
    assert {where[n][:4] for n in ("T.1", "T.2", "T.3", "T.4")} == {"Tar,"}


def test_html_links_its_figures(tiny):
    """The HTML embeds no image: thumbnails link the PNGs next to it; internal links resolve."""
    out, *_ = tiny
    h = (out / "report.html").read_text()
    assert "data:image" not in h
    srcs = re.findall(r'\bsrc\s*=\s*["\']([^"\']*)["\']', h)
    hrefs = re.findall(r'\bhref\s*=\s*["\']([^"\']*)["\']', h)
    assert sorted(srcs) == sorted(f"figures/fig_{n}.png" for n in EXPECTED_FIGURES)
    ids = re.findall(r'\bid\s*=\s*["\']([^"\']*)["\']', h)
    assert len(ids) == len(set(ids)), "duplicate ids"
    assert hrefs, "the contents links"
    for ref in hrefs:
        if ref.startswith("#"):
            assert ref[1:] in ids, f"no anchor {ref}"
        else:
            assert ref in srcs and (out / ref).is_file(), f"link out of the folder: {ref}"
    assert not re.search(r"<(link|script|iframe)\b", h)
    assert "url(" not in h


def test_markdown_anchors_match_headings(tiny):
    out, *_ = tiny
    from bench.reporting.report import slug

    md = (out / "report.md").read_text()
    heads = {slug(m) for m in re.findall(r"^#+ (.+)$", md, flags=re.M)}
    links = re.findall(r"\]\((#[^)]+)\)", md)
    assert {"#claims", "#studies"} <= set(links)
    assert all(link[1:] in heads for link in links), links


def test_claims_table_md_and_html(tiny):
    out, _, claims, _ = tiny
    md = (out / "report.md").read_text()
    by_id = {c["id"]: c for c in claims}
    table = next(t for t in _md_tables(md) if t[0][:4] == ["id", "source", "claim", "verdict"])
    assert all(len(r) == 6 for r in table), [len(r) for r in table]  # |θ̂ − θ| kept in its cell
    assert table[0][5] == "readings" and {r[5] for r in table[1:]} <= {
        "robust to reading", "reading-dependent", "one reading"}
    ids = [re.fullmatch(r"\[(\w+)\]\(#claim-\w+\)", r[0]).group(1) for r in table[1:]]
    # a partial suite: the claims whose runs are here, the others named in one line
    shown, left = split_not_run(claims)
    assert ids == [c["id"] for c in sort_claims(shown)] and ids[:2] == ["C1", "C2"] and left
    assert left_out_line(left)[0] in md.splitlines() and sorted(ids + [c["id"] for c in left]) \
        == sorted(CLAIM_IDS)
    claims = shown
    for r, cid in zip(table[1:], ids, strict=True):
        c = by_id[cid]
        assert r[3].endswith(f"**{c['verdict']}**") and r[2] == c["wording"]
        n_held = sum(ch["holds"] is True for ch in c["checks"])
        assert r[4].startswith(f"{n_held}/{len(c['checks'])} hold")
    # the summary's counts are the verdicts'
    line = next(ln for ln in md.splitlines() if ln.startswith(f"**{len(claims)} claims:**"))
    for v in ("reproduced", "partly", "not reproduced", "not evaluated"):
        n = sum(c["verdict"] == v for c in claims)
        assert (f"{n} " in line and f"**{v}**" in line) if n else f"**{v}**" not in line
    # per claim a block: one row per check, ✓/✗ as its `holds`
    checks = [t for t in _md_tables(md) if t[0][:5] == ["check", "phrase", "value", "rule", "holds"]]
    assert len(checks) == len(claims)
    for t, cid in zip(checks, ids, strict=True):
        assert [r[0] for r in t[1:]] == [ch["text"] for ch in by_id[cid]["checks"]]
        assert [r[4][:3] for r in t[1:]] == [
            {True: "✓", False: "✗ r" if ch["reversal"] else "✗", None: "n/a"}[ch["holds"]]
            for ch in by_id[cid]["checks"]]
    assert "max |θ̄ − θ|/|θ| (θ̄: mean over the last second), Kelly (< 5 %)" in checks[0][8][0]
    # a run too short for t ≥ 1 s: C2 cannot be measured, and the report says why
    c2 = checks[ids.index("C2")]
    assert by_id["C2"]["verdict"] != "reproduced" and any(r[4].startswith("n/a: ") for r in c2)

    h = (out / "report.html").read_text()
    first = h.split("<table>", 1)[1].split("</table>", 1)[0]
    trs = re.findall(r"<tr>(.*?)</tr>", first, flags=re.S)
    cells = [re.findall(r"<t[dh]>(.*?)</t[dh]>", tr, flags=re.S) for tr in trs]
    assert cells[0] == ["id", "source", "claim", "verdict", "checks", "readings"]
    assert [re.sub(r"<[^>]+>", "", c[0]) for c in cells[1:]] == ids
    assert [re.sub(r"<[^>]+>", "", c[3]) for c in cells[1:]] == [by_id[i]["verdict"] for i in ids]
    assert all(re.fullmatch(r'<span class="badge v-[a-z]+">[a-z ]+</span>', c[3]) for c in cells[1:])


def test_scenario_tables(tiny):
    out, rows, _, _ = tiny
    md = (out / "report.md").read_text()
    for sc in ("rt-equivalent", "xy-exp-rigid-diagonal", "rt-disturbance"):
        assert f"### {sc} (" in md
    tables = [t for t in _md_tables(md) if t[0][0] == "controller"]
    assert [[r[0] for r in t[1:]] for t in tables] == [
        ["kelly", "slotine_li"], ["slotine_li", "slotine_li_int"], ["kelly", "slotine_li"]]
    assert all(len(r) == 7 for t in tables for r in t)
    r0 = next(r for r in rows if r["run_id"] == "rt-equivalent__kelly")
    assert tables[0][0][1] == "RMS error (r [m], phi [rad])"
    assert tables[0][1][1] == ", ".join(sig(v) for v in r0["rms_error"])
    # rt-disturbance runs with adaptation off: θ̂ never moves, no fluctuation is shown
    assert [r[4] for r in tables[1][1:]] == ["—", "—"]


def test_report_without_figures_or_rows(tmp_path):
    """Claims only (no runs): the report is still written and self-consistent."""
    from bench.evaluation.claims import evaluate_claims
    from bench.reporting.report import write_report

    write_report(tmp_path, [], evaluate_claims([], {}), [], {})
    md = (tmp_path / "report.md").read_text()
    ids = [re.match(r"\[(\w+)\]", r[0]).group(1) for r in _md_tables(md)[0][1:]]
    line = next(ln for ln in md.splitlines() if "claims are left out" in ln)
    left = line.rsplit(": ", 1)[1].rstrip(".").split(", ")
    assert sorted(ids + left) == sorted(CLAIM_IDS) and len(left) > len(ids)
    assert "![" not in md and "## Chapter" not in md
    h = (tmp_path / "report.html").read_text()
    ids = set(re.findall(r'id="([^"]*)"', h))
    assert all(ref[1:] in ids for ref in re.findall(r'href="([^"]*)"', h))


def test_figure_files_are_named_by_number(tiny):
    out, _, _, figs = tiny
    for f in figs:
        assert f["file"] == f"figures/fig_{f['number']}.png"
        assert Path(out, f["file"]).stat().st_size > 5000  # a drawn figure, not an empty canvas


@pytest.mark.parametrize(("row", "expected"), [
    ({"diverged": True, "diverged_at": 0.808, "diverged_reason": "tracking error beyond 10",
      "rms_effort": [1.0, 2.0]}, "diverged at t = 0.808 s (tracking error beyond 10)"),
    ({"diverged": False, "rms_effort": [0.0, 0.0]}, "ok, but zero input throughout"),
    ({"diverged": False, "rms_effort": [0.0, 1e-12]}, "ok"),
    ({"diverged": False, "rms_effort": [None, None]}, "ok"),
])
def test_status_text(row, expected):
    """A run whose controller never acted is not shown as a plain 'ok'."""
    from bench.reporting.text import status_text

    got = status_text(row)
    assert got.startswith(expected) and (expected != "ok" or got == "ok")


def test_rows_carry_the_declared_identity(tiny):
    """Each row: run_id is the text of its RunId, group and chapter as declared."""
    _, rows, _, _ = tiny
    by = {r["run_id"]: r for r in rows}
    b2 = SWEEPS["B2-theta0"]
    r = by[str(b2.run_id(0.0, "kelly"))]
    assert r["run_id"] == "B2-theta0__rt-motor__theta0_fraction=0.0__kelly"
    assert (r["group"], r["chapter"], r["label"]) == ("B2-theta0", "3", "kelly theta0_fraction=0.0")
    r = by[str(get_scenario("xy-exp-rigid-diagonal").run_id("kelly"))]
    assert (r["group"], r["chapter"], r["label"]) == ("xy-exp-rigid-diagonal", "5", "kelly")
    from bench.results.key import MODEL_PACKAGES

    assert set(r["versions"]) - set(MODEL_PACKAGES) == {"mujoco", "pinocchio", "numpy",
                                                        "adaptive_bench"}


@pytest.mark.parametrize("rid", [
    RunId("rt-equivalent", "kelly"),
    RunId("rt-equivalent", "kelly", "T1"),
    RunId("rt-motor", "slotine_li", "B2-theta0", (("theta0_fraction", 0.0),)),
    RunId("xy-exp-flex-diagonal", "kelly", "chatter", (("f", 2.5), ("omega0", [1.0, 2.0]))),
])
def test_run_id_text_round_trip(rid):
    """The figure catalogue's run ids in text form read back into their RunId."""
    assert parse_run_id(str(rid)) == rid


@pytest.mark.parametrize("text", ["kelly", "a__b__lambda=x__kelly", "T1__rt__l=1.00__k",
                                  "a__b__nokey__c"])
def test_run_id_text_refused(text):
    with pytest.raises(ValueError):
        parse_run_id(text)
