"""The claims of the sources (``bench/data/claims.toml``) evaluated on a benchmark's metrics.

A claim is data: id, source, the source's wording, and checks. Each check names a *kind* of
measurement — one of the few generic functions registered in
:data:`~bench.evaluation.kinds.registry.KINDS` (a ratio of two runs' metrics, a relative
change, an estimate error, a trend along a sweep, a value of a study, ...; the kinds and their
field validators are in the package :mod:`bench.evaluation.kinds`) — with all its inputs
(runs, metric, coordinates, thresholds) given in the TOML, and a rule (``<``, ``>``,
``between``). The schema of every kind is documented at the head of ``claims.toml`` and
checked by :func:`load_claims` (:class:`~bench.errors.ConfigError` naming the claim and the
field). No run, sweep value or threshold is written in this module. This module loads and
validates the table, evaluates it, gives the verdicts and formats them.

**The file's rules** (:func:`check_table_rules`, at load): a claim's id is
:data:`CLAIM_ID` (``C``: WFW report 91.044, ``T``: Tar, ``A``: this benchmark's own, then a
number and an optional letter a–d); its source names a section (:data:`SECTION`); a claim
of this benchmark (``A…``) says so, its source beginning with :data:`OWN_SOURCE`, and no
other does; no check names a run by its id text; a statement is either checked
(``[[claim]]``) or listed (``[[unchecked]]``), never both.

**Vocabulary.** The file's ``[vocabulary]`` table gives each phrase of the sources one rule
(``docs/claims_inventory.md`` §1.2); every check of the file names its phrase, and a check whose
rule is not one of its phrase's rules is refused (:func:`check_phrase`). ``[[unchecked]]`` lists
the statements no run measures yet, each with its reason (:func:`load_table`).

**Readings** (:mod:`bench.evaluation.readings`, ``docs/readings.md``): each phrase declares its
family of reasonable readings (a load-time rule); every check is evaluated under each reading
that concerns it, and each claim's verdict under each reading says whether it is robust to
reading or reading-dependent. A failing check whose ratio points the other way is a reversal.
No check adds metres to radians (:mod:`bench.evaluation.coordinates`, at load): where a
check's coordinates have different units it reads them with ``coord = "each"``, each
coordinate one reading (the first as written).

**Explanations** (:mod:`bench.evaluation.evidence`): an explanation that blames the model or
the set-up names its experiments (a check measured again on a sweep's runs); the claim's
``evidence`` says whether they move its number toward the source, else its class is
*unexplained* (a load-time rule refuses such an explanation without an experiment).

Verdicts: every check holds → ``reproduced``; some → ``partly``; none → ``not reproduced``; a
quantity that cannot be measured → ``not evaluated``, unless a measured check of the same claim
fails (a failure is never hidden behind missing data). A claim reading a run or a study that
is not in these results (a partial suite) is ``not evaluated``: it was not tested as a whole;
its measured checks, failing or not, are still listed.
"""

from __future__ import annotations

import functools
import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bench.errors import ConfigError
from bench.evaluation.coordinates import (
    as_written,
    check_units,
    coordinate_readings,
    written_coordinate,
)
from bench.evaluation.evidence import check_evidence_table, format_experiment, judge
from bench.evaluation.kinds.fields import is_number, nonempty
from bench.evaluation.kinds.registry import KINDS, Check, Missing, NotRun, Where
from bench.evaluation.readings import (
    DEPENDENT,
    check_label,
    check_readings,
    claim_readings,
    family,
    parts,
    reversal,
    under_readings,
    validate_reversal,
)
from bench.evaluation.vocabulary import RULES, check, check_phrase, validate_vocabulary

__all__ = ["RULES", "check", "check_phrase", "evaluate_claims", "format_claims", "load_claims",
           "load_table", "validate_claims", "validate_vocabulary", "verdict"]

CLAIMS_FILE = Path(__file__).resolve().parents[1] / "data" / "claims.toml"
#: a claim's id in the file: C (WFW report 91.044), T (Tar) or A (this benchmark's own), a
#: number, an optional letter a–d
CLAIM_ID = re.compile(r"[CTA]\d+[a-d]?")
#: what a claim's source names: a section of its source document (§, an appendix) or the benchmark's purpose
SECTION = re.compile(r"§|App\.|B\.\d|purpose")
#: the beginning of the source of a claim of this benchmark (id A…): never a source's
OWN_SOURCE = "not from the sources"


