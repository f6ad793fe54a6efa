"""bench.mc.columns: the metric columns of a study, one coordinate each, with their units."""

from __future__ import annotations

import pytest

from bench.errors import ConfigError
from bench.mc.columns import column_units, coordinate_columns, metric_columns


@pytest.fixture(scope="module")
def rt_units():
    return column_units("rt-equivalent-8ms", "kelly", {"duration": 1.2})


def test_units_of_the_rt_robots_columns(rt_units):
    """r is a length [m], φ an angle [rad] (the RT robot, Table 4.1); inputs N and N m; the
    estimates' units those of θ = (kg, kg m, kg m²)."""
    u = rt_units
    assert (u["rms_error_after_1s[r]"], u["rms_error_after_1s[phi]"]) == ("m", "rad")
    assert (u["rms_effort[u1]"], u["rms_effort[u2]"]) == ("N", "N m")
    assert [u[f"theta_hat_final[theta{j}]"] for j in (1, 2, 3)] == ["kg", "kg m", "kg m^2"]
    assert u["J_e"] == "m² + rad²"
    assert not [c for c in u if c.endswith("_total")]  # no column sums over coordinates


def test_metric_columns_per_coordinate_and_refusals(rt_units):
    assert metric_columns(["rms_error_after_1s", "rms_error_after_1s[r]", "rms_effort[u1]"],
                          rt_units) == ["rms_error_after_1s[r]", "rms_error_after_1s[phi]",
                                        "rms_effort[u1]"]
    with pytest.raises(ConfigError, match=r"sums m.* \+ rad"):
        metric_columns(["J_e"], rt_units)
    with pytest.raises(ConfigError, match=r"'nope'.*rms_error_after_1s"):
        metric_columns(["nope"], rt_units)


def test_a_sum_of_one_unit_is_a_metric():
    """xy-exp reports both axes in linear units [m]: J_e [m²] sums no different units."""
    u = column_units("xy-exp-rigid-circle", "kelly")
    assert u["J_e"] == "m²" and metric_columns(["J_e"], u) == ["J_e"]


def test_coordinate_columns_name_each_coordinate_with_its_unit():
    met = {"coords": ["r", "phi"], "units": ["m", "rad"], "rms_error_after_1s": [1e-3, 2e-3]}
    assert coordinate_columns("rms_error_after_1s", met) == {"rms_error_after_1s[r]": "m",
                                                             "rms_error_after_1s[phi]": "rad"}
