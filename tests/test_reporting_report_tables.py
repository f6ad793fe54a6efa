"""The report's scenario tables (bench.reporting.report_tables)."""

from __future__ import annotations

import re
from typing import Any

import pytest

from bench.reporting.report_tables import coords_header, fixed_estimates, scaled, scenario_table


def _row(controller: str = "kelly", **kw: Any) -> dict[str, Any]:
    base = {"scenario": "s", "controller": controller, "coords": ["r", "phi"], "units": ["m", "rad"],
            "rms_error": [0.0058812, 0.0024], "max_error": [0.0207, 0.0096],
            "theta_true": [15.0, 5.0, 8.333], "theta_hat_final": [14.97, 5.013, 8.3],
            "theta_fluct": [0.015, 0.039, 0.029], "theta_fluct_detrended": [0.014, 0.022, 0.026],
            "rms_effort": [65.1, 61.3], "diverged": False, "diverged_at": None,
            "diverged_reason": None}
    return {**base, **kw}


def _cells(lines: list[str]) -> list[list[str]]:
    return [[c.strip() for c in re.split(r"(?<!\\)\|", ln.strip()[1:-1])]
            for ln in lines if not re.fullmatch(r"\|[-| ]+\|", ln)]


def test_headers_carry_the_units():
    assert coords_header("RMS error", ["r", "phi"], ["m", "rad"]) == "RMS error (r [m], phi [rad])"
    assert coords_header("max error", ["x_motor", "y_motor", "x", "y"], ["m"] * 4) == (
        "max error [m] (x_motor, y_motor, x, y)")
    assert coords_header("RMS error", [f"j{i}" for i in range(1, 7)], ["rad"] * 6) == (
        "RMS error [rad] (j1, …, j6)")
    head = _cells(scenario_table([_row()]))[0]
    assert head[1] == "RMS error (r [m], phi [rad])" and "[θ's units]" in head[3]


def test_a_diverged_run_shows_no_error():
    r = _row("slotine_li", diverged=True, diverged_at=1.234, diverged_reason="tracking error",
             rms_error=[0.0, 0.0], max_error=[0.0, 0.0], theta_hat_final=[1e4, 2e4, 3e4])
    _, cells = _cells(scenario_table([r]))
    assert cells[-1] == "diverged at t = 1.234 s (tracking error)"
    assert cells[1:6] == ["—"] * 5  # errors, θ̂, fluctuation, effort: not a zero
    assert not any(re.fullmatch(r"0(\.0*)?(, 0(\.0*)?)*", c) for c in cells)


@pytest.mark.parametrize(("controller", "adapt", "fixed"), [
    ("computed_torque", True, True), ("pd", True, True), ("kelly", False, True),
    ("slotine_li_int", False, True), ("kelly", True, False), ("slotine_li", True, False)])
def test_fixed_estimates_have_no_fluctuation(controller, adapt, fixed):
    r = _row(controller, theta_fluct=[0.0, 0.0, 1.1e-13],
             theta_fluct_detrended=[6.5e-15, 1.6e-15, 2.3e-15])
    assert fixed_estimates(r, adapt) is fixed
    _, cells = _cells(scenario_table([r], adapt))
    assert (cells[4] == "—") is fixed
    if not fixed:
        assert cells[4] == "0, 0, 1.1e-13 (detrended 6.5e-15, 1.6e-15, 2.3e-15)"
    assert cells[3] == "14.97, 5.013, 8.3"  # θ̂ itself is shown either way


def test_many_parameters_are_summarised():
    """More than 6 parameters: the largest scaled error |θ̂ − θ| / max(|θ|, 1e-3 max|θ|)."""
    true = [2.0, 0.0, 1.0, 0.5, 0.25, 4.0, 1.0]
    hat = [2.2, 0.001, 1.0, 0.5, 0.25, 4.0, 1.05]  # scaled: 0.1, 0.001/0.004 = 0.25, ..., 0.05
    assert scaled([h - t for h, t in zip(hat, true, strict=True)], true) == pytest.approx(0.25)
    r = _row(theta_true=true, theta_hat_final=hat, theta_fluct=[0.0] * 6 + [0.1],
             theta_fluct_detrended=[0.0] * 6 + [0.01])
    head, cells = _cells(scenario_table([r]))
    assert head[3] == "θ̂ final: max scaled error of 7 parameters [1]"
    assert cells[3] == "0.25" and cells[4] == "0.1 (detrended 0.01)"
    assert scaled([1.0], [0.0]) is None and scaled([None], [1.0]) is None


def test_effort_header_names_the_inputs_units():
    from bench.reporting.report_tables import effort_header

    assert effort_header([_row(input_units=["N", "N m"])]) == "RMS effort [N, N m]"
    assert effort_header([_row(input_units=["N m"] * 6)]) == "RMS effort [N m]"
    assert effort_header([_row()]) == "RMS effort [controller input: N or N m]"  # stored before


@pytest.mark.parametrize("scenario, units", [
    ("rt-equivalent", ["N", "N m"]),             # τ = (F, M) of eq. 3.1-3.2
    ("xy-sim", ["N m", "N m"]),                  # chapter 4: motor torques (native units)
    ("xy-exp-rigid-diagonal", ["N", "N"]),       # chapter 5: forces at the wheel (§5.1)
    ("puma-nominal", ["N m"] * 6),               # six hinges
])
def test_runs_record_the_units_of_their_inputs(scenario: str, units: list[str],
                                               capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from bench.cli.main import main

    assert main(["run", scenario, "--controller", "pd", "--set", "duration=0.05", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["input_units"] == units and len(out["rms_effort"]) == len(units)
