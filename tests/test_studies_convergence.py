"""bench.studies.convergence: the change of the claim metrics on halving the physics step, and
whether each chapter's declared physics is converged (docs/convergence.md)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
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


def test_a_chapter_that_samples_faster_gets_a_finer_ladder() -> None:
    """Chapter 3 and Tar's RT runs sample at 0.25 ms: the ladder starts there (a physics step
    cannot exceed the control period); the other chapters keep STEPS."""
    assert N.ladder("4") == N.LADDER and N.ladder("arms") == N.LADDER
    for ch in ("3", "tar"):
        rungs = N.ladder(ch)
        assert len(rungs) == len(N.LADDER)
        assert [dt for i, dt in rungs if i == "rk4"] == [2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5]
        assert N.default_setting(ch) == ("rk4", 2.5e-4)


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
    # chapter 5: the encoders' counts turn the physics error at the samples (0.1-6 µm, first
    # order: the friction's stick-slip) into count flips; the true path passes 2.3 nm from a
    # count boundary. Measured over the four headline runs: the worst change on halving is
    # 1.7-26 (θ̂ drift; errors 3.2-8.9 %) at every RK4 step from 1 to 1/16 ms and 2.1-18
    # (errors 13-18 %) for implicitfast/implicit to 1/8 ms; the ensemble rule fails at every
    # one of them too (docs/convergence.md, "Chapter 5: where the step enters"). The second
    # rule (32 starts spread over one encoder count) fails at all six declared settings,
    # implicitfast 1 ms to RK4 0.25 ms: 35 failing (run, metric) pairs at the default, 12 at
    # RK4 0.5 ms, where the step's measured shifts are ≤ 2 % and the rest is θ̂ drift and the
    # θ̂ high-frequency shares, which 32 members do not resolve to ±10 % ("Chapter 5 under the
    # second rule")
    pytest.param("xy-exp-rigid-diagonal", "kelly", {}, id="5", marks=pytest.mark.xfail(
        strict=True, reason=NOT_CONVERGED + ": implicitfast 1 ms (θ̂ drift 76 %); the "
        "1-nm ensemble rule fails at every setting tried (RK4 to 1/16 ms, implicit(fast) to "
        "1/8 ms), the one-count ensemble rule at every declared one (to RK4 0.25 ms)")),
    # Tar's SVD laws at the chapter's RK4 1 ms, q̈ read at the sample (measured: 1e-9 on
    # halving; with the one-step-old q̈ it took RK4 at 1/16 ms for 0.58 %)
    pytest.param("rt-equivalent", "slotine_li_svd", {"theta0_fraction": 0.5}, id="tar"),
    pytest.param("puma-nominal", "kelly", {}, id="arms"),
]


@pytest.mark.parametrize(("scenario", "controller", "extra"), CASES)
def test_declared_physics_is_converged(run_scenario, scenario, controller, extra) -> None:
    """The scenario's own integrator and step against half the step: every claim metric moves
    by less than 1 % (measured: rt-equivalent 2e-9, rt-motor 1e-8, rt-motor-friction
    2e-4, xy-sim 9e-3, puma-nominal 1e-7, tar 1e-9)."""
    from bench.evaluation.metrics import compute
    from bench.experiments.scenarios import get_scenario

    dt = get_scenario(scenario).effective(extra, controller).timing.physics_dt
    rows = []
    for step in (dt, dt / 2):
        ep = run_scenario(scenario, controller, **extra, physics_dt=step)
        rows.append({**compute(ep, scenario).to_dict(), "run_id": scenario})
    worst = max(N.change(*rows).values())
    assert worst < N.TOL, f"{scenario}/{controller}: {worst:.3g}"


def test_chapter5_without_the_encoders_counts_is_converged_at_rk4_half_ms(run_scenario) -> None:
    """The diagnosis of chapter 5 (docs/convergence.md): with the same loop but unquantised
    encoder readings (``encoder_counts`` = 0; Kalman observer, motor lag, harmonic friction and
    8-ms sampling kept), RK4 at 0.5 ms meets the single-run rule (measured: 0.23 % on this run,
    0.82 % at most over chapter 5's four runs), while the quantised run moves by 76 % at the
    declared implicitfast 1 ms and by 42-735 % at every RK4 step: the step enters through the
    counts."""
    from bench.evaluation.metrics import compute

    sc = "xy-exp-rigid-diagonal"
    rows = []
    for step in (5e-4, 2.5e-4):
        ep = run_scenario(sc, "kelly", integrator="rk4", physics_dt=step, encoder_counts=0)
        rows.append({**compute(ep, sc).to_dict(), "run_id": sc})
    worst = max(N.change(*rows).values())
    assert worst < N.TOL, f"{sc}/kelly without counts: {worst:.3g}"


# --- sensitive runs: the twin and the ensemble rule (bench/studies/sensitivity.py) ----------
def _members(values, metric="rms_error"):
    return [_row(**{metric: [v]}) for v in values]


def test_the_ensemble_rule_passes_a_shift_below_one_percent_or_within_the_resolution() -> None:
    from bench.studies import sensitivity as S

    rng = np.random.default_rng(1)
    base = 1e-3 * (1 + 0.02 * rng.standard_normal(16))
    assert S.ensemble_change(_members(base), _members(base))["rms_error"]["converged"]
    # a 0.5 % shift of every member: |r| < 1 %
    assert S.ensemble_change(_members(base), _members(base * 1.005))["rms_error"]["converged"]
    # a 5 % shift with a 2 % spread: the interval excludes 0
    r = S.ensemble_change(_members(base), _members(base * 1.05))["rms_error"]
    assert not r["converged"] and r["ci"][0] > 0 and r["rel"] == pytest.approx(0.05 / 1.05,
                                                                               rel=0.2)
    # unpaired noise of 2 %: the medians differ, the interval contains 0 inside ±10 %
    other = 1e-3 * (1 + 0.02 * rng.standard_normal(16))
    r = S.ensemble_change(_members(base), _members(other))["rms_error"]
    assert r["converged"] == (abs(r["rel"]) < N.TOL or r["ci"][0] <= 0 <= r["ci"][1])
    assert -S.ENSEMBLE_RESOLUTION < r["ci"][0] and r["ci"][1] < S.ENSEMBLE_RESOLUTION
    # a spread of ×10: the interval is wider than ±10 %, so not converged (not resolved)
    wide = 1e-3 * rng.uniform(0.1, 2.0, 16)
    wide2 = 1e-3 * rng.uniform(0.1, 2.0, 16)
    r = S.ensemble_change(_members(wide), _members(wide2))["rms_error"]
    assert abs(r["rel"]) < N.TOL or not r["converged"]
    assert r["ci"][1] - r["ci"][0] > 2 * S.ENSEMBLE_RESOLUTION


def test_the_ensemble_refuses_a_diverged_member_and_the_offsets_are_fixed() -> None:
    from bench.studies import sensitivity as S

    a = _members([1e-3] * 4)
    b = [*_members([1e-3] * 3), _row(rms_error=[1e-3], diverged=True)]
    assert S.ensemble_change(a, b)["rms_error"]["rel"] == math.inf
    off = S.ensemble_offsets(2)
    assert off == S.ensemble_offsets(2) and len(off) == S.K_MEMBERS
    assert max(abs(x) for o in off for x in o) <= S.DELTA
    assert S.sensitive(_row(rms_error=[1e-3]), _row(rms_error=[1.02e-3]))
    assert not S.sensitive(_row(rms_error=[1e-3]), _row(rms_error=[1.0001e-3]))


def test_q0_offset_moves_the_start_and_is_checked(run_scenario) -> None:
    from bench.errors import ConfigError

    ep = run_scenario("rt-equivalent", "kelly", duration=0.01, q0_offset=[1e-4, -2e-4])
    ep0 = run_scenario("rt-equivalent", "kelly", duration=0.01)
    assert np.allclose(ep.q[0] - ep0.q[0], [1e-4, -2e-4], atol=1e-12, rtol=0)
    with pytest.raises(ConfigError, match="q0_offset"):
        run_scenario("rt-equivalent", "kelly", q0_offset=0.1)


def test_the_ladder_runs_in_one_call_each_rung_gets_its_rows(monkeypatch) -> None:
    """convergence() gives the runner every rung's jobs at once (one pool, no worker idle
    between rungs) and hands each rung the rows of its own jobs."""
    import bench.studies.convergence as conv

    calls: list[list[str]] = []

    def runner(jobs):
        calls.append([j.run_id for j in jobs])
        return [{"run_id": j.run_id} for j in jobs]

    seen = {}

    def evaluate(chapter, rows, durations):
        seen.update(rows)
        return {"settings": [], "chosen": None,
                "default": {"integrator": "x", "physics_dt": 1.0, "converged": False}}

    monkeypatch.setattr(conv, "evaluate", evaluate)
    monkeypatch.setattr(conv, "_table", lambda chapter, res: "")
    chapter = next(iter(conv.CHAPTERS))
    res = conv.convergence(chapter, runner)
    assert len(calls) == 1 and calls[0] == res["runs"]
    assert list(seen) == list(conv.ladder(chapter))
    for (integ, dt), rows in seen.items():
        assert [r["run_id"] for r in rows] == [j.run_id for j in conv._jobs(chapter, integ, dt)]


def test_sensitivity_at_another_setting_runs_every_job_there() -> None:
    """sensitivity(chapter, runner, setting): the twins and the ensembles at the setting asked
    for (its integrator, Δt and Δt/2), not at the declared one; a run whose twin moves a metric
    by ≥ 1 % gets its K members at both steps."""
    from bench.studies import sensitivity as S

    seen: list[dict] = []

    def runner(jobs):
        out = []
        for j in jobs:
            seen.append(dict(j.overrides))
            off = j.overrides.get("q0_offset")
            # the first headline run is sensitive: an offset moves its error by 2 %
            moved = off is not None and j.run.scenario == "xy-exp-rigid-diagonal" \
                and j.run.controller == "kelly"
            out.append(_row(run_id=j.run_id, rms_error=[1.02e-3 if moved else 1e-3]))
        return out

    res = S.sensitivity("5", runner, ("rk4", 2.5e-4))
    assert [e["sensitive"] for e in res] == [True, False, False, False]
    assert all(o["integrator"] == "rk4" for o in seen)
    assert {o["physics_dt"] for o in seen} == {2.5e-4, 1.25e-4}
    # 4 runs + 4 twins + one run's members at both steps
    assert len(seen) == 8 + 2 * S.K_MEMBERS
    assert res[0]["converged"]  # the members agree with each other at both steps


def test_the_count_members_span_one_encoder_count_read_from_the_run() -> None:
    """The second rule's members (indistinguishable starts): per axis c_i·u_j with c_i the
    axis's encoder count in position units, 2π r_i / N, read from the run's encoders (chapter
    5: 2000 counts/rev, r_x = 7.093 mm, r_y = 8.07 mm), u_j a fixed table in [−½, ½)."""
    from bench.errors import ConfigError
    from bench.robots.xy_table_values import VALUES as XY_VALUES
    from bench.studies import sensitivity as S

    c = S.count_quanta("xy-exp-rigid-diagonal", "kelly", {})
    assert c == pytest.approx([2 * math.pi * XY_VALUES.r_x / 2000,
                               2 * math.pi * XY_VALUES.r_y / 2000], rel=1e-12)
    # the count follows the run's configuration, not a constant
    assert S.count_quanta("xy-exp-rigid-diagonal", "kelly", {"encoder_counts": 4000}) == \
        pytest.approx([x / 2 for x in c], rel=1e-12)
    off = np.array(S.count_offsets(c))
    assert off.shape == (S.K_COUNT, 2) and off.tolist() == S.count_offsets(c)
    assert np.all(np.abs(off) <= 0.5 * np.array(c)) and np.all(off < 0.5 * np.array(c))
    # they spread over the count (not a few nanometres): the extremes reach past ±0.4 count
    assert np.all(off.max(axis=0) > 0.4 * np.array(c)) and np.all(off.min(axis=0) < -0.4 * np.array(c))
    with pytest.raises(ConfigError, match="encoder_counts"):
        S.count_quanta("xy-exp-rigid-diagonal", "kelly", {"encoder_counts": 0})


def test_count_ensemble_runs_every_headline_run_at_both_steps_paired() -> None:
    """count_ensemble: every headline run (sensitive or not) gets K_COUNT members at Δt and
    Δt/2 with the same offsets; a step that shifts one run's members by 5 % fails it."""
    from bench.studies import sensitivity as S

    seen: list = []

    def runner(jobs):
        out = []
        for j in jobs:
            seen.append(dict(j.overrides))
            off = j.overrides["q0_offset"]
            v = 1e-3 * (1 + 100.0 * off[0])  # the metric depends on the start (≈ ±0.1 %)
            if j.run.controller == "slotine_li" and j.overrides["physics_dt"] < 2e-4:
                v *= 1.05
            out.append(_row(run_id=j.run_id, rms_error=[v]))
        return out

    res = S.count_ensemble("5", runner, ("rk4", 2.5e-4))
    assert len(seen) == 4 * 2 * S.K_COUNT
    assert {o["physics_dt"] for o in seen} == {2.5e-4, 1.25e-4}
    for dt in (2.5e-4, 1.25e-4):
        offs = [o["q0_offset"] for o in seen if o["physics_dt"] == dt]
        assert offs[:S.K_COUNT] == S.count_offsets(S.count_quanta("xy-exp-rigid-diagonal",
                                                                  "kelly", {}))
    assert [e["converged"] for e in res] == [True, False, True, False]
    assert res[1]["ensemble"]["rms_error"]["rel"] == pytest.approx(0.05 / 1.05, rel=0.05)


def test_the_chapter5_study_reports_both_ensemble_rules() -> None:
    """with_sensitivity on chapter 5: the 1-nm rule's verdict as before, and the second rule's
    (every headline run's K_COUNT members over one count at the default, Δt and Δt/2)."""
    from bench.studies import sensitivity as S

    n_jobs = []

    def runner(jobs):
        n_jobs.append(len(jobs))
        return [_row(run_id=j.run_id, rms_error=[1e-3]) for j in jobs]

    res = S.with_sensitivity("5", runner, {"default": {}, "table": ""})
    assert res["default"]["converged_with_ensembles"]
    assert res["default"]["converged_with_count_ensembles"]
    assert [e["run"] for e in res["count_ensemble"]] == [e["run"] for e in res["sensitivity"]]
    assert n_jobs[-1] == 4 * 2 * S.K_COUNT and "over one count" in res["table"]
    # chapters without the rule do not get it
    res4 = S.with_sensitivity("4", runner, {"default": {}, "table": ""})
    assert "count_ensemble" not in res4 and "converged_with_count_ensembles" not in res4["default"]
