"""The report's claims: the verdict summary, the overview table, one block per claim.

From ``claims.json`` (:func:`bench.evaluation.claims.evaluate_claims`): a summary line
("51 claims: 23 reproduced · 14 partly · …"), a table with one row per claim (id, source, the
sources' wording, the verdict as a coloured badge, how many checks hold, the robustness label)
and, per claim, a block with its explanation on its own line and one table row per check:
the quantity, its phrase of the vocabulary, the value (:mod:`bench.reporting.numbers`), the
rule, ✓ / ✗, and — with the robustness study (:mod:`bench.reporting.mc_report`) — that
check's robustness in the same row. Claims are listed by id in natural order (C1, C2, …, C5a,
C5b, …, C10, …, then T*, A*, the others). The vocabulary (phrase → rule, ``claims.toml``'s
``[vocabulary]``, ``docs/claims_inventory.md`` §1.2) and the unchecked statements follow.

A claim that is ``not evaluated`` because no run or study it reads is in the results folder
(every check ``not_run``: a partial suite, ``--scenarios``) has no row and no block; one line names these
claims by id (:func:`split_not_run`, :func:`left_out_line`), so a partial suite's report shows
its own chapters' claims and says which others exist.

Badges: in HTML a ``<span class="badge v-…">`` (colours in :mod:`bench.reporting.report_html`),
in the Markdown file a coloured disc (🟢 reproduced, 🟠 partly, 🔴 not reproduced, ⚪ not
evaluated) before the word, so that the file reads the same in a terminal.

Readings (:mod:`bench.evaluation.readings`, ``docs/readings.md``): the summary counts the
reading-dependent claims beside the verdicts; the overview has a column with each claim's
label (robust to reading, reading-dependent, one reading); each block says which checks of a
"partly" hold and which fail, marks a reversal (✗ reversed), and gives each check's outcome
under every other reading of its phrase.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Collection, Mapping, Sequence
from typing import Any

from bench.evaluation.evidence import UNEXPLAINED, format_experiment
from bench.reporting import mc_report
from bench.reporting.numbers import DASH, check_rule_text, check_value_text, sig
from bench.reporting.text import md_table

#: the verdicts in the order of the summary, with their Markdown disc and their CSS class
VERDICTS = {"reproduced": ("🟢", "v-reproduced"), "partly": ("🟠", "v-partly"),
            "not reproduced": ("🔴", "v-not"), "not evaluated": ("⚪", "v-none")}
#: a check's mark (holds → ✓, fails → ✗), in Markdown and in HTML (coloured)
MARKS = {True: ("✓", '<span class="ok">✓</span>'), False: ("✗", '<span class="ko">✗</span>')}
#: the order of the claims' id prefixes (the claims of WFW 91.044, Tar's, the arms'; others after)
PREFIXES = ("C", "T", "A")


def natural_key(cid: str) -> tuple[int, str, int, str]:
    """Sort key of a claim id: prefix (C, T, A, then others alphabetically), number, suffix —
    ``C5a < C5b < C10``."""
    m = re.fullmatch(r"([A-Za-z]*)(\d*)(.*)", cid)
    pre, num, rest = (m.group(1), m.group(2), m.group(3)) if m else (cid, "", "")
    rank = PREFIXES.index(pre) if pre in PREFIXES else len(PREFIXES)
    return rank, pre, int(num) if num else -1, rest


def sort_claims(claims: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The claims by id in natural order (:func:`natural_key`)."""
    return sorted(claims, key=lambda c: natural_key(str(c["id"])))


def not_run(cl: Mapping[str, Any]) -> bool:
    """Whether a claim is not evaluated because none of the runs or studies its checks read
    is in the results (every check ``not_run``, :func:`bench.evaluation.claims.measure`): a
    claim of other chapters. One with a check measured here stays in the tables."""
    checks = cl["checks"]
    return cl["verdict"] == "not evaluated" and bool(checks) and \
        all(c.get("not_run") for c in checks)


def split_not_run(claims: Sequence[Mapping[str, Any]], keep: Collection[str] = ()
                  ) -> tuple[list[Mapping[str, Any]], list[Mapping[str, Any]]]:
    """``(shown, left out)``: the claims whose runs are in the results (or whose id is in
    ``keep``: the robustness study evaluated them), and the others :func:`not_run` (both in
    the given order)."""
    out = [c for c in claims if not_run(c) and c["id"] not in keep]
    return [c for c in claims if c not in out], out


def left_out_line(left: Sequence[Mapping[str, Any]]) -> list[str]:
    """One line naming the claims left out of the tables (none: no line)."""
    if not left:
        return []
    ids = ", ".join(str(c["id"]) for c in sort_claims(left))
    return [f"{len(left)} claims are left out: none of the runs or studies they read is in this "
            f"results folder (a partial suite; `python -m bench suite` runs them all): {ids}.", ""]


