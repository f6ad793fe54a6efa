"""The report's numbers (bench.reporting.numbers): 4 significant digits, never a misleading round."""

from __future__ import annotations

import pytest

from bench.reporting.numbers import (
    DASH,
    check_rule_text,
    check_value_text,
    distinct,
    rule_text,
    seq,
    sig,
    value_text,
)


@pytest.mark.parametrize(("x", "text"), [
    (1.00028, "1.000"), (0.84771, "0.8477"), (10.0, "10"), (0.95, "0.95"), (0.0, "0"),
    (1290.8673, "1291"), (1.23456e-5, "1.235e-5"), (123456.0, "1.235e+5"), (-120.73, "-120.7"),
    (3, "3"), (None, DASH), ("nan", DASH), (float("nan"), DASH), ("inf", "∞"),
    (float("-inf"), "−∞"), (True, "yes"), (False, "no"), ("never", "never"),
])
def test_sig(x, text):
    assert sig(x) == text


def test_distinct_from_its_threshold():
    """A value next to its threshold gets the digits that tell them apart, on both sides."""
    assert distinct(1.00028, 1.0) == "1.0003"  # not "1.000" beside "< 1"
    assert distinct(0.99995, 1.0) == "0.99995"
    assert distinct(1.2854, 1.25) == "1.285"  # far enough: 4 digits
    assert distinct(5.0, 5.0) == "5"  # equal: nothing to tell apart
    assert distinct(1.0000001, 1.0) == "1.0000001"  # up to 8 digits
    assert distinct(1.000000001, 1.0) == "1.0000000"  # beyond 8: 8 digits, no more


def test_check_texts():
    c = {"kind": "ratio", "op": "<", "lo": 1.0, "value": 1.00028, "holds": False}
    assert (check_value_text(c), check_rule_text(c)) == ("1.0003", "< 1")
    assert "1 (< 1)" not in f"{check_value_text(c)} ({check_rule_text(c)})"
    c = {"kind": "ratio", "op": "between", "lo": 0.8, "hi": 1.25, "value": 1.2854, "holds": False}
    assert (check_value_text(c), check_rule_text(c)) == ("1.285", "0.8 … 1.25")
    assert check_rule_text({"op": "between", "lo": 25.0, "hi": 25.0}) == "= 25"
    assert rule_text(">", 1.0526315789473684) == "> 1.053"
    # a run completing is a yes/no outcome, its rule = yes (op >) or = no (op <)
    done = {"kind": "completed", "op": ">", "lo": 0.5, "value": 1.0, "holds": True}
    assert (check_value_text(done), check_rule_text(done)) == ("yes", "= yes")
    failed = {"kind": "completed", "op": "<", "lo": 0.5, "value": 1.0, "holds": False}
    assert (check_value_text(failed), check_rule_text(failed)) == ("yes", "= no")
    assert check_value_text({"op": ">", "lo": 1.05, "value": "nan", "holds": None}) == DASH
    assert check_value_text({"op": ">", "lo": 1.05, "value": "inf", "holds": True}) == "∞"


def test_value_and_seq():
    assert seq([0.0023049337, None, 2.0]) == "0.002305, —, 2"
    assert value_text([]) == DASH and value_text(None) == DASH
    assert value_text({"a": 1.0, "b": [1.5, 2.25]}) == "a: 1; b: 1.5, 2.25"
