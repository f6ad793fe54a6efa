"""bench.sim.timing: the control period as a whole number of physics steps."""

from __future__ import annotations

import pytest

from bench.errors import TimingError
from bench.experiments.episode import run_episode
from bench.experiments.scenarios import get_scenario
from bench.sim.timing import substeps


# --- timing --------------------------------------------------------------------------------
@pytest.mark.parametrize(("ts", "dt", "n"), [(0.008, 0.001, 8), (0.003, 0.001, 3),
                                             (0.001, 0.001, 1), (0.0005, 0.0005, 1),
                                             (0.1, 0.0001, 1000), (0.006, 0.002, 3)])
def test_substeps_of_whole_multiples(ts, dt, n):
    """Floating-point periods that are whole multiples (0.003/0.001 = 2.9999999999999996)."""
    assert substeps(ts, dt) == n


@pytest.mark.parametrize(("ts", "dt"), [(0.0015, 0.001), (0.0005, 0.001), (0.008, 0.003),
                                        (0.0010001, 0.001), (0.0, 0.001), (0.001, -0.001)])
def test_substeps_rejects_non_multiples(ts, dt):
    with pytest.raises(TimingError):
        substeps(ts, dt)


# (rt-equivalent samples at 0.25 ms with a 0.25-ms physics step: 1.5 ms would be 6 steps of it)
@pytest.mark.parametrize("over", [{"control_period": 0.0015, "physics_dt": 0.001},
                                  {"control_period": 0.008, "physics_dt": 0.003}])
def test_run_episode_raises_timing_error(over):
    """Through the harness: a configuration error raises (it is not a divergence)."""
    with pytest.raises(TimingError):
        run_episode(get_scenario("rt-equivalent").effective({**over, "duration": 0.1}, "kelly"),
                    "kelly")
