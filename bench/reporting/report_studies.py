"""The report's studies section: each study's structured result as tables (``studies.json``).

A study (:mod:`bench.studies`) returns a JSON-ready dict: a few parameters (``tol``), records
per controller or case (``{"kelly": {"share_converged": 0.0, "n": 40, ...}}``), tables keyed
by controller (``{"T4": {"kelly": {"ratio": 5.6, ...}}}``), sweeps as lists of rows
(``{"rows": [{"value": 10.0, "J_e": ...}]}``), and its ``table`` text. The section is built
from the structure, never from the text:

- the study's one-line description: its registered function's docstring
  (:data:`bench.studies.registry.STUDIES`);
- scalar entries: one line ``tol = 0.1``;
- records (dicts of values): one table, a row per record, a column per field (nested dicts
  flattened as ``experiments.xy-exp-rigid-diagonal``);
- dicts of records: a table each, a row per key;
- a list of rows inside a record: its own table under the record's name;
- a list longer than :data:`MAX_LIST` in a cell: ``n entries`` in the table, the entries
  listed under it.

Values: numbers to 4 significant digits, lists joined, None → ``—``
(:func:`bench.reporting.numbers.value_text`). ``text``, ``table``, ``runs`` and ``kind`` are
not shown (the run ids are in ``studies.json``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bench.reporting.numbers import value_text
from bench.reporting.text import md_table

#: entries of a study's result that are not rendered
SKIP = frozenset({"text", "table", "runs", "kind"})
#: longer lists are listed under the table, not in a cell
MAX_LIST = 6


def _is_rows(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, Mapping) for x in v)


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """A record's fields, nested dicts as dotted keys (lists of rows left out)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k in SKIP or _is_rows(v):
            continue
        if isinstance(v, Mapping):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _table(records: Mapping[str, Mapping[str, Any]], first: str,
           long: list[str]) -> list[str]:
    """One table: a row per record, a column per (flattened) field; long lists go to
    ``long`` (lines under the table)."""
    flat = {name: _flatten(rec) for name, rec in records.items()}
    cols: list[str] = []
    for f in flat.values():
        cols += [k for k in f if k not in cols]
    rows = []
    for name, f in flat.items():
        cells = [name]
        for k in cols:
            v = f.get(k)
            if isinstance(v, list) and len(v) > MAX_LIST:
                cells.append(f"{len(v)} entries (below)")
                long.append(f"- *{name} · {k}* ({len(v)}): " + "; ".join(map(value_text, v)))
            else:
                cells.append("" if k not in f else value_text(v))
        rows.append(cells)
    return md_table([first, *cols], rows)


def _rows_table(rows: list[Mapping[str, Any]]) -> list[str]:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    return md_table(cols, [[value_text(r.get(k)) for k in cols] for r in rows])


def description(name: str) -> str:
    """The registered study's one-line description (its function's docstring), or ``""``."""
    from bench.studies import register_all
    from bench.studies.registry import STUDIES

    register_all()

    st = STUDIES.get(name)
    doc = (st.fn.__doc__ or "") if st is not None else ""
    return " ".join(doc.strip().split("\n\n", 1)[0].split())


def study_section(name: str, res: Any, html: bool = False) -> list[str]:
    """The Markdown lines of one study (heading ``### name``); ``html``: the long lists in
    a collapsed ``<details>`` block."""
    out = [f"### {name}", ""]
    desc = description(name)
    if desc:
        out += [desc, ""]
    if not isinstance(res, Mapping):
        return [*out, value_text(res), ""]
    params = {k: v for k, v in res.items() if k not in SKIP and not isinstance(v, Mapping)
              and not _is_rows(v)}
    if params:
        out += ["; ".join(f"{k} = {value_text(v)}" for k, v in params.items()), ""]
    maps = {k: v for k, v in res.items() if k not in SKIP and isinstance(v, Mapping)}
    tables = {k: v for k, v in maps.items() if v and all(isinstance(x, Mapping) for x in v.values())}
    records = {k: v for k, v in maps.items() if k not in tables}
    long: list[str] = []
    if records:
        out += [*_table(records, "", long), ""]
    for k, v in tables.items():
        out += [f"**{k}**", "", *_table(v, "", long), ""]
    for k, v in records.items():  # sweeps inside records: a table each
        for field, rows in v.items():
            if _is_rows(rows):
                out += [f"**{k} · {field}**", "", *_rows_table(rows), ""]
    for k, v in res.items():
        if k not in SKIP and _is_rows(v):
            out += [f"**{k}**", "", *_rows_table(v), ""]
    if long and html:
        out += ["<details markdown=\"1\"><summary>the long lists</summary>", "", *long, "",
                "</details>", ""]
    elif long:
        out += [*long, ""]
    if not (params or maps or long) and "table" in res:  # a study with no structure at all
        out += ["```", str(res["table"]), "```", ""]
    return out


def section(studies: Mapping[str, Any], html: bool = False) -> list[str]:
    """The report's ``## Studies`` section (empty without studies)."""
    if not studies:
        return []
    out = ["", "## Studies", ""]
    for name, res in studies.items():
        out += study_section(name, res, html)
    return out
