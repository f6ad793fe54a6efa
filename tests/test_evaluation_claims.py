"""The claims evaluator (bench/evaluation/claims.py, bench/data/claims.toml) on synthetic data.

No simulation: metric rows are built by a small fixture for chosen :class:`RunId` s with chosen
metric values, studies by hand. Each *kind* of check is tested generically, on checks written in
the test (not on the shipped claims): its measured value at the threshold and just beyond it on
both sides for every rule (``<`` and ``>`` strict, ``between`` inclusive), its arithmetic
(x/0 = ±inf, 0/0 not evaluated) and its missing inputs (absent, diverged or unmeasured run,
study not run) → not evaluated, never an exception. Then the loader's validation, the verdict
rules, and the shipped table: well formed, and every claim evaluates on a synthetic full
benchmark.
"""

from __future__ import annotations

import copy
import math
import random
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from bench.errors import ConfigError
from bench.evaluation import claims as C
from bench.evaluation.kinds.registry import KINDS
from bench.evaluation.kinds.rows import run_id
from bench.experiments.runid import RunId
from bench.experiments.scenarios import SCENARIOS, SWEEPS

K, S = "kelly", "slotine_li"


def sc(name: str, controller: str | None = None) -> dict[str, Any]:
    """A run table for a scenario's own run (a template without controller if None)."""
    return {"scenario": name} if controller is None else {"scenario": name, "controller": controller}


def sw(name: str, value: Any, controller: str) -> dict[str, Any]:
    """A run table for a point of a sweep."""
    return {"sweep": name, "value": value, "controller": controller}


def rid(spec: dict[str, Any]) -> RunId:
    if "sweep" in spec:
        return SWEEPS[spec["sweep"]].run_id(spec["value"], spec["controller"])
    return SCENARIOS[spec["scenario"]].run_id(spec["controller"])


