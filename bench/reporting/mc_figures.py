"""Figures of Monte Carlo studies (python-control style: ``ax=``, the figure returned).

For a study folder of ``python -m bench mc`` (``episodes.parquet`` + ``summary.json``,
:mod:`bench.mc.study`), or a case of the robustness study (:mod:`bench.mc.claims`), from the
rows (one per episode and controller) and the summary's statistics:

- :func:`plot_distribution`: a metric's distribution per controller (box, the episodes as
  points; diverged episodes counted in the tick label, never drawn as a value);
- :func:`plot_paired`: the paired differences per pair of controllers (episodes as points)
  with the mean and its bootstrap CI from ``summary.json``;
- :func:`plot_vs_draws`: the metric against each drawn perturbation, one panel per drawn
  column, a scatter per controller;
- :func:`plot_check_values`: for the robustness study, each check's value over the episodes
  against its threshold(s), one panel per claim.

Labels and units come from :data:`METRIC_LABELS`, :data:`DRAW_LABELS` and
:data:`bench.reporting.style.LABELS`; controller names and colours from
:mod:`bench.reporting.style` (``docs/figures.md``), as in every other figure.
:func:`write_study_figures` writes ``DIR/figures/{distribution,paired,draws}.png``;
:func:`robustness_figures` the report's ``figures/mc_*.png``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bench.mc.study import TOTAL
from bench.reporting.plots import save_figure
from bench.reporting.style import LABELS, display_name, line_style

#: metric column -> axis label with unit (a ``name[coord]`` column: the name's label and the
#: coordinate's, see :func:`metric_label`)
METRIC_LABELS = {
    TOTAL: "RMS error t ≥ 1 s (RSS of coord.) [m, rad]",
    "rms_error": "RMS error",
    "max_error": "max |error|",
    "rms_error_after_1s": "RMS error t ≥ 1 s",
    "rms_error_first_0p5s": "RMS error t < 0.5 s",
    "rms_error_after_0p5s": "RMS error t ≥ 0.5 s",
    "rms_effort": "RMS effort",
    "theta_hat_final": r"$\hat\theta$ at the end",
    "theta_fluct": r"std of $\hat\theta$ over the last second",
    "J_e": r"$J_e = \sum_{t \geq 2\,s} e^T e$ [m², rad²]",
}
#: drawn key -> axis label with unit (a ``key[j]`` column adds "entry j")
DRAW_LABELS = {
    "theta0_fraction": r"initial estimates $\hat\theta(0)/\theta$ [1]",
    "plant.mass": "plant mass scale [1]",
    "plant.inertia": "plant inertia scale [1]",
    "plant.friction": "plant Coulomb friction scale [1]",
    "plant.damping": "plant damping scale [1]",
    "plant.stiffness": "plant spring stiffness scale [1]",
    "plant.armature": "plant rotor inertia scale [1]",
    "plant.payload": "plant payload [kg]",
    "puma560.payload": "payload [kg]",
    "encoder.noise": "encoder noise std [m or rad]",
    "encoder_noise": "encoder noise std [m or rad]",
    "xy_table.harmonic_friction": "harmonic friction amplitude a [1]",
    "gamma_inv": r"adaptation gain $\Gamma^{-1}$",
    "omega0": r"design $\omega_0$ [rad/s]",
}
#: the robustness study's check values on a log axis when all are positive and they span more
#: than this factor
LOG_SPAN = 20.0


def _split(col: str) -> tuple[str, str]:
    m = re.fullmatch(r"(.+)\[(.+)\]", col)
    return (m.group(1), m.group(2)) if m else (col, "")


def _column_label(col: str, labels: dict[str, str], suffix: Callable[[str], str]) -> str:
    """A column's label from ``labels`` (whole column, else its name plus ``suffix(index)``)."""
    if col in labels:
        return labels[col]
    name, index = _split(col)
    base = labels.get(name, name)
    return base + suffix(index) if index else base


def metric_label(col: str) -> str:
    """The axis label of a metric column (``rms_error[phi]``: "RMS error: angle error ... [rad]")."""
    return _column_label(col, METRIC_LABELS, lambda c: f": {LABELS.get(c, c)}")


def draw_label(col: str) -> str:
    """The axis label of a drawn column (``plant.mass[1]``: "plant mass scale [1], entry 1")."""
    return _column_label(col, DRAW_LABELS, lambda e: f", entry {e}")


