r"""Cells and scores of the leaderboard, from a tidy table of episodes (pure functions).

A row of the episode table has ``cell``, ``controller``, ``episode``, ``coordinate`` and its
``unit``, ``value`` (the RMS tracking error after 1 s of that coordinate,
``rms_error_after_1s[<coordinate>]``, or None), ``diverged`` and ``saturated``: one row per
episode and coordinate, so that no number adds metres to radians (the RT robot's r [m] and
φ [rad]). A cell of a law is

- **diverged** when any of its episodes diverged, **saturated** when any met its torque limit
  (:mod:`bench.evaluation.saturation`): such a cell is counted, never scored;
- else **clean**: per coordinate its median over the episodes and a percentile bootstrap CI of
  the median.

The ratio of a clean cell c to the reference (the non-adaptive computed torque with the
controller's nominal model, clean in c) is the geometric mean over its K_c coordinates of the
per-coordinate median ratios, and the score of a law the geometric mean of those over the
cells C,

.. math::

    S = \exp\Big(\frac{1}{|C|}\sum_{c \in C} \frac{1}{K_c}\sum_{k=1}^{K_c}
        \ln \frac{\operatorname{med}_i e_{c,k,i}}{\operatorname{med}_i e^{\mathrm{ref}}_{c,k,i}}\Big),

so S < 1 tracks better than the reference. Every ratio is dimensionless, so S does not depend
on the units a coordinate is measured in, and every cell weighs the same whatever its robot's
number of axes. Its CI resamples the episodes of every cell with replacement, the law's and the
reference's together and every coordinate alike (paired, the same indices), and takes the 2.5
and 97.5 % quantiles of S. The ranking orders by the number of flagged cells, then by S (a law
that diverges somewhere never ranks above one that does not).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from bench.errors import ConfigError

#: the metric of a cell, one column per coordinate (``rms_error_after_1s[<coordinate>]``)
METRIC = "rms_error_after_1s"
#: the reference law of the score
REFERENCE = "computed_torque"


def _median_ci(x: np.ndarray, n_resamples: int, rng: np.random.Generator,
               confidence: float = 0.95) -> tuple[float | None, float | None]:
    """Percentile bootstrap CI of the median (None for fewer than 2 values)."""
    if len(x) < 2:
        return None, None
    idx = rng.integers(0, len(x), size=(n_resamples, len(x)))
    med = np.median(x[idx], axis=1)
    a = (1 - confidence) / 2
    return float(np.quantile(med, a)), float(np.quantile(med, 1 - a))


def cell_status(rows: Sequence[dict[str, Any]]) -> str:
    """``diverged``, ``saturated``, ``missing`` (an episode without the metric) or ``clean``."""
    if any(r["diverged"] for r in rows):
        return "diverged"
    if any(r["saturated"] for r in rows):
        return "saturated"
    if not rows or any(r["value"] is None or not math.isfinite(r["value"]) for r in rows):
        return "missing"
    return "clean"


def _coord(r: dict[str, Any]) -> str:
    return str(r.get("coordinate", ""))


def _group(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """Rows by (cell, law), in (coordinate, episode) order."""
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    order: dict[str, int] = {}
    for r in rows:
        order.setdefault(_coord(r), len(order))
        by.setdefault((r["cell"], r["controller"]), []).append(r)
    for v in by.values():
        v.sort(key=lambda r: (order[_coord(r)], r["episode"]))
    return by


def _by_coordinate(rs: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {}
    for r in rs:
        out.setdefault(_coord(r), []).append(r)
    return out


def cell_table(rows: Sequence[dict[str, Any]], *, seed: int = 0,
               n_resamples: int = 2000) -> list[dict[str, Any]]:
    """One row per (cell, controller, coordinate): the cell's status, n, counts, and the
    coordinate's unit, median and its CI (clean only)."""
    out: list[dict[str, Any]] = []
    for (cell, c), rs in _group(rows).items():
        st = cell_status(rs)
        for coord, cr in _by_coordinate(rs).items():
            x = np.asarray([r["value"] for r in cr], float) if st == "clean" else np.empty(0)
            rng = np.random.default_rng(np.random.SeedSequence([seed, len(out)]))
            lo, hi = _median_ci(x, n_resamples, rng) if st == "clean" else (None, None)
            out.append({"cell": cell, "controller": c, "coordinate": coord,
                        "unit": cr[0].get("unit", ""), "status": st, "n": len(cr),
                        "n_diverged": sum(bool(r["diverged"]) for r in cr),
                        "n_saturated": sum(bool(r["saturated"]) for r in cr),
                        "median": float(np.median(x)) if st == "clean" else None,
                        "ci_low": lo, "ci_high": hi})
    return out


