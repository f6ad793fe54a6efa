"""Every reasonable reading of a phrase: the reading families of ``claims.toml``'s vocabulary,
a check evaluated under each, whether a verdict survives them, and what a "partly" holds.

A phrase of the sources (``[vocabulary.Vn]``) has one rule, and the table writes each check
one way (one window, one error measure, one chattering level). An expert may read the same
words another reasonable way; the phrase's ``readings`` list, declared in the table before
any result, names these other readings (``docs/readings.md``). A reading is

- ``name``, ``why``: what it reads and why it is a reasonable reading of the words;
- ``when`` (optional): the checks it concerns, ``{field: value or [values]}`` (a dotted field
  ``"a.scenario"`` reads a run table's key);
- ``replace`` (optional): ``{field: {written: read}}``: the field's value as written becomes
  the read one; a check whose value is not a key is not concerned;
- ``set``, ``drop`` (optional): fields set to a value or removed;
- ``rule`` (optional): another rule ``{op, lo[, hi]}`` or ``{op, lo_offset[, hi_offset]}``
  (relative to the check's ``printed``);
- ``missing`` (optional, then only with ``when``): the reading needs a run or a metric this
  benchmark does not have yet; it is declared, and evaluates to *not evaluated* with that
  reason, never to a number.

A reading with none of these is the phrase's only reading (the words admit no other), and
stands alone. The check as written is always the first reading. A reading is never dropped
because it fails: each applicable one is evaluated and reported.

**Verdicts under the readings.** The claim's verdict is recomputed under each reading (that
reading on the checks it concerns, the others as written); the claim is *robust to reading*
when every evaluated reading gives the verdict as written, *reading-dependent* otherwise,
*one reading* when no reading but the written one concerns its checks. A reading that cannot
be measured on a check whose written reading was measured is listed as not evaluated, and
counts neither way.

**Reversals.** A check of a ratio kind (the table's ``[reversal]`` table: kinds, and the
margin of V2) whose rule claims a direction, R < 1 or R > 1, is a *reversal* when the value
lies beyond the margin on the other side:

.. math::

    \\text{claimed } R < 1:\\ R > r_+, \\qquad \\text{claimed } R > 1:\\ R < r_-

(:math:`r_- = 0.95`, :math:`r_+ = 1/0.95`): the measured direction is opposite to the
source's, which is more than failing its margin.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from bench.errors import ConfigError
from bench.evaluation.kinds.fields import is_number, nonempty
from bench.evaluation.kinds.registry import Check, Where

#: the fields of a reading (name and why required)
READING_FIELDS = ("name", "why", "when", "replace", "set", "drop", "rule", "missing")
#: the fields that change a check (a reading without any is the phrase's only reading)
_CHANGES = ("replace", "set", "drop", "rule", "missing")
#: the label of the written reading in the results
AS_WRITTEN = "as written"
#: a claim's label under the readings
ROBUST, DEPENDENT, ONE = "robust to reading", "reading-dependent", "one reading"
#: the fields of the ``[reversal]`` table
REVERSAL_FIELDS = ("kinds", "below", "above", "why")


# =================================================================================================
# the families in the table
# =================================================================================================
def _get(ch: Mapping[str, Any], field: str) -> Any:
    """A check's field; ``"a.scenario"`` the key of a run table (None if absent)."""
    node: Any = ch
    for k in field.split("."):
        if not isinstance(node, Mapping) or k not in node:
            return None
        node = node[k]
    return node


def _put(ch: dict[str, Any], field: str, value: Any) -> None:
    *head, last = field.split(".")
    node = ch
    for k in head:
        node = node[k]
    node[last] = value


def _key(v: Any) -> str:
    """A value as the key of a ``replace`` map (TOML keys are strings: true, 25.0)."""
    return str(v).lower() if isinstance(v, bool) else str(v)


