"""The leaderboard as text: the report's chapter (Markdown) and a sortable HTML page.

The page has two tables, the ranking and the cells; a click on a column header sorts by it
(numbers as numbers, an empty cell last; a second click reverses), with a few lines of plain
JavaScript (:data:`SORT_JS`). Each cell links to its study's ``summary.json`` (the runs'
statistics; the episodes are in ``episodes.parquet`` beside it).
"""

from __future__ import annotations

from html import escape
from typing import Any

from bench.leaderboard.conditions import CONDITIONS, ROBOTS

#: sorts a table by the clicked header (numeric where both cells parse, empty last)
SORT_JS = """
function sortTable(th) {
  const table = th.closest("table"), body = table.tBodies[0];
  const col = Array.from(th.parentNode.children).indexOf(th);
  const dir = th.dataset.dir === "asc" ? -1 : 1;
  th.dataset.dir = dir === 1 ? "asc" : "desc";
  const key = tr => tr.children[col].dataset.v ?? tr.children[col].textContent.trim();
  const rows = Array.from(body.rows);
  rows.sort((a, b) => {
    const x = key(a), y = key(b);
    if (x === "" || y === "") return (x === "") - (y === "");
    const nx = Number(x), ny = Number(y);
    return dir * (isNaN(nx) || isNaN(ny) ? x.localeCompare(y) : nx - ny);
  });
  rows.forEach(r => body.appendChild(r));
}
document.querySelectorAll("th").forEach(th => th.addEventListener("click", () => sortTable(th)));
"""


def _g(x: Any) -> str:
    return "" if x is None else f"{x:.4g}"


def _ci(lo: Any, hi: Any) -> str:
    return "—" if lo is None else f"[{lo:.3g}, {hi:.3g}]"


def _flags(s: dict[str, Any]) -> str:
    return f"{s['n_diverged']} / {s['n_saturated']} / {s['n_missing']}"


def _policy_text(res: dict[str, Any]) -> str:
    """What the gain policies are, with the tuned policy's budget and seeds."""
    t = res.get("tuning")
    text = ("Gain policies: **default** (each law's documented default gains)")
    if not t:
        return text + "; the equal-budget tuned policy was not run (`--tune-trials`)."
    return text + (
        f" and **tuned**: every law's gains tuned per robot with the same budget, "
        f"{t['trials']} seeded Optuna trials of {t['episodes_per_trial']} episode each "
        f"(`{t['metric']}` on the robot's nominal cell; trial 0 = the defaults), on the "
        f"tuning episode drawn from seed {t['seed']} (none of the evaluation episodes, seed "
        f"{res['seed']}), then fixed in every cell of that robot (docs/leaderboard.md).")


def chapter(res: dict[str, Any]) -> str:
    """The report's leaderboard chapter: score, conditions, seeds, gain policies, ranking."""
    lines = [
        "# Leaderboard", "",
        f"Every law on {len(res['cells'])} cells (robot × standard condition, listed below; "
        f"`make bench-mc` runs all of them), {res['n_episodes']} paired "
        f"Monte Carlo episodes per cell (study seed {res['seed']}: episode i draws from "
        f"(seed, i) alone, every law on the same draws). " + _policy_text(res), "",
        f"**Score**: the geometric mean over the cells of a cell's ratio, itself the "
        f"geometric mean over the cell's coordinates of the ratio of a law's median "
        f"`{res['metric']}[<coordinate>]` to that of `{res['reference']}` (non-adaptive "
        "computed torque, the controller's nominal model, under the same policy) in the same "
        "cell: dimensionless, so metres and radians are never added; below 1 is better. Its "
        "95 % CI resamples every cell's episodes (paired). A cell where the law diverged or "
        "met its torque limit in any episode is counted (diverged / saturated / missing), "
        "never scored; the ranking orders by that count, then by the score "
        "(docs/leaderboard.md).", ""]
    if res.get("figure"):
        lines += [f"![score with its 95 % CI per law and policy]({res['figure']})", ""]
    lines += ["| policy | rank | law | score | 95 % CI | cells scored | "
              "diverged / saturated / missing |", "|---|---:|---|---:|---|---:|---|"]
    ext = set(res.get("external", ()))
    for s in res["scores"]:
        name = s["controller"] + (" (yours)" if s["controller"] in ext else "")
        lines.append(f"| {s.get('policy', 'default')} | {s['rank']} | {name} | "
                     f"{_g(s['score'])} | {_ci(s['ci_low'], s['ci_high'])} | {s['n_scored']} | "
                     f"{_flags(s)} |")
    t = res.get("tuning")
    if t:
        wall = "" if t.get("wall_time_s") is None else f" ({t['wall_time_s']:.0f} s)"
        lines += ["", f"## Tuning{wall}", "",
                  "| robot | law | tuned | error, defaults | error, best | best trial | "
                  "complete / diverged / failed |", "|---|---|---|---:|---:|---:|---|"]
        for st in t["studies"]:
            if not st["tuned"]:
                lines.append(f"| {st['robot']} | {st['law']} | no ({st['why']}) | | | | |")
                continue
            c = st["counts"]
            lines.append(f"| {st['robot']} | {st['law']} | yes | {_g(st['default_value'])} | "
                         f"{_g(st['best_value'])} | {st['best_trial']} | {c['complete']} / "
                         f"{c['diverged']} / {c['failed']} |")
    lines += ["", "## Conditions", ""]
    for c in CONDITIONS:
        lines.append(f"- **{c.name}**: {c.description}")
    lines += ["", "## Cells", "", "| robot | condition | scenario | episode draw | keys |",
              "|---|---|---|---|---|"]
    for c in res["cells"]:
        keys = ", ".join(f"{k} = {v}" for k, v in c["overrides"].items())
        lines.append(f"| {c['robot']} | {c['condition']} | {c['scenario']} | "
                     f"{'; '.join(c['perturb'])} | {keys} |")
    if res["skipped"]:
        lines += ["", "Left out (the condition does not apply):", ""]
        lines += [f"- {s['robot']} × {s['condition']}: {s['reason']}" for s in res["skipped"]]
    robots = ", ".join(f"{r.name} = {r.label}" for r in ROBOTS)
    lines += ["", f"Robots: {robots}.", ""]
    return "\n".join(lines)


