"""The report's figures, rebuilt from stored runs (numbers and captions of the seed)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.plots import PRETTY, SWEEP_STYLES, Line, desired_xy_figure, plot_quantity, save_figure
from bench.results import load_run
from bench.suite import sweep_run_id


@dataclass(frozen=True)
class FigureSpec:
    """One figure: its number, caption, quantity and lines."""

    number: str
    caption: str
    quantity: str
    lines: tuple[Line, ...]
    scenario: str = ""


def _quantities(n_coords: int, n_theta: int) -> list[str]:
    return [f"error:{i}" for i in range(n_coords)] + [f"theta:{i}" for i in range(n_theta)]


def _caption(q: str, coords: list[str], thetas: list[str], what: str) -> str:
    kind, _, i = q.partition(":")
    name = coords[int(i)] if kind == "error" else thetas[int(i)]
    nice = {"r": "Radius error", "phi": "Angle error", "x": "Error x-direction",
            "y": "Error y-direction", "x_motor": "Error x-motor", "y_motor": "Error y-motor"}
    base = nice.get(name, name) if kind == "error" else f"Estimate θ{name[-1]}"
    return f"{base} {what}"


def figure_specs(rows: list[dict[str, Any]]) -> list[FigureSpec]:
    """Figure specifications from the scenario and sweep registries and the runs present."""
    from bench.scenarios import SCENARIOS, SWEEPS

    have = {r["run_id"]: r for r in rows}
    specs: list[FigureSpec] = []
    for sc in SCENARIOS.values():
        pair = [c for c in ("kelly", "slotine_li") if f"{sc.name}__{c}" in have]
        if not sc.figures or not pair:
            continue
        r0 = have[f"{sc.name}__{pair[0]}"]
        qs = _quantities(len(r0["coords"]), len(r0["theta_names"]))
        for num, q in zip(sc.figures, qs, strict=False):
            lines = tuple(Line(f"{sc.name}__{c}", PRETTY[c]) for c in pair)
            specs.append(FigureSpec(num, _caption(q, r0["coords"], r0["theta_names"],
                                                  f"— {sc.name}"), q, lines, sc.name))
    for sw in SWEEPS.values():
        c = sw.controllers[0]
        ids = [(sweep_run_id(sw.name, sw.key, v, c), v) for v in sw.values]
        ids = [(rid, v) for rid, v in ids if rid in have]
        if not ids:
            continue
        r0 = have[ids[0][0]]
        qs = _quantities(len(r0["coords"]), len(r0["theta_names"]))
        if len(ids) == 1:  # a single value: the pair comparison (e.g. B.26-B.32)
            lines = tuple(
                Line(k, PRETTY[have[k]["controller"]]) for k in have
                if k.startswith(f"{sw.name}__")
            )
        else:
            lines = tuple(Line(rid, f"{sw.key} = {v}", SWEEP_STYLES[i % 4])
                          for i, (rid, v) in enumerate(ids))
        for num, q in zip(sw.figures, qs, strict=False):
            specs.append(FigureSpec(num, _caption(q, r0["coords"], r0["theta_names"],
                                                  f"for varying {sw.key} ({PRETTY[c]}, {sw.scenario})"
                                                  if len(ids) > 1 else f"— {sw.scenario}"),
                                    q, lines, sw.scenario))
    return specs


def make_figures(folder: Path, rows: list[dict[str, Any]], quiet: bool = False) -> list[dict]:
    """Render every figure; return ``[{number, caption, file}]`` in report order."""
    figdir = folder / "figures"
    cache: dict[str, dict[str, Any]] = {}

    def data(rid: str) -> dict[str, Any]:
        if rid not in cache:
            cache[rid] = load_run(folder / "runs" / f"{rid}.npz")
        return cache[rid]

    out = []
    ids = {r["run_id"] for r in rows}
    if "rt-equivalent__kelly" in ids:  # Fig. 3.2-3.4: the desired trajectory
        d = data("rt-equivalent__kelly")
        for num, i, cap in (("3.2", 0, "Desired radius"), ("3.3", 1, "Desired angle")):
            fig = plot_quantity([(d, Line("", "desired", "-"))], f"desired:{i}")
            save_figure(fig, figdir / f"fig_{num}.png")
            out.append({"number": num, "caption": cap, "file": f"figures/fig_{num}.png"})
        save_figure(desired_xy_figure(d["t"], d["report_desired"]), figdir / "fig_3.4.png")
        out.append({"number": "3.4", "caption": "Desired x- and y-coordinates",
                    "file": "figures/fig_3.4.png"})
    for spec in figure_specs(rows):
        runs = [(data(ln.run), ln) for ln in spec.lines]
        fig = plot_quantity(runs, spec.quantity)
        fig.axes[0].set_title(f"Fig. {spec.number}: {spec.caption}", fontsize=9)
        save_figure(fig, figdir / f"fig_{spec.number}.png")
        out.append({"number": spec.number, "caption": spec.caption,
                    "file": f"figures/fig_{spec.number}.png", "scenario": spec.scenario})
    return out