def validate_family(vid: str, readings: Any, source: str = "claims") -> list[dict[str, Any]]:
    """Check the ``readings`` list of phrase ``vid`` (ConfigError naming the phrase and the
    field); return it unchanged."""
    w = Where(source, f"vocabulary {vid}")
    if not isinstance(readings, list) or not readings:
        raise w.error("readings", "expected a non-empty list of reading tables")
    names = set()
    for r in readings:
        if not isinstance(r, dict) or not {"name", "why"} <= set(r) <= set(READING_FIELDS):
            raise w.error("readings", f"a reading has name, why and some of "
                          f"{', '.join(READING_FIELDS[2:])}; got {r!r}")
        nonempty(r["name"], w, "readings.name")
        nonempty(r["why"], w, "readings.why")
        if r["name"] in names or r["name"] == AS_WRITTEN:
            raise w.error("readings.name", f"{r['name']!r} repeated or reserved")
        names.add(r["name"])
        for f in ("when", "replace", "set"):
            if f in r and (not isinstance(r[f], dict) or not r[f]):
                raise w.error(f"readings.{f}", f"expected a non-empty table, got {r[f]!r}")
        for f, m in r.get("replace", {}).items():
            if not isinstance(m, dict) or not m:
                raise w.error("readings.replace", f"{f}: expected {{written = read}}, got {m!r}")
        if "drop" in r and (not isinstance(r["drop"], list) or not r["drop"]):
            raise w.error("readings.drop", f"expected a list of fields, got {r['drop']!r}")
        if "missing" in r:
            nonempty(r["missing"], w, "readings.missing")
            if set(r) & {"replace", "set", "drop", "rule"}:
                raise w.error("readings.missing", "a reading not measurable yet changes "
                              "nothing: only name, why, when and missing")
        if "rule" in r:
            ru = r["rule"]
            rel = isinstance(ru, dict) and "lo_offset" in ru
            need = ("lo_offset", "hi_offset") if rel else ("lo", "hi")
            if (not isinstance(ru, dict) or ru.get("op") not in ("<", ">", "between")
                    or not is_number(ru.get(need[0]))
                    or (ru["op"] == "between") != (need[1] in ru)
                    or (need[1] in ru and not is_number(ru[need[1]]))):
                raise w.error("readings.rule", f"expected {{op, lo[, hi]}} or "
                              f"{{op, lo_offset[, hi_offset]}}, got {ru!r}")
    if len(readings) > 1 and any(not set(r) & set(_CHANGES) for r in readings):
        raise w.error("readings", "a reading that changes nothing is the phrase's only "
                      "reading and stands alone")
    return readings


def validate_reversal(table: Any, source: str = "claims") -> dict[str, Any] | None:
    """Check the ``[reversal]`` table: kinds (list), below < 1 < above, why (None: a table
    without one flags no reversal)."""
    if table is None:
        return None
    if (not isinstance(table, dict) or set(table) != set(REVERSAL_FIELDS)
            or not isinstance(table["kinds"], list) or not table["kinds"]
            or not all(is_number(table[k]) for k in ("below", "above"))
            or not table["below"] < 1.0 < table["above"]):
        raise ConfigError(f"{source}: [reversal] needs kinds (a list), below < 1 < above and "
                          f"why; got {table!r}")
    nonempty(table["why"], Where(source, "reversal"), "why")
    return table


def applies(r: Mapping[str, Any], ch: Check) -> bool:
    """Whether reading ``r`` concerns check ``ch`` (its ``when`` and ``replace`` match)."""
    for f, v in r.get("when", {}).items():
        got = _get(ch, f)
        if got is None or got not in (v if isinstance(v, list) else [v]):
            return False
    return all(_get(ch, f) is not None and _key(_get(ch, f)) in m
               for f, m in r.get("replace", {}).items())


def read(r: Mapping[str, Any], ch: Check) -> dict[str, Any]:
    """The check under reading ``r`` (which must apply): fields replaced, set, dropped, and
    its rule; the ``text`` stays the written check's."""
    out = copy.deepcopy(dict(ch))
    for f, m in r.get("replace", {}).items():
        _put(out, f, m[_key(_get(ch, f))])
    for f, v in r.get("set", {}).items():
        _put(out, f, v)
    for f in r.get("drop", []):
        out.pop(f, None)
    if "rule" in r:
        ru = r["rule"]
        out.pop("hi", None)
        base = ch.get("printed", 0.0) if "lo_offset" in ru else 0.0
        out["op"] = ru["op"]
        out["lo"] = base + ru.get("lo_offset", ru.get("lo", 0.0))
        if ru["op"] == "between":
            out["hi"] = base + ru.get("hi_offset", ru.get("hi", 0.0))
    return out


def family(vocab: Mapping[str, Any], ch: Check) -> list[dict[str, Any]]:
    """The readings of the check's phrase that concern it and change it (qualified names
    ``V20/narrow window``)."""
    ph = ch["phrase"]
    return [{**r, "name": f"{ph}/{r['name']}"} for r in vocab[ph].get("readings", [])
            if set(r) & set(_CHANGES) and applies(r, ch)]