def _row(cells: list[tuple[str, Any]]) -> str:
    """A table row; each item (text, sort value or None)."""
    tds = []
    for text, v in cells:
        attr = "" if v is None else f' data-v="{escape(str(v))}"'
        tds.append(f"<td{attr}>{text}</td>")
    return "<tr>" + "".join(tds) + "</tr>"


def _table(cls: str, head: list[str], rows: list[str]) -> str:
    ths = "".join(f"<th>{escape(h)}</th>" for h in head)
    return (f'<table class="{cls}"><thead><tr>{ths}</tr></thead><tbody>\n'
            + "\n".join(rows) + "\n</tbody></table>")


def html_page(res: dict[str, Any]) -> str:
    """The leaderboard page (self-contained; sortable tables; cells link to their runs)."""
    ext = set(res.get("external", ()))
    ranking = [_row([(escape(s.get("policy", "default")), None), (str(s["rank"]), s["rank"]),
                     (escape(s["controller"]) + (" (yours)" if s["controller"] in ext else ""),
                      s["controller"]),
                     (_g(s["score"]), "" if s["score"] is None else s["score"]),
                     (_ci(s["ci_low"], s["ci_high"]), None),
                     (str(s["n_scored"]), s["n_scored"]),
                     (str(s["n_diverged"]), s["n_diverged"]),
                     (str(s["n_saturated"]), s["n_saturated"])]) for s in res["scores"]]
    info = {c["cell"]: c for c in res["cells"]}
    cells = []
    for r in res["table"]:
        c = info[r["cell"]]
        pol = r.get("policy", "default")
        href = c["summary"] if pol == "default" else \
            f"cells-tuned/{r['cell']}/{r['controller']}/summary.json"
        link = f'<a href="{escape(href)}">{escape(r["cell"])}</a>'
        cells.append(_row([(escape(pol), None), (escape(c["robot"]), None),
                           (escape(c["condition"]), None), (escape(r["controller"]), None),
                           (escape(str(r.get("coordinate", ""))), None),
                           (escape(str(r.get("unit", "")) or "—"), None), (r["status"], None),
                           (_g(r["median"]), "" if r["median"] is None else r["median"]),
                           (_ci(r["ci_low"], r["ci_high"]), None),
                           (str(r["n"]), r["n"]), (link, r["cell"])]))
    return "\n".join([
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        "<title>adaptive-bench leaderboard</title>",
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;"
        "margin:1em 0}th,td{border:1px solid #ccc;padding:2px 8px}th{cursor:pointer;"
        "background:#eee}td[data-v]{text-align:right}</style></head><body>",
        "<h1>Leaderboard</h1>",
        f"<p>{res['n_episodes']} paired episodes per cell, seed {res['seed']}, gain "
        f"policies {escape(', '.join(res.get('policies_built', ['default'])))}. Score: "
        "geometric mean over cells of the geometric mean over the cell's coordinates of the "
        f"median {escape(res['metric'])} of the coordinate relative to "
        f"{escape(res['reference'])} (dimensionless); flagged cells "
        "(diverged, saturated) are counted, not scored. Click a header to sort.</p>",
        f"<p>{escape(_policy_text(res).replace('**', '').replace('`', ''))}</p>",
        *([f'<img src="{escape(res["figure"])}" alt="score with its 95 % CI per law">']
          if res.get("figure") else []),
        _table("ranking", ["policy", "rank", "law", "score", "95 % CI", "cells scored", "diverged",
                           "saturated"], ranking),
        "<h2>Cells</h2>",
        _table("cells", ["policy", "robot", "condition", "law", "coordinate", "unit", "status",
                         "median", "95 % CI", "n", "runs"], cells),
        f"<script>{SORT_JS}</script>", "</body></html>", ""])