# =================================================================================================
# rules and verdicts
# =================================================================================================
def verdict(results: list[bool | None], not_run: bool = False) -> str:
    """Combine check results (None = not measured) into a verdict.

    A failing check is never hidden behind a missing one: with some checks unmeasured the
    verdict is ``not reproduced`` / ``partly`` when a measured check fails, and
    ``not evaluated`` only when every measured check holds (or nothing was measured).
    ``not_run``: a run or study a check reads is not in the results → ``not evaluated``.
    """
    measured = [r for r in results if r is not None]
    if not measured or not_run:
        return "not evaluated"
    if not all(measured):
        return "partly" if any(measured) else "not reproduced"
    return "reproduced" if len(measured) == len(results) else "not evaluated"


# =================================================================================================
# the table
# =================================================================================================
_CLAIM_FIELDS = ("id", "source", "wording", "checks")
_CLAIM_OPTIONAL = ("explanation", "experiments")
_RULE_FIELDS = ("text", "kind", "op", "lo", "hi", "phrase", "printed")
_UNCHECKED_FIELDS = ("id", "source", "words", "reason")


@functools.cache
def _file_vocabulary() -> dict[str, dict[str, Any]]:
    with CLAIMS_FILE.open("rb") as fh:
        return validate_vocabulary(tomllib.load(fh).get("vocabulary"), CLAIMS_FILE.name)


def validate_unchecked(items: Any, source: str = "claims") -> list[dict[str, Any]]:
    """Check the ``[[unchecked]]`` list: statements no run can check yet, each with a reason."""
    if not isinstance(items, list):
        raise ConfigError(f"{source}: expected a list of [[unchecked]] tables")
    for n, it in enumerate(items):
        w = Where(source, f"unchecked #{n + 1}")
        if not isinstance(it, dict) or set(it) != set(_UNCHECKED_FIELDS):
            raise w.error("unchecked", f"expected the fields {', '.join(_UNCHECKED_FIELDS)}")
        for f in _UNCHECKED_FIELDS:
            nonempty(it[f], w, f)
    return items


def validate_check(ch: Any, w: Where) -> None:
    """Check one check table (ConfigError naming the claim and the field)."""
    if not isinstance(ch, dict):
        raise w.error("checks", f"expected a table, got {ch!r}")
    if "kind" not in ch:
        raise w.error("kind", f"missing; one of {', '.join(KINDS)}")
    k = KINDS.get(ch["kind"])
    if k is None:
        raise w.error("kind", f"unknown kind {ch['kind']!r}; valid: {', '.join(KINDS)}")
    w.kind = k.name
    for f in ("text", "op", "lo", *k.required):
        if f not in ch:
            raise w.error(f, "missing")
    nonempty(ch["text"], w, "text")
    if ch["op"] not in RULES:
        raise w.error("op", f"unknown rule {ch['op']!r}; valid: {', '.join(RULES)}")
    if not is_number(ch["lo"]):
        raise w.error("lo", f"expected a finite number, got {ch['lo']!r}")
    if ch["op"] == "between":
        if "hi" not in ch:
            raise w.error("hi", "missing (required with op = \"between\")")
        if not is_number(ch["hi"]) or ch["hi"] < ch["lo"]:
            raise w.error("hi", f"expected a finite number ≥ lo, got {ch['hi']!r}")
    elif "hi" in ch:
        raise w.error("hi", f"only with op = \"between\" (op is {ch['op']!r})")
    for f in ch:
        if f not in _RULE_FIELDS and f not in k.required and f not in k.optional:
            known = [*_RULE_FIELDS, *k.required, *k.optional]
            raise w.error(f, f"unknown field for kind {k.name!r}; valid: {', '.join(known)}")
    for f, val in {**k.required, **k.optional}.items():
        if f in ch:
            val(ch[f], w, f)
    if k.cross is not None:
        k.cross(ch, w)


