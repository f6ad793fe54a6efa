"""The robustness study in the report (bench.reporting.mc_report, report.py's column)."""

from __future__ import annotations

import re
from typing import Any

from bench.evaluation.claims import evaluate_claims
from bench.reporting import mc_report
from bench.reporting.mc_robustness_figures import robustness_figures
from bench.reporting.report import build_markdown, slug, write_report

HEAD = ["id", "source", "claim", "verdict", "checks", "readings"]
HEAD_MC = [*HEAD, "robustness"]


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip()[1:-1].split(" | ")]


def _check(**kw: Any) -> dict[str, Any]:
    base = {"index": 0, "label": "robust", "side": "holds", "held": 11, "n": 12,
            "share_ci_low": 0.616, "share_ci_high": 0.998, "n_unmeasured": 1}
    return {**base, **kw}


def test_anchor_is_the_reports_slug_of_the_title() -> None:
    assert slug(mc_report.TITLE) == mc_report.ANCHOR


def test_check_text() -> None:
    assert mc_report.check_text(_check(), True) == "robust, holds: 11/12 [0.62, 1.00], 1 unmeasured"
    assert mc_report.check_text(_check(side="fails", held=0, n_unmeasured=0), True).startswith(
        "robust, fails (≠ nominal): 0/12")
    assert mc_report.check_text(_check(label="fragile", side=None), False).startswith("fragile: ")
    assert mc_report.check_text(_check(label="not evaluated")) == "—"


def test_the_claims_table_column_paragraph_and_section(tiny_robustness: dict[str, Any]) -> None:
    root, summary, table = (tiny_robustness[k] for k in ("root", "summary", "claims"))
    claims = evaluate_claims([], {}, table)  # nominal runs absent: not evaluated
    assert _cells(next(ln for ln in build_markdown([], claims, [], {}).splitlines()
                       if ln.startswith("| id "))) == HEAD  # without the study: as before
    figs = robustness_figures(root, summary)
    md = build_markdown([], claims, [], {}, robustness=summary, robustness_figs=figs)
    lines = md.splitlines()
    assert _cells(next(ln for ln in lines if ln.startswith("| id "))) == HEAD_MC
    rob = summary["claims"][0]
    row = _cells(next(ln for ln in lines if ln.startswith("| [X1](#claim-x1)")))
    assert row[6] == f"{rob['label']} (N = 3)"
    # the claim's block: the robustness of each check in the check's own row
    head = next(i for i, ln in enumerate(lines) if ln.startswith("| check "))
    assert _cells(lines[head])[-1] == "robustness"
    checks = [_cells(ln) for ln in lines[head + 2:head + 2 + len(claims[0]["checks"])]]
    assert [c[0] for c in checks] == [c["text"] for c in claims[0]["checks"]]
    assert checks[-1][-1] == "—"  # the study check: not over MC
    c0 = rob["checks"][0]
    assert f"{c0['held']}/3 [" in checks[c0["index"]][-1]
    para = next(ln for ln in lines if ln.startswith("**Robustness**"))
    for text in ("N = 3", "SeedSequence([11, i])", "`plant.mass=uniform:0.1`", "Clopper–Pearson",
                 "bootstrap", "test set", f"(#{slug(mc_report.TITLE)})"):
        assert text in para
    assert f"- [{mc_report.TITLE}](#{slug(mc_report.TITLE)})" in lines
    assert f"## {mc_report.TITLE}" in lines
    assert any(ln.startswith("| rt-equivalent | kelly |") for ln in lines)
    for f in figs:
        assert f"![{f['caption']}]({f['file']})" in lines
    write_report(root, [], claims, [], {}, robustness=summary, robustness_figs=figs)
    html = (root / "report.html").read_text()
    assert "data:image" not in html  # linked, not embedded
    assert sorted(set(re.findall(r'<img [^>]*src="([^"]+)"', html))) == sorted(f["file"] for f in figs)
    assert "<th>robustness</th>" in html


def test_the_sections_tables_are_per_coordinate_with_units() -> None:
    """The robustness section shows each coordinate in its own unit and, per pair, the median
    paired ratio with its CI beside the Wilcoxon p; never a sum of m and rad."""
    cols = ["rms_error_after_1s[r]", "rms_error_after_1s[phi]"]
    d = {"median": 1e-3, "q05": 5e-4, "q95": 2e-3, "n_diverged": 1}
    pr = {"n": 12, "median_ratio": 0.5, "ratio_ci_low": 0.4, "ratio_ci_high": 0.6,
          "wilcoxon_p": 0.0005}
    info = {"controllers": ["kelly", "slotine_li"], "metrics": cols,
            "units": {cols[0]: "m", cols[1]: "rad"}, "ratio_geomean": {"kelly - slotine_li": 0.5},
            "stats": {"controllers": {c: {k: d for k in cols} for c in ("kelly", "slotine_li")},
                      "pairs": {"kelly - slotine_li": {k: pr for k in cols}}}}
    dist, eff = mc_report.case_lines("rt-motor", info)
    assert dist[0] == "| rt-motor | kelly | r | m | 0.001 | 0.0005 | 0.002 | 1 |"
    assert dist[1].startswith("| rt-motor | kelly | phi | rad | ")
    assert len(dist) == 4
    assert eff == ["| rt-motor | kelly - slotine_li | r | 0.5 [0.4, 0.6] | 0.0005 | 12 |",
                   "| rt-motor | kelly - slotine_li | phi | 0.5 [0.4, 0.6] | 0.0005 | 12 |",
                   "| rt-motor | kelly - slotine_li | all (geometric mean) | 0.5 | — | — |"]
    md = "\n".join(mc_report.section({"episodes": 12, "seed": 1, "computed": 0, "reused": 0,
                                      "cases": {"rt-motor": info}}, []))
    assert "| case | controller | coordinate | unit | median | 5 % | 95 % | diverged |" in md
    assert "median ratio [95 % CI] | Wilcoxon p" in md and "_total" not in md
