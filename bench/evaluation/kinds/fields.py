"""The validators of the kinds' input fields, and the field groups several kinds share.

A validator ``val(value, where, field)`` returns nothing or raises the
:class:`~bench.evaluation.kinds.registry.Where`'s :class:`~bench.errors.ConfigError`, naming
the claim, the check and the field (:func:`~bench.evaluation.kinds.registry.kind` takes one
per field). The run tables (``run``, ``a``, ``b``, ``runs``, templates) are checked against
the registered scenarios, sweeps, sweep values and controllers here, before any run is
read (:mod:`bench.evaluation.kinds.rows` names their runs).
"""

from __future__ import annotations

import math
from typing import Any

from bench.evaluation.kinds.registry import Check, Validator, Where
from bench.evaluation.kinds.rows import ESTIMATES, LIST_METRICS, frozen
from bench.experiments.scenarios import SCENARIOS, SWEEPS, needs_extra


def is_number(v: Any) -> bool:
    """Whether ``v`` is a finite number (not a bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def is_index(v: Any) -> bool:
    """Whether ``v`` is an index 0, 1, ... (not a bool)."""
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


# --- values ----------------------------------------------------------------------------------------
def choice(*options: str) -> Validator:
    """A validator accepting one of ``options``."""
    def val(v: Any, w: Where, f: str) -> None:
        if v not in options:
            raise w.error(f, f"{v!r} is not one of {', '.join(map(repr, options))}")
    return val


def nonempty(v: Any, w: Where, f: str) -> None:
    """A non-empty string."""
    if not isinstance(v, str) or not v.strip():
        raise w.error(f, f"expected a non-empty string, got {v!r}")


def metric(v: Any, w: Where, f: str) -> None:
    """A per-coordinate (or per-parameter) metric of a run."""
    if v not in LIST_METRICS:
        raise w.error(f, f"unknown metric {v!r}; valid: {', '.join(LIST_METRICS)}")


def coord(v: Any, w: Where, f: str) -> None:
    """A coordinate index, ``"rss"``, ``"max"`` or ``"each"`` (every coordinate, one reading
    each: :mod:`bench.evaluation.coordinates`, which also refuses ``rss`` and ``max`` over
    coordinates of different units at load)."""
    if v not in ("rss", "max", "each") and not is_index(v):
        raise w.error(f, f"expected a coordinate index (0, 1, ...), \"rss\", \"max\" or "
                      f"\"each\", got {v!r}")


def coords(v: Any, w: Where, f: str) -> None:
    """Two coordinates ``[numerator, denominator]`` (an index, ``"rss"`` or ``"max"``)."""
    if not isinstance(v, list) or len(v) != 2:
        raise w.error(f, f"expected two coordinates [numerator, denominator], got {v!r}")
    for x in v:
        if x == "each":
            raise w.error(f, "\"each\" reads one coordinate at a time; a ratio of ratios "
                          "names its two coordinates")
        coord(x, w, f)


def param(v: Any, w: Where, f: str) -> None:
    """A parameter index."""
    if not is_index(v):
        raise w.error(f, f"expected a parameter index (0, 1, ...), got {v!r}")


def first(v: Any, w: Where, f: str) -> None:
    """A number of coordinates ≥ 1."""
    if not is_index(v) or v < 1:
        raise w.error(f, f"expected a number of coordinates ≥ 1, got {v!r}")


def positive(v: Any, w: Where, f: str) -> None:
    """A positive finite number."""
    if not is_number(v) or v <= 0:
        raise w.error(f, f"expected a positive number, got {v!r}")


def key_path(v: Any, w: Where, f: str) -> None:
    """A key path into a study's result (a list of strings)."""
    if not isinstance(v, list) or not v or not all(isinstance(k, str) and k for k in v):
        raise w.error(f, f"expected a key path (a list of strings), got {v!r}")


def boolean(v: Any, w: Where, f: str) -> None:
    """true or false."""
    if not isinstance(v, bool):
        raise w.error(f, f"expected true or false, got {v!r}")


def by_params(v: Any, w: Where, f: str) -> None:
    """A list of distinct parameter indices."""
    if not isinstance(v, list) or not v or not all(is_index(i) for i in v) or len(set(v)) != len(v):
        raise w.error(f, f"expected a list of distinct parameter indices (0-based), got {v!r}")


def by_cross(v: Any, w: Where, f: str) -> None:
    """A field validated by the kind's cross-field check (it depends on another field)."""


# --- runs ------------------------------------------------------------------------------------------
def known_controller(v: Any, w: Where, f: str, among: tuple[str, ...] | None = None,
                     what: str = "") -> None:
    """A registered controller (``among``: one of these, ``what`` saying where from)."""
    from controllers import CONTROLLERS

    valid = tuple(CONTROLLERS) if among is None else among
    if v not in valid:
        raise w.error(f, f"unknown controller {v!r}{what}; valid: {', '.join(valid)}")


def run_table(v: Any, w: Where, f: str, *, controller: bool = True,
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
        # a scenario of an optional robot that is not installed (ur5-* without the extra
        # arms) is valid: its checks are not evaluated (not run), the table still loads
        if v["scenario"] not in SCENARIOS and needs_extra(v["scenario"]) is None:
            raise w.error(f, f"unknown scenario {v['scenario']!r}")
        if controller:
            known_controller(v["controller"], w, f)
        return
    sw = SWEEPS.get(v["sweep"])
    if sw is None:
        raise w.error(f, f"unknown sweep {v['sweep']!r}; valid: {', '.join(sorted(SWEEPS))}")
    vals = v["values"] if values else [v["value"]]
    if values and (not isinstance(vals, list) or len(vals) < 2):
        raise w.error(f, f"expected a list of at least two values of sweep {sw.name}, got {vals!r}")
    for x in vals:
        if frozen(x) not in [frozen(y) for y in sw.values]:
            raise w.error(f, f"{x!r} is not a value of sweep {sw.name} {list(sw.values)}")
    if controller:
        known_controller(v["controller"], w, f, sw.controllers, f" in sweep {sw.name}")


def run(v: Any, w: Where, f: str) -> None:
    """A table naming one run."""
    run_table(v, w, f)


def template(v: Any, w: Where, f: str) -> None:
    """A table naming a run without its controller."""
    run_table(v, w, f, controller=False)


def sweep_runs(v: Any, w: Where, f: str) -> None:
    """A table naming a sweep's runs (``values``)."""
    run_table(v, w, f, values=True)


def controllers(v: Any, w: Where, f: str) -> None:
    """A non-empty list of registered controllers."""
    if not isinstance(v, list) or not v:
        raise w.error(f, f"expected a non-empty list of controllers, got {v!r}")
    for c in v:
        known_controller(c, w, f)


# --- shared field groups -----------------------------------------------------------------------
def first_only_with_rss(ch: Check, w: Where) -> None:
    """The cross-field check of ``first``: only with ``coord = "rss"``."""
    cs = ch["coords"] if "coords" in ch else [ch.get("coord")]
    if "first" in ch and "rss" not in cs:
        raise w.error("first", 'only with coord = "rss" (the root-sum-square of the first k)')


#: a metric at a coordinate (with the optional ``first`` of :data:`AGG_OPT`)
AGG: dict[str, Validator] = {"metric": metric, "coord": coord}
AGG_OPT: dict[str, Validator] = {"first": first}
#: which estimates (``at``, :data:`~bench.evaluation.kinds.rows.ESTIMATES`)
AT: dict[str, Validator] = {"at": choice(*ESTIMATES)}
#: which parameters (optional)
PARAMS: dict[str, Validator] = {"params": by_params}
