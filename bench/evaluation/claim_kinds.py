"""The measurement kinds of the claims (``bench/data/claims.toml``): the registry
:data:`KINDS`, each kind's field validators and its measurement on a benchmark's metrics.

A *kind* is one generic measurement (a ratio of two runs' metrics, a relative change, an
estimate error, a trend along a sweep, a value of a study, ...), registered with the
:func:`kind` decorator together with the validators of its input fields (required and
optional) and an optional cross-field check. A measurement ``f(check, index, studies)``
returns a float: ``nan`` (or :class:`Missing`) means *not measured*, ``±inf`` compares as a
number. The schema of every kind is documented at the head of ``claims.toml``; loading,
evaluation, verdicts and formatting are in :mod:`bench.evaluation.claims`, which re-exports
every public name of this module.

Units: every quantity is a ratio or a relative error [1], except the kinds that return a
metric (``value``: the metric's unit, m or rad; ``argmin``: the sweep value) or a study's
value (its own unit, e.g. Hz).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from bench.errors import ConfigError
from bench.evaluation.metrics import Metrics
from bench.experiments.runid import RunId
from bench.experiments.scenarios import SCENARIOS, SWEEPS

#: metric rows (``metrics.json``) by their run id text
Index = dict[str, dict[str, Any]]
#: one check table of ``claims.toml``
Check = Mapping[str, Any]

#: the per-coordinate (or per-parameter) metrics of a run a check may name
LIST_METRICS = tuple(f.name for f in fields(Metrics) if str(f.type).startswith("list[float"))
#: ``at`` → the estimates read
ESTIMATES = {"end": "theta_hat_final", "1s": "theta_at_1s", "mean": "theta_mean_last"}


class Missing(Exception):
    """A quantity cannot be measured (run absent or diverged, study not run)."""


# =================================================================================================
# helpers on metric rows
# =================================================================================================
def row(index: Index, run_id: RunId | str) -> dict[str, Any]:
    """The metrics of a run, or :class:`Missing` if absent or diverged."""
    r = index.get(str(run_id))
    if r is None:
        raise Missing(f"run {run_id} not in results")
    if r["diverged"]:
        at = r.get("diverged_at")
        raise Missing(f"run {run_id} diverged" + (f" at {at:.3f} s" if at is not None else ""))
    return r


def div(a: float, b: float) -> float:
    """a / b with IEEE semantics: x / 0 = ±inf for x ≠ 0, 0 / 0 = nan (no exception)."""
    a, b = float(a), float(b)
    if b == 0.0:
        return math.nan if a == 0.0 or math.isnan(a) else math.copysign(math.inf, a)
    return a / b


def vec(r: Mapping[str, Any], key: str) -> np.ndarray:
    """A metric list as an array (None -> nan)."""
    return np.array([np.nan if x is None else x for x in r[key]], dtype=float)


def total(r: Mapping[str, Any], key: str, first: int | None = None) -> float:
    """Root-sum-square over coordinates (the first ``first`` if given) of a per-coordinate
    metric."""
    x = vec(r, key)
    if first is not None:
        x = x[:first]
    return float(np.sqrt(np.sum(x**2)))


def coordinate(r: Mapping[str, Any], key: str, coord: int | str, first: int | None = None) -> float:
    """A metric at a coordinate index, its root-sum-square (``coord = "rss"``) or its largest
    value over the coordinates (``coord = "max"``)."""
    if coord == "rss":
        return total(r, key, first)
    if coord == "max":
        return float(np.max(vec(r, key)))
    return float(vec(r, key)[int(coord)])


def rel_theta_err(r: Mapping[str, Any], key: str = "theta_hat_final") -> float:
    """max_i |θ̂_i − θ_i| / |θ_i|."""
    th, tt = vec(r, key), vec(r, "theta_true")
    return float(np.max(np.abs(th - tt) / np.abs(tt)))


def rel_fluct(r: Mapping[str, Any], detrended: bool = False) -> float:
    """Sum over parameters of std(θ̂_i over the last second) / |θ_i| (F; ``detrended``: about
    the least-squares line, ``theta_fluct_detrended``)."""
    key = "theta_fluct_detrended" if detrended else "theta_fluct"
    return float(np.sum(vec(r, key) / np.abs(vec(r, "theta_true"))))


def monotone(xs: list[float], decreasing: bool = True) -> float:
    """1.0 if the sequence is strictly monotone in the given sense, else 0.0 (nan if a value
    is not measured: an unknown value is not evidence against the claim)."""
    if np.isnan(np.asarray(xs, dtype=float)).any():
        return math.nan
    d = np.diff(xs)
    return float(np.all(d < 0) if decreasing else np.all(d > 0))


def _frozen(v: Any) -> Any:
    """A value with its lists as tuples (a TOML list names a sweep's tuple value)."""
    return tuple(_frozen(x) for x in v) if isinstance(v, list | tuple) else v


def _sweep_value(sweep: str, value: Any) -> Any:
    """The sweep's own value equal to ``value`` (so that 0 and 0.0 name the same run, and a
    list the tuple of a per-parameter value such as B3-friction's ``theta0_fraction``)."""
    for v in SWEEPS[sweep].values:
        if _frozen(v) == _frozen(value):
            return v
    raise KeyError(value)


def run_id(spec: Mapping[str, Any], controller: str | None = None) -> RunId:
    """The run a run table names: ``{scenario, controller}`` or ``{sweep, value, controller}``
    (``controller`` given here for a template without one)."""
    c = spec["controller"] if controller is None else controller
    if "sweep" in spec:
        return SWEEPS[spec["sweep"]].run_id(_sweep_value(spec["sweep"], spec["value"]), c)
    return SCENARIOS[spec["scenario"]].run_id(c)


def sweep_run_ids(spec: Mapping[str, Any]) -> list[RunId]:
    """The runs of ``{sweep, values, controller}``, in the order of ``values``."""
    return [run_id({"sweep": spec["sweep"], "value": v, "controller": spec["controller"]})
            for v in spec["values"]]


# =================================================================================================
# the kinds of check
# =================================================================================================
Measure = Callable[[Check, Index, Mapping[str, Any]], float]


class _Where:
    """Where a table entry sits, for error messages."""

    def __init__(self, source: str, claim: str, check: int | None = None, kind: str = "") -> None:
        self.source, self.claim, self.check, self.kind = source, claim, check, kind

    def error(self, field: str, problem: str) -> ConfigError:
        at = f"{self.source}: claim {self.claim!r}"
        if self.check is not None:
            at += f", check {self.check + 1}" + (f" (kind {self.kind!r})" if self.kind else "")
        return ConfigError(f"{at}, field {field!r}: {problem}")


Validator = Callable[[Any, _Where, str], None]


@dataclass(frozen=True)
class Kind:
    """A kind of check: its input fields (name → validator) and its measurement."""

    name: str
    required: dict[str, Validator]
    optional: dict[str, Validator]
    measure: Measure
    cross: Callable[[Check, _Where], None] | None = None


KINDS: dict[str, Kind] = {}


def kind(name: str, required: dict[str, Validator], optional: dict[str, Validator] | None = None,
         cross: Callable[[Check, _Where], None] | None = None) -> Callable[[Measure], Measure]:
    """Decorator registering a kind of check ``f(check, index, studies) -> float``."""

    def deco(fn: Measure) -> Measure:
        KINDS[name] = Kind(name, required, optional or {}, fn, cross)
        return fn

    return deco


# --- field validators ----------------------------------------------------------------------------
def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _index(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def _choice(*options: str) -> Validator:
    def val(v: Any, w: _Where, f: str) -> None:
        if v not in options:
            raise w.error(f, f"{v!r} is not one of {', '.join(map(repr, options))}")
    return val


def _name(v: Any, w: _Where, f: str) -> None:
    if not isinstance(v, str) or not v.strip():
        raise w.error(f, f"expected a non-empty string, got {v!r}")


def _metric(v: Any, w: _Where, f: str) -> None:
    if v not in LIST_METRICS:
        raise w.error(f, f"unknown metric {v!r}; valid: {', '.join(LIST_METRICS)}")


def _coord(v: Any, w: _Where, f: str) -> None:
    if v not in ("rss", "max") and not _index(v):
        raise w.error(f, f"expected a coordinate index (0, 1, ...), \"rss\" or \"max\", got {v!r}")


def _coords(v: Any, w: _Where, f: str) -> None:
    if not isinstance(v, list) or len(v) != 2:
        raise w.error(f, f"expected two coordinates [numerator, denominator], got {v!r}")
    for x in v:
        _coord(x, w, f)


def _param(v: Any, w: _Where, f: str) -> None:
    if not _index(v):
        raise w.error(f, f"expected a parameter index (0, 1, ...), got {v!r}")


def _first(v: Any, w: _Where, f: str) -> None:
    if not _index(v) or v < 1:
        raise w.error(f, f"expected a number of coordinates ≥ 1, got {v!r}")


def _positive(v: Any, w: _Where, f: str) -> None:
    if not _number(v) or v <= 0:
        raise w.error(f, f"expected a positive number, got {v!r}")


def _path(v: Any, w: _Where, f: str) -> None:
    if not isinstance(v, list) or not v or not all(isinstance(k, str) and k for k in v):
        raise w.error(f, f"expected a key path (a list of strings), got {v!r}")


def _controller(v: Any, w: _Where, f: str, among: tuple[str, ...] | None = None,
                what: str = "") -> None:
    from controllers import CONTROLLERS

    valid = tuple(CONTROLLERS) if among is None else among
    if v not in valid:
        raise w.error(f, f"unknown controller {v!r}{what}; valid: {', '.join(valid)}")


def _run_table(v: Any, w: _Where, f: str, *, controller: bool = True,
               values: bool = False) -> None:
    """A run (``controller``), a template without controller, or a sweep's runs (``values``)."""
    if not isinstance(v, dict):
        raise w.error(f, f"expected a table naming a run, got {v!r}")
    if "sweep" in v:
        keys = {"sweep", "values" if values else "value"}
    elif "scenario" in v and not values:
        keys = {"scenario"}
    else:
        raise w.error(f, "a run table names a sweep (with value[s])" +
                      ("" if values else " or a scenario") + f"; got {v!r}")
    keys |= {"controller"} if controller else set()
    if set(v) != keys:
        extra, lack = sorted(set(v) - keys), sorted(keys - set(v))
        raise w.error(f, (f"missing {', '.join(lack)}" if lack else "") +
                      ("; " if lack and extra else "") +
                      (f"unknown key {', '.join(extra)}" if extra else "") + f" in {v!r}")
    if "scenario" in v:
        if v["scenario"] not in SCENARIOS:
            raise w.error(f, f"unknown scenario {v['scenario']!r}")
        if controller:
            _controller(v["controller"], w, f)
        return
    sw = SWEEPS.get(v["sweep"])
    if sw is None:
        raise w.error(f, f"unknown sweep {v['sweep']!r}; valid: {', '.join(sorted(SWEEPS))}")
    vals = v["values"] if values else [v["value"]]
    if values and (not isinstance(vals, list) or len(vals) < 2):
        raise w.error(f, f"expected a list of at least two values of sweep {sw.name}, got {vals!r}")
    for x in vals:
        if _frozen(x) not in [_frozen(y) for y in sw.values]:
            raise w.error(f, f"{x!r} is not a value of sweep {sw.name} {list(sw.values)}")
    if controller:
        _controller(v["controller"], w, f, sw.controllers, f" in sweep {sw.name}")


def _run(v: Any, w: _Where, f: str) -> None:
    _run_table(v, w, f)


def _template(v: Any, w: _Where, f: str) -> None:
    _run_table(v, w, f, controller=False)


def _sweep_runs(v: Any, w: _Where, f: str) -> None:
    _run_table(v, w, f, values=True)


def _controllers(v: Any, w: _Where, f: str) -> None:
    if not isinstance(v, list) or not v:
        raise w.error(f, f"expected a non-empty list of controllers, got {v!r}")
    for c in v:
        _controller(c, w, f)


def _first_only_with_rss(ch: Check, w: _Where) -> None:
    coords = ch["coords"] if "coords" in ch else [ch.get("coord")]
    if "first" in ch and "rss" not in coords:
        raise w.error("first", 'only with coord = "rss" (the root-sum-square of the first k)')


_AGG: dict[str, Validator] = {"metric": _metric, "coord": _coord}
_AGG_OPT: dict[str, Validator] = {"first": _first}


def _agg(ch: Check, r: Mapping[str, Any], coord: int | str | None = None) -> float:
    return coordinate(r, ch["metric"], ch["coord"] if coord is None else coord, ch.get("first"))


def _bool(v: Any, w: _Where, f: str) -> None:
    if not isinstance(v, bool):
        raise w.error(f, f"expected true or false, got {v!r}")


def _by_params(v: Any, w: _Where, f: str) -> None:
    if not isinstance(v, list) or not v or not all(_index(i) for i in v) or len(set(v)) != len(v):
        raise w.error(f, f"expected a list of distinct parameter indices (0-based), got {v!r}")


def _reduce(x: np.ndarray, how: str) -> float:
    """max or min of the values (nan if one is not measured)."""
    if np.isnan(x).any():
        return math.nan
    return float(np.max(x) if how == "max" else np.min(x))


def _pick(x: np.ndarray, params: list[int] | None) -> np.ndarray:
    if params is None:
        return x
    if max(params) >= len(x):
        raise Missing(f"parameter index {max(params)} beyond the run's {len(x)} estimates")
    return x[list(params)]


def eps(r: Mapping[str, Any], key: str = "theta_mean_last",
        params: list[int] | None = None) -> np.ndarray:
    """ε_i = |θ̂_i − θ_i| / |θ_i| of the named parameters (all if ``params`` is None)."""
    return _pick(np.abs(vec(r, key) - vec(r, "theta_true")) / np.abs(vec(r, "theta_true")), params)


def fluct_rel(r: Mapping[str, Any], params: list[int] | None = None) -> np.ndarray:
    """F_i: detrended std of θ̂_i over the last second / |θ_i|."""
    return _pick(vec(r, "theta_fluct_detrended") / np.abs(vec(r, "theta_true")), params)


# --- the kinds -----------------------------------------------------------------------------------
@kind("value", {"run": _run, **_AGG}, _AGG_OPT, _first_only_with_rss)
def _value(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    return _agg(ch, row(ix, run_id(ch["run"])))


@kind("ratio", {"a": _run, "b": _run, **_AGG}, _AGG_OPT, _first_only_with_rss)
def _ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    a, b = row(ix, run_id(ch["a"])), row(ix, run_id(ch["b"]))
    return div(_agg(ch, a), _agg(ch, b))


@kind("ratio_of_ratios", {"a": _run, "b": _run, "metric": _metric, "coords": _coords}, _AGG_OPT,
      _first_only_with_rss)
def _ratio_of_ratios(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    a, b = row(ix, run_id(ch["a"])), row(ix, run_id(ch["b"]))
    i, j = ch["coords"]
    return div(div(_agg(ch, a, i), _agg(ch, b, i)), div(_agg(ch, a, j), _agg(ch, b, j)))


@kind("relative_change", {"a": _run, "b": _run, **_AGG}, _AGG_OPT, _first_only_with_rss)
def _relative_change(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    a, b = row(ix, run_id(ch["a"])), row(ix, run_id(ch["b"]))
    xa, xb = _agg(ch, a), _agg(ch, b)
    return div(abs(xa - xb), xb)


_AT: dict[str, Validator] = {"at": _choice(*ESTIMATES)}


@kind("theta_error", {"run": _run, **_AT}, {"params": _by_params, "reduce": _choice("max", "min")})
def _theta_error(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    r = row(ix, run_id(ch["run"]))
    return _reduce(eps(r, ESTIMATES[ch["at"]], ch.get("params")), ch.get("reduce", "max"))


@kind("theta_ratio", {"run": _run, **_AT})
def _theta_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    r = row(ix, run_id(ch["run"]))
    return float(np.min(vec(r, ESTIMATES[ch["at"]]) / vec(r, "theta_true")))


@kind("fluct_ratio", {"a": _run, "b": _run}, {"detrended": _bool})
def _fluct_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    d = bool(ch.get("detrended", False))
    return div(rel_fluct(row(ix, run_id(ch["a"])), d), rel_fluct(row(ix, run_id(ch["b"])), d))


@kind("bias_ratio", {"a": _run, "b": _run, "param": _param, **_AT})
def _bias_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    i, key = ch["param"], ESTIMATES[ch["at"]]
    a, b = row(ix, run_id(ch["a"])), row(ix, run_id(ch["b"]))
    return div(abs(vec(a, key)[i] - vec(a, "theta_true")[i]),
               abs(vec(b, key)[i] - vec(b, "theta_true")[i]))


def _by_cross(v: Any, w: _Where, f: str) -> None:
    """A field validated by the kind's cross-field check (it depends on another field)."""


def _monotone_fields(ch: Check, w: _Where) -> None:
    need = {"metric": {"metric", "coord"}, "theta_error": {"at"}, "fluct": set()}[ch["of"]]
    allowed = need | ({"first"} if ch["of"] == "metric" else set())
    for f in ("metric", "coord", "at", "first"):
        if f in need and f not in ch:
            raise w.error(f, f"missing (required with of = {ch['of']!r})")
        if f in ch and f not in allowed:
            raise w.error(f, f"not used with of = {ch['of']!r}")
    for f, val in (("metric", _metric), ("coord", _coord), ("at", _AT["at"])):
        if f in ch:
            val(ch[f], w, f)
    _first_only_with_rss(ch, w)


@kind("monotone", {"runs": _sweep_runs, "of": _choice("metric", "theta_error", "fluct"),
                   "direction": _choice("decreasing", "increasing")},
      {"metric": _by_cross, "coord": _by_cross, "at": _by_cross, **_AGG_OPT}, _monotone_fields)
def _monotone(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    rows = [row(ix, rid) for rid in sweep_run_ids(ch["runs"])]
    of = ch["of"]
    measure: Callable[[Mapping[str, Any]], float] = (
        (lambda r: _agg(ch, r)) if of == "metric" else
        (lambda r: rel_theta_err(r, ESTIMATES[ch["at"]])) if of == "theta_error" else rel_fluct)
    return monotone([measure(r) for r in rows], decreasing=ch["direction"] == "decreasing")


def _study_fields(ch: Check, w: _Where) -> None:
    if ("b" in ch) != ("combine" in ch):
        raise w.error("combine" if "b" in ch else "b",
                      "a second value b and its combination go together")


def _study_value(ch: Check, res: Mapping[str, Any], path: list[str]) -> Any:
    node: Any = res
    for k in path:
        if not isinstance(node, Mapping) or k not in node:
            raise Missing(f"study {ch['study']} has no {'/'.join(path)}")
        node = node[k]
    return node


@kind("study", {"study": _name, "a": _path},
      {"b": _path, "combine": _choice("difference", "ratio", "min", "max"),
       "null": _choice("missing", "inf", "-inf")},
      _study_fields)
def _study(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    res = st.get(ch["study"])
    if not res:
        raise Missing(f"study {ch['study']} not run")
    paths = [ch["a"], *([ch["b"]] if "b" in ch else [])]
    vals = [_study_value(ch, res, p) for p in paths]
    nulls = ["/".join(p) for p, v in zip(paths, vals, strict=True) if v is None]
    # two nulls combine to nothing by a difference or ratio (∞ − ∞); one null, or min/max, count
    both = len(nulls) == 2 and ch.get("combine") in ("difference", "ratio")
    if nulls and (ch.get("null", "missing") == "missing" or both):
        raise Missing(f"study {ch['study']}: {' and '.join(nulls)} not measured (null)")
    # null = "inf": e.g. never converged; "-inf": e.g. a chattering limit below the grid
    none = -math.inf if ch.get("null") == "-inf" else math.inf
    vals = [none if v is None else v for v in vals]
    if len(vals) == 1:
        return float(vals[0])
    if ch["combine"] in ("min", "max"):
        return float(min(vals) if ch["combine"] == "min" else max(vals))
    if ch["combine"] == "difference":
        return float(vals[0] - vals[1])
    return div(vals[0], vals[1])


@kind("min_ratio_over_controllers",
      {"a": _template, "b": _template, "controllers": _controllers, **_AGG,
       "b_at_most": _positive}, _AGG_OPT, _first_only_with_rss)
def _min_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    # over the controllers whose run b has the metric ≤ b_at_most (not measured: excluded); a
    # run a that diverged counts as an infinite ratio
    ratios = []
    for c in ch["controllers"]:
        a, b = ix.get(str(run_id(ch["a"], c))), ix.get(str(run_id(ch["b"], c)))
        if a is None or b is None or b["diverged"]:
            continue
        xb = _agg(ch, b)
        if not xb <= ch["b_at_most"]:
            continue
        ratio = math.inf if a["diverged"] else div(_agg(ch, a), xb)
        if not math.isnan(ratio):
            ratios.append(ratio)
    if not ratios:
        raise Missing("no controller ran both runs within the limit")
    return float(min(ratios))


# --- kinds of the vocabulary's rules (docs/claims_inventory.md §1.2) ----------------------------
_PARAMS: dict[str, Validator] = {"params": _by_params}


@kind("theta_drift", {"run": _run}, _PARAMS)
def _theta_drift(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """max_i δ_i, the relative change of θ̂_i over the last second (V7, V8)."""
    return _reduce(_pick(vec(row(ix, run_id(ch["run"])), "theta_drift"), ch.get("params")), "max")


@kind("unsettled", {"run": _run}, _PARAMS)
def _unsettled(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """max_i max(δ_i, F_i) over the named parameters: > 1 % means "does not converge" (V9)."""
    r = row(ix, run_id(ch["run"]))
    d = _pick(vec(r, "theta_drift"), ch.get("params"))
    return _reduce(np.maximum(d, fluct_rel(r, ch.get("params"))), "max")


@kind("fluct_max", {"run": _run}, _PARAMS)
def _fluct_max(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """max_i F_i (detrended): ≤ 1 % means "not fluctuating" (V12)."""
    return _reduce(fluct_rel(row(ix, run_id(ch["run"])), ch.get("params")), "max")


#: ``b_at`` → the estimates of run b a comparison reads: θ̄ (default) or θ̂(0) (claim C22)
B_AT = {"mean": "theta_mean_last", "start": "theta_hat_initial"}
_B_AT: dict[str, Validator] = {"b_at": _choice(*B_AT)}


@kind("theta_error_ratio", {"a": _run, "b": _run},
      {"params_a": _by_params, "params_b": _by_params, "b_reduce": _choice("max", "min"),
       **_B_AT})
def _theta_error_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """(max_i ε_i of a over params_a) / (max or min_i ε_i of b over params_b), ε at θ̄ (V10 c,
    "better estimation"); ``b_at = "start"`` reads b's ε at θ̂(0), |θ̂_i(0) − θ_i| / |θ_i|,
    so that a = b asks whether a run's estimates ended nearer the plant's θ than they began."""
    a, b = row(ix, run_id(ch["a"])), row(ix, run_id(ch["b"]))
    return div(_reduce(eps(a, params=ch.get("params_a")), "max"),
               _reduce(eps(b, B_AT[ch.get("b_at", "mean")], ch.get("params_b")),
                       ch.get("b_reduce", "max")))


@kind("estimate_gap", {"a": _run, "b": _run, "mode": _choice("same", "differ")},
      {"params": _by_params, "among": _choice("all", "any"), **_B_AT})
def _estimate_gap(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """Two runs' mean estimates θ̄ compared (V11).

    ``same``: max_i |θ̄ᵃ_i − θ̄ᵇ_i| / |θ̄ᵇ_i|. ``differ``: z_i = |θ̄ᵃ_i − θ̄ᵇ_i| /
    max(0.05 |θ̄ᵇ_i|, 2 √(σ_a² + σ_b²)) with σ the detrended std over the last second, so that
    z > 1 means "more than 5 % and more than 2σ apart"; the smallest z over the parameters
    (``among = "all"``) or the largest (``"any"``: at least one differs). ``b_at = "start"``
    puts b's initial estimates θ̂ᵇ(0) in place of θ̄ᵇ, with σ_b = 0 (a fixed value): with
    a = b, whether the estimates ended away from where they started (claim C22).
    """
    a, b = row(ix, run_id(ch["a"])), row(ix, run_id(ch["b"]))
    p = ch.get("params")
    start = ch.get("b_at", "mean") == "start"
    ma, mb = _pick(vec(a, "theta_mean_last"), p), _pick(vec(b, B_AT[ch.get("b_at", "mean")]), p)
    gap = np.abs(ma - mb)
    if ch["mode"] == "same":
        return _reduce(gap / np.abs(mb), "max")
    sa = _pick(vec(a, "theta_fluct_detrended"), p)
    sb = np.zeros_like(sa) if start else _pick(vec(b, "theta_fluct_detrended"), p)
    z = gap / np.maximum(0.05 * np.abs(mb), 2.0 * np.sqrt(sa**2 + sb**2))
    return _reduce(z, "min" if ch.get("among", "all") == "all" else "max")


def _measure_of(ch: Check) -> Callable[[Mapping[str, Any]], float]:
    """The measure of a run that ``of`` names (trend and argmin kinds)."""
    of = ch["of"]
    if of == "metric":
        return lambda r: _agg(ch, r)
    if of == "theta_error":
        return lambda r: rel_theta_err(r, ESTIMATES[ch["at"]])
    if of == "J_e":
        return lambda r: math.nan if r["J_e"] is None else float(r["J_e"])
    return lambda r: rel_fluct(r, detrended=True)


def _of_fields(ch: Check, w: _Where) -> None:
    if ch["of"] == "J_e":
        for f in ("metric", "coord", "at", "first"):
            if f in ch:
                raise w.error(f, "not used with of = 'J_e'")
        return
    _monotone_fields({**ch, "of": "fluct" if ch["of"] == "fluct" else ch["of"]}, w)


_OF = _choice("metric", "theta_error", "fluct", "J_e")
_OF_OPT: dict[str, Validator] = {"metric": _by_cross, "coord": _by_cross, "at": _by_cross,
                                 **_AGG_OPT}


@kind("step_ratio", {"runs": _sweep_runs, "of": _OF,
                     "direction": _choice("decreasing", "increasing")}, _OF_OPT, _of_fields)
def _step_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """The weakest step of a trend along a sweep (V14): max_k x_{k+1}/x_k when decreasing,
    min_k x_{k+1}/x_k when increasing (``fluct`` is detrended here)."""
    m = _measure_of(ch)
    xs = [m(row(ix, rid)) for rid in sweep_run_ids(ch["runs"])]
    steps = [div(x1, x0) for x0, x1 in itertools.pairwise(xs)]
    if any(math.isnan(q) for q in steps):
        return math.nan
    return float(max(steps) if ch["direction"] == "decreasing" else min(steps))


@kind("ratio_to_min", {"a": _run, "runs": _sweep_runs, **_AGG}, _AGG_OPT, _first_only_with_rss)
def _ratio_to_min(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """A / min over the sweep runs ``runs`` of B (V14b: one point better than all others)."""
    xb = [_agg(ch, row(ix, rid)) for rid in sweep_run_ids(ch["runs"])]
    return div(_agg(ch, row(ix, run_id(ch["a"]))), _reduce(np.array(xb), "min"))


@kind("argmin", {"runs": _sweep_runs, "of": _OF}, _OF_OPT, _of_fields)
def _argmin(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """The sweep value whose run minimises the measure (V15: "optimal"); a diverged run is
    never the argmin, and a run not in the results makes it unmeasured."""
    m, best = _measure_of(ch), (math.inf, math.nan)
    for v in ch["runs"]["values"]:
        rid = run_id({"sweep": ch["runs"]["sweep"], "value": v,
                      "controller": ch["runs"]["controller"]})
        r = ix.get(str(rid))
        if r is None:
            raise Missing(f"run {rid} not in results")
        x = math.inf if r["diverged"] else m(r)
        if math.isnan(x):
            return math.nan
        best = min(best, (x, float(v)), key=lambda t: t[0])
    return best[1]


@kind("effect_ratio", {"a": _run, "b": _run, "c": _run, "d": _run, **_AGG}, _AGG_OPT,
      _first_only_with_rss)
def _effect_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """|A/B − 1| / |C/D − 1|: one effect's relative change against another's (V24)."""
    x = {k: _agg(ch, row(ix, run_id(ch[k]))) for k in "abcd"}
    return div(abs(div(x["a"], x["b"]) - 1.0), abs(div(x["c"], x["d"]) - 1.0))


@kind("window_ratio", {"run": _run, "metric": _metric, "metric_b": _metric, "coord": _coord},
      _AGG_OPT, _first_only_with_rss)
def _window_ratio(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """One run's metric over another of its metrics (e.g. the last second's error over the
    first second's, V22 within a run)."""
    r = row(ix, run_id(ch["run"]))
    return div(coordinate(r, ch["metric"], ch["coord"], ch.get("first")),
               coordinate(r, ch["metric_b"], ch["coord"], ch.get("first")))


@kind("completed", {"run": _run})
def _completed(ch: Check, ix: Index, st: Mapping[str, Any]) -> float:
    """1 if the run ran its course, 0 if it diverged (a measured outcome, V25 and T6)."""
    r = ix.get(str(run_id(ch["run"])))
    if r is None:
        raise Missing(f"run {run_id(ch['run'])} not in results")
    return 0.0 if r["diverged"] else 1.0