def _pretty(c: str) -> str:
    return display_name(c)


def _colour(c: str) -> str | None:
    return line_style(c)[0]


def _value(r: Mapping[str, Any], metric: str) -> float | None:
    """A row's metric (None when the episode diverged or the value is missing)."""
    if r.get("diverged"):
        return None
    v = r.get(metric)
    return None if v is None or not math.isfinite(float(v)) else float(v)


def _controllers(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str] | None) -> list[str]:
    return list(controllers) if controllers else list(dict.fromkeys(r["controller"] for r in rows))


def _jitter(n: int, width: float = 0.12, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-width, width, n)


def plot_distribution(rows: Sequence[Mapping[str, Any]], metric: str = TOTAL, *,
                      controllers: Sequence[str] | None = None, ax: Any = None) -> Any:
    """A metric's distribution per controller: a box per controller over the episodes that
    ran their course, each episode a point; the tick label counts the episodes and the
    diverged ones. Returns the figure."""
    own = ax is None
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.6))
    fig = ax.figure
    ctrls = _controllers(rows, controllers)
    data, ticks = [], []
    for c in ctrls:
        mine = [r for r in rows if r["controller"] == c]
        vals = [v for v in (_value(r, metric) for r in mine) if v is not None]
        n_div = sum(1 for r in mine if r.get("diverged"))
        data.append(vals)
        ticks.append(f"{_pretty(c)}\n(n = {len(vals)}" + (f", {n_div} diverged)" if n_div else ")"))
    pos = np.arange(1, len(ctrls) + 1)
    filled = [(p, d) for p, d in zip(pos, data, strict=True) if d]
    if filled:
        ax.boxplot([d for _, d in filled], positions=[p for p, _ in filled], widths=0.5,
                   showfliers=False)
    for p, d, c in zip(pos, data, ctrls, strict=True):
        ax.plot(p + _jitter(len(d)), d, "o", ms=3, alpha=0.6, color=_colour(c))
    ax.set_xticks(pos, ticks, fontsize=8)
    ax.set_xlim(0.4, len(ctrls) + 0.6)
    ax.set_xlabel("controller")
    ax.set_ylabel(metric_label(metric), fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    if own:
        fig.tight_layout()
    return fig


def plot_paired(rows: Sequence[Mapping[str, Any]], pairs: Mapping[str, Any],
                metric: str = TOTAL, *, ax: Any = None) -> Any:
    """The paired differences a − b per pair ``"a - b"`` of ``pairs`` (``summary.json``'s
    ``stats.pairs``): the episodes where both ran their course as points, the mean with its
    bootstrap CI (from ``pairs``) as an error bar, zero as a line. Returns the figure."""
    own = ax is None
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.6))
    fig = ax.figure
    by: dict[str, dict[int, Mapping[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["controller"], {})[int(r["episode"])] = r
    ticks = []
    for k, (name, st) in enumerate(pairs.items(), start=1):
        a, b = name.split(" - ")
        eps = sorted(set(by.get(a, {})) & set(by.get(b, {})))
        d = [va - vb for i in eps
             if (va := _value(by[a][i], metric)) is not None
             and (vb := _value(by[b][i], metric)) is not None]
        ax.plot(k + _jitter(len(d)), d, "o", ms=3, alpha=0.5, color="0.4")
        s = st.get(metric, {}) if isinstance(st, Mapping) else {}
        mean, lo, hi = s.get("mean_diff"), s.get("ci_low"), s.get("ci_high")
        if mean is not None:
            err = None if lo is None or hi is None else [[mean - lo], [hi - mean]]
            ax.errorbar([k + 0.3], [mean], yerr=err, fmt="s", color="k", capsize=4, ms=5,
                        label="mean, 95 % bootstrap CI" if k == 1 else None)
        p = s.get("wilcoxon_p")
        ticks.append(f"{_pretty(a)} − {_pretty(b)}\n(n = {len(d)}"
                     + (f", p = {p:.2g})" if p is not None else ")"))
    ax.axhline(0.0, color="k", lw=0.7)
    ax.set_xticks(np.arange(1, len(ticks) + 1), ticks, fontsize=8)
    ax.set_xlim(0.4, len(ticks) + 0.8)
    ax.set_xlabel("pair of controllers (Wilcoxon signed-rank p)")
    ax.set_ylabel(f"paired difference of\n{metric_label(metric)}", fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    if own:
        fig.tight_layout()
    return fig


def draw_columns(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> list[str]:
    """The columns of the drawn ``keys`` (``key`` or ``key[j]``) that vary over the rows."""
    cols: list[str] = []
    for k in keys:
        pat = re.compile(re.escape(k) + r"(\[\d+\])?")
        for c in dict.fromkeys(c for r in rows for c in r):
            if pat.fullmatch(c) and c not in cols:
                vals = {r.get(c) for r in rows if isinstance(r.get(c), int | float)}
                if len(vals) > 1:
                    cols.append(c)
    return cols


def plot_vs_draws(rows: Sequence[Mapping[str, Any]], columns: Sequence[str],
                  metric: str = TOTAL, *, controllers: Sequence[str] | None = None,
                  ax: Any = None) -> Any:
    """The metric against each drawn column, one panel per column (``ax``: as many axes, or
    None for a grid of three or four columns), a scatter per controller. Returns the
    figure."""
    n = max(1, len(columns))
    own = ax is None
    if ax is None:
        ncol = min(3 if n <= 9 else 4, n)
        nrow = math.ceil(n / ncol)
        fig, grid = plt.subplots(nrow, ncol, figsize=(2.8 * ncol, 2.2 * nrow + 0.4),
                                 sharey=True, squeeze=False)
        axes = list(grid.ravel())
        for extra in axes[n:]:
            extra.set_visible(False)
    else:
        axes = list(np.atleast_1d(ax))
    fig = axes[0].figure
    ctrls = _controllers(rows, controllers)
    for a, col in zip(axes, columns, strict=False):
        for c in ctrls:
            pts = [(float(r[col]), v) for r in rows if r["controller"] == c
                   and isinstance(r.get(col), int | float) and (v := _value(r, metric)) is not None]
            if pts:
                x, y = zip(*pts, strict=True)
                a.plot(x, y, "o", ms=3, alpha=0.7, color=_colour(c), label=_pretty(c))
        a.set_xlabel(draw_label(col), fontsize=8)
        a.grid(alpha=0.3)
        a.tick_params(labelsize=7)
    for a in axes[:n]:
        if a.get_subplotspec() is None or a.get_subplotspec().is_first_col():
            a.set_ylabel(metric_label(metric), fontsize=7)
    if columns and axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=7)
    if own:  # fixed margins [in]: tight_layout would draw the whole grid once more
        w, h = fig.get_size_inches()
        fig.subplots_adjust(left=0.75 / w, right=1 - 0.1 / w, bottom=0.5 / h, top=1 - 0.4 / h,
                            hspace=0.55 / 1.6, wspace=0.12)
    return fig


def load_study(folder: str | Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The rows of ``episodes.parquet`` and the parsed ``summary.json`` of a study folder."""
    import pyarrow.parquet as pq

    folder = Path(folder)
    rows = pq.read_table(folder / "episodes.parquet").to_pylist()
    return rows, json.loads((folder / "summary.json").read_text())


def _draw_keys(perturbations: Sequence[str]) -> list[str]:
    return [p.split("=", 1)[0].strip() for p in perturbations]


def write_study_figures(folder: str | Path, metric: str = TOTAL) -> list[Path]:
    """Write ``folder/figures/{distribution,paired,draws}.png`` of a ``python -m bench mc``
    study (paired: with two or more controllers; draws: when a drawn value varies)."""
    folder = Path(folder)
    rows, summary = load_study(folder)
    ctrls = list(summary["controllers"])
    title = f"{summary['scenario']}: {summary['n_episodes']} episodes (seed {summary['seed']})"
    out = []
    figs = {"distribution": plot_distribution(rows, metric, controllers=ctrls)}
    pairs = summary["stats"].get("pairs", {})
    if pairs:
        figs["paired"] = plot_paired(rows, pairs, metric)
    cols = draw_columns(rows, _draw_keys(summary.get("perturbations", [])))
    if cols:
        figs["draws"] = plot_vs_draws(rows, cols, metric, controllers=ctrls)
    for name, fig in figs.items():
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        path = folder / "figures" / f"{name}.png"
        save_figure(fig, path)
        out.append(path)
    return out


# =================================================================================================
# the robustness study (bench.mc.claims)
# =================================================================================================
def _rule(c: Mapping[str, Any]) -> str:
    return (f"in [{c['lo']:g}, {c['hi']:g}]" if c["op"] == "between" else f"{c['op']} {c['lo']:g}")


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
        _, ax = plt.subplots(figsize=(6.4, 0.9 + 0.45 * len(claim["checks"])))
    fig = ax.figure
    checks = measured_checks(claim)
    allv: list[float] = []
    ticks = []
    for k, c in enumerate(checks):
        y = len(checks) - k
        v = [float(t["value"]) for t in tidy if t["claim"] == claim["id"]
             and t["check"] == c["index"] and t["measured"] and math.isfinite(t["value"])]
        allv += v + [c["lo"]] + ([c["hi"]] if c.get("hi") is not None else [])
        ax.plot(v, y + _jitter(len(v), 0.1), "o", ms=3, alpha=0.5,
                color="C0" if c["label"] == "robust" else "C3")
        if c["median"] is not None and c["median_ci_low"] is not None:
            m, lo, hi = c["median"], c["median_ci_low"], c["median_ci_high"]
            ax.errorbar([m], [y + 0.3], xerr=[[m - lo], [hi - m]], fmt="s", color="k",
                        ms=4, capsize=3)
        for t in (c["lo"], c.get("hi")):
            if t is not None:
                ax.plot([t, t], [y - 0.35, y + 0.35], "-", color="r", lw=1.5)
        lab = c["label"] + (f", {c['side']}" if c.get("side") else "")
        ticks.append(f"{c['index'] + 1}: {lab} ({c['held']}/{c['n']} hold, {_rule(c)})")
    ax.set_yticks(np.arange(len(checks), 0, -1), ticks, fontsize=7)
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
    ``summary["figures"]`` its distribution and paired differences
    (``figures/mc_<case>.png``) and its metric against the draws
    (``figures/mc_<case>_draws.png``). Returns ``[{file, caption}]``."""
    import pyarrow.parquet as pq

    out: list[dict[str, str]] = []
    n = summary["episodes"]
    claims = [cl for cl in summary["claims"] if measured_checks(cl)]
    if claims:
        tidy = pq.read_table(folder / sub / "checks.parquet").to_pylist()
        heights = [0.9 + 0.42 * len(measured_checks(cl)) for cl in claims]
        width, total = 7.5, sum(heights)
        fig, axes = plt.subplots(len(claims), 1, figsize=(width, total), squeeze=False,
                                 gridspec_kw={"height_ratios": heights})
        for a, cl in zip(axes[:, 0], claims, strict=True):
            plot_check_values(tidy, cl, ax=a)
        gap = 0.8  # [in] between panels: a title and an axis label (fixed: no tight_layout)
        avg = (total - 0.7 - gap * (len(claims) - 1)) / len(claims)
        fig.subplots_adjust(left=2.4 / width, right=1 - 0.15 / width, top=1 - 0.3 / total,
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
        info = cases[case]
        crow = [r for r in rows if r["group"] == info["group"] and r["run_id"] in info["runs"]
                and r["episode"] < n]
        ctrls, slug = info["controllers"], re.sub(r"[^\w.-]", "_", case)
        pairs = info["stats"].get("pairs", {})
        fig, axes = plt.subplots(1, 2 if pairs else 1, figsize=(10.0 if pairs else 6.4, 3.8),
                                 squeeze=False)
        plot_distribution(crow, controllers=ctrls, ax=axes[0, 0])
        if pairs:
            plot_paired(crow, pairs, ax=axes[0, 1])
        fig.suptitle(f"{case}: {n} perturbed episodes", fontsize=9)
        fig.tight_layout()
        save_figure(fig, folder / "figures" / f"mc_{slug}.png")
        out.append({"file": f"figures/mc_{slug}.png",
                    "caption": f"{case}: RMS error t ≥ 1 s over {n} perturbed episodes per "
                               "controller, and the paired differences (mean, 95 % bootstrap "
                               "CI, Wilcoxon p)"})
        cols = draw_columns(crow, info["perturbations"])
        if cols:
            fig = plot_vs_draws(crow, cols, controllers=ctrls)
            fig.suptitle(f"{case}: RMS error t ≥ 1 s against each drawn value", fontsize=9)
            save_figure(fig, folder / "figures" / f"mc_{slug}_draws.png")
            out.append({"file": f"figures/mc_{slug}_draws.png",
                        "caption": f"{case}: RMS error t ≥ 1 s against each drawn "
                                   "perturbation, per controller"})
    return out
