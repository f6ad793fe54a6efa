"""bench.studies.convergence: the change of the claim metrics on halving the physics step, and
whether each chapter's declared physics is converged (docs/convergence.md)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from bench.studies import convergence as N

ROOT = Path(__file__).resolve().parents[1]


def _row(**kw):
    base = {"run_id": "x", "diverged": False, "theta_true": [2.0, -4.0]}
    return {**base, **kw}


def test_change_is_relative_with_the_family_floor() -> None:
    a = _row(rms_error=[1.00e-3, 1e-9], chatter=[0.0], theta_mean_last=[2.0, -4.0])
    b = _row(rms_error=[1.01e-3, 3e-9], chatter=[5e-4], theta_mean_last=[2.02, -4.0])
    c = N.change(a, b)
    assert c["rms_error"] == pytest.approx(0.01 / 1.01)  # the 1e-9 pair is below the 1e-6 floor
    assert c["chatter"] == pytest.approx(5e-4 / N.FLOORS["share"])
    # an estimate: θ̂_i / |θ_i| (the floor is a share of |θ_i|): 0.01 / 1.01
    assert c["theta_mean_last"] == pytest.approx(0.01 / 1.01)
    tiny = N.change(_row(theta_mean_last=[2e-4, 0.0]), _row(theta_mean_last=[4e-4, 0.0]))
    assert tiny["theta_mean_last"] == pytest.approx(1e-4 / N.FLOORS["estimate"])


def test_a_diverged_run_or_a_missing_value_is_not_converged() -> None:
    a, b = _row(rms_error=[1.0]), _row(rms_error=[None])
    assert N.change(a, b)["rms_error"] == math.inf
    assert all(v == math.inf for v in N.change(a, _row(diverged=True)).values())


def test_every_metric_a_claim_reads_is_compared() -> None:
    text = (ROOT / "bench" / "data" / "claims.toml").read_text()
    read = set(re.findall(r'metric(?:_b)? *= *"(\w+)"', text))
    assert read and read <= set(N.metrics_read())


def test_every_chapter_has_headline_runs_and_a_ladder() -> None:
    assert set(N.CHAPTERS) == {"3", "4", "5", "tar", "arms"}
    for integ, dt in N.LADDER:
        assert integ in N.STAGES and dt in N.STEPS
    assert N.cost("rk4", 1e-3, 3.0) == 4 * N.cost("euler", 1e-3, 3.0) == 12000


#: one headline run per chapter; the chapters whose declared physics the study measured as not
#: converged are strict xfails with the measured change (docs/convergence.md): they turn into
#: failures when fixed, so that the mark is removed
NOT_CONVERGED = "declared physics not converged (docs/convergence.md)"
CASES = [
    pytest.param("rt-equivalent", "kelly", {}, id="3"),
    pytest.param("rt-motor", "kelly", {}, id="3-motor"),
    # the friction's time constant fixed at the scene's 2 ms: rt-motor-friction converged at
    # its RK4 1 ms (measured 2.1e-4), chapter 4 at RK4 0.25 ms (measured 9.4e-3)
    pytest.param("rt-motor-friction", "slotine_li", {}, id="3-friction"),
    pytest.param("xy-sim", "slotine_li", {}, id="4"),
    pytest.param("xy-exp-rigid-diagonal", "kelly", {}, id="5", marks=pytest.mark.xfail(
        strict=True, reason=NOT_CONVERGED + ": quantised loop, θ̂ drift 42–735 % and errors "
        "2.7–11 % on halving at every RK4 step to 1/16 ms, friction time constant fixed")),
    pytest.param("rt-equivalent", "slotine_li_svd", {"theta0_fraction": 0.5}, id="tar",
                 marks=pytest.mark.xfail(strict=True, reason=NOT_CONVERGED
                                         + ": RK4 at 1 ms, high-frequency share 10 %")),
    pytest.param("puma-nominal", "kelly", {}, id="arms"),
]


@pytest.mark.parametrize(("scenario", "controller", "extra"), CASES)
def test_declared_physics_is_converged(run_scenario, scenario, controller, extra) -> None:
    """The scenario's own integrator and step against half the step: every claim metric moves
    by less than 1 % (measured: rt-equivalent 2e-9, rt-motor 1e-8, rt-motor-friction
    2e-4, xy-sim 9e-3, puma-nominal 1e-7)."""
    from bench.evaluation.metrics import compute
    from bench.experiments.scenarios import get_scenario

    dt = get_scenario(scenario).effective(extra, controller).timing.physics_dt
    rows = []
    for step in (dt, dt / 2):
        ep = run_scenario(scenario, controller, **extra, physics_dt=step)
        rows.append({**compute(ep, scenario).to_dict(), "run_id": scenario})
    worst = max(N.change(*rows).values())
    assert worst < N.TOL, f"{scenario}/{controller}: {worst:.3g}"
