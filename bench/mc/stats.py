"""Statistics of a study's rows: per controller and metric, and paired differences.

A diverged episode has no error metric: it is counted (``n_diverged``) and left out, never
averaged as zero. A paired difference uses the episodes where both controllers ran their
course. Bootstrap CIs are :func:`scipy.stats.bootstrap` (BCa, seeded; the percentile interval
where BCa is undefined, e.g. many ties); p-values are :func:`scipy.stats.wilcoxon` (two-sided
signed-rank).

Beside the p-value a pair has its effect size: the median over the episodes of the paired
ratio :math:`r_i = a_i / b_i` (episodes with :math:`b_i \\neq 0`; ``n_ratio`` of them) with
the bootstrap CI of that median. A p-value alone cannot tell a 1e-7 m difference from a 2x
one; the ratio is unit-free, so it reads the same on every coordinate. Statistics are per
metric column, one coordinate each (``rms_error_after_1s[r]`` [m] beside
``rms_error_after_1s[phi]`` [rad]); a column that sums different units is refused by
:func:`bench.mc.columns.metric_columns`, and :func:`summarize` has no default column: its
caller names the columns (``python -m bench mc``: its ``--metric`` columns; the robustness
study: ``rms_error_after_1s`` per coordinate, :func:`bench.mc.claims.evaluate.case_stats`).
Where one number must rank across coordinates it is dimensionless:
:func:`geometric_mean_ratio` of the per-coordinate median ratios.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import stats as sps


def _f(x: Any) -> float | None:
    return float(x) if x is not None and math.isfinite(float(x)) else None


def bootstrap_ci(x: np.ndarray, *, confidence: float = 0.95, n_resamples: int = 2000,
                 seed: int = 0, statistic: Any = np.mean) -> tuple[float | None, float | None]:
    """BCa bootstrap CI of ``statistic`` (the mean by default; the percentile interval where
    BCa is undefined; ``None`` for fewer than 2 values or a constant sample)."""
    x = np.asarray(x, float)
    if len(x) < 2 or np.all(x == x[0]):
        return None, None
    lo = hi = None
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # BCa's degenerate-sample warning: we fall back
            r = sps.bootstrap((x,), statistic, confidence_level=confidence,
                              n_resamples=n_resamples, method=method,
                              rng=np.random.default_rng(seed))
        lo, hi = _f(r.confidence_interval.low), _f(r.confidence_interval.high)
        if lo is not None and hi is not None:
            break
    return lo, hi


def describe(values: Sequence[float | None], diverged: Sequence[bool], *,
             confidence: float = 0.95, n_resamples: int = 2000, seed: int = 0) -> dict[str, Any]:
    """mean, median, 5/95 % quantiles, bootstrap CI of the mean, counts.

    ``n`` counts the values used; ``n_diverged`` the diverged episodes (excluded);
    ``n_missing`` the completed episodes without the metric.
    """
    dv = np.asarray(diverged, bool)
    ok = [v for v, d in zip(values, dv, strict=True) if not d and v is not None]
    x = np.asarray(ok, float)
    out: dict[str, Any] = {"n": len(x), "n_diverged": int(dv.sum()),
                           "n_missing": int(sum(1 for v, d in zip(values, dv, strict=True)
                                                if not d and v is None))}
    if len(x) == 0:
        return {**out, "mean": None, "median": None, "q05": None, "q95": None,
                "ci_low": None, "ci_high": None}
    lo, hi = bootstrap_ci(x, confidence=confidence, n_resamples=n_resamples, seed=seed)
    return {**out, "mean": _f(x.mean()), "median": _f(np.median(x)),
            "q05": _f(np.quantile(x, 0.05)), "q95": _f(np.quantile(x, 0.95)),
            "ci_low": lo, "ci_high": hi}


def paired(a: Sequence[float | None], b: Sequence[float | None], *, confidence: float = 0.95,
           n_resamples: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Paired difference a − b over the episodes where both have a value (None: diverged),
    and the effect size: the median paired ratio a / b with its bootstrap CI (see the module
    docstring)."""
    both = [(float(x), float(y)) for x, y in zip(a, b, strict=True)
            if x is not None and y is not None]
    d = np.asarray([x - y for x, y in both], float)
    out: dict[str, Any] = {"n": len(d), "mean_diff": _f(d.mean()) if len(d) else None,
                           "median_diff": _f(np.median(d)) if len(d) else None}
    out["ci_low"], out["ci_high"] = bootstrap_ci(d, confidence=confidence,
                                                 n_resamples=n_resamples, seed=seed)
    p = None
    if len(d) >= 1 and np.any(d != 0):
        p = _f(sps.wilcoxon(d).pvalue)
    out["wilcoxon_p"] = p
    ratio = np.asarray([x / y for x, y in both if y != 0], float)
    ratio = ratio[np.isfinite(ratio)]
    out["n_ratio"] = len(ratio)
    out["median_ratio"] = _f(np.median(ratio)) if len(ratio) else None
    out["ratio_ci_low"], out["ratio_ci_high"] = bootstrap_ci(
        ratio, confidence=confidence, n_resamples=n_resamples, seed=seed, statistic=np.median)
    return out


def geometric_mean_ratio(pair: dict[str, Any], columns: Sequence[str]) -> float | None:
    r"""The dimensionless summary of a pair over coordinates: the geometric mean of the
    per-coordinate median paired ratios,

    .. math::

        \bar r = \exp\Big(\frac{1}{K}\sum_{k=1}^{K} \ln \operatorname{med}_i
            \frac{a_{i,k}}{b_{i,k}}\Big),

    over the K ``columns`` of ``pair`` (one :func:`paired` result per column). Each ratio is
    unit-free, so a metre column and a radian column weigh the same whatever the units;
    ``None`` when a column has no ratio or a ratio is not positive.
    """
    rs = [pair.get(c, {}).get("median_ratio") for c in columns]
    if not rs or any(r is None or not r > 0 for r in rs):
        return None
    return math.exp(sum(math.log(r) for r in rs) / len(rs))


def summarize(rows: Sequence[dict[str, Any]], controllers: Sequence[str],
              metrics: Sequence[str], *, seed: int = 0,
              n_resamples: int = 2000) -> dict[str, Any]:
    """Per controller and metric column :func:`describe`; per pair of controllers and column
    :func:`paired` (rows matched by episode). ``metrics`` are columns of one coordinate each
    (never a sum over coordinates of different units; see the module docstring)."""
    by: dict[str, dict[int, dict[str, Any]]] = {c: {} for c in controllers}
    for r in rows:
        by[r["controller"]][r["episode"]] = r
    kw = {"seed": seed, "n_resamples": n_resamples}
    per: dict[str, Any] = {}
    for c in controllers:
        eps = sorted(by[c])
        dv = [bool(by[c][i]["diverged"]) for i in eps]
        per[c] = {m: describe([None if by[c][i]["diverged"] else by[c][i].get(m)
                               for i in eps], dv, **kw) for m in metrics}
    pairs: dict[str, Any] = {}
    for j, a in enumerate(controllers):
        for b in controllers[j + 1:]:
            eps = sorted(set(by[a]) & set(by[b]))

            def val(c: str, i: int, m: str) -> float | None:
                r = by[c][i]
                return None if r["diverged"] else r.get(m)

            pairs[f"{a} - {b}"] = {m: paired([val(a, i, m) for i in eps],
                                             [val(b, i, m) for i in eps], **kw)
                                   for m in metrics}
    return {"controllers": per, "pairs": pairs}
