"""bench.studies.optimize_space: a fair-tuning study's problem (validated), the gains it
searches (what the controller declares tunable) and the tune ranges."""

from __future__ import annotations

import math

import pytest

import controllers  # noqa: F401
from bench.errors import ConfigError, OutOfRangeError, UnknownNameError
from bench.studies.optimize_space import Problem, search_space


def test_search_space_is_what_the_controller_declares() -> None:
    sl = search_space(Problem("rt-motor", "slotine_li"))[0]
    assert [g.key for g in sl] == ["gamma_inv", "kd", "Lambda"]
    kd = next(g for g in sl if g.key == "kd")
    assert kd.printed == (150.0, 200.0 / 3.0) and (kd.lo, kd.hi, kd.log) == (0.1, 10.0, True)
    assert kd.value(2.0) == [300.0, 400.0 / 3.0]  # one factor for every axis
    kelly = search_space(Problem("rt-motor", "kelly"))[0]
    assert [g.key for g in kelly] == ["gamma_inv", "kv", "kp", "lambda"]
    # adaptation off: Γ⁻¹ is not searched; a gain set by the user is held
    off = search_space(Problem("rt-disturbance", "slotine_li"))[0]
    assert [g.key for g in off] == ["kd", "Lambda"]
    held, fixed = search_space(Problem("rt-motor", "kelly", extra={"kv": 30.0}))
    assert "kv" not in [g.key for g in held] and fixed == {"kv": 30.0}
    # the §5.3 design: omega0 unset, the designed gains pinned (then scaled by the factors)
    _, fixed5 = search_space(Problem("xy-exp-rigid-diagonal", "kelly"))
    assert fixed5["omega0"] is None and len(fixed5["kelly.kp"]) == 2


def test_tune_ranges_are_validated() -> None:
    from benchcore.params import Tune

    assert Tune(0.1, 10.0).scale == "log"
    for lo, hi in ((0.5, 0.9), (0.0, 10.0), (2.0, 10.0), (0.1, math.inf)):
        with pytest.raises(OutOfRangeError):
            Tune(lo, hi)
    with pytest.raises(UnknownNameError, match="linear, log"):
        Tune(0.1, 10.0, "cubic")  # type: ignore[arg-type]


def test_problem_is_validated() -> None:
    with pytest.raises(UnknownNameError, match="valid: J_e"):
        Problem("rt-motor", "kelly", metric="nope")
    with pytest.raises(OutOfRangeError, match=r"trials=0 .*\[1, 10000\]"):
        Problem("rt-motor", "kelly", n_trials=0)
    with pytest.raises(OutOfRangeError, match="seed"):
        Problem("rt-motor", "kelly", seed=-1)
    with pytest.raises(ConfigError, match="J_e is undefined"):
        search_space(Problem("rt-motor", "kelly", extra={"duration": 1.5}))


def test_a_per_coordinate_objective_is_the_geometric_mean() -> None:
    """(∏ m_j)^(1/n), J_e as it is; the ranking of trials does not change with the units of a
    coordinate, where a root sum of squares' does (a closed-form counterexample)."""

    from bench.studies.optimize_space import geometric_mean, objective

    assert objective({"rms_error": [2e-3, 8e-3]}, "rms_error") == pytest.approx(4e-3)
    assert objective({"rms_error": [1.0, 0.0, 5.0]}, "rms_error") == 0.0
    assert objective({"rms_error": [1e-3, None]}, "rms_error") is None
    assert objective({"J_e": 0.25}, "J_e") == 0.25  # the source's sum, not recombined
    with pytest.raises(ValueError, match="non-negative"):
        geometric_mean([1.0, -1.0])
    # two trials' (r [m], φ [rad]) errors; in mm and degrees they are (1e3 r, φ·180/π)
    a, b = [1e-3, 4e-3], [3e-3, 1e-3]
    scale = [1e3, 180 / math.pi]
    rescaled = [[x * c for x, c in zip(t, scale, strict=True)] for t in (a, b)]
    g = [objective({"m": t}, "m") for t in (a, b)]
    g2 = [objective({"m": t}, "m") for t in rescaled]
    assert (g[0] < g[1]) == (g2[0] < g2[1])  # 2.00e-3 < 1.73e-3 is false in both units
    assert g2[0] / g[0] == pytest.approx(g2[1] / g[1])  # the same constant factor
    rss = [math.hypot(*t) for t in (a, b)]
    rss2 = [math.hypot(*t) for t in rescaled]
    assert (rss[0] < rss[1]) != (rss2[0] < rss2[1])  # the sum's optimum moves with the units
