"""Explanations are experiments: the evidence class of a claim's explanation, the experiments
that support an explanation blaming the model or the set-up, and whether they do.

An explanation (``claims.toml``, printed beside a verdict that is not "reproduced") names its
evidence class in its text, ``Evidence: <class>`` (:data:`CLASSES`): *sources* (a slip of the
source, with its errata id), *model* (an effect the plant lacks or has), *set-up* (a choice
the source does not print), *code*, or *unexplained*. An explanation that blames the model or
the set-up must name the experiment that supports it: a ``[[claim.experiments]]`` table, the
claim's check ``check`` (1-based) measured again on a sweep's runs (``sweep``, registered and
read by the table's run tables), with the check's own rule. The fields beside ``check``,
``sweep`` and ``text`` are the variant check's kind and inputs, validated like a check
(:func:`validate_experiments`, at load: an explanation of class model or set-up without an
experiment is refused, and must say "unexplained"; an unexplained one may list the experiments
that were tried and did not support a cause).

**Whether an experiment moves the number.** With :math:`v_0` the check as run and
:math:`v_1` the experiment's value, the distance of a value from the rule's region is

.. math::

    d(v) = \\max\\big(0,\\ \\ln(v / \\ell)\\big)\\ (\\text{rule } v < \\ell), \\qquad
    d(v) = \\max\\big(0,\\ \\ln(\\ell / v)\\big)\\ (v > \\ell),

the larger of both for ``between`` (:func:`distance`; on the linear scale, |v − ℓ|, when a
value or a bound is not positive). The experiment *supports* the explanation when the check
as run fails its rule (:math:`d(v_0) > 0`) and the experiment's value holds it, or moves toward it
by at least the margin of the table's ``[reversal]``
(V2's visible 5 %: :math:`d(v_0) - d(v_1) \\ge \\ln(1/0.95)` on the log scale; 5 % of the gap on
the linear one). A claim whose experiments all fail to support it, or are not in the results,
has the evidence class *unexplained*, whatever its text says; the movement is computed from
the runs, never typed in.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from bench.evaluation.kinds.fields import nonempty
from bench.evaluation.kinds.registry import Check, Where
from bench.experiments.scenarios import SWEEPS

#: the evidence classes an explanation names, ``Evidence: <class>``
CLASSES = ("sources", "model", "set-up", "code", "unexplained")
#: the classes that need an experiment
NEEDS_EXPERIMENT = ("model", "set-up")
#: the class of an explanation no experiment supports
UNEXPLAINED = "unexplained"
_EVIDENCE = re.compile(r"Evidence: (" + "|".join(CLASSES) + r")\b")
#: the fields of an experiment besides its variant check's kind and inputs
_OWN = ("check", "sweep", "text")
#: the fields of the claim's check an experiment keeps (its rule)
_RULE = ("op", "lo", "hi", "printed")
#: the default margin of "moves toward the source" (V2's 5 %, the [reversal] table's)
MARGIN = 1.0 / 0.95


def evidence_class(explanation: str | None) -> str | None:
    """The class an explanation names (its first ``Evidence: <class>``), or None."""
    m = _EVIDENCE.search(explanation or "")
    return m.group(1) if m else None


def variant(ex: Mapping[str, Any], ch: Check) -> dict[str, Any]:
    """The check an experiment measures: its kind and inputs, the claim's check's rule."""
    return {**{k: v for k, v in ex.items() if k not in ("check", "sweep")},
            **{k: ch[k] for k in _RULE if k in ch}}


def _names(x: Any, key: str) -> list[str]:
    """The values of ``key`` in a nest of tables and lists (the sweeps run tables name)."""
    if isinstance(x, Mapping):
        return [*([x[key]] if isinstance(x.get(key), str) else []),
                *(n for v in x.values() for n in _names(v, key))]
    if isinstance(x, list):
        return [n for v in x for n in _names(v, key)]
    return []


def validate_experiments(cl: Mapping[str, Any], validate: Callable[[Any, Where], None],
                         source: str = "claims") -> None:
    """The load-time rule of the explanations (module docstring).

    Raises:
        ConfigError: naming the claim and the field (an explanation of class model or set-up
            without an experiment; an experiment without such an explanation; a bad check
            index, an unknown sweep, a sweep the variant does not read, an invalid variant).
    """
    cid, exps = cl["id"], cl.get("experiments", [])
    w = Where(source, cid)
    cls = evidence_class(cl.get("explanation"))
    if cls in NEEDS_EXPERIMENT and not exps:
        raise w.error("explanation", f"the evidence class {cls!r} names no experiment: add a "
                      "[[claim.experiments]] table (the sweep that moves the number toward the "
                      "source) or say 'Evidence: unexplained'")
    if not isinstance(exps, list):
        raise w.error("experiments", "expected a list of [[claim.experiments]] tables")
    if exps and cls not in (*NEEDS_EXPERIMENT, UNEXPLAINED):
        raise w.error("experiments", f"only for an explanation of class model, set-up or "
                      f"unexplained (tested, not supported); the explanation names {cls!r}")
    for i, ex in enumerate(exps):
        we = Where(source, f"{cid} experiment {i + 1}")
        if not isinstance(ex, dict) or not set(_OWN) <= set(ex):
            raise we.error("experiments", f"expected the fields {', '.join(_OWN)} and the "
                           f"variant check's kind and inputs, got {ex!r}")
        nonempty(ex["text"], we, "text")
        n = ex["check"]
        if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= len(cl["checks"]):
            raise we.error("check", f"expected a check number 1..{len(cl['checks'])}, got {n!r}")
        if ex["sweep"] not in SWEEPS:
            raise we.error("sweep", f"unknown sweep {ex['sweep']!r} (python -m bench list)")
        for f in _RULE:
            if f in ex:
                raise we.error(f, "the rule is the claim's check's; an experiment names none")
        v = variant(ex, cl["checks"][n - 1])
        if ex["sweep"] not in _names(v, "sweep"):
            raise we.error("sweep", f"the variant check reads no run of {ex['sweep']!r}")
        validate(v, we)


def distance(v: float, op: str, lo: float, hi: float | None = None) -> float:
    """How far ``v`` lies from the rule's region (module docstring; 0 inside, nan for nan)."""
    if math.isnan(v):
        return math.nan
    bounds = [("<", lo)] if op == "<" else [(">", lo)] if op == ">" else [(">", lo), ("<", hi)]
    out = 0.0
    for side, b in bounds:
        assert b is not None
        if v > 0 and b > 0 and math.isfinite(v):
            d = math.log(v / b) if side == "<" else math.log(b / v)
        else:
            d = (v - b) if side == "<" else (b - v)
        out = max(out, d)
    return out


