"""Numbers and rules as the report prints them: 4 significant digits, never a misleading round.

A value is printed to 4 significant digits (``1.00028`` → ``1.000``, ``0.84771`` → ``0.8477``);
a value that is exactly a short number stays short (``10.0`` → ``10``, ``0.95`` → ``0.95``).
A check's value is printed with as many more digits (up to 8) as it takes to differ from its
threshold's text, so that ``0.99995`` against ``< 1`` never reads ``1.000 (< 1)``. Missing
values (None, NaN) are ``—``; infinities ``∞`` / ``−∞``; booleans ``yes`` / ``no``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

#: the text of a missing value in every table of the report
DASH = "—"
#: significant digits of the report's numbers
DIGITS = 4


def _float(x: Any) -> float | None:
    """``x`` as a float (JSON's ``"inf"``, ``"nan"`` strings too); None when not a number."""
    if isinstance(x, bool) or x is None:
        return None
    if isinstance(x, int | float):
        return float(x)
    if isinstance(x, str):
        try:
            return float(x)
        except ValueError:
            return None
    return None


def sig(x: Any, digits: int = DIGITS) -> str:
    """A number to ``digits`` significant digits (trailing zeros kept when the value is not
    exactly the shorter number); None / NaN → ``—``; bool → ``yes``/``no``; text unchanged."""
    if isinstance(x, bool):
        return "yes" if x else "no"
    v = _float(x)
    if v is None:
        return DASH if x is None else str(x)
    if math.isnan(v):
        return DASH
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    short = f"{v:.{digits}g}"
    text = short if float(short) == v else f"{v:#.{digits}g}".replace(".e", "e")
    text = text[:-1] if text.endswith(".") else text
    return text.replace("e+0", "e+").replace("e-0", "e-")


def distinct(x: float, ref: float, digits: int = DIGITS) -> str:
    """``x`` to ``digits`` significant digits, or more (up to 8) while its text reads as the
    same number as ``ref``'s (a value beside its threshold)."""
    if x == ref or not (math.isfinite(x) and math.isfinite(ref)):
        return sig(x, digits)
    for d in range(digits, 9):
        if float(sig(x, d)) != float(sig(ref, DIGITS)):
            return sig(x, d)
    return sig(x, 8)


def seq(values: Iterable[Any], digits: int = DIGITS) -> str:
    """Values joined with ``", "`` (each by :func:`sig`)."""
    return ", ".join(sig(v, digits) for v in values)


def value_text(v: Any) -> str:
    """Any study value as a cell: numbers by :func:`sig`, lists joined, None → ``—``."""
    if isinstance(v, list | tuple):
        return seq(v) if v else DASH
    if isinstance(v, Mapping):
        return "; ".join(f"{k}: {value_text(x)}" for k, x in v.items())
    return sig(v)


def rule_text(op: str, lo: Any, hi: Any = None) -> str:
    """A check's rule: ``< 1.05``, ``> 0.5``, ``0.8 … 1.25`` (``= 25`` for a one-point range)."""
    if op == "between":
        if hi is None:
            return f"≥ {sig(lo)}"
        if _float(lo) == _float(hi):
            return f"= {sig(lo)}"
        return f"{sig(lo)} … {sig(hi)}"
    return f"{op} {sig(lo)}"


def check_value_text(c: Mapping[str, Any]) -> str:
    """A check's measured value beside its rule: a run completing is ``yes``/``no``; a value
    printed distinctly from its threshold (:func:`distinct`); ``—`` when not measured."""
    v = _float(c.get("value"))
    if c.get("holds") is None and (v is None or math.isnan(v)):
        return DASH
    if c.get("kind") == "completed" and v is not None:
        return "yes" if v > 0.5 else "no"
    if v is None:
        return DASH
    refs = [r for r in (_float(c.get("lo")), _float(c.get("hi"))) if r is not None]
    near = min(refs, key=lambda r: abs(r - v), default=None) if math.isfinite(v) else None
    return sig(v) if near is None else distinct(v, near)


def check_rule_text(c: Mapping[str, Any]) -> str:
    """A check's rule as text; a *completed* check reads ``= yes`` / ``= no``."""
    if c.get("kind") == "completed":
        return "= yes" if c["op"] == ">" else "= no"
    return rule_text(c["op"], c.get("lo"), c.get("hi"))
