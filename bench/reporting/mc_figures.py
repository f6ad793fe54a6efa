"""Figures of Monte Carlo studies (python-control style: ``ax=``, the figure returned).

For a study folder of ``python -m bench mc`` (``episodes.parquet`` + ``summary.json``,
:mod:`bench.mc.study`), or a case of the robustness study (:mod:`bench.mc.claims`), from the
rows (one per episode and controller) and the summary's statistics:

- :func:`plot_distribution`: a metric's distribution per controller (box, the episodes as
  points; diverged episodes counted in the tick label, never drawn as a value);
- :func:`plot_paired`: the paired differences per pair of controllers (episodes as points)
  with the mean and its bootstrap CI from ``summary.json``;
- :func:`plot_vs_draws`: the metric against each drawn perturbation, one panel per drawn
  column, a scatter per controller.

Every figure shows one metric column, one coordinate in its own unit (a study has no column
that sums over coordinates, :mod:`bench.mc.columns`). Labels and units come from
:data:`METRIC_LABELS`, :data:`DRAW_LABELS` and
:data:`bench.reporting.style.LABELS`; controller names and colours from
:mod:`bench.reporting.style` (``docs/figures.md``), as in every other figure.
:func:`write_study_figures` writes ``DIR/figures/{distribution,paired,draws}.png``; the
robustness study's own figures (its checks against their thresholds, the report's
``figures/mc_*.png``) are :mod:`bench.reporting.mc_robustness_figures`.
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

from bench.reporting.plots import save_figure
from bench.reporting.style import LABELS, display_name, line_style

#: metric column -> axis label with unit (a ``name[coord]`` column: the name's label and the
#: coordinate's, see :func:`metric_label`)
METRIC_LABELS = {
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


def metric_label(col: str, unit: str | None = None) -> str:
    """The axis label of a metric column (``rms_error[phi]``: "RMS error: angle error ... [rad]");
    ``unit`` (``summary.json``'s) is added as ``[unit]`` to a label that has none
    (``rms_error[q1]`` of an arm: "RMS error: q1 [rad]")."""
    lab = _column_label(col, METRIC_LABELS, lambda c: f": {LABELS.get(c, c)}")
    return lab if not unit or lab.endswith("]") else f"{lab} [{unit}]"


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


def jitter(n: int, width: float = 0.12, seed: int = 0) -> np.ndarray:
    """``n`` seeded offsets, uniform in [−``width``, ``width``], that spread points drawn at
    one position."""
    return np.random.default_rng(seed).uniform(-width, width, n)


def plot_distribution(rows: Sequence[Mapping[str, Any]], metric: str, *,
                      controllers: Sequence[str] | None = None, ax: Any = None,
                      unit: str | None = None) -> Any:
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
        ax.plot(p + jitter(len(d)), d, "o", ms=3, alpha=0.6, color=_colour(c))
    ax.set_xticks(pos, ticks, fontsize=8)
    ax.set_xlim(0.4, len(ctrls) + 0.6)
    ax.set_xlabel("controller")
    ax.set_ylabel(metric_label(metric, unit), fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    if own:
        fig.tight_layout()
    return fig


def plot_paired(rows: Sequence[Mapping[str, Any]], pairs: Mapping[str, Any],
                metric: str, *, ax: Any = None, unit: str | None = None) -> Any:
    """The paired differences a − b per pair ``"a - b"`` of ``pairs`` (``summary.json``'s
    ``stats.pairs``): the episodes where both ran their course as points, the mean with its
    bootstrap CI (from ``pairs``) as an error bar, zero as a line; under each pair its
    Wilcoxon p and, where the summary has it, the median paired ratio (the effect size,
    :mod:`bench.mc.stats`). Returns the figure."""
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
        ax.plot(k + jitter(len(d)), d, "o", ms=3, alpha=0.5, color="0.4")
        s = st.get(metric, {}) if isinstance(st, Mapping) else {}
        mean, lo, hi = s.get("mean_diff"), s.get("ci_low"), s.get("ci_high")
        if mean is not None:
            err = None if lo is None or hi is None else [[mean - lo], [hi - mean]]
            ax.errorbar([k + 0.3], [mean], yerr=err, fmt="s", color="k", capsize=4, ms=5,
                        label="mean, 95 % bootstrap CI" if k == 1 else None)
        p, ratio = s.get("wilcoxon_p"), s.get("median_ratio")
        ticks.append(f"{_pretty(a)} − {_pretty(b)}\n(n = {len(d)}"
                     + (f", p = {p:.2g}" if p is not None else "")
                     + (f"; median {_pretty(a)} / {_pretty(b)} = {ratio:.3g})"
                        if ratio is not None else ")"))
    ax.axhline(0.0, color="k", lw=0.7)
    ax.set_xticks(np.arange(1, len(ticks) + 1), ticks, fontsize=8)
    ax.set_xlim(0.4, len(ticks) + 0.8)
    ax.set_xlabel("pair of controllers (Wilcoxon signed-rank p)")
    ax.set_ylabel(f"paired difference of\n{metric_label(metric, unit)}", fontsize=8)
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
                  metric: str, *, controllers: Sequence[str] | None = None,
                  ax: Any = None, unit: str | None = None) -> Any:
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
            a.set_ylabel(metric_label(metric, unit), fontsize=7)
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


def write_study_figures(folder: str | Path, metric: str | None = None) -> list[Path]:
    """Write ``folder/figures/{distribution,paired,draws}.png`` of a ``python -m bench mc``
    study (paired: with two or more controllers; draws: when a drawn value varies) for one
    metric column (default: the study's first, ``summary.json``'s ``metrics[0]``)."""
    folder = Path(folder)
    rows, summary = load_study(folder)
    metric = summary["metrics"][0] if metric is None else metric
    unit = summary.get("column_units", {}).get(metric)
    ctrls = list(summary["controllers"])
    title = f"{summary['scenario']}: {summary['n_episodes']} episodes (seed {summary['seed']})"
    out = []
    figs = {"distribution": plot_distribution(rows, metric, controllers=ctrls, unit=unit)}
    pairs = summary["stats"].get("pairs", {})
    if pairs:
        figs["paired"] = plot_paired(rows, pairs, metric, unit=unit)
    cols = draw_columns(rows, _draw_keys(summary.get("perturbations", [])))
    if cols:
        figs["draws"] = plot_vs_draws(rows, cols, metric, controllers=ctrls, unit=unit)
    for name, fig in figs.items():
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        path = folder / "figures" / f"{name}.png"
        save_figure(fig, path)
        out.append(path)
    return out