def counts(claims: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """Number of claims per verdict, in :data:`VERDICTS` order (then any other verdict)."""
    n = Counter(str(c["verdict"]) for c in claims)
    return {v: n[v] for v in [*VERDICTS, *sorted(set(n) - set(VERDICTS))] if n[v]}


def badge(verdict: str, html: bool) -> str:
    """A verdict as a badge: an HTML span, or a coloured disc and the word in bold."""
    disc, css = VERDICTS.get(verdict, ("⚪", "v-none"))
    if html:
        return f'<span class="badge {css}">{verdict}</span>'
    return f"{disc} **{verdict}**"


def reading_label(cl: Mapping[str, Any]) -> str:
    """A claim's label under the readings (``—`` for a claims file without readings)."""
    return str(cl.get("reading", {}).get("label", DASH))


def summary_line(claims: Sequence[Mapping[str, Any]], html: bool) -> str:
    """``51 claims: 23 reproduced · 14 partly · 13 not reproduced · 1 not evaluated`` (badges),
    then how many are reading-dependent, how many have a reversed check and how many
    explanations no experiment supports (unexplained)."""
    parts = [f"{n} {badge(v, html)}" for v, n in counts(claims).items()]
    dep = sum(reading_label(c) == "reading-dependent" for c in claims)
    rev = sum(bool(c.get("parts", {}).get("reversed")) for c in claims)
    return (f"**{len(claims)} claims:** " + " · ".join(parts) +
            f" — {dep} reading-dependent · {rev} with a reversed check · "
            f"{n_unexplained(claims)} unexplained")


def n_unexplained(claims: Sequence[Mapping[str, Any]]) -> int:
    """How many claims' explanations have the evidence class unexplained (as written, or
    because no experiment of theirs moves the number, :mod:`bench.evaluation.evidence`)."""
    return sum((c.get("evidence") or {}).get("class") == UNEXPLAINED for c in claims)


def evidence_lines(cl: Mapping[str, Any]) -> list[str]:
    """The explanation's experiments and the evidence class they support (none: no line)."""
    ev = cl.get("evidence") or {}
    if not ev.get("experiments"):
        return []
    head = f"Evidence: **{ev['class']}**" + (
        f" (the explanation says {ev['declared']}; no experiment moves its number toward the "
        "source)" if ev["class"] != ev["declared"] else "")
    return [head + ". " + "; ".join(format_experiment(o) for o in ev["experiments"]) + ".", ""]


def anchor(cid: str) -> str:
    """The anchor of a claim's block (its heading ``Claim <id>``, report.py's ``slug``)."""
    return f"claim-{cid.lower()}"


def _held(cl: Mapping[str, Any]) -> str:
    hs = [c.get("holds") for c in cl["checks"]]
    out = f"{sum(h is True for h in hs)}/{len(hs)} hold"
    na = sum(h is None for h in hs)
    return out + (f", {na} n/a" if na else "")


def _robustness(summary: Mapping[str, Any] | None) -> dict[str, Mapping[str, Any]]:
    return {cl["id"]: cl for cl in (summary or {}).get("claims", [])}


def _rob_label(rob: Mapping[str, Any] | None) -> str:
    if rob is None or rob["label"] == "not evaluated":
        return DASH
    return f"{rob['label']} (N = {rob['n']})"


def overview(claims: Sequence[Mapping[str, Any]], html: bool,
             robustness: Mapping[str, Any] | None = None) -> list[str]:
    """The summary line and the table of claims, one row each (id links to its block)."""
    rob = _robustness(robustness)
    heads = ["id", "source", "claim", "verdict", "checks", "readings",
             *(["robustness"] if robustness else [])]
    rows = []
    for cl in sort_claims(claims):
        cells = [f"[{cl['id']}](#{anchor(str(cl['id']))})", cl["source"], cl["wording"],
                 badge(str(cl["verdict"]), html), _held(cl), reading_label(cl)]
        if robustness:
            cells.append(_rob_label(rob.get(cl["id"])))
        rows.append(cells)
    return [summary_line(claims, html), "", *md_table(heads, rows)]


def _mark(c: Mapping[str, Any], html: bool) -> str:
    h = c.get("holds")
    if h is None:
        return f"n/a: {c['missing']}" if c.get("missing") else "n/a"
    return MARKS[h][int(html)] + (" reversed" if c.get("reversal") else "")


def readings_text(c: Mapping[str, Any], html: bool = False) -> str:
    """A check's outcomes under its phrase's other readings: ``V15/J_e: 25 (= 10) ✗``."""
    outs = c.get("readings", [])
    if not outs:
        return DASH
    return "; ".join(f"{o['reading']}: " + (
        f"n/a ({o['missing']})" if o["holds"] is None else
        f"{check_value_text({**c, **o})} ({check_rule_text({**c, **o})}) {_mark(o, html)}")
        for o in outs)


def parts_line(cl: Mapping[str, Any]) -> str:
    """What a "partly" claim holds and fails (check texts), reversed checks marked."""
    ps, checks = cl.get("parts", {}), cl["checks"]
    hold = "; ".join(checks[i]["text"] for i in ps.get("hold", []))
    fail = "; ".join(checks[i]["text"] + (" (**reversed**)" if checks[i].get("reversal") else "")
                     for i in ps.get("fail", []))
    return f"Holds: {hold or DASH}. Fails: {fail or DASH}."


def check_rows(cl: Mapping[str, Any], rob: Mapping[str, Any] | None,
               with_robustness: bool, html: bool = False) -> list[list[str]]:
    """One row per check: quantity, phrase, value (``on r [m]``: the coordinate a check read
    on each coordinate is written on), rule, ✓/✗ (``n/a: why``; ``reversed``), the other
    readings' outcomes, robustness."""
    by_index = {c["index"]: c for c in (rob or {}).get("checks", [])}
    rows = []
    for i, c in enumerate(cl["checks"]):
        h = c.get("holds")
        on = f" on {c['coordinate']}" if c.get("coordinate") else ""  # coord = "each"
        row = [c["text"], c.get("phrase") or "", check_value_text(c) + on, check_rule_text(c),
               _mark(c, html), readings_text(c, html)]
        if with_robustness:
            rc = by_index.get(i)
            row.append(DASH if rc is None else mc_report.check_text(rc, h))
        rows.append(row)
    return rows


def blocks(claims: Sequence[Mapping[str, Any]], html: bool,
           robustness: Mapping[str, Any] | None = None) -> list[str]:
    """Per claim: a heading ``Claim <id>``, the verdict and source, the wording, the
    explanation on its own line, the table of its checks."""
    rob = _robustness(robustness)
    heads = ["check", "phrase", "value", "rule", "holds", "other readings",
             *(["robustness"] if robustness else [])]
    out: list[str] = []
    for cl in sort_claims(claims):
        r = rob.get(cl["id"])
        line = f"{badge(str(cl['verdict']), html)} · {cl['source']} · {reading_label(cl)}"
        rd = cl.get("reading", {})
        if rd.get("verdicts") or rd.get("not_evaluated"):
            line += " (" + "; ".join([*(f"{n}: {v}" for n, v in rd["verdicts"].items()),
                                      *(f"{n}: not evaluated" for n in rd["not_evaluated"])]) + ")"
        if robustness:
            line += f" · robustness: {_rob_label(r)}"
        body = [f"#### Claim {cl['id']}", "", line, "", f"> {cl['wording']}", ""]
        if cl.get("explanation"):
            body += [f"*{cl['explanation']}*", "", *evidence_lines(cl)]
        if cl["verdict"] == "partly" or cl.get("parts", {}).get("reversed"):
            body += [parts_line(cl), ""]
        body += [*md_table(heads, check_rows(cl, r, bool(robustness), html)), ""]
        out += (['<div class="claim" markdown="1">', "", *body, "</div>", ""] if html
                else body)
    return out


def rule_text(ru: Mapping[str, Any]) -> str:
    """A vocabulary rule as text: ``x < 0.95``, ``0.8 ≤ x ≤ 1.25``, ``printed −0.5 ≤ x ≤
    printed +0.5``, extra fields after (``(mode = …)``)."""
    extra = ", ".join(f"{k} = {v}" for k, v in ru.items()
                      if k not in ("op", "lo", "hi", "lo_offset", "hi_offset"))
    if "lo_offset" in ru:
        lo = f"printed {ru['lo_offset']:+g}"
        hi = f"printed {ru.get('hi_offset', 0.0):+g}"
    else:
        lo, hi = sig(ru["lo"]), sig(ru.get("hi", 0.0))
    txt = f"{lo} ≤ x ≤ {hi}" if ru["op"] == "between" else f"x {ru['op']} {lo}"
    return txt + (f" ({extra})" if extra else "")


def vocabulary(table: Mapping[str, Any] | None = None) -> list[str]:
    """The vocabulary of the rules, then the statements no run checks (``[[unchecked]]``)."""
    if table is None:
        from bench.evaluation.claims import load_table

        table = load_table()
    out = ["Vocabulary: each phrase of the sources has one rule (`bench/data/claims.toml`, "
           "from `docs/claims_inventory.md` §1.2; fixed before any result was looked at).", ""]
    rows = [[vid, e["words"], "; ".join(rule_text(ru) for ru in e["rules"]), e["why"],
             "; ".join(f"{r['name']}: {r['why']}" + (f" (not measured yet: {r['missing']})"
                                                     if "missing" in r else "")
                       for r in e.get("readings", []))]
            for vid, e in table["vocabulary"].items()]
    out += [*md_table(["phrase", "the sources' words", "rule", "why", "readings"], rows), "",
            "Statements of the sources not checked here (a new set-up is needed, or they cannot "
            "be checked):", ""]
    return out + [f"- **{u['id']}** ({u['source']}): {u['words']}. *{u['reason']}*"
                  for u in table["unchecked"]]