def check_readings(claims: list[dict[str, Any]], vocab: Mapping[str, Any],
                   validate: Callable[[Any, Where], None], source: str = "claims") -> None:
    """The load-time rule of the readings: every check's phrase declares its family, and each
    reading that concerns a check gives a valid check of its kind (``validate``:
    :func:`bench.evaluation.claims.validate_check`).

    Raises:
        ConfigError: naming the claim, the check, the phrase and the reading.
    """
    for cl in claims:
        for i, ch in enumerate(cl["checks"]):
            ph = ch["phrase"]
            if "readings" not in vocab[ph]:
                raise Where(source, cl["id"], i, ch["kind"]).error(
                    "phrase", f"{ph} declares no reading family ([vocabulary.{ph}] readings): "
                    "every phrase lists its reasonable readings before results")
            for r in family(vocab, ch):
                if "missing" not in r:
                    validate(read(r, ch), Where(source, f"{cl['id']} under {r['name']}", i))


# =================================================================================================
# outcomes
# =================================================================================================
def under_readings(ch: Check, vocab: Mapping[str, Any],
                   measure: Callable[[Check], dict[str, Any]]) -> list[dict[str, Any]]:
    """The outcomes of the check's other readings: ``{reading, value, holds[, missing][, op,
    lo, hi]}`` (``measure(check) -> {value, holds[, missing]}``)."""
    out = []
    for r in family(vocab, ch):
        if "missing" in r:
            out.append({"reading": r["name"], "value": math.nan, "holds": None,
                        "missing": r["missing"]})
            continue
        rc = read(r, ch)
        res = measure(rc)
        out.append({"reading": r["name"], **res, "op": rc["op"], "lo": rc["lo"],
                    **({"hi": rc["hi"]} if rc["op"] == "between" else {})})
    return out


def check_label(c: Mapping[str, Any]) -> str:
    """A check's label: :data:`DEPENDENT` when a measured reading's outcome differs from the
    written one's, :data:`ONE` without other readings, else :data:`ROBUST`."""
    outs = c.get("readings", [])
    if not outs:
        return ONE
    if any(o["holds"] is not None and o["holds"] != c["holds"] for o in outs):
        return DEPENDENT
    return ROBUST


def claim_readings(checks: list[dict[str, Any]], written: str,
                   verdict: Callable[[list[bool | None]], str]) -> dict[str, Any]:
    """The claim's verdict under each reading its checks have, and its label
    (:data:`ROBUST`, :data:`DEPENDENT`, :data:`ONE`).

    Returns:
        ``{"label", "verdicts": {reading: verdict}, "not_evaluated": [reading, ...]}``.
    """
    names = list(dict.fromkeys(o["reading"] for c in checks for o in c.get("readings", [])))
    verdicts, unmeasured = {}, []
    for n in names:
        res, lost = [], False
        for c in checks:
            o = next((o for o in c.get("readings", []) if o["reading"] == n), None)
            if o is None:
                res.append(c["holds"])
            else:
                lost |= o["holds"] is None and c["holds"] is not None
                res.append(o["holds"])
        if lost:
            unmeasured.append(n)
        else:
            verdicts[n] = verdict(res)
    if not names:
        label = ONE
    else:
        label = DEPENDENT if any(v != written for v in verdicts.values()) else ROBUST
    return {"label": label, "verdicts": verdicts, "not_evaluated": unmeasured}


def reversal(ch: Mapping[str, Any], table: Mapping[str, Any] | None) -> bool:
    """Whether an evaluated check is a reversal (module docstring; ``table``: ``[reversal]``)."""
    v = ch.get("value")
    if table is None or ch["kind"] not in table["kinds"] or ch.get("holds") is not False \
            or not isinstance(v, float) or math.isnan(v):
        return False
    op, lo, hi = ch["op"], ch["lo"], ch.get("hi")
    below = (op == "<" and lo <= 1.0) or (op == "between" and hi is not None and hi < 1.0)
    above = (op == ">" and lo >= 1.0) or (op == "between" and lo > 1.0)
    return (below and v > table["above"]) or (above and v < table["below"])


def parts(checks: Sequence[Mapping[str, Any]]) -> dict[str, list[int]]:
    """Which checks hold, which fail, which are not measured and which fail reversed
    (indices), what a "partly" consists of."""
    return {"hold": [i for i, c in enumerate(checks) if c["holds"] is True],
            "fail": [i for i, c in enumerate(checks) if c["holds"] is False],
            "unmeasured": [i for i, c in enumerate(checks) if c["holds"] is None],
            "reversed": [i for i, c in enumerate(checks) if c.get("reversal")]}
