"""The robustness study in the report: the claims table's column, its paragraph, its section.

From the robustness summary (``results/robustness/summary.json``, :mod:`bench.mc.claims`)
and the nominal claims (``claims.json``): per claim a cell "robust / fragile / —" with, per
check, the label, the share of episodes where it holds with its Clopper–Pearson interval, and
the number of episodes; a paragraph stating the perturbation set and the rule
(:mod:`bench.evaluation.robustness`); a section with the Monte Carlo figures
(:func:`bench.reporting.mc_robustness_figures.robustness_figures`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

#: the heading of the report's robustness section, and its anchor (report.py's ``slug``)
TITLE = "Robustness (Monte Carlo)"
ANCHOR = "robustness-monte-carlo"


def _by_id(summary: Mapping[str, Any] | None) -> dict[str, Mapping[str, Any]]:
    return {cl["id"]: cl for cl in (summary or {}).get("claims", [])}


def check_text(c: Mapping[str, Any], nominal: bool | None = None) -> str:
    """One check's robustness in a cell: ``robust, holds: 12/12 [0.74, 1]`` (the share held
    and its 95 % interval); ``—`` when not evaluated; ``≠ nominal`` when a robust check falls
    on the other side than the nominal run's verdict."""
    if c["label"] == "not evaluated":
        return "—"
    lab = c["label"] + (f", {c['side']}" if c.get("side") else "")
    if c.get("side") and nominal is not None and (c["side"] == "holds") != nominal:
        lab += " (≠ nominal)"
    ci = ("" if c["share_ci_low"] is None else
          f" [{c['share_ci_low']:.2f}, {c['share_ci_high']:.2f}]")
    extra = f", {c['n_unmeasured']} unmeasured" if c["n_unmeasured"] else ""
    return f"{lab}: {c['held']}/{c['n']}{ci}{extra}"


def cell(summary: Mapping[str, Any] | None, claim: Mapping[str, Any]) -> str:
    """The robustness cell of a claim of the claims table (``—``: not in the study); its
    lines follow the claim's checks, as the *measured* column's do."""
    rob = _by_id(summary).get(claim["id"])
    if rob is None:
        return "—"
    head = "—" if rob["label"] == "not evaluated" else f"**{rob['label']}**"
    nominal = [c.get("holds") for c in claim["checks"]]
    lines = [check_text(c, nominal[c["index"]] if c["index"] < len(nominal) else None)
             for c in rob["checks"]]
    return "<br>".join([f"{head} (N = {rob['n']})", *lines])


def _specs(summary: Mapping[str, Any]) -> str:
    return "; ".join(f"{name}: " + ", ".join(f"`{s}`" for s in specs)
                     for name, specs in summary.get("perturb", {}).items())


def paragraph(summary: Mapping[str, Any]) -> list[str]:
    """The paragraph under the claims table: the perturbation set and the rule."""
    n, seed = summary["episodes"], summary["seed"]
    return [
        f"**Robustness** (column *robustness*, section [{TITLE}](#{ANCHOR})): the runs "
        f"of each claim are rerun in N = {n} episodes; episode i draws the perturbations from "
        f"SeedSequence([{seed}, i]) and applies the same draw to every run of the claim "
        f"(paired). {summary.get('note', '').strip()} The sets (`bench/data/robustness.toml`): "
        f"{_specs(summary)}. A check is *robust* when the 95 % bootstrap interval of its "
        "median value lies entirely on one side of its threshold (for a *between* rule: "
        "entirely inside or entirely outside), so its verdict does not flip under the "
        "perturbations, and *fragile* otherwise; *k/N [lo, hi]* is the share of episodes in "
        "which it holds with its 95 % Clopper–Pearson interval (an episode where it cannot be "
        "measured, e.g. a diverged run, counts as not holding, and is counted). A claim is "
        "robust when every measured check is. Checks of kind *study* read a whole study's "
        "result and are not evaluated over MC (—). `make bench-mc` runs N = 200.", ""]


def _coordinate(col: str) -> str:
    """``rms_error_after_1s[phi]`` -> ``phi``."""
    return col.split("[", 1)[1].rstrip("]") if "[" in col else col


def _num(x: Any) -> str:
    return "—" if x is None else f"{x:.4g}"


def case_lines(case: str, info: Mapping[str, Any]) -> tuple[list[str], list[str]]:
    """A case's rows of the section's two tables: per controller and coordinate the median
    [5 %, 95 %] with its unit; per pair and coordinate the median paired ratio with its CI
    beside the Wilcoxon p, and the pair's geometric mean of the ratios over the coordinates
    (dimensionless)."""
    cols, units = info.get("metrics", []), info.get("units", {})
    per, pairs = info["stats"]["controllers"], info["stats"].get("pairs", {})
    dist = []
    for c in info["controllers"]:
        for col in cols:
            s = per[c].get(col, {})
            vals = " | ".join(_num(s.get(k)) for k in ("median", "q05", "q95"))
            dist.append(f"| {case} | {c} | {_coordinate(col)} | {units.get(col) or '—'} | "
                        f"{vals} | {s.get('n_diverged', 0)} |")
    eff = []
    for p, st in pairs.items():
        for col in cols:
            s = st.get(col, {})
            ci = ("" if s.get("ratio_ci_low") is None else
                  f" [{s['ratio_ci_low']:.3g}, {s['ratio_ci_high']:.3g}]")
            eff.append(f"| {case} | {p} | {_coordinate(col)} | "
                       f"{_num(s.get('median_ratio'))}{ci} | {_num(s.get('wilcoxon_p'))} | "
                       f"{s.get('n', 0)} |")
        g = info.get("ratio_geomean", {}).get(p)
        eff.append(f"| {case} | {p} | all (geometric mean) | {_num(g)} | — | — |")
    return dist, eff


def section(summary: Mapping[str, Any], figs: Sequence[Mapping[str, Any]]) -> list[str]:
    """The report's robustness section: what was run, per case the controllers' statistics
    per coordinate with their units, the pairs' effect sizes, the figures."""
    out = ["", f"## {TITLE}", "",
           f"{summary['episodes']} perturbed episodes per run (seed {summary['seed']}); "
           f"{summary['computed']} runs computed, {summary['reused']} reused from "
           "`robustness/runs.parquet`. Per case and coordinate: the RMS error t ≥ 1 s in the "
           "coordinate's unit (median [5 %, 95 %] over the episodes; diverged episodes "
           "counted, not averaged). Coordinates of different units are never summed.",
           "", "| case | controller | coordinate | unit | median | 5 % | 95 % | diverged |",
           "|---|---|---|---|---|---|---|---|"]
    effects: list[str] = []
    for case, info in summary.get("cases", {}).items():
        dist, eff = case_lines(case, info)
        out += dist
        effects += eff
    if effects:
        out += ["", "Per pair a − b and coordinate: the median over the episodes of the paired "
                "ratio a / b of the RMS error t ≥ 1 s with its 95 % bootstrap CI (the effect "
                "size, unit-free) beside the Wilcoxon signed-rank p of the differences; *all* "
                "is the geometric mean of the coordinates' median ratios, a dimensionless "
                "summary that weighs every coordinate alike whatever its unit.",
                "", "| case | pair | coordinate | median ratio [95 % CI] | Wilcoxon p | n |",
                "|---|---|---|---|---|---|", *effects]
    out.append("")
    for f in figs:
        out += [f"**{f['caption']}**", "", f"![{f['caption']}]({f['file']})", ""]
    return out