def _log_scale(*vals: float) -> bool:
    return all(v > 0 and math.isfinite(v) for v in vals)


def judge(cl: Mapping[str, Any], checks: Sequence[Mapping[str, Any]],
          measure: Callable[[Check], dict[str, Any]], margin: float = MARGIN) -> dict[str, Any]:
    """The evidence of an evaluated claim: the class its explanation names, each experiment's
    outcome and the class the experiments support (module docstring).

    Args:
        cl: the claim as in the table (``explanation``, ``experiments``).
        checks: its evaluated checks (``value``, ``holds``).
        measure: ``measure(check) -> {value, holds[, missing][, not_run]}``.
        margin: the factor an experiment must move the number by (default V2's 1/0.95).

    Returns:
        ``{"declared", "class", "experiments": [{check, sweep, text, as_run, value, holds,
        moved, supports[, missing]}]}``; ``class`` is the declared one if some experiment
        supports it, else :data:`UNEXPLAINED` (None without an explanation class).
    """
    declared = evidence_class(cl.get("explanation"))
    outs = []
    for ex in cl.get("experiments", []):
        ch = checks[ex["check"] - 1]
        res = measure(variant(ex, ch))
        v0, v1 = float(ch["value"]), float(res["value"])
        d0 = distance(v0, ch["op"], ch["lo"], ch.get("hi"))
        d1 = distance(v1, ch["op"], ch["lo"], ch.get("hi"))
        moved = d0 - d1  # > 0: toward the rule of the source
        bounds = [ch["lo"], *([ch["hi"]] if "hi" in ch else [])]
        enough = (math.log(margin) if _log_scale(v0, v1, *bounds)
                  else (1.0 - 1.0 / margin) * abs(d0))
        # a check that holds as run has no gap to explain: nothing supports a cause there
        supports = not math.isnan(d0) and d0 > 0 and (
            bool(res["holds"]) or (not math.isnan(moved) and moved >= enough))
        outs.append({"check": ex["check"], "sweep": ex["sweep"], "text": ex["text"],
                     "as_run": v0, "value": v1, "holds": res["holds"], "moved": moved,
                     "supports": supports,
                     **({"missing": res["missing"]} if "missing" in res else {})})
    cls = declared
    if declared in NEEDS_EXPERIMENT and not any(o["supports"] for o in outs):
        cls = UNEXPLAINED
    return {"declared": declared, "class": cls, "experiments": outs}


def format_experiment(o: Mapping[str, Any]) -> str:
    """One experiment's line: the check's value as run → in the experiment, and the verdict."""
    what = ("holds the rule" if o["holds"] and o["supports"] else
            "holds, as the check already does (nothing to explain)" if o["holds"] else
            "not measured" if math.isnan(o["value"]) else
            f"moves toward the source (distance −{o['moved']:.3g})" if o["supports"] else
            "does not move toward the source (a value is infinite)" if math.isnan(o["moved"])
            else f"does not move toward the source (distance change {-o['moved']:+.3g})")
    return (f"experiment {o['sweep']} (check {o['check']}): {o['as_run']:.4g} → "
            f"{o['value']:.4g}, {what}")


def check_evidence_table(claims: list[dict[str, Any]], validate: Callable[[Any, Where], None],
                         source: str = "claims") -> None:
    """:func:`validate_experiments` for every claim of a table."""
    for cl in claims:
        validate_experiments(cl, validate, source)


__all__ = ["CLASSES", "MARGIN", "NEEDS_EXPERIMENT", "UNEXPLAINED", "check_evidence_table",
           "distance", "evidence_class", "format_experiment", "judge", "validate_experiments",
           "variant"]