class Lab:
    """Synthetic metric rows (like ``metrics.json``), keyed by the RunId text, and studies.

    A row starts neutral: ``n`` coordinates with every RMS error 1, ``p`` parameters with
    estimates at the true values 1 and fluctuation 1.
    """

    def __init__(self) -> None:
        self.rows: dict[str, dict[str, Any]] = {}
        self.studies: dict[str, Any] = {}

    def row(self, run: RunId | dict[str, Any], n: int = 2, p: int = 3, **metrics: Any) -> dict[str, Any]:
        run = run if isinstance(run, RunId) else rid(run)
        key = str(run)
        if key not in self.rows:
            self.rows[key] = {
                "run_id": key, "scenario": run.scenario, "controller": run.controller,
                "diverged": False, "diverged_at": None, "diverged_reason": None,
                **{k: [1.0] * n for k in ("rms_error", "max_error", "rms_error_after_1s",
                                           "rms_error_first_0p5s", "rms_error_after_0p5s")},
                **{k: [1.0] * p for k in ("theta_true", "theta_hat_final", "theta_fluct",
                                           "theta_at_1s")},
            }
        self.rows[key].update(metrics)
        return self.rows[key]

    def evaluate(self, table: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return C.evaluate_claims(list(self.rows.values()), self.studies, table)

    def one(self, chk: dict[str, Any]) -> dict[str, Any]:
        """The evaluated check ``chk`` (in a one-claim table)."""
        return self.evaluate([claim(chk)])[0]["checks"][0]


def claim(*checks: dict[str, Any], cid: str = "X1") -> dict[str, Any]:
    return {"id": cid, "source": "test §0", "wording": "a claim", "checks": list(checks)}


def chk(kind: str, op: str = ">", lo: float = 1.0, hi: float | None = None, **fields: Any) -> dict[str, Any]:
    out = {"text": f"a {kind} check", "kind": kind, **fields, "op": op, "lo": lo}
    if hi is not None:
        out["hi"] = hi
    return out


@pytest.fixture
def lab() -> Lab:
    return Lab()


# =================================================================================================
# one setup per kind: the check's inputs, and a setter giving the measured value v
# =================================================================================================
EQ_K, EQ_S = sc("rt-equivalent", K), sc("rt-equivalent", S)
XYE_K, XYE_S = sc("xy-exp-rigid-diagonal", K), sc("xy-exp-rigid-diagonal", S)


def _value(lab: Lab, v: float) -> None:
    lab.row(EQ_K, rms_error_after_1s=[0.0, v])  # RSS of (0, v) = v


def _ratio(lab: Lab, v: float) -> None:
    lab.row(EQ_K, rms_error=[7.0, v])
    lab.row(EQ_S, rms_error=[3.0, 1.0])


def _ratio_first(lab: Lab, v: float) -> None:  # RSS of the first 2 of 4 coordinates
    lab.row(XYE_K, n=4, p=4, rms_error=[v, 0.0, 9.0, 9.0])
    lab.row(XYE_S, n=4, p=4, rms_error=[0.0, 1.0, 5.0, 5.0])


def _ratio_of_ratios(lab: Lab, v: float) -> None:  # (y_k / y_s) / (x_k / x_s) = (v / 1) / (2 / 2)
    lab.row(EQ_K, rms_error=[2.0, v])
    lab.row(EQ_S, rms_error=[2.0, 1.0])


def _relative_change(lab: Lab, v: float) -> None:  # |(1 + v) − 1| / 1
    lab.row(sc("rt-motor-friction", K), rms_error=[0.0, 1.0 + v])
    lab.row(sw("B2-theta0", 0.0, K), rms_error=[1.0, 0.0])


def _theta_error(lab: Lab, v: float) -> None:  # max |θ̂ − θ|/θ with θ = 4: (4 + 4v − 4)/4
    lab.row(EQ_K, theta_true=[4.0, 4.0, 4.0], theta_hat_final=[4.0, 4.0 + 4.0 * v, 4.0])


def _theta_ratio(lab: Lab, v: float) -> None:  # min θ̂/θ with θ = 2
    lab.row(EQ_K, theta_true=[2.0, 2.0, 2.0], theta_hat_final=[2.0 * v + 2.0, 2.0 * v, 2.0 * v + 4.0])


def _fluct_ratio(lab: Lab, v: float) -> None:  # Σ fluct/θ with θ = 2
    lab.row(EQ_K, theta_true=[2.0] * 3, theta_fluct=[0.0, 2.0 * v, 0.0])
    lab.row(EQ_S, theta_true=[2.0] * 3, theta_fluct=[1.0, 0.0, 1.0])


def _bias_ratio(lab: Lab, v: float) -> None:  # |θ̂_2 − θ_2|: 2 − (2 − v) = v over 3 − 2 = 1
    lab.row(sc("xy-sim", K), p=4, theta_true=[2.0] * 4, theta_hat_final=[9.0, 2.0, 2.0 - v, 9.0])
    lab.row(sc("xy-sim-rigid", K), p=4, theta_true=[2.0] * 4, theta_hat_final=[9.0, 9.0, 3.0, 9.0])


def _study(lab: Lab, v: float) -> None:
    lab.studies["some-study"] = {"flex/kelly": {"limit_hz": v}}


def _study_difference(lab: Lab, v: float) -> None:  # (3 + v) − 3
    lab.studies["some-study"] = {"a": {"x": 3.0 + v}, "b": {"x": 3.0}}


def _study_ratio(lab: Lab, v: float) -> None:
    lab.studies["some-study"] = {"a": {"x": 3.0 * v}, "b": {"x": 3.0}}


def _min_ratio(lab: Lab, v: float) -> None:  # one controller tracking (2⁻⁶ ≤ 0.05), ratio v
    lab.row(sc("rt-equivalent", "aid"), rms_error=[2.0**-6, 0.0])
    lab.row(sc("rt-motor-friction", "aid"), rms_error=[0.0, v * 2.0**-6])


def _theta_error_params(lab: Lab, v: float) -> None:  # min over θ̄1, θ̄3 of ε: (v, 2v)
    lab.row(EQ_K, theta_true=[4.0] * 3, theta_mean_last=[4.0 + 4.0 * v, 40.0, 4.0 + 8.0 * v])


def _theta_drift(lab: Lab, v: float) -> None:
    lab.row(EQ_K, theta_drift=[0.0, v, 0.5 * v])


def _unsettled(lab: Lab, v: float) -> None:  # max(δ, F): δ = v/2, F = 2v/2
    lab.row(EQ_K, theta_true=[2.0] * 3, theta_drift=[0.5 * v, 0.0, 0.0],
            theta_fluct_detrended=[0.0, 2.0 * v, 0.0])


def _fluct_max(lab: Lab, v: float) -> None:  # F_i = fluct_i / 2
    lab.row(EQ_K, theta_true=[2.0] * 3, theta_fluct_detrended=[0.0, 2.0 * v, v])


def _fluct_ratio_detrended(lab: Lab, v: float) -> None:  # the raw theta_fluct is not read
    lab.row(EQ_K, theta_true=[2.0] * 3, theta_fluct_detrended=[0.0, 2.0 * v, 0.0],
            theta_fluct=[9.0] * 3)
    lab.row(EQ_S, theta_true=[2.0] * 3, theta_fluct_detrended=[1.0, 0.0, 1.0],
            theta_fluct=[1.0] * 3)


def _theta_error_ratio(lab: Lab, v: float) -> None:  # max ε of a = v; max ε of b = 1
    lab.row(EQ_K, theta_true=[4.0] * 3, theta_mean_last=[4.0, 4.0 + 4.0 * v, 4.0])
    lab.row(EQ_S, theta_true=[4.0] * 3, theta_mean_last=[8.0, 4.0, 4.0])


def _gap_same(lab: Lab, v: float) -> None:  # |θ̄a − θ̄b| / |θ̄b| = 2v / 2
    lab.row(EQ_K, theta_mean_last=[2.0, 2.0 + 2.0 * v, 2.0], theta_fluct_detrended=[0.0] * 3)
    lab.row(EQ_S, theta_mean_last=[2.0, 2.0, 2.0], theta_fluct_detrended=[0.0] * 3)


def _gap_differ(lab: Lab, v: float) -> None:  # 5 % of 20 = 1 > 2σ: z = |Δ| / 1, min over all
    lab.row(EQ_K, theta_mean_last=[20.0 + v, 29.0, 11.0], theta_fluct_detrended=[0.25] * 3)
    lab.row(EQ_S, theta_mean_last=[20.0, 20.0, 20.0], theta_fluct_detrended=[0.25] * 3)


G3 = {"sweep": "B1-gamma", "values": [50.0, 100.0, 200.0], "controller": K}


def _step_ratio(lab: Lab, v: float) -> None:  # steps v/1 and (v/8)/v = 1/8: the largest is v
    for val, x in zip(G3["values"], (1.0, v, 0.125 * v), strict=True):
        lab.row(sw("B1-gamma", val, K), rms_error=[0.0, x])


def _ratio_to_min(lab: Lab, v: float) -> None:  # v / min(2, 1)
    lab.row(sw("B1-gamma", 200.0, K), rms_error=[0.0, v])
    lab.row(sw("B1-gamma", 50.0, K), rms_error=[0.0, 2.0])
    lab.row(sw("B1-gamma", 100.0, K), rms_error=[1.0, 0.0])


def _effect_ratio(lab: Lab, v: float) -> None:  # |(1 + v)/1 − 1| / |2/1 − 1|
    lab.row(sc("rt-motor-friction", K), rms_error=[0.0, 1.0 + v])
    lab.row(sw("B2-theta0", 0.0, K), rms_error=[1.0, 0.0])
    lab.row(sc("rt-motor", K), rms_error=[2.0, 0.0])
    lab.row(EQ_K, rms_error=[0.0, 1.0])


def _window_ratio(lab: Lab, v: float) -> None:
    lab.row(EQ_K, rms_error_last_1s=[0.0, v], rms_error_first_1s=[1.0, 0.0])


def _study_min(lab: Lab, v: float) -> None:
    lab.studies["some-study"] = {"a": {"x": 9.0}, "b": {"x": v}}


KIND_SETUPS: dict[str, tuple[dict[str, Any], Callable[[Lab, float], None]]] = {
    "theta_error-params": ({"run": EQ_K, "at": "mean", "params": [0, 2], "reduce": "min"},
                           _theta_error_params),
    "theta_drift": ({"run": EQ_K}, _theta_drift),
    "unsettled": ({"run": EQ_K}, _unsettled),
    "fluct_max": ({"run": EQ_K}, _fluct_max),
    "fluct_ratio-detrended": ({"a": EQ_K, "b": EQ_S, "detrended": True}, _fluct_ratio_detrended),
    "theta_error_ratio": ({"a": EQ_K, "b": EQ_S}, _theta_error_ratio),
    "estimate_gap-same": ({"a": EQ_K, "b": EQ_S, "mode": "same"}, _gap_same),
    "estimate_gap-differ": ({"a": EQ_K, "b": EQ_S, "mode": "differ", "among": "all"}, _gap_differ),
    "step_ratio": ({"runs": G3, "of": "metric", "metric": "rms_error", "coord": "rss",
                    "direction": "decreasing"}, _step_ratio),
    "ratio_to_min": ({"a": sw("B1-gamma", 200.0, K),
                      "runs": {**G3, "values": [50.0, 100.0]}, "metric": "rms_error",
                      "coord": "rss"}, _ratio_to_min),
    "effect_ratio": ({"a": sc("rt-motor-friction", K), "b": sw("B2-theta0", 0.0, K),
                      "c": sc("rt-motor", K), "d": EQ_K, "metric": "rms_error", "coord": "rss"},
                     _effect_ratio),
    "window_ratio": ({"run": EQ_K, "metric": "rms_error_last_1s",
                      "metric_b": "rms_error_first_1s", "coord": "rss"}, _window_ratio),
    "study-min": ({"study": "some-study", "a": ["a", "x"], "b": ["b", "x"], "combine": "min"},
                  _study_min),
    "value": ({"run": EQ_K, "metric": "rms_error_after_1s", "coord": "rss"}, _value),
    "ratio": ({"a": EQ_K, "b": EQ_S, "metric": "rms_error", "coord": 1}, _ratio),
    "ratio-first": ({"a": XYE_K, "b": XYE_S, "metric": "rms_error", "coord": "rss", "first": 2},
                    _ratio_first),
    "ratio_of_ratios": ({"a": EQ_K, "b": EQ_S, "metric": "rms_error", "coords": [1, 0]},
                        _ratio_of_ratios),
    "relative_change": ({"a": sc("rt-motor-friction", K), "b": sw("B2-theta0", 0.0, K),
                         "metric": "rms_error", "coord": "rss"}, _relative_change),
    "theta_error": ({"run": EQ_K, "at": "end"}, _theta_error),
    "theta_ratio": ({"run": EQ_K, "at": "end"}, _theta_ratio),
    "fluct_ratio": ({"a": EQ_K, "b": EQ_S}, _fluct_ratio),
    "bias_ratio": ({"a": sc("xy-sim", K), "b": sc("xy-sim-rigid", K), "param": 2, "at": "end"},
                   _bias_ratio),
    "study": ({"study": "some-study", "a": ["flex/kelly", "limit_hz"]}, _study),
    "study-difference": ({"study": "some-study", "a": ["a", "x"], "b": ["b", "x"],
                          "combine": "difference"}, _study_difference),
    "study-ratio": ({"study": "some-study", "a": ["a", "x"], "b": ["b", "x"], "combine": "ratio",
                     "null": "inf"}, _study_ratio),
    "min_ratio_over_controllers": ({"a": sc("rt-motor-friction"), "b": sc("rt-equivalent"),
                                    "controllers": [K, "aid"], "metric": "rms_error",
                                    "coord": "rss", "b_at_most": 0.05}, _min_ratio),
}
#: the kinds measured on runs (the study kinds read only studies)
RUN_SETUPS = [k for k in KIND_SETUPS if not k.startswith("study")]


def _kind(setup: str) -> str:
    return setup.split("-")[0]


def test_every_kind_has_a_setup():
    """Guards this file: a kind added to claims.py must get a generic test here."""
    # monotone, argmin, spread and completed give no arbitrary value: tested on their own below
    assert {_kind(k) for k in KIND_SETUPS} | {"monotone", "argmin", "spread",
                                               "completed"} == set(KINDS)


def _threshold_cases():
    """Per kind and rule: at the threshold and a relative 1e-6 either side."""
    eps = 1e-6
    for setup in KIND_SETUPS:
        for op, lo, hi, cases in (
            ("<", 0.25, None, [(0.25, False), (0.25 * (1 - eps), True), (0.25 * (1 + eps), False)]),
            (">", 2.0, None, [(2.0, False), (2.0 * (1 + eps), True), (2.0 * (1 - eps), False)]),
            ("between", 0.5, 2.0, [(0.5, True), (2.0, True), (1.0, True),
                                   (0.5 * (1 - eps), False), (2.0 * (1 + eps), False)]),
        ):
            for v, exp in cases:
                yield pytest.param(setup, op, lo, hi, v, exp, id=f"{setup}-{op}{lo:g}-at-{v:.9g}")


@pytest.mark.parametrize(("setup", "op", "lo", "hi", "v", "expected"), list(_threshold_cases()))
def test_kind_at_and_around_threshold(lab, setup, op, lo, hi, v, expected):
    fields, setter = KIND_SETUPS[setup]
    setter(lab, v)
    got = lab.one(chk(_kind(setup), op, lo, hi, **fields))
    if v in (lo, hi, 1.0):
        assert got["value"] == v  # exactly at the threshold (the synthetic data are exact)
    else:
        assert got["value"] == pytest.approx(v, rel=1e-12)
    assert got["holds"] is expected
    assert "missing" not in got


@pytest.mark.parametrize("setup", RUN_SETUPS)
def test_missing_run_is_not_evaluated(lab, setup):
    """Each run a check reads is necessary: without it the check is not evaluated and names
    the run."""
    fields, setter = KIND_SETUPS[setup]
    setter(lab, 1.5)
    full = copy.deepcopy(lab)
    assert lab.one(chk(_kind(setup), **fields))["holds"] is True
    for run in full.rows:
        lab.rows = copy.deepcopy(full.rows)
        del lab.rows[run]
        got = lab.one(chk(_kind(setup), **fields))
        assert got["holds"] is None and math.isnan(got["value"]), run
        if _kind(setup) != "min_ratio_over_controllers":  # skips controllers without both runs
            assert f"run {run} not in results" in got["missing"]


@pytest.mark.parametrize("setup", [s for s in RUN_SETUPS if s != "min_ratio_over_controllers"])
def test_diverged_run_is_not_evaluated(lab, setup):
    fields, setter = KIND_SETUPS[setup]
    setter(lab, 1.5)
    for run in list(lab.rows):
        lab2 = copy.deepcopy(lab)
        lab2.rows[run].update(diverged=True, diverged_at=0.123, diverged_reason="error beyond bound")
        got = lab2.one(chk(_kind(setup), **fields))
        assert got["holds"] is None and f"run {run} diverged at 0.123 s" in got["missing"]


@pytest.mark.parametrize("setup", RUN_SETUPS)
def test_none_metrics_are_not_evaluated(lab, setup):
    """A metric stored as None (not measurable) makes the value nan: not evaluated, neither a
    crash nor a pass."""
    fields, setter = KIND_SETUPS[setup]
    setter(lab, 1.5)
    for run in list(lab.rows):
        lab2 = copy.deepcopy(lab)
        r = lab2.rows[run]
        for k, v in r.items():
            if isinstance(v, list):
                r[k] = [None] * len(v)
        got = lab2.one(chk(_kind(setup), **fields))
        assert got["holds"] is None and math.isnan(got["value"]) and got["missing"], run


def test_incomplete_rows_are_not_evaluated(lab):
    _ratio(lab, 1.5)
    del lab.rows[str(rid(EQ_K))]["rms_error"]  # an older metrics file
    got = lab.one(chk("ratio", **KIND_SETUPS["ratio"][0]))
    assert got["holds"] is None and "incomplete data (KeyError" in got["missing"]
    _ratio(lab, 1.5)
    lab.rows[str(rid(EQ_K))]["rms_error"] = [1.0]  # too short
    got = lab.one(chk("ratio", **KIND_SETUPS["ratio"][0]))
    assert got["holds"] is None and "IndexError" in got["missing"]


# --- arithmetic: IEEE division, absolute values, aggregates --------------------------------------
@pytest.mark.parametrize(("setup", "zero_b", "zero_a"), [
    ("ratio", lambda lab: lab.row(EQ_S, rms_error=[3.0, 0.0]),
     lambda lab: lab.row(EQ_K, rms_error=[7.0, 0.0])),
    ("fluct_ratio", lambda lab: lab.row(EQ_S, theta_fluct=[0.0, 0.0, 0.0]),
     lambda lab: lab.row(EQ_K, theta_fluct=[0.0, 0.0, 0.0])),
    ("bias_ratio", lambda lab: lab.row(sc("xy-sim-rigid", K), theta_hat_final=[9.0, 9.0, 2.0, 9.0]),
     lambda lab: lab.row(sc("xy-sim", K), theta_hat_final=[9.0, 9.0, 2.0, 9.0])),
    ("relative_change", lambda lab: lab.row(sw("B2-theta0", 0.0, K), rms_error=[0.0, 0.0]),
     lambda lab: lab.row(sc("rt-motor-friction", K), rms_error=[0.0, 0.0])),
])
def test_zero_denominator_is_infinite(lab, setup, zero_b, zero_a):
    """x / 0 = +inf (a '>' check holds, a '<' check fails); 0 / 0 is not evaluated."""
    fields, setter = KIND_SETUPS[setup]
    setter(lab, 1.5)
    zero_b(lab)
    for op, holds in ((">", True), ("<", False)):
        got = lab.one(chk(_kind(setup), op, 1.0, **fields))
        assert got["value"] == math.inf and got["holds"] is holds
    zero_a(lab)
    got = lab.one(chk(_kind(setup), **fields))
    assert math.isnan(got["value"]) and got["holds"] is None
    assert "not a number" in got["missing"]


def test_relative_change_is_absolute(lab):
    fields, _ = KIND_SETUPS["relative_change"]
    lab.row(sc("rt-motor-friction", K), rms_error=[0.0, 0.75])
    lab.row(sw("B2-theta0", 0.0, K), rms_error=[1.0, 0.0])
    assert lab.one(chk("relative_change", **fields))["value"] == 0.25


def test_rss_aggregate(lab):
    """coord = "rss": root-sum-square over all coordinates (3-4-5); first = k: the first k."""
    lab.row(EQ_K, rms_error=[3.0, 4.0])
    lab.row(EQ_S, rms_error=[1.0, 0.0])
    assert lab.one(chk("ratio", a=EQ_K, b=EQ_S, metric="rms_error", coord="rss"))["value"] == 5.0
    assert lab.one(chk("ratio", a=EQ_K, b=EQ_S, metric="rms_error", coord="rss", first=1))[
        "value"] == 3.0
    assert lab.one(chk("ratio", a=EQ_K, b=EQ_S, metric="rms_error", coord=0))["value"] == 3.0


def test_estimates_at_1s_and_at_the_end(lab):
    lab.row(EQ_K, theta_true=[4.0] * 3, theta_hat_final=[4.0, 5.0, 4.0], theta_at_1s=[6.0, 4.0, 4.0])
    assert lab.one(chk("theta_error", run=EQ_K, at="end"))["value"] == 0.25
    assert lab.one(chk("theta_error", run=EQ_K, at="1s"))["value"] == 0.5
    assert lab.one(chk("theta_ratio", run=EQ_K, at="1s"))["value"] == 1.0


def test_sweep_runs_are_found_by_their_runid(lab):
    """A sweep point is named by its RunId text (study, base scenario, point, controller); an
    integer value in the table names the sweep's float value."""
    assert run_id(sw("B2-theta0", 0, K)) == SWEEPS["B2-theta0"].run_id(0.0, K)
    assert str(run_id(sw("B2-theta0", 0, K))) == "B2-theta0__rt-motor__theta0_fraction=0.0__kelly"
    _relative_change(lab, 0.5)
    assert str(rid(sw("B2-theta0", 0.0, K))) in lab.rows
    fields = {**KIND_SETUPS["relative_change"][0], "b": sw("B2-theta0", 0, K)}
    assert lab.one(chk("relative_change", **fields))["value"] == 0.5


# --- monotone --------------------------------------------------------------------------------
_G = [50.0, 100.0, 200.0]


def _mono_rows(lab: Lab, seq: list[float], of: str) -> None:
    for x, g in zip(seq, _G, strict=True):
        run = sw("B1-gamma", g, K)
        if of == "metric":
            lab.row(run, rms_error=[x, 0.0])
        elif of == "theta_error":  # relative error x/4 at 1 s, θ = 1
            lab.row(run, theta_at_1s=[1.0 + x / 4, 1.0, 1.0])
        else:
            lab.row(run, theta_fluct=[x, 0.0, 0.0])


_MONO = {"metric": {"metric": "rms_error", "coord": "rss"}, "theta_error": {"at": "1s"}, "fluct": {}}


@pytest.mark.parametrize("of", list(_MONO))
@pytest.mark.parametrize("direction", ["decreasing", "increasing"])
@pytest.mark.parametrize(("seq", "dec"), [([3.0, 2.0, 1.0], 1.0), ([1.0, 2.0, 3.0], 0.0),
                                          ([3.0, 3.0, 1.0], 0.0), ([1.0, 3.0, 2.0], 0.0),
                                          ([1.0, 1.0, 1.0], 0.0)])
def test_monotone(lab, of, direction, seq, dec):
    """1 if strictly monotone in the claimed sense (holds > 0.5), else 0; a tie is not
    monotone."""
    _mono_rows(lab, seq, of)
    expect = dec if direction == "decreasing" else float(seq == [1.0, 2.0, 3.0])
    runs = {"sweep": "B1-gamma", "values": _G, "controller": K}
    got = lab.one(chk("monotone", ">", 0.5, runs=runs, of=of, direction=direction, **_MONO[of]))
    assert got["value"] == expect and got["holds"] is (expect == 1.0)


def test_monotone_follows_the_order_of_values(lab):
    _mono_rows(lab, [3.0, 2.0, 1.0], "metric")
    runs = {"sweep": "B1-gamma", "values": _G[::-1], "controller": K}
    got = lab.one(chk("monotone", runs=runs, of="metric", direction="increasing", **_MONO["metric"]))
    assert got["value"] == 1.0


def test_monotone_missing_and_unmeasured(lab):
    _mono_rows(lab, [3.0, 2.0, 1.0], "metric")
    runs = {"sweep": "B1-gamma", "values": _G, "controller": K}
    c = chk("monotone", ">", 0.5, runs=runs, of="metric", direction="decreasing", **_MONO["metric"])
    lab.row(sw("B1-gamma", 100.0, K))["rms_error"] = [None, None]
    got = lab.one(c)
    assert got["holds"] is None and math.isnan(got["value"])
    del lab.rows[str(rid(sw("B1-gamma", 100.0, K)))]
    assert "not in results" in lab.one(c)["missing"]


# --- study ----------------------------------------------------------------------------------
def test_study_not_run_or_incomplete(lab):
    fields = KIND_SETUPS["study-difference"][0]
    got = lab.one(chk("study", **fields))
    assert got["holds"] is None and "study some-study not run" in got["missing"]
    lab.studies["some-study"] = {"a": {"x": 3.0}}  # half a study
    got = lab.one(chk("study", **fields))
    assert got["holds"] is None and "has no b/x" in got["missing"]
    lab.studies["some-study"] = {"a": {"x": 3.0}, "b": {}}
    assert lab.one(chk("study", **fields))["holds"] is None


@pytest.mark.parametrize(("a", "b", "null", "value"), [
    (None, 1.0, "missing", None), (1.0, None, "missing", None), (None, None, "missing", None),
    # null = "inf": never converged = infinitely slow
    (None, 1.0, "inf", math.inf), (1.0, None, "inf", 0.0), (None, None, "inf", None),
    (2.0, 0.0, "inf", math.inf), (0.0, 0.0, "inf", math.nan),
])
def test_study_null_values(lab, a, b, null, value):
    lab.studies["some-study"] = {"a": {"x": a}, "b": {"x": b}}
    fields = {**KIND_SETUPS["study-ratio"][0], "null": null}
    got = lab.one(chk("study", **fields))
    if value is None:
        assert got["holds"] is None and "not measured (null)" in got["missing"]
    elif math.isnan(value):
        assert got["holds"] is None and math.isnan(got["value"])
    else:
        assert got["value"] == value


def test_study_single_null_default_is_missing(lab):
    lab.studies["some-study"] = {"flex/kelly": {"limit_hz": None}}
    got = lab.one(chk("study", **KIND_SETUPS["study"][0]))
    assert got["holds"] is None and "flex/kelly/limit_hz not measured" in got["missing"]


# --- min_ratio_over_controllers ---------------------------------------------------------------
def test_min_ratio_selection_of_controllers(lab):
    """The minimum over the listed controllers whose run b is within b_at_most; a diverged run a
    counts as ∞."""
    fields = KIND_SETUPS["min_ratio_over_controllers"][0]
    fields = {**fields, "controllers": [K, S, "aid", "aid_svd"]}

    def value() -> float:
        return lab.one(chk("min_ratio_over_controllers", ">", 2.0, **fields))["value"]

    _min_ratio(lab, 3.0)
    assert value() == 3.0
    # slotine_li: tracks, its run a diverged → ∞, the minimum stays 3
    lab.row(sc("rt-equivalent", S), rms_error=[0.01, 0.0])
    lab.row(sc("rt-motor-friction", S), diverged=True, diverged_at=0.5, rms_error=[None, None])
    assert value() == 3.0
    # aid_svd: above the tracking limit (6 cm): left out even with a ratio of 1
    lab.row(sc("rt-equivalent", "aid_svd"), rms_error=[0.06, 0.0])
    lab.row(sc("rt-motor-friction", "aid_svd"), rms_error=[0.06, 0.0])
    assert value() == 3.0
    # pd is not in the list: ignored
    lab.row(sc("rt-equivalent", "pd"), rms_error=[0.01, 0.0])
    lab.row(sc("rt-motor-friction", "pd"), rms_error=[0.01, 0.0])
    assert value() == 3.0
    # exactly at the limit a controller counts
    lab.row(sc("rt-equivalent", "aid_svd"), rms_error=[0.05, 0.0])
    lab.row(sc("rt-motor-friction", "aid_svd"), rms_error=[0.05, 0.0])
    assert value() == 1.0
    # a diverged run b leaves the controller out; a b not measured too
    lab.row(sc("rt-equivalent", "aid_svd"), diverged=True)
    assert value() == 3.0
    lab.row(sc("rt-equivalent", "aid_svd"), diverged=False, rms_error=[None, 0.0])
    assert value() == 3.0


def test_min_ratio_all_diverged_is_infinite(lab):
    fields = KIND_SETUPS["min_ratio_over_controllers"][0]
    _min_ratio(lab, 3.0)
    lab.row(sc("rt-motor-friction", "aid"), diverged=True, diverged_at=0.2)
    got = lab.one(chk("min_ratio_over_controllers", ">", 2.0, **fields))
    assert got["value"] == math.inf and got["holds"] is True


def test_min_ratio_nothing_measured(lab):
    fields = KIND_SETUPS["min_ratio_over_controllers"][0]
    lab.row(sc("rt-equivalent", "aid"), rms_error=[0.5, 0.0])  # does not track
    lab.row(sc("rt-motor-friction", "aid"), rms_error=[0.5, 0.0])
    got = lab.one(chk("min_ratio_over_controllers", **fields))
    assert got["holds"] is None and "no controller" in got["missing"]


# =================================================================================================
# rules and verdicts
# =================================================================================================
@pytest.mark.parametrize(("op", "lo", "hi", "value", "expected"), [
    ("<", 1.0, None, 1.0, False), ("<", 1.0, None, 0.999999, True), ("<", 1.0, None, 1.000001, False),
    (">", 1.0, None, 1.0, False), (">", 1.0, None, 1.000001, True), (">", 1.0, None, 0.999999, False),
    ("between", 0.5, 2.0, 0.5, True), ("between", 0.5, 2.0, 2.0, True),
    ("between", 0.5, 2.0, 0.4999999, False), ("between", 0.5, 2.0, 2.0000001, False),
    ("<", 1.0, None, -math.inf, True), (">", 2.0, None, math.inf, True),
    ("between", 0.5, 2.0, math.inf, False),
])
def test_rule(op, lo, hi, value, expected):
    assert C.check(value, op, lo, hi) is expected


def test_unknown_rule_is_an_error():
    with pytest.raises(ValueError, match="unknown rule"):
        C.check(1.0, "<=", 1.0)


@pytest.mark.parametrize(("results", "expected"), [
    ([True, True], "reproduced"), ([True, False], "partly"), ([False, False], "not reproduced"),
    ([True, None], "not evaluated"), ([None], "not evaluated"), ([], "not evaluated"),
    # a measured failure is never hidden behind an unmeasured check
    ([False, None], "not reproduced"), ([True, False, None], "partly"),
])
def test_verdict_combination(results, expected):
    assert C.verdict(results) == expected


def test_verdict_of_a_claim(lab):
    """The claim's verdict combines its checks (one check read twice with two rules)."""
    fields, setter = KIND_SETUPS["ratio"]
    table = [claim(chk("ratio", "between", 0.67, 1.5, **fields), chk("ratio", ">", 1.0, **fields))]
    for v, holds, verdict in ((1.2, [True, True], "reproduced"), (0.9, [True, False], "partly"),
                              (1.6, [False, True], "partly"), (0.5, [False, False], "not reproduced")):
        setter(lab, v)
        out = lab.evaluate(table)[0]
        assert [c["holds"] for c in out["checks"]] == holds and out["verdict"] == verdict
    del lab.rows[str(rid(EQ_S))]
    assert lab.evaluate(table)[0]["verdict"] == "not evaluated"


# =================================================================================================
# the loader's validation
# =================================================================================================
GOOD = chk("ratio", a=EQ_K, b=EQ_S, metric="rms_error", coord=1)


@pytest.mark.parametrize(("change", "field", "message"), [
    ({"kind": "ratioo"}, "kind", "unknown kind 'ratioo'"),
    ({"kind": None}, "kind", "missing"),
    ({"b": None}, "b", "missing"),
    ({"metric": None}, "metric", "missing"),
    ({"text": None}, "text", "missing"),
    ({"op": "<="}, "op", "unknown rule"),
    ({"lo": "1"}, "lo", "finite number"),
    ({"lo": math.inf}, "lo", "finite number"),
    ({"op": "between"}, "hi", "missing"),
    ({"op": "between", "hi": 0.5}, "hi", "≥ lo"),
    ({"hi": 2.0}, "hi", "only with op"),
    ({"cord": 1}, "cord", "unknown field"),
    ({"metric": "rms_eror"}, "metric", "unknown metric 'rms_eror'"),
    ({"coord": -1}, "coord", "coordinate index"),
    ({"coord": "sum"}, "coord", "coordinate index"),
    ({"coord": True}, "coord", "coordinate index"),
    ({"first": 2}, "first", 'only with coord = "rss"'),
    ({"coord": "rss", "first": 0}, "first", "≥ 1"),
    ({"a": {"scenario": "rt-equivalnt", "controller": K}}, "a", "unknown scenario 'rt-equivalnt'"),
    ({"a": {"scenario": "rt-equivalent", "controller": "kely"}}, "a", "unknown controller 'kely'"),
    ({"a": {"scenario": "rt-equivalent"}}, "a", "missing controller"),
    ({"a": {"scenario": "rt-equivalent", "controller": K, "value": 1}}, "a", "unknown key value"),
    ({"a": "rt-equivalent__kelly"}, "a", "a table naming a run"),
    ({"a": {"run": "x"}}, "a", "names a sweep"),
    ({"a": sw("B2-thet0", 0.0, K)}, "a", "unknown sweep 'B2-thet0'"),
    ({"a": sw("B2-theta0", 0.5, K)}, "a", "0.5 is not a value of sweep B2-theta0"),
    ({"a": sw("B1-lambda", 10.0, S)}, "a", "unknown controller 'slotine_li' in sweep B1-lambda"),
])
def test_validation_of_a_check(change, field, message):
    bad = {k: v for k, v in {**GOOD, **change}.items() if v is not None}  # None: field removed
    with pytest.raises(ConfigError) as exc:
        C.validate_claims([claim(GOOD, cid="C9"), claim(bad, cid="X7")])
    text = str(exc.value)
    assert "claim 'X7', check 1" in text and f"field {field!r}" in text and message in text, text


@pytest.mark.parametrize(("check", "field", "message"), [
    (chk("monotone", runs={"sweep": "B1-gamma", "values": _G, "controller": K}, of="metric",
         direction="decreasing", metric="rms_error"), "coord", "required with of = 'metric'"),
    (chk("monotone", runs={"sweep": "B1-gamma", "values": _G, "controller": K}, of="fluct",
         direction="decreasing", at="1s"), "at", "not used with of = 'fluct'"),
    (chk("monotone", runs={"sweep": "B1-gamma", "values": _G, "controller": K}, of="fluct",
         direction="down"), "direction", "not one of"),
    (chk("monotone", runs={"sweep": "B1-gamma", "values": [50.0], "controller": K}, of="fluct",
         direction="decreasing"), "runs", "at least two values"),
    (chk("monotone", runs={"sweep": "B1-gamma", "values": [50.0, 60.0], "controller": K},
         of="fluct", direction="decreasing"), "runs", "60.0 is not a value of sweep B1-gamma"),
    (chk("monotone", runs={"scenario": "rt-equivalent", "controller": K}, of="fluct",
         direction="decreasing"), "runs", "names a sweep"),
    (chk("theta_error", run=EQ_K, at="3s"), "at", "not one of"),
    (chk("bias_ratio", a=EQ_K, b=EQ_S, param=-1, at="end"), "param", "parameter index"),
    (chk("study", study="s", a=["x"], b=["y"]), "combine", "go together"),
    (chk("study", study="s", a=["x"], combine="ratio"), "b", "go together"),
    (chk("study", study="s", a="x/y"), "a", "key path"),
    (chk("study", study="s", a=["x"], null="zero"), "null", "not one of"),
    (chk("ratio_of_ratios", a=EQ_K, b=EQ_S, metric="rms_error", coords=[1]), "coords", "two"),
    (chk("min_ratio_over_controllers", a=sc("rt-motor-friction"), b=sc("rt-equivalent"),
         controllers=[K, "nobody"], metric="rms_error", coord="rss", b_at_most=0.05),
     "controllers", "unknown controller 'nobody'"),
    (chk("min_ratio_over_controllers", a=sc("rt-motor-friction", K), b=sc("rt-equivalent"),
         controllers=[K], metric="rms_error", coord="rss", b_at_most=0.05), "a", "unknown key"),
    (chk("min_ratio_over_controllers", a=sc("rt-motor-friction"), b=sc("rt-equivalent"),
         controllers=[K], metric="rms_error", coord="rss"), "b_at_most", "missing"),
])
def test_validation_per_kind(check, field, message):
    with pytest.raises(ConfigError) as exc:
        C.validate_claims([claim(check, cid="X8")])
    text = str(exc.value)
    assert "claim 'X8'" in text and f"field {field!r}" in text and message in text, text


@pytest.mark.parametrize(("table", "message"), [
    ([], "non-empty list"),
    ([claim(GOOD), claim(GOOD)], "field 'id': duplicate claim id"),
    ([{"id": "X1", "source": "s", "wording": "w", "checks": []}], "at least one"),
    ([{"id": "X1", "source": "s", "checks": [GOOD]}], "field 'wording': missing"),
    ([{**claim(GOOD), "verdict": "reproduced"}], "field 'verdict': unknown field"),
])
def test_validation_of_claims(table, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        C.validate_claims(table)


def test_load_claims_from_a_file(tmp_path):
    good = tmp_path / "claims.toml"
    good.write_text('[vocabulary.V9]\nwords = "w"\nrules = [{ op = "<", lo = 1.0 }]\nwhy = "y"\n'
                    'readings = [{ name = "only", why = "w" }]\n\n'
                    '[[claim]]\nid = "C1"\nsource = "s §1"\nwording = "w"\n\n[[claim.checks]]\n'
                    'text = "t"\nphrase = "V9"\nkind = "value"\nrun = { sweep = "B2-theta0", value = 1.0, '
                    'controller = "kelly" }\nmetric = "rms_error"\ncoord = "each"\nop = "<"\n'
                    'lo = 1.0\n')
    (table,) = C.load_claims(good)
    assert table["checks"][0]["run"]["sweep"] == "B2-theta0"
    bad = tmp_path / "bad.toml"
    bad.write_text(good.read_text().replace('"B2-theta0"', '"B9-nothing"'))
    with pytest.raises(ConfigError, match=r"bad.toml: claim 'C1', check 1 \(kind 'value'\), "
                                          r"field 'run': unknown sweep 'B9-nothing'"):
        C.load_claims(bad)
    bad.write_text("[[claim]\n")
    with pytest.raises(ConfigError, match=r"bad\.toml"):
        C.load_claims(bad)
    bad.write_text('threshold = 0.05\n' + good.read_text())
    with pytest.raises(ConfigError, match="expected"):
        C.load_claims(bad)


@pytest.mark.parametrize(("change", "message"), [
    (('id = "C1"', 'id = "X1"'), "claim 'X1', field 'id': breaks the rule of claim ids "
                                 r"[CTA]\d+[a-d]?"),
    (('id = "C1"', 'id = "C1e"'), "claim 'C1e', field 'id': breaks the rule of claim ids"),
    (('id = "C1"', 'id = "c1"'), "claim 'c1', field 'id': breaks the rule of claim ids"),
    (('source = "s §1"', 'source = "somewhere"'), "claim 'C1', field 'source': 'somewhere' "
                                                  "names no section"),
    (('id = "C1"', 'id = "A1"'), "claim 'A1', field 'source': a claim of this benchmark (id A…), "
                                 "and only it, has a source beginning 'not from the sources'"),
    (('source = "s §1"', 'source = "not from the sources: §1"'), "claim 'C1', field 'source': a claim "
                                                             "of this benchmark"),
    (('wording = "w"\n', 'wording = "w"\n'), "claim 'C1', field 'id': also listed [[unchecked]]"),
])
def test_load_checks_the_file_rules(tmp_path, change, message):
    """The rules of the file's header (id, source, A claims, no run id text, checked or listed)
    are checked at load, with the claim, the field and the rule in the message."""
    f = tmp_path / "c.toml"
    good = ('[vocabulary.V9]\nwords = "w"\nrules = [{ op = "<", lo = 1.0 }]\nwhy = "y"\n'
                    'readings = [{ name = "only", why = "w" }]\n\n'
            '[[claim]]\nid = "C1"\nsource = "s §1"\nwording = "w"\n\n[[claim.checks]]\n'
            'text = "t (rt-motor__kelly: the text may name a run)"\nphrase = "V9"\nkind = "value"\n'
            'run = { scenario = "rt-equivalent", controller = "kelly" }\nmetric = "rms_error"\n'
            'coord = "each"\nop = "<"\nlo = 1.0\n')
    f.write_text(good)
    assert [c["id"] for c in C.load_claims(f)] == ["C1"]
    text = good.replace(*change)
    if "[[unchecked]]" in message:
        text += '\n[[unchecked]]\nid = "C1"\nsource = "s §2"\nwords = "w"\nreason = "r"\n'
    f.write_text(text)
    with pytest.raises(ConfigError, match="c.toml: " + re.escape(message)):
        C.load_claims(f)
    C.validate_claims([claim(GOOD, cid="X1")])  # the rules are the file's, not every table's


def test_a_run_id_text_in_a_check_is_refused_at_load():
    table = [{"id": "C1", "source": "s §1", "wording": "w",
              "checks": [chk("study", study="s", a=["rt-motor__kelly", "x"])]}]
    C.validate_claims(table)  # a well-formed check ...
    with pytest.raises(ConfigError, match=r"claim 'C1', check 1 \(kind 'study'\), field 'a': "
                                          r"'rt-motor__kelly' spells a run id"):
        C.check_table_rules(table, [], "claims.toml")  # ... breaks the file's rule


def test_evaluate_validates_a_given_table():
    with pytest.raises(ConfigError, match="unknown kind"):
        C.evaluate_claims([], {}, [claim({**GOOD, "kind": "no_such_kind"})])


# =================================================================================================
# the shipped table
# =================================================================================================
CLAIMS = C.load_claims()
CLAIM_IDS = [c["id"] for c in CLAIMS]


def test_shipped_table_is_complete():
    assert len(CLAIM_IDS) == len(set(CLAIM_IDS))
    assert {"C1", "C2", "C3", "C4", "C5a", "C5b", "C5c", "C5d", "C6", "C7",
            "T1", "T2", "T3", "T4", "A1", "A2", "A3", "A4", "A5", "A6"} <= set(CLAIM_IDS)
    assert len(CLAIM_IDS) >= 35  # docs/claims_inventory.md: the statements measurable today
    for cl in CLAIMS:
        assert re.fullmatch(r"[CTA]\d+[a-d]?", cl["id"]), cl["id"]
        assert re.search(r"§|App\.|B\.\d|purpose", cl["source"]), cl["source"]  # a section
        # a claim of this benchmark (A*) says so: it is never presented as a source's
        assert cl["id"].startswith("A") == cl["source"].startswith("not from the sources")


def _strings(x: Any) -> list[str]:
    if isinstance(x, str):
        return [x]
    if isinstance(x, dict):
        return [s for v in x.values() for s in _strings(v)]
    if isinstance(x, list):
        return [s for v in x for s in _strings(v)]
    return []


def test_shipped_table_spells_no_run_id():
    """Runs are named by scenario/sweep + value + controller, never by their id text."""
    for cl in CLAIMS:
        for ch in cl["checks"]:
            inputs = _strings({k: v for k, v in ch.items() if k != "text"})
            assert not [s for s in inputs if "__" in s or "=" in s], (cl["id"], ch["text"])


def _full_benchmark(seed: int = 0) -> Lab:
    """Every scenario with every controller and every sweep point, random plausible metrics
    (errors of 1–20 mm so that every controller tracks), and every study a check reads."""
    from controllers import CONTROLLERS

    rng = random.Random(seed)
    lab = Lab()
    runs = [s.run_id(c) for s in SCENARIOS.values() for c in CONTROLLERS]
    runs += [r for s in SWEEPS.values() for r in s.run_ids()]

    def some(n: int, lo: float, hi: float) -> list[float]:
        return [rng.uniform(lo, hi) for _ in range(n)]

    for run in runs:
        th = some(5, 1.0, 2.0)
        errs: dict[str, Any] = {k: some(4, 0.001, 0.02) for k in (
            "rms_error", "max_error", "rms_error_after_1s", "rms_error_first_0p5s",
            "rms_error_after_0p5s", "rms_error_first_1s", "rms_error_last_1s",
            "rms_error_0p15_0p35s", "rms_error_0p25_0p5s", "rms_error_0p5_0p75s", "rms_effort",
            "rms_effort_0p15_0p35s", "chatter", "rms_velocity_estimate_error",
            "rms_sliding_first_1s", "rms_sliding_last_1s", "hf_theta", "hf_measure")}
        lab.row(run, **errs,
            J_e=rng.uniform(0.1, 1.0), theta_mean_last=[t * rng.uniform(0.5, 1.5) for t in th],
            theta_drift=some(5, 0.0, 0.05), theta_fluct_detrended=some(5, 0.01, 0.1),
            theta_true=th, theta_hat_final=[t * rng.uniform(0.5, 1.5) for t in th],
            theta_at_1s=[t * rng.uniform(0.5, 1.5) for t in th], theta_fluct=some(5, 0.01, 0.1),
            theta_hat_initial=[t * rng.uniform(0.5, 1.5) for t in th])
    for cl in CLAIMS:
        for ch in cl["checks"]:
            if ch["kind"] == "study":
                for p in (ch["a"], ch.get("b")):
                    node = lab.studies.setdefault(ch["study"], {})
                    for k in (p or [])[:-1]:
                        node = node.setdefault(k, {})
                    if p:
                        node[p[-1]] = rng.uniform(0.01, 5.0)
    return lab


def test_every_shipped_claim_evaluates_on_a_full_benchmark():
    lab = _full_benchmark()
    out = C.evaluate_claims(list(lab.rows.values()), lab.studies)
    assert [c["id"] for c in out] == CLAIM_IDS
    for c, cl in zip(out, CLAIMS, strict=True):
        assert [x["text"] for x in c["checks"]] == [x["text"] for x in cl["checks"]]
        assert c["verdict"] in ("reproduced", "partly", "not reproduced"), c
        for x in c["checks"]:
            assert "missing" not in x and isinstance(x["holds"], bool), (c["id"], x)
            assert not math.isnan(x["value"])
    text = C.format_claims(out)
    shown = [c for c in out if c["verdict"] != "reproduced" and c.get("explanation")]
    # per shown explanation: its line, an evidence line when the experiments change its
    # class, one line per experiment
    why = sum(1 + (c["evidence"]["class"] != c["evidence"]["declared"])
              + len(c["evidence"]["experiments"]) for c in shown)
    assert text.count("\n") == len(out) + sum(len(c["checks"]) for c in out) + why


def test_every_shipped_claim_reads_its_runs():
    """Removing every run leaves the run claims not evaluated (and the study claims as they
    were): no claim reads something the full benchmark does not provide by accident."""
    lab = _full_benchmark()
    full = {c["id"]: c for c in C.evaluate_claims(list(lab.rows.values()), lab.studies)}
    out = C.evaluate_claims([], lab.studies)
    for c in out:
        for x, y in zip(c["checks"], full[c["id"]]["checks"], strict=True):
            if x["kind"] == "study":
                assert x["value"] == y["value"]
            else:
                assert x["holds"] is None and x["missing"], (c["id"], x["text"])


def test_no_data_at_all():
    out = C.evaluate_claims([], {})
    assert [c["id"] for c in out] == CLAIM_IDS
    for c in out:
        assert c["verdict"] == "not evaluated"
        for x in c["checks"]:
            assert x["holds"] is None and math.isnan(x["value"]) and x["missing"]
    text = C.format_claims(out)  # the terminal summary prints without error
    assert text.count("[not evaluated]") == len(CLAIM_IDS)


def test_evaluation_does_not_modify_the_table():
    table = C.load_claims()
    before = copy.deepcopy(table)
    lab = _full_benchmark()
    C.evaluate_claims([], {}, table)
    C.evaluate_claims(list(lab.rows.values()), lab.studies, table)
    assert table == before


def test_output_structure():
    """What report.py and pipeline/ read: id, source, wording, verdict; per check text, op,
    lo (hi with between), value, holds (missing when not measured)."""
    lab = _full_benchmark()
    out = C.evaluate_claims(list(lab.rows.values()), lab.studies)
    for c in out:
        assert {"id", "source", "wording", "checks", "verdict"} <= set(c)
        for x in c["checks"]:
            assert {"text", "op", "lo", "value", "holds"} <= set(x)
            assert ("hi" in x) == (x["op"] == "between")


def test_claims_file_is_the_shipped_one():
    assert Path(C.CLAIMS_FILE).name == "claims.toml" and Path(C.CLAIMS_FILE).is_file()


# =================================================================================================
# the kinds without an arbitrary value, and the vocabulary (docs/claims_inventory.md §1.2)
# =================================================================================================
L3 = {"sweep": "B1-lambda", "values": [10.0, 25.0, 50.0], "controller": K}


@pytest.mark.parametrize(("errors", "best"), [((3.0, 1.0, 2.0), 25.0), ((1.0, 2.0, 3.0), 10.0),
                                              ((3.0, 2.0, 1.0), 50.0)])
def test_argmin(lab, errors, best):
    for v, e in zip(L3["values"], errors, strict=True):
        lab.row(sw("B1-lambda", v, K), rms_error=[0.0, e], J_e=e)
    for of in ({"of": "metric", "metric": "rms_error", "coord": "rss"}, {"of": "J_e"}):
        ck = chk("argmin", "between", 25.0, 25.0, runs=L3, **of)
        got = lab.one(ck)
        assert got["value"] == best and got["holds"] is (best == 25.0)


def test_argmin_diverged_never_best_missing_not_evaluated(lab):
    for v, e in zip(L3["values"], (3.0, 1.0, 2.0), strict=True):
        lab.row(sw("B1-lambda", v, K), rms_error=[0.0, e])
    lab.rows[str(rid(sw("B1-lambda", 25.0, K)))]["diverged"] = True
    ck = chk("argmin", "between", 50.0, 50.0, runs=L3, of="metric", metric="rms_error", coord="rss")
    assert lab.one(ck)["value"] == 50.0
    del lab.rows[str(rid(sw("B1-lambda", 10.0, K)))]
    assert lab.one(ck)["holds"] is None


def test_spread_is_largest_over_smallest_a_divergence_infinite(lab):
    """spread = max_k x_k / min_k x_k along the sweep; a diverged run counts as ∞ (as T7's
    study counts it never converged), a run not in the results leaves it unmeasured."""
    for v, e in zip(L3["values"], (3.0, 1.0, 2.0), strict=True):
        lab.row(sw("B1-lambda", v, K), rms_error=[0.0, e])
    ck = chk("spread", "between", 0.8, 1.25, runs=L3, of="metric", metric="rms_error",
             coord="rss")
    got = lab.one(ck)
    assert got["value"] == pytest.approx(3.0) and got["holds"] is False
    lab.rows[str(rid(sw("B1-lambda", 25.0, K)))]["diverged"] = True
    assert lab.one(ck)["value"] == math.inf
    del lab.rows[str(rid(sw("B1-lambda", 10.0, K)))]
    assert lab.one(ck)["holds"] is None


def test_completed_counts_a_divergence_as_measured(lab):
    lab.row(EQ_K)
    ok, fails = chk("completed", ">", 0.5, run=EQ_K), chk("completed", "<", 0.5, run=EQ_K)
    assert lab.one(ok)["value"] == 1.0 and lab.one(ok)["holds"] is True
    lab.rows[str(rid(EQ_K))]["diverged"] = True
    assert lab.one(ok)["value"] == 0.0 and lab.one(ok)["holds"] is False
    assert lab.one(fails)["holds"] is True
    lab.rows.clear()
    assert lab.one(ok)["holds"] is None


@pytest.mark.parametrize(("seq", "value"), [((1.0, 1.1, 1.21), 1.1), ((1.0, 1.5, 1.55), 1.55 / 1.5)])
def test_step_ratio_increasing_is_the_weakest_step(lab, seq, value):
    for v, x in zip(G3["values"], seq, strict=True):
        lab.row(sw("B1-gamma", v, K), rms_error=[0.0, x])
    got = lab.one(chk("step_ratio", ">", 1.0 / 0.95, runs=G3, of="metric", metric="rms_error",
                      coord="rss", direction="increasing"))
    assert got["value"] == pytest.approx(value, rel=1e-12)
    assert got["holds"] is (value > 1.0 / 0.95)  # 1.1 holds; 1.033 (a 3 % step) fails


def test_estimate_gap_two_sigma_gate(lab):
    """Two estimates 10 % apart differ only if the gap also exceeds 2σ (σ detrended)."""
    lab.row(EQ_K, theta_mean_last=[1.1] * 3, theta_fluct_detrended=[0.04] * 3)
    lab.row(EQ_S, theta_mean_last=[1.0] * 3, theta_fluct_detrended=[0.04] * 3)
    got = lab.one(chk("estimate_gap", ">", 1.0, a=EQ_K, b=EQ_S, mode="differ"))
    assert got["value"] == pytest.approx(0.1 / (2 * math.sqrt(0.0032))) and got["holds"] is False
    lab.row(EQ_S, theta_fluct_detrended=[0.01] * 3)  # 2σ = 0.082 < 0.1
    assert lab.one(chk("estimate_gap", ">", 1.0, a=EQ_K, b=EQ_S, mode="differ"))["holds"] is True


def test_study_min_max_and_minus_inf_null(lab):
    lab.studies["some-study"] = {"a": {"x": None}, "b": {"x": 3.5}}
    f = {"study": "some-study", "a": ["a", "x"], "b": ["b", "x"]}
    assert lab.one(chk("study", **f, combine="min", null="-inf"))["value"] == -math.inf
    assert lab.one(chk("study", **f, combine="max", null="-inf"))["value"] == 3.5
    # a limit below the grid is below every band: K − (−∞) = ∞, and its band check fails
    got = lab.one(chk("study", ">", 0.25, **{**f, "a": ["b", "x"], "b": ["a", "x"]},
                      combine="difference", null="-inf"))
    assert got["value"] == math.inf and got["holds"] is True
    assert lab.one(chk("study", "between", 2.0, 3.0, study="some-study", a=["a", "x"],
                       null="-inf"))["holds"] is False


def test_coord_max(lab):
    lab.row(EQ_K, chatter=[0.01, 0.03])
    assert lab.one(chk("value", "<", 0.02, run=EQ_K, metric="chatter", coord="max"))["holds"] is False


VOCAB = {"V1": {"words": "almost the same", "why": "w",
                "rules": [{"op": "between", "lo": 0.8, "hi": 1.25}]},
         "V2": {"words": "smaller", "why": "w",
                "rules": [{"op": "<", "lo": 0.95}, {"op": ">", "lo": 1.0 / 0.95}]},
         "V12": {"words": "less fluctuating", "why": "w",
                 "rules": [{"kind": "fluct_ratio", "detrended": True, "op": "<", "lo": 0.95}]},
         "V18": {"words": "3.5 Hz", "why": "w",
                 "rules": [{"kind": "study", "op": "between", "lo_offset": -0.5,
                            "hi_offset": 0.5}]}}


@pytest.mark.parametrize(("phrase", "rule", "ok"), [
    ("V1", {"op": "between", "lo": 0.8, "hi": 1.25}, True),
    ("V1", {"op": "between", "lo": 0.5, "hi": 2.0}, False),  # C1's old band
    ("V1", {"op": "between", "lo": 0.8, "hi": 1.3}, False),
    ("V2", {"op": "<", "lo": 0.95}, True),
    ("V2", {"op": ">", "lo": 1.0 / 0.95}, True),
    ("V2", {"op": "<", "lo": 1.0}, False),  # the old "< 1": passes on invisible differences
    ("V2", {"op": ">", "lo": 0.95}, False),
    ("V3", {"op": "<", "lo": 0.95}, False),  # unknown phrase
])
def test_vocabulary_refuses_a_mismatched_rule(phrase, rule, ok):
    ck = {**GOOD, **rule, "phrase": phrase}
    ck.pop("hi", None) if rule["op"] != "between" else None
    if ok:
        C.validate_claims([claim(ck)], "t", VOCAB)
    else:
        with pytest.raises(ConfigError, match=r"field 'op'|field 'phrase'"):
            C.validate_claims([claim(ck)], "t", VOCAB)


def test_vocabulary_rule_fields_and_printed_offsets():
    fr = chk("fluct_ratio", "<", 0.95, a=EQ_K, b=EQ_S, phrase="V12")
    with pytest.raises(ConfigError, match="not a rule of phrase V12"):  # not detrended
        C.validate_claims([claim(fr)], "t", VOCAB)
    C.validate_claims([claim({**fr, "detrended": True})], "t", VOCAB)
    st = chk("study", "between", 3.0, 4.0, study="s", a=["x"], phrase="V18", printed=3.5)
    C.validate_claims([claim(st)], "t", VOCAB)
    for bad in ({"printed": 2.5}, {"lo": 2.5}, {"printed": None}):
        b = {k: v for k, v in {**st, **bad}.items() if v is not None}
        with pytest.raises(ConfigError, match="not a rule of phrase V18"):
            C.validate_claims([claim(b)], "t", VOCAB)


def test_load_requires_a_phrase_per_check(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[vocabulary.V9]\nwords = "w"\nrules = [{ op = "<", lo = 1.0 }]\nwhy = "y"\n'
                    'readings = [{ name = "only", why = "w" }]\n\n'
                 '[[claim]]\nid = "C1"\nsource = "s §1"\nwording = "w"\n\n[[claim.checks]]\n'
                 'text = "t"\nkind = "value"\nrun = { scenario = "rt-equivalent", controller = '
                 '"kelly" }\nmetric = "rms_error"\ncoord = "each"\nop = "<"\nlo = 1.0\n')
    with pytest.raises(ConfigError, match="field 'phrase': missing"):
        C.load_claims(f)
    f.write_text(f.read_text().replace('text = "t"', 'text = "t"\nphrase = "V9"')
                 .replace('lo = 1.0\n', 'lo = 2.0\n'))
    with pytest.raises(ConfigError, match="not a rule of phrase V9"):
        C.load_claims(f)


def test_shipped_vocabulary_and_unchecked():
    t = C.load_table()
    assert {f"V{i}" for i in (1, 2, 3, 4, 6, 7, 9, 10, 11, 12, 15, 17, 18, 19, 22)} <= set(t["vocabulary"])
    phrases = {ch["phrase"] for cl in t["claim"] for ch in cl["checks"]}
    assert phrases <= set(t["vocabulary"])
    # the thresholds of §1.2, as fixed before any result was seen
    assert t["vocabulary"]["V1"]["rules"] == [{"op": "between", "lo": 0.8, "hi": 1.25}]
    assert t["vocabulary"]["V2"]["rules"][0] == {"op": "<", "lo": 0.95}
    assert t["unchecked"], "the statements a run cannot check are listed"
    for u in t["unchecked"]:
        assert u["reason"].strip() and u["words"].strip() and u["source"].strip()
    ids = {cl["id"] for cl in t["claim"]}
    assert not ids & {u["id"] for u in t["unchecked"]}  # a statement is checked or listed


def test_unchecked_without_a_reason_is_refused():
    with pytest.raises(ConfigError, match="reason"):
        C.validate_unchecked([{"id": "C8", "source": "s", "words": "w"}])
    with pytest.raises(ConfigError, match="reason"):
        C.validate_unchecked([{"id": "C8", "source": "s", "words": "w", "reason": " "}])


# =================================================================================================
# second readings: every check of a claim repeated on the other reading of the source
# =================================================================================================
def _swap(obj: Any, names: dict[str, str]) -> Any:
    """A check with its run tables' scenarios (and sweeps) renamed."""
    if isinstance(obj, dict):
        out = {k: _swap(v, names) for k, v in obj.items() if k != "text"}
        for k in ("scenario", "sweep"):
            if k in out:
                out[k] = names.get(out[k], out[k])
        return out
    return obj


def _readings(cid: str, names: dict[str, str]) -> tuple[list[dict], list[dict]]:
    """(checks on the first reading, checks on the second) of claim ``cid``; the second are
    the checks naming a renamed run."""
    (cl,) = [c for c in C.load_claims() if c["id"] == cid]
    new = set(names.values())

    def on_new(ch: dict) -> bool:
        return any(isinstance(v, dict) and (v.get("scenario") in new or v.get("sweep") in new)
                   for v in ch.values())

    first = [ch for ch in cl["checks"] if not on_new(ch)]
    second = [ch for ch in cl["checks"] if on_new(ch)]
    return first, second


@pytest.mark.parametrize(("cid", "names", "n"), [
    # App. B.1's θ̂0 = [1, 1, 1]ᵀ: every check of C1 again
    ("C1", {"rt-equivalent": "rt-equivalent-b1"}, 11),
    # the circle reading of §4.2 (errata E5): the spring's bias against the rigid circle
    ("C20", {"xy-sim": "xy-sim-circle", "xy-sim-rigid": "xy-sim-rigid-circle"}, 5),
    ("C17", {"E1-lambda": "E1-lambda-circle"}, 1),
])
def test_second_reading_repeats_every_check(cid, names, n):
    """The second reading applies the same rules (phrase, kind, metric, op, threshold) to the
    other reading's runs: the first reading's checks mapped onto it are exactly its checks."""
    first, second = _readings(cid, names)
    assert len(second) == n and len(first) == n
    assert sorted(map(repr, (_swap(ch, names) for ch in first))) == \
        sorted(map(repr, (_swap(ch, {}) for ch in second)))


def test_c4_bias_rule_on_both_paths():
    """C4's V10 checks (the spring's bias: flexible against rigid) on the diagonal and on the
    circle, for both controllers; its y-error and fluctuation checks were there already."""
    names = {"xy-sim": "xy-sim-circle", "xy-sim-rigid": "xy-sim-rigid-circle"}
    first, second = _readings("C4", names)
    v10 = [ch for ch in first if ch["phrase"] == "V10"]
    assert len(v10) == 6
    mapped = sorted(repr(_swap(ch, names)) for ch in v10)
    assert mapped == sorted(repr(_swap(ch, {})) for ch in second if ch["phrase"] == "V10")
    runs = {ch.get("run", ch.get("a"))["scenario"] for ch in second if ch["phrase"] == "V10"}
    assert runs == {"xy-sim-circle", "xy-sim-rigid-circle"}


def test_c13_is_checked_as_c3_and_c12_on_the_b3_start():
    """C13 (App. B.3, 50 % friction compensation) left [[unchecked]]: its checks are C3's (V1)
    and C12's (V24) with the friction run replaced by B3-friction's point."""
    t = C.load_table()
    assert "C13" not in {u["id"] for u in t["unchecked"]}
    by = {c["id"]: c for c in t["claim"]}
    b3 = {"sweep": "B3-friction", "value": [0.0, 0.0, 0.0, 0.5, 0.5]}

    def as_b3(ch: dict) -> str:
        out = _swap(ch, {})
        for k in ("a",):
            if out[k].get("scenario") == "rt-motor-friction":
                out[k] = {**b3, "controller": out[k]["controller"]}
        return repr(out)

    assert sorted(as_b3(ch) for ch in [*by["C3"]["checks"], *by["C12"]["checks"]]) == \
        sorted(repr(_swap(ch, {})) for ch in by["C13"]["checks"])
    for ch in by["C13"]["checks"]:
        assert run_id(ch["a"]) == SWEEPS["B3-friction"].run_id(
            SWEEPS["B3-friction"].values[0], ch["a"]["controller"])
