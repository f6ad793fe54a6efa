"""The report's scenario tables: one row per controller of a scenario's own runs.

Columns (the metrics of :mod:`bench.evaluation.metrics`): RMS and max tracking error per
report coordinate, with the coordinates' units (the rows' ``units``, the robot's
``report_units``: m or rad) in the header; θ̂ at the end and its fluctuation (standard
deviation over the last second, raw and detrended, ``docs/claims_inventory.md`` §1.1) in θ's
own units; RMS effort in the controller's input units; the status. Numbers to 4 significant
digits (:mod:`bench.reporting.numbers`).

- A diverged run has no error metric: its errors, estimates and effort read ``—`` and its
  status ``diverged at t = … s (reason)`` (what it covered before diverging is not ranked).
- A run whose estimates are fixed — a law that does not adapt (``adaptive = False``:
  computed torque, PD) or a scenario with ``adapt = false`` — has no θ̂ fluctuation: ``—``
  (not the 1e-13 of rounding).
- More than :data:`MAX_PARAMS` parameters (the arms' 40+ base parameters): θ̂ is summarised by
  the largest scaled error max_i |θ̂_i − θ_i| / max(|θ_i|, ε), ε = 10⁻³ max_j |θ_j| (the arms
  study's scale, ``bench/studies/arms.py``: many true base parameters are 0), and the
  fluctuation by the largest scaled standard deviation, on the same scale.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from bench.reporting.numbers import DASH, seq, sig
from bench.reporting.text import md_table, status_text

#: more parameters than this: θ̂ and its fluctuation are summarised (one number each)
MAX_PARAMS = 6
#: more coordinates than this: a header names the first and last only
MAX_COORDS = 4


def fixed_estimates(row: Mapping[str, Any], adapt: bool = True) -> bool:
    """Whether the run's θ̂ never moves: its law does not adapt (the registry's
    ``adaptive``), or the run's configuration switched adaptation off (``adapt``)."""
    if not adapt:
        return True
    from controllers.registry import CONTROLLERS

    name = str(row["controller"])
    return name in CONTROLLERS and not CONTROLLERS[name].adaptive


def coords_header(label: str, coords: Sequence[str], units: Sequence[str]) -> str:
    """A per-coordinate column's header with units: ``RMS error [m] (x_motor, …, y)``, or
    ``RMS error (r [m], phi [rad])`` when the units differ."""
    if not coords:
        return label
    units = list(units) if len(units) == len(coords) else ["?"] * len(coords)
    names = list(coords) if len(coords) <= MAX_COORDS else [coords[0], "…", coords[-1]]
    if len(set(units)) == 1:
        return f"{label} [{units[0]}] ({', '.join(names)})"
    return f"{label} (" + ", ".join(f"{c} [{u}]" for c, u in zip(coords, units, strict=True)) + ")"


def scaled(values: Sequence[float | None], theta_true: Sequence[float | None]) -> float | None:
    """max_i |v_i| / max(|θ_i|, ε), ε = 10⁻³ max_j |θ_j| (None: a value or θ missing)."""
    if not values or any(v is None for v in values) or any(t is None for t in theta_true):
        return None
    t = np.abs(np.asarray(theta_true, dtype=float))
    if len(t) != len(values) or not t.any():
        return None
    scale = np.maximum(t, 1e-3 * t.max())
    return float(np.max(np.abs(np.asarray(values, dtype=float)) / scale))


def _errors(r: Mapping[str, Any], key: str) -> str:
    vals = r.get(key) or []
    return DASH if r["diverged"] or not vals else seq(vals)


def _theta(r: Mapping[str, Any]) -> str:
    th = r.get("theta_hat_final") or []
    if r["diverged"] or not th:
        return DASH
    if len(th) <= MAX_PARAMS:
        return seq(th)
    true = r.get("theta_true") or []
    err = None if len(true) != len(th) else scaled(
        [None if a is None or b is None else a - b for a, b in zip(th, true, strict=True)], true)
    return sig(err)


def _fluct(r: Mapping[str, Any], fixed: bool) -> str:
    raw, det = r.get("theta_fluct") or [], r.get("theta_fluct_detrended")
    if r["diverged"] or fixed or not raw:
        return DASH
    if len(raw) <= MAX_PARAMS:
        return seq(raw) + ("" if det is None else f" (detrended {seq(det)})")
    true = r.get("theta_true") or []
    out = sig(scaled(raw, true))
    return out + ("" if det is None else f" (detrended {sig(scaled(det, true))})")


def effort_header(rows: Sequence[Mapping[str, Any]]) -> str:
    """The effort column's header with the controller inputs' units: ``RMS effort [N, N m]``
    (one unit when all inputs share it; the generic text for runs stored without them)."""
    units = next((list(r["input_units"]) for r in rows if r.get("input_units")), [])
    if not units:
        return "RMS effort [controller input: N or N m]"
    shown = units if len(set(units)) > 1 else units[:1]
    return f"RMS effort [{', '.join(shown)}]"


def scenario_table(rows: Sequence[Mapping[str, Any]], adapt: bool = True) -> list[str]:
    """The Markdown table of a scenario's runs (``adapt``: the scenario's ``adapt`` key)."""
    if not rows:
        return []
    first = rows[0]
    coords, units = first.get("coords") or [], first.get("units") or []
    p = max(len(r.get("theta_hat_final") or []) for r in rows)
    if p <= MAX_PARAMS:
        th_head = "θ̂ final [θ's units]"
        fl_head = "θ̂ fluctuation, std over the last 1 s [θ's units]"
    else:
        th_head = f"θ̂ final: max scaled error of {p} parameters [1]"
        fl_head = "θ̂ fluctuation: max scaled std over the last 1 s [1]"
    heads = ["controller", coords_header("RMS error", coords, units),
             coords_header("max error", coords, units), th_head, fl_head,
             effort_header(rows), "status"]
    body = []
    for r in rows:
        fixed = fixed_estimates(r, adapt)
        effort = DASH if r["diverged"] else seq(r.get("rms_effort") or [])
        body.append([str(r["controller"]), _errors(r, "rms_error"), _errors(r, "max_error"),
                     _theta(r), _fluct(r, fixed), effort or DASH, status_text(dict(r))])
    return md_table(heads, body)