def scores(rows: Sequence[dict[str, Any]], reference: str = REFERENCE, *, seed: int = 0,
           n_resamples: int = 2000, confidence: float = 0.95) -> list[dict[str, Any]]:
    """The score of every law (the reference's is 1 by definition), ranked.

    Returns:
        per law: ``controller``, ``score``, ``ci_low``, ``ci_high``, ``n_scored`` (cells in
        the score), ``n_diverged``/``n_saturated``/``n_missing`` (its flagged cells),
        ``n_reference_flagged`` (cells left out because the reference is not clean), ``rank``.

    Raises:
        ConfigError: the reference is not in the table, or the episodes or coordinates of a
            cell are not paired (a law and the reference ran different episodes).
    """
    by = _group(rows)
    laws = sorted({c for _, c in by})
    if reference not in laws:
        raise ConfigError(f"leaderboard: reference law {reference!r} not in the table")
    cells = sorted({cell for cell, _ in by})
    ref_ok = {cell: cell_status(by.get((cell, reference), [])) == "clean" for cell in cells}
    rng = np.random.default_rng(seed)
    out: list[dict[str, Any]] = []
    for law in laws:
        flags = {"diverged": 0, "saturated": 0, "missing": 0}
        pairs = []
        for cell in cells:
            rs = by.get((cell, law))
            if rs is None:
                continue
            st = cell_status(rs)
            if st != "clean":
                flags[st] += 1
                continue
            if not ref_ok[cell]:
                continue
            ref = by[(cell, reference)]
            if [(_coord(r), r["episode"]) for r in rs] != [(_coord(r), r["episode"]) for r in ref]:
                raise ConfigError(f"leaderboard: cell {cell}: {law} and {reference} ran "
                                  "different episodes or coordinates (not paired)")
            mine, theirs = _by_coordinate(rs), _by_coordinate(ref)
            pairs.append([(np.asarray([r["value"] for r in mine[k]], float),
                           np.asarray([r["value"] for r in theirs[k]], float)) for k in mine])
        s, lo, hi = _score(pairs, rng, n_resamples, confidence)
        out.append({"controller": law, "score": s, "ci_low": lo, "ci_high": hi,
                    "n_scored": len(pairs), **{f"n_{k}": v for k, v in flags.items()},
                    "n_reference_flagged": sum(1 for c in cells if not ref_ok[c]
                                               and (c, law) in by)})
    order = sorted(out, key=lambda r: (r["n_diverged"] + r["n_saturated"] + r["n_missing"],
                                       math.inf if r["score"] is None else r["score"],
                                       r["controller"]))
    for k, r in enumerate(order, 1):
        r["rank"] = k
    return order


def _score(pairs: list[list[tuple[np.ndarray, np.ndarray]]], rng: np.random.Generator,
           n_resamples: int, confidence: float) -> tuple[float | None, float | None, float | None]:
    """The score of the module docstring and its paired percentile bootstrap CI; ``pairs``
    per cell, per coordinate (the law's values, the reference's). With one episode per cell
    the CI is ``None``: resampling one value gives a zero-width interval, not a confidence."""
    if not pairs:
        return None, None, None
    s = math.exp(float(np.mean([np.mean([math.log(np.median(a) / np.median(b))
                                         for a, b in cell]) for cell in pairs])))
    if min(len(cell[0][0]) for cell in pairs) < 2:  # one episode: no resampling to do
        return s, None, None
    logs = np.zeros(n_resamples)
    for cell in pairs:
        idx = rng.integers(0, len(cell[0][0]), size=(n_resamples, len(cell[0][0])))
        logs += np.mean([np.log(np.median(a[idx], axis=1) / np.median(b[idx], axis=1))
                         for a, b in cell], axis=0)
    boot = np.exp(logs / len(pairs))
    q = (1 - confidence) / 2
    return s, float(np.quantile(boot, q)), float(np.quantile(boot, 1 - q))