def validate_claims(table: Any, source: str = "claims",
                    vocabulary: Mapping[str, Any] | None = None, *,
                    require_phrase: bool = False) -> list[dict[str, Any]]:
    """Check a claims table (the list under ``[[claim]]``); return it unchanged.

    A check naming a ``phrase`` must use that vocabulary entry's rule (``vocabulary``:
    default the one of ``claims.toml``); ``require_phrase``: every check must name one.
    """
    if not isinstance(table, list) or not table:
        raise ConfigError(f"{source}: expected a non-empty list of [[claim]] tables")
    seen: set[str] = set()
    for n, cl in enumerate(table):
        cid = cl.get("id", f"#{n + 1}") if isinstance(cl, dict) else f"#{n + 1}"
        w = Where(source, str(cid))
        if not isinstance(cl, dict):
            raise w.error("claim", f"expected a table, got {cl!r}")
        for f in _CLAIM_FIELDS:
            if f not in cl:
                raise w.error(f, "missing")
        for f in cl:
            if f not in _CLAIM_FIELDS and f not in _CLAIM_OPTIONAL:
                raise w.error(f, "unknown field; valid: "
                              f"{', '.join((*_CLAIM_FIELDS, *_CLAIM_OPTIONAL))}")
        if "explanation" in cl:
            nonempty(cl["explanation"], w, "explanation")
        for f in ("id", "source", "wording"):
            nonempty(cl[f], w, f)
        if cid in seen:
            raise w.error("id", "duplicate claim id")
        seen.add(cid)
        if not isinstance(cl["checks"], list) or not cl["checks"]:
            raise w.error("checks", "expected at least one [[claim.checks]] table")
        for i, ch in enumerate(cl["checks"]):
            wc = Where(source, cid, i)
            validate_check(ch, wc)
            if "phrase" in ch:
                check_phrase(ch, wc, _file_vocabulary() if vocabulary is None else vocabulary)
            elif require_phrase:
                raise wc.error("phrase", "missing: every check names its vocabulary entry")
    return table


def _strings(x: Any) -> list[str]:
    """Every string in a nest of tables and lists."""
    if isinstance(x, str):
        return [x]
    if isinstance(x, dict):
        return [t for v in x.values() for t in _strings(v)]
    if isinstance(x, list):
        return [t for v in x for t in _strings(v)]
    return []


def check_table_rules(claims: list[dict[str, Any]], unchecked: list[dict[str, Any]],
                      source: str = "claims") -> None:
    """The rules of the file's claims (validated tables), beyond each claim's own fields:
    the id (:data:`CLAIM_ID`), the source naming a section (:data:`SECTION`), a claim of this
    benchmark (``A…``) and only it with a source beginning :data:`OWN_SOURCE`, no run named
    by its id text, and no statement both checked and listed ``[[unchecked]]``.

    Raises:
        ConfigError: naming the claim, the field and the rule it breaks.
    """
    listed = {u["id"] for u in unchecked}
    for cl in claims:
        cid, src = cl["id"], cl["source"]
        w = Where(source, cid)
        if not CLAIM_ID.fullmatch(cid):
            raise w.error("id", f"breaks the rule of claim ids {CLAIM_ID.pattern} (C: 91.044, "
                          "T: Tar, A: this benchmark's own; a number, an optional letter a-d)")
        if not SECTION.search(src):
            raise w.error("source", f"{src!r} names no section (the rule {SECTION.pattern}: a §, "
                          "an appendix App. or B.n, or the benchmark's purpose)")
        if cid.startswith("A") != src.startswith(OWN_SOURCE):
            raise w.error("source", f"a claim of this benchmark (id A…), and only it, has a "
                          f"source beginning {OWN_SOURCE!r}; got {src!r}")
        if cid in listed:
            raise w.error("id", "also listed [[unchecked]]: a statement is checked or listed, "
                          "not both")
        for i, ch in enumerate(cl["checks"]):
            for f, v in ch.items():
                bad = [t for t in _strings(v) if "__" in t or "=" in t] if f != "text" else []
                if bad:
                    raise Where(source, cid, i, ch["kind"]).error(
                        f, f"{bad[0]!r} spells a run id: name the run by a table "
                        "({scenario, controller} or {sweep, value, controller})")


def load_table(path: Path = CLAIMS_FILE) -> dict[str, Any]:
    """The whole file, validated: ``{"vocabulary": {...}, "claim": [...], "unchecked": [...]}``."""
    with path.open("rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path.name}: {exc}") from None
    if not {"claim"} <= set(data) <= {"claim", "vocabulary", "unchecked", "reversal"}:
        raise ConfigError(f"{path.name}: expected [vocabulary], [reversal], [[claim]] and "
                          f"[[unchecked]] tables, got {sorted(data)}")
    vocab = validate_vocabulary(data.get("vocabulary"), path.name)
    validate_claims(data["claim"], path.name, vocab, require_phrase=True)
    validate_unchecked(data.get("unchecked", []), path.name)
    check_table_rules(data["claim"], data.get("unchecked", []), path.name)
    check_readings(data["claim"], vocab, validate_check, path.name)
    check_evidence_table(data["claim"], validate_check, path.name)
    check_units(data["claim"], vocab, path.name)  # the runs' names are valid by now
    rev = validate_reversal(data.get("reversal"), path.name)
    return {"vocabulary": vocab, "claim": data["claim"], "unchecked": data.get("unchecked", []),
            "reversal": rev}


