"""The report's claims (bench.reporting.report_claims): order, badges, one row per check."""

from __future__ import annotations

import random
import re
from typing import Any

from bench.evaluation.claims import load_claims
from bench.reporting.report_claims import (
    VERDICTS,
    blocks,
    counts,
    left_out_line,
    natural_key,
    overview,
    sort_claims,
    split_not_run,
    summary_line,
    vocabulary,
)


def _claim(cid: str, verdict: str, holds: list[bool | None], **kw: Any) -> dict[str, Any]:
    checks = [{"text": f"check {i} of {cid}", "phrase": "V1", "kind": "ratio", "op": "<",
               "lo": 1.0, "value": 0.5 if h else 1.00028, "holds": h} for i, h in enumerate(holds)]
    return {"id": cid, "source": "91.044 §0", "wording": f"claim {cid} with |θ̂ − θ|",
            "checks": checks, "verdict": verdict, **kw}


def _rows(lines: list[str]) -> list[list[str]]:
    """The body rows of the Markdown tables in ``lines`` (escaped pipes kept in cells)."""
    out = []
    for ln in lines:
        if ln.startswith("|") and not re.fullmatch(r"\|[-| ]+\|", ln):
            out.append([c.strip().replace("\\|", "|")
                        for c in re.split(r"(?<!\\)\|", ln.strip()[1:-1])])
    return out


def test_natural_order():
    ids = ["C1", "C2", "C5a", "C5b", "C10", "C48", "T1", "T2", "T12", "A1", "A6", "X1"]
    shuffled = random.Random(0).sample(ids, len(ids))
    assert [c["id"] for c in sort_claims([{"id": i} for i in shuffled])] == ids
    assert natural_key("C5a") < natural_key("C10") < natural_key("T1") < natural_key("A1")


def test_the_table_lists_every_claim_in_natural_order():
    claims = [{**c, "verdict": "reproduced"} for c in load_claims()]
    rows = _rows(overview(claims, html=False))[1:]
    got = [re.match(r"\[(\w+)\]", r[0]).group(1) for r in rows]
    assert sorted(got) == sorted(c["id"] for c in claims) and got[:3] == ["C1", "C2", "C3"]
    assert got == sorted(got, key=natural_key)


def test_summary_counts_equal_the_verdict_counts():
    verdicts = ["reproduced"] * 5 + ["partly"] * 3 + ["not reproduced"] * 2 + ["not evaluated"]
    claims = [_claim(f"C{i}", v, [True]) for i, v in enumerate(verdicts)]
    for html in (False, True):
        line = summary_line(claims, html)
        assert line.startswith(f"**{len(claims)} claims:** ")
        found = dict(re.findall(r"(\d+) (?:<span class=\"badge [\w-]+\">|\S+ \*\*)([a-z ]+?)(?:</span>|\*\*)",
                                line))
        assert {v: int(n) for n, v in found.items()} == {"reproduced": 5, "partly": 3,
                                                         "not reproduced": 2, "not evaluated": 1}
    assert counts(claims) == {"reproduced": 5, "partly": 3, "not reproduced": 2, "not evaluated": 1}
    assert sum(counts(claims).values()) == len(claims)
    # a badge per verdict, each with its colour class
    html = summary_line(claims, True)
    for v, (_, css) in VERDICTS.items():
        assert f'<span class="badge {css}">{v}</span>' in html


def test_one_row_per_check_with_its_mark():
    holds = [True, False, None, True]
    cl = _claim("C7", "partly", holds, explanation="Measured: why.")
    lines = blocks([cl], html=False)
    rows = _rows(lines)
    assert rows[0] == ["check", "phrase", "value", "rule", "holds", "other readings"]
    body = rows[1:]
    assert len(body) == len(cl["checks"])
    marks = {True: "✓", False: "✗", None: "n/a"}
    for r, c, h in zip(body, cl["checks"], holds, strict=True):
        assert r[0] == c["text"] and r[4] == marks[h]
        assert r[2] == ("0.5" if h else "1.0003") and r[3] == "< 1"
    assert "*Measured: why.*" in lines  # the explanation on its own line
    assert "1 (< 1)" not in "\n".join(lines)
    hl = "\n".join(blocks([cl], html=True))
    assert hl.count('<span class="ok">✓</span>') == 2 and hl.count('<span class="ko">✗</span>') == 1


