"""Figures of the robustness study (:mod:`bench.mc.claims`) in the report: each claim's checks
over the perturbed episodes against their thresholds (:func:`plot_check_values`), and per
case of the study the Monte Carlo figures of :mod:`bench.reporting.mc_figures` (distribution,
paired differences, the metric against the draws), one coordinate at a time in its own unit
(the RMS error t ≥ 1 s of ``r`` [m] and of ``phi`` [rad] on the RT robot, never their sum).
:func:`robustness_figures` writes the report's ``figures/mc_*.png``.
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bench.reporting.mc_figures import draw_columns, jitter, plot_distribution, plot_paired, plot_vs_draws
from bench.reporting.plots import save_figure

#: a row's label: the check's name on at most two lines of this many characters
NAME_WIDTH, NAME_LINES = 46, 2
#: the height of one check's row [in] (three lines of labels)
ROW_IN = 0.62
#: characters a figure's file name may not hold (replaced by "_")
_SAFE = re.compile(r"[^\w.-]")
#: the robustness study's check values on a log axis when all are positive and they span more
#: than this factor
LOG_SPAN = 20.0


def _rule(c: Mapping[str, Any]) -> str:
    return (f"in [{c['lo']:g}, {c['hi']:g}]" if c["op"] == "between" else f"{c['op']} {c['lo']:g}")


def row_label(c: Mapping[str, Any]) -> str:
    """A check's row: its number and name (the claims table's check text, wrapped), then
    its label, how many episodes it held in and its rule."""
    name = textwrap.wrap(str(c.get("text") or ""), NAME_WIDTH, max_lines=NAME_LINES,
                         placeholder=" …")
    lab = c["label"] + (f", {c['side']}" if c.get("side") else "")
    return "\n".join([f"{c['index'] + 1}: " + (name[0] if name else ""), *name[1:],
                      f"{lab} ({c['held']}/{c['n']} hold, {_rule(c)})"])


def measured_checks(claim: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """The checks of a robustness claim that were measured in some episode."""
    return [c for c in claim["checks"] if c["n_measured"]]


def plot_check_values(tidy: Sequence[Mapping[str, Any]], claim: Mapping[str, Any], *,
                      ax: Any = None) -> Any:
    """One claim's checks over the episodes: per check its measured values (points), the
    median with its bootstrap CI (error bar) and the threshold(s) (red ticks); a log axis
    when every value is positive and they span more than :data:`LOG_SPAN`. ``claim`` is a
    claim of the robustness summary. Returns the figure."""
    own = ax is None
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 0.9 + ROW_IN * len(claim["checks"])))
    fig = ax.figure
    checks = measured_checks(claim)
    allv: list[float] = []
    ticks = []
    for k, c in enumerate(checks):
        y = len(checks) - k
        v = [float(t["value"]) for t in tidy if t["claim"] == claim["id"]
             and t["check"] == c["index"] and t["measured"] and math.isfinite(t["value"])]
        allv += v + [c["lo"]] + ([c["hi"]] if c.get("hi") is not None else [])
        ax.plot(v, y + jitter(len(v), 0.1), "o", ms=3, alpha=0.5,
                color="C0" if c["label"] == "robust" else "C3")
        if c["median"] is not None and c["median_ci_low"] is not None:
            m, lo, hi = c["median"], c["median_ci_low"], c["median_ci_high"]
            ax.errorbar([m], [y + 0.3], xerr=[[m - lo], [hi - m]], fmt="s", color="k",
                        ms=4, capsize=3)
        for t in (c["lo"], c.get("hi")):
            if t is not None:
                ax.plot([t, t], [y - 0.35, y + 0.35], "-", color="r", lw=1.5)
        ticks.append(row_label(c))
    ax.set_yticks(np.arange(len(checks), 0, -1), ticks, fontsize=6.5)
    ax.set_ylim(0.4, len(checks) + 0.7)
    pos = [x for x in allv if x > 0]
    if pos and len(pos) == len(allv) and max(pos) / min(pos) > LOG_SPAN:
        ax.set_xscale("log")
    ax.set_xlabel("the check's value (its own quantity, see the claims table); red: threshold",
                  fontsize=7)
    ax.set_title(f"{claim['id']}: {claim['label']}", fontsize=9)
    ax.grid(alpha=0.3, axis="x")
    if own:
        fig.tight_layout()
    return fig


def robustness_figures(folder: Path, summary: Mapping[str, Any],
                       sub: str = "robustness") -> list[dict[str, str]]:
    """The report's robustness figures: the check values of every claim with a measured
    check, one panel per claim (``figures/mc_checks.png``), and for each case of
    ``summary["figures"]`` its figures per coordinate (:func:`case_figures`). Returns
    ``[{file, caption}]``."""
    import pyarrow.parquet as pq

    out: list[dict[str, str]] = []
    n = summary["episodes"]
    claims = [cl for cl in summary["claims"] if measured_checks(cl)]
    if claims:
        tidy = pq.read_table(folder / sub / "checks.parquet").to_pylist()
        heights = [0.9 + ROW_IN * len(measured_checks(cl)) for cl in claims]
        width, total = 8.5, sum(heights)
        fig, axes = plt.subplots(len(claims), 1, figsize=(width, total), squeeze=False,
                                 gridspec_kw={"height_ratios": heights})
        for a, cl in zip(axes[:, 0], claims, strict=True):
            plot_check_values(tidy, cl, ax=a)
        gap = 0.8  # [in] between panels: a title and an axis label (fixed: no tight_layout)
        avg = (total - 0.7 - gap * (len(claims) - 1)) / len(claims)
        fig.subplots_adjust(left=3.2 / width, right=1 - 0.15 / width, top=1 - 0.3 / total,
                            bottom=0.4 / total, hspace=gap / max(avg, 0.1))
        save_figure(fig, folder / "figures" / "mc_checks.png")
        out.append({"file": "figures/mc_checks.png",
                    "caption": f"The claims' checks over {n} perturbed episodes: values (blue: "
                               "a robust check, red: a fragile one), median with its 95 % "
                               "bootstrap CI (black), threshold (red ticks)"})
    cases = summary.get("cases", {})
    want = [c for c in summary.get("figures", []) if c in cases]
    rows = pq.read_table(folder / sub / "runs.parquet").to_pylist() if want else []
    for case in want:
        out += case_figures(folder, case, cases[case], rows, n)
    return out


def case_figures(folder: Path, case: str, info: Mapping[str, Any],
                 rows: Sequence[Mapping[str, Any]], n: int) -> list[dict[str, str]]:
    """A case's figures, one row of panels per coordinate (``info["metrics"]``: the RMS error
    t ≥ 1 s of each coordinate, in its own unit; never their sum): the distribution per
    controller and the paired differences (``figures/mc_<case>.png``), and per coordinate
    its metric against each drawn value (``figures/mc_<case>_draws_<coordinate>.png``: one
    figure each, as a case draws many values). Returns ``[{file, caption}]``."""
    crow = [r for r in rows if r["group"] == info["group"] and r["run_id"] in info["runs"]
            and r["episode"] < n]
    ctrls, slug = info["controllers"], _SAFE.sub("_", case)
    cols = list(info.get("metrics", []))
    if not cols:
        return []
    pairs = info["stats"].get("pairs", {})
    k = len(cols)
    fig, axes = plt.subplots(k, 2 if pairs else 1, figsize=(10.0 if pairs else 6.4, 3.4 * k),
                             squeeze=False)
    for j, col in enumerate(cols):
        unit = info.get("units", {}).get(col)
        plot_distribution(crow, col, controllers=ctrls, ax=axes[j, 0], unit=unit)
        if pairs:
            plot_paired(crow, pairs, col, ax=axes[j, 1], unit=unit)
    fig.suptitle(f"{case}: {n} perturbed episodes", fontsize=9)
    fig.tight_layout()
    save_figure(fig, folder / "figures" / f"mc_{slug}.png")
    out = [{"file": f"figures/mc_{slug}.png",
            "caption": f"{case}: RMS error t ≥ 1 s per coordinate (one row each, in its unit) "
                       f"over {n} perturbed episodes per controller, and the paired "
                       "differences (mean, 95 % bootstrap CI, Wilcoxon p, median paired "
                       "ratio)"}]
    draws = draw_columns(crow, info["perturbations"])
    for col in cols if draws else []:
        coord = col.split("[", 1)[1].rstrip("]") if "[" in col else col
        unit = info.get("units", {}).get(col) or "—"
        fig = plot_vs_draws(crow, draws, col, controllers=ctrls, unit=info["units"].get(col))
        fig.suptitle(f"{case}: RMS error t ≥ 1 s of {coord} [{unit}] against each drawn "
                     "value", fontsize=9)
        name = f"mc_{slug}_draws_{_SAFE.sub('_', coord)}.png"
        save_figure(fig, folder / "figures" / name)
        out.append({"file": f"figures/{name}",
                    "caption": f"{case}: RMS error t ≥ 1 s of {coord} [{unit}] against each "
                               "drawn perturbation, per controller"})
    return out