def load_claims(path: Path = CLAIMS_FILE) -> list[dict[str, Any]]:
    """The claims table (list of claims with their checks), validated against the
    vocabulary (:func:`load_table`)."""
    return list(load_table(path)["claim"])


def measure(ch: Check, index: dict[str, Any], studies: Mapping[str, Any]) -> dict[str, Any]:
    """One check measured: ``{value, holds[, missing][, not_run]}`` (holds None: not measured;
    a ``coord = "each"`` check as written, on its first coordinate)."""
    out: dict[str, Any] = {}
    ch = as_written(ch)
    try:
        v = float(KINDS[ch["kind"]].measure(ch, index, studies))
    except Missing as exc:
        v, out = math.nan, {"missing": str(exc), **({"not_run": True} if isinstance(
            exc, NotRun) else {})}
    except (KeyError, IndexError, TypeError) as exc:  # incomplete metrics or study
        v, out = math.nan, {"missing": f"incomplete data ({type(exc).__name__}: {exc})"}
    if math.isnan(v):  # not measurable (None metrics, 0/0); ±inf compares as a number
        out.setdefault("missing", "not a number (a metric not measured, or 0/0)")
        return {**out, "value": v, "holds": None}
    return {"value": v, "holds": check(v, ch["op"], ch["lo"], ch.get("hi"))}


def evaluate_claims(
    rows: list[dict[str, Any]], studies: dict[str, Any] | None = None,
    claims: list[dict[str, Any]] | None = None, table: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Evaluate every claim; return claims with measured values, check results (under every
    reading of their phrase), verdicts, the label under the readings and, for each claim,
    which checks hold, fail and fail reversed (``parts``).

    ``rows`` are metric rows (``metrics.json``), found by their ``run_id`` (the text of a
    :class:`RunId`); ``claims`` defaults to :func:`load_claims` and is validated; the
    vocabulary and the ``[reversal]`` table are the file's (or ``table``'s).
    """
    index = {r["run_id"]: r for r in rows if "run_id" in r}
    studies = studies or {}
    tb = load_table() if table is None else table
    items = tb["claim"] if claims is None else validate_claims(claims)
    out = []
    for cl in items:
        checks = []
        for ch in cl["checks"]:
            c = {**ch, **measure(ch, index, studies)}
            c["reversal"] = reversal(c, tb.get("reversal"))
            if "phrase" in ch and ch["phrase"] in tb["vocabulary"]:
                c["readings"] = under_readings(ch, tb["vocabulary"],
                                               lambda rc: measure(rc, index, studies))
            if (on := written_coordinate(ch)) is not None:  # each coordinate one reading
                c["coordinate"] = on
                c["readings"] = [*c.get("readings", []), *coordinate_readings(
                    ch, lambda rc: measure(rc, index, studies),
                    family(tb["vocabulary"], ch) if ch.get("phrase") in tb["vocabulary"]
                    else [])]
            c["reading_label"] = check_label(c)
            checks.append(c)
        v = verdict([c["holds"] for c in checks], any(c.get("not_run") for c in checks))
        rev = tb.get("reversal")
        ev = judge(cl, checks, lambda vc: measure(vc, index, studies),
                   **({"margin": rev["above"]} if rev else {}))
        out.append({**cl, "checks": checks, "verdict": v, "parts": parts(checks),
                    "reading": claim_readings(checks, v, verdict), "evidence": ev})
    return out


def format_claims(claims: list[dict[str, Any]]) -> str:
    """The claim lines printed by ``make bench``."""
    lines = ["claims:"]
    for cl in claims:
        dep = " (reading-dependent)" if cl.get("reading", {}).get("label") == DEPENDENT else ""
        lines.append(f"  {cl['id']:4s} [{cl['verdict']}]{dep} {cl['source']}: {cl['wording']}")
        if cl["verdict"] != "reproduced" and cl.get("explanation"):
            lines.append(f"         why: {cl['explanation']}")
            ev = cl.get("evidence") or {}
            if ev.get("class") and ev["class"] != ev.get("declared"):
                lines.append(f"         evidence: {ev['class']} (the explanation says "
                             f"{ev['declared']}; no experiment supports it)")
            for o in ev.get("experiments", []):
                lines.append(f"         {format_experiment(o)}")
        for c in cl["checks"]:
            mark = {True: "yes", False: "NO", None: "n/a"}[c["holds"]]
            rule = (f"in [{c['lo']:g}, {c['hi']:g}]" if c["op"] == "between"
                    else f"{c['op']} {c['lo']:g}")
            lines.append(f"         {mark:3s} {c['text']}: {c['value']:.4g} ({rule})")
    return "\n".join(lines)