def test_robustness_per_check_row():
    cl = _claim("C9", "partly", [True, False, True])
    rob = {"claims": [{"id": "C9", "label": "robust", "n": 12, "checks": [
        {"index": 1, "label": "robust", "side": "fails", "held": 0, "n": 12,
         "share_ci_low": 0.0, "share_ci_high": 0.26, "n_unmeasured": 0},
        {"index": 2, "label": "fragile", "side": None, "held": 7, "n": 12,
         "share_ci_low": 0.28, "share_ci_high": 0.85, "n_unmeasured": 0}]}]}
    body = _rows(blocks([cl], html=False, robustness=rob))[1:]
    assert [r[6] for r in body] == ["—", "robust, fails: 0/12 [0.00, 0.26]",
                                    "fragile: 7/12 [0.28, 0.85]"]
    ov = _rows(overview([cl], html=False, robustness=rob))
    assert ov[0][-1] == "robustness" and ov[1][-1] == "robust (N = 12)"
    assert ov[1][4] == "2/3 hold"


def test_vocabulary_table():
    from bench.evaluation.claims import load_table

    table = {"vocabulary": {"V1": {"words": "almost the same", "why": "w1",
                                   "rules": [{"op": "between", "lo": 0.8, "hi": 1.25}]},
                            "V2": {"words": "better", "why": "w2",
                                   "rules": [{"op": "<", "lo": 0.95}, {"op": ">", "lo": 1 / 0.95}]},
                            "V18": {"words": "printed", "why": "w3",
                                    "rules": [{"op": "between", "lo_offset": -0.5, "hi_offset": 0.5}]}},
             "unchecked": [{"id": "C8", "source": "91.044 §3.2", "words": "w", "reason": "r"}]}
    lines = vocabulary(table)
    assert _rows(lines)[1:] == [["V1", "almost the same", "0.8 ≤ x ≤ 1.25", "w1", ""],
                                ["V2", "better", "x < 0.95; x > 1.053", "w2", ""],
                                ["V18", "printed", "printed -0.5 ≤ x ≤ printed +0.5", "w3", ""]]
    assert lines[-1] == "- **C8** (91.044 §3.2): w. *r*"
    real = load_table()
    assert [r[0] for r in _rows(vocabulary(real))[1:]] == list(real["vocabulary"])


def test_claims_whose_runs_are_not_here_are_left_out_in_one_line():
    """A partial suite: C2 reads only runs that are not in the folder (not_run) and has
    neither a row nor a block, only its id in one line; C3 is not evaluated for another reason
    (a metric not measured) and C4 has a check measured here: both stay; the summary counts
    the shown claims."""
    run = _claim("C1", "reproduced", [True])
    absent = _claim("C2", "not evaluated", [None, None])
    for ch in absent["checks"]:
        ch.update(missing="run xy-sim__kelly not in results", not_run=True)
    unmeasured = _claim("C3", "not evaluated", [None])
    unmeasured["checks"][0]["missing"] = "not a number (a metric not measured, or 0/0)"
    half = _claim("C4", "not evaluated", [None, True])
    half["checks"][0].update(missing="run xy-sim__kelly not in results", not_run=True)
    empty = _claim("C5", "not evaluated", [])  # no check at all: nothing says "not run"
    shown, left = split_not_run([absent, run, unmeasured, half, empty])
    assert [c["id"] for c in shown] == ["C1", "C3", "C4", "C5"] and \
        [c["id"] for c in left] == ["C2"]
    assert split_not_run([absent], keep={"C2"}) == ([absent], [])  # evaluated over MC
    shown = shown[:3]
    line = left_out_line(left)
    assert len(line) == 2 and line[0].startswith("1 claims are left out") and \
        line[0].endswith(": C2.")
    assert left_out_line([]) == []
    ids = [re.match(r"\[(\w+)\]", r[0]).group(1) for r in _rows(overview(shown, False))[1:]]
    assert ids == ["C1", "C3", "C4"] and summary_line(shown, False).startswith("**3 claims:**")


def test_a_check_read_on_each_coordinate_names_its_written_coordinate():
    from bench.reporting.report_claims import check_rows

    c = {"text": "t", "phrase": "V2", "kind": "ratio", "value": 0.5, "holds": True, "op": "<",
         "lo": 0.95, "coordinate": "r [m]",
         "readings": [{"reading": "on phi", "value": 1.5, "holds": False, "op": "<", "lo": 0.95}]}
    (row,) = check_rows({"checks": [c]}, None, False)
    assert row[2].endswith(" on r [m]") and row[2].startswith("0.5")
    assert row[5].startswith("on phi: 1.5")
