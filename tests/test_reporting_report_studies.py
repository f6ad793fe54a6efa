"""The report's studies section (bench.reporting.report_studies): tables from the structure."""

from __future__ import annotations

import re

from bench.reporting.report_studies import description, section, study_section


def _tables(lines: list[str]) -> list[list[list[str]]]:
    out, cur = [], None
    for ln in lines:
        if ln.startswith("|"):
            if re.fullmatch(r"\|[-| ]+\|", ln):
                continue
            if cur is None:
                cur = []
                out.append(cur)
            cur.append([c.strip() for c in ln.strip()[1:-1].split("|")])
        else:
            cur = None
    return out


def test_records_become_one_table():
    res = {"tol": 0.05, "runs": ["a__b"], "table": "T1: text never shown",
           "slotine_li": {"t_conv": 2.169, "diverged": False, "rms_error": [0.0023049, 0.00081]},
           "aid": {"t_conv": None, "diverged": True, "rms_error": [0.029, 0.0248]}}
    lines = study_section("T1-convergence", res)
    assert lines[0] == "### T1-convergence" and "tol = 0.05" in lines
    assert "T1: text never shown" not in "\n".join(lines) and "a__b" not in "\n".join(lines)
    (t,) = _tables(lines)
    assert t == [["", "t_conv", "diverged", "rms_error"],
                 ["slotine_li", "2.169", "no", "0.002305, 0.00081"],
                 ["aid", "—", "yes", "0.029, 0.0248"]]


def test_nested_tables_sweeps_and_long_lists():
    res = {"T4": {"kelly": {"ratio": 5.5518, "experiments": {"a": [1.0, 2.0], "b": None}},
                  "pd": {"ratio": None, "experiments": {"a": [3.0, 4.0], "b": [5.0, 6.0]}}},
           "diagonal": {"best": 10.0, "rows": [{"value": 10.0, "J_e": 0.00088035},
                                               {"value": 20.0, "J_e": 0.000982}]},
           "kelly": {"n": 8, "not_converged": [f"p{i}" for i in range(8)]}}
    lines = study_section("x", res)
    tables = _tables(lines)
    t4 = next(t for t in tables if t[0][1:] == ["ratio", "experiments.a", "experiments.b"])
    assert t4[1:] == [["kelly", "5.552", "1, 2", "—"], ["pd", "—", "3, 4", "5, 6"]]
    sweep = next(t for t in tables if t[0] == ["value", "J_e"])
    assert sweep[1:] == [["10", "0.0008804"], ["20", "0.000982"]]
    rec = next(t for t in tables if "not_converged" in t[0])
    assert rec[2][rec[0].index("not_converged")] == "8 entries (below)"
    assert "- *kelly · not_converged* (8): p0; p1; p2; p3; p4; p5; p6; p7" in lines
    assert "<details" in "\n".join(study_section("x", res, html=True))


def test_section_and_descriptions():
    assert section({}) == []
    out = section({"G-tuning": {"table": "t"}})
    assert "## Studies" in out and "### G-tuning" in out
    assert "λ minimising J_e" in description("G-tuning")  # the registered function's docstring
    assert description("not-a-study") == ""
