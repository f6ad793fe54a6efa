"""Monte Carlo studies (bench.mc): perturbation specs, seeding, pairing, stats, resume."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy import stats as sps

from bench.errors import ConfigError
from bench.experiments.scenarios import get_scenario
from bench.mc import perturb, stats
from bench.mc.schedulers import Serial
from bench.mc.study import run_study, write_table
from bench.mc.tasks import run_one

SC = "rt-equivalent-8ms"
CTRL = ["kelly", "computed_torque"]
PERT = ["kelly.gamma_inv=uniform:0.5", "theta0_fraction=abs-uniform:0:1",
        "rt_robot.disturbance=choice:[null,[5,2]]"]
BASE = {"duration": 1.2}


def _study(tmp, name, n=6, jobs=1, pert=PERT, scheduler=None, batch=None):
    return run_study(SC, CTRL, n, 7, pert, tmp / name, jobs=jobs, scheduler=scheduler,
                     overrides=BASE, n_resamples=500, batch=batch)


class Counting(Serial):
    """A serial scheduler that records the (episode, controller) pairs it runs."""

    def __init__(self):
        self.seen = []

    def map_unordered(self, fn, tasks):
        for t in tasks:
            self.seen.extend((s["episode"], s["controller"]) for s in t)
        return super().map_unordered(fn, tasks)


def _table(out):
    return pq.read_table(out / "episodes.parquet")


def test_determinism_and_jobs(tmp_path):
    a, b = _table(_study(tmp_path, "a")), _table(_study(tmp_path, "b"))
    c = _table(_study(tmp_path, "c", jobs=2))
    e = _table(_study(tmp_path, "e", jobs=2, batch=1))
    assert a.num_rows == 12
    assert a.equals(b) and a.equals(c) and a.equals(e)
    assert a.schema.metadata[b"study_key"] == c.schema.metadata[b"study_key"]
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["metrics"] == ["rms_error_after_1s[r]", "rms_error_after_1s[phi]"]
    assert s["units"] == {"rms_error_after_1s[r]": "m", "rms_error_after_1s[phi]": "rad"}
    assert "rms_error_after_1s_total" not in s["stats"]["controllers"]["kelly"]  # m + rad
    assert not [c for c in a.column_names if c.endswith("_total")]  # no m + rad column
    assert s["stats"]["controllers"]["kelly"]["rms_error_after_1s[phi]"]["n"] == 6
    # another seed draws other values
    d = _table(run_study(SC, CTRL, 6, 8, PERT, tmp_path / "d", overrides=BASE, n_resamples=50))
    assert d.column("theta0_fraction").to_pylist() != a.column("theta0_fraction").to_pylist()


def test_pairing_and_seed_stream(tmp_path):
    rows = _table(_study(tmp_path, "p")).to_pylist()
    draws = [k for k in rows[0] if k.startswith(("kelly.gamma_inv", "theta0", "rt_robot"))]
    assert len(draws) == 5
    for i in range(6):
        k, ct = (r for r in rows if r["episode"] == i)
        assert [k[d] for d in draws] == [ct[d] for d in draws]
    # episode i's draw comes from SeedSequence([seed, i]) alone
    rng = np.random.default_rng(np.random.SeedSequence([7, 3]))
    nominal = get_scenario(SC).effective(BASE, "kelly")
    specs = [perturb.parse(p) for p in PERT]
    d = perturb.draw(specs, {s.key: nominal[s.key] for s in specs}, rng)
    r3 = next(r for r in rows if r["episode"] == 3)
    assert [r3[f"kelly.gamma_inv[{j}]"] for j in range(3)] == d["kelly.gamma_inv"]
    assert r3["theta0_fraction"] == d["theta0_fraction"]
    assert all(50 <= r3[f"kelly.gamma_inv[{j}]"] <= 150 for j in range(3))
    # the draw reaches the run: the fixed-θ̂ law ignores theta0_fraction, Kelly starts there
    k3 = next(r for r in rows if r["episode"] == 3 and r["controller"] == "kelly")
    assert k3["theta_hat_final[theta1]"] != 15.0


def test_stats_against_scipy():
    x = [0.3, 0.1, 0.7, None, 0.4, 0.2, 0.9, 0.5]
    dv = [False, False, False, True, False, False, False, False]
    got = stats.describe(x, dv, n_resamples=999, seed=3)
    v = np.array([0.3, 0.1, 0.7, 0.4, 0.2, 0.9, 0.5])
    assert got["n"] == 7 and got["n_diverged"] == 1
    assert got["mean"] == pytest.approx(v.sum() / 7)
    assert got["median"] == pytest.approx(0.4)
    # numpy's linear quantile by hand: position 0.05·6 = 0.3 between sorted[0], sorted[1]
    s = np.sort(v)
    assert got["q05"] == pytest.approx(s[0] + 0.3 * (s[1] - s[0]))
    assert got["q95"] == pytest.approx(s[5] + 0.7 * (s[6] - s[5]))
    ref = sps.bootstrap((v,), np.mean, n_resamples=999, rng=np.random.default_rng(3))
    assert got["ci_low"] == pytest.approx(ref.confidence_interval.low)
    assert got["ci_high"] == pytest.approx(ref.confidence_interval.high)
    assert got["ci_low"] < got["mean"] < got["ci_high"]
    a = [1.0, 2.0, None, 4.0, 5.5, 3.0]
    b = [0.5, 2.5, 1.0, 3.0, None, 1.0]
    pr = stats.paired(a, b, n_resamples=999, seed=1)
    diff = np.array([0.5, -0.5, 1.0, 2.0])
    assert pr["n"] == 4 and pr["mean_diff"] == pytest.approx(0.75)
    assert pr["wilcoxon_p"] == pytest.approx(sps.wilcoxon(diff).pvalue)
    # by hand: |d| ranks 1.5, 1.5, 3, 4; the negative one has rank 1.5 -> W = min(W+, W-) = 1.5
    assert sps.wilcoxon(diff).statistic == pytest.approx(1.5)
    ref = sps.bootstrap((diff,), np.mean, n_resamples=999, rng=np.random.default_rng(1))
    assert pr["ci_low"] == pytest.approx(ref.confidence_interval.low)
    empty = stats.describe([None, None], [True, True])
    assert empty["n"] == 0 and empty["mean"] is None and empty["n_diverged"] == 2


def test_diverged_counted_not_averaged(tmp_path):
    pert = ["kelly.gamma_inv=abs-uniform:1e9:1e10"]
    out = run_study(SC, CTRL, 6, 2, pert, tmp_path / "dv", overrides=BASE, n_resamples=100)
    rows = _table(out).to_pylist()
    k = [r for r in rows if r["controller"] == "kelly"]
    assert all(r["diverged"] for r in k) and all(r["rms_error_after_1s[r]"] is None for r in k)
    assert all(r["diverged_reason"] and r["diverged_at"] > 0 for r in k)
    s = json.loads((out / "summary.json").read_text())["stats"]
    for col in ("rms_error_after_1s[r]", "rms_error_after_1s[phi]"):
        m = s["controllers"]["kelly"][col]
        assert m["n_diverged"] == 6 and m["n"] == 0 and m["mean"] is None
        ct = s["controllers"]["computed_torque"][col]
        assert ct["n_diverged"] == 0 and ct["n"] == 6
        pr = s["pairs"]["kelly - computed_torque"][col]
        assert pr["n"] == pr["n_ratio"] == 0 and pr["median_ratio"] is None


def test_resume_only_missing(tmp_path):
    out = _study(tmp_path, "r")
    full = _table(out)
    keep = [r for r in full.to_pylist() if not (r["episode"] in (1, 4)
                                                 and r["controller"] == "kelly")]
    import pyarrow as pa

    write_table(out / "episodes.parquet",
                pa.Table.from_pylist(keep, schema=full.schema))
    sched = Counting()
    _study(tmp_path, "r", scheduler=sched)
    assert sorted(sched.seen) == [(1, "kelly"), (4, "kelly")]
    assert _table(out).equals(full)
    s = json.loads((out / "summary.json").read_text())
    assert s["computed"] == 2 and s["reused"] == 10
    # another study (other perturbations) in the same folder recomputes everything
    sched = Counting()
    _study(tmp_path, "r", pert=PERT[:1], scheduler=sched)
    assert len(sched.seen) == 12
    # extending the study computes the new episodes only
    sched = Counting()
    run_study(SC, CTRL, 7, 7, PERT[:1], tmp_path / "r", scheduler=sched,
              overrides=BASE, n_resamples=50)
    assert sorted(sched.seen) == [(6, "computed_torque"), (6, "kelly")]


def test_run_one_is_pure():
    from bench.mc.study import episode_specs

    spec = episode_specs(SC, CTRL, [0], 7, PERT, BASE)[0]
    a, b = run_one(spec), run_one(spec)
    assert a == b


@pytest.mark.parametrize("bad", [
    "no_such_key=uniform:0.1", "kelly.nope=uniform:0.1", "kelly.gamma_inv=uniform:2",
    "kelly.gamma_inv=uniform:0", "kelly.gamma_inv=normal:-1", "kelly.gamma_inv=normal:x",
    "kelly.gamma_inv=garbage", "garbage", "kelly.gamma_inv=abs-uniform:3:1",
    "kelly.gamma_inv=abs-uniform:1", "kelly.gamma_inv=choice:[1,2", "kelly.gamma_inv=choice:3",
    "rt_robot.disturbance=uniform:0.1",  # no nominal value to scale
    "xy_table.units=choice:[\"linear\"]",  # another robot's key
    "theta0_fraction=abs-uniform:20:30",  # out of the key's range
])
def test_bad_input(tmp_path, bad):
    with pytest.raises(ConfigError) as e:
        run_study(SC, CTRL, 2, 0, [bad], tmp_path / "bad", overrides=BASE)
    key = bad.split("=", 1)[0] if "=" in bad else ""
    msg = str(e.value)
    assert key in msg
    if not key.startswith(("no_such", "kelly.nope", "xy_table", "theta0")):
        assert "abs-uniform:LO:HI" in msg


def test_paired_ratio_is_the_median_ratio_with_its_bootstrap_ci():
    """The effect size beside the p-value: the median of a_i / b_i and the BCa CI of that
    median (scipy, same seed); a b_i = 0 has no ratio; a 1e-7 shift is significant and its
    ratio says it is nothing."""
    b = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    f = np.array([1.9, 2.0, 2.1, 2.0, 1.8, 2.2, 2.05])
    pr = stats.paired([*(b * f), 1.0], [*b, 0.0], n_resamples=999, seed=4)
    assert pr["n"] == 8 and pr["n_ratio"] == 7
    assert pr["median_ratio"] == pytest.approx(2.0, rel=1e-12)
    ref = sps.bootstrap((b * f / b,), np.median, n_resamples=999, method="BCa",
                        rng=np.random.default_rng(4)).confidence_interval
    lo, hi = pr["ratio_ci_low"], pr["ratio_ci_high"]
    if np.isfinite(ref.low) and np.isfinite(ref.high):
        assert (lo, hi) == pytest.approx((ref.low, ref.high))
    assert 1.8 <= lo <= 2.0 <= hi <= 2.2
    tiny = stats.paired(list(b + 1e-7), list(b), n_resamples=999)
    assert tiny["wilcoxon_p"] == pytest.approx(2 / 2**7)  # every sign positive: p = 2/2^n
    assert tiny["median_ratio"] == pytest.approx(1.0, abs=1e-7) and tiny["median_ratio"] > 1


def test_geometric_mean_ratio_is_dimensionless_and_unit_free():
    """One number over coordinates of different units: the geometric mean of the
    per-coordinate median paired ratios; r in mm instead of m does not change it."""
    b_r, b_phi = np.array([1e-3, 2e-3, 3e-3, 4e-3]), np.array([0.1, 0.2, 0.3, 0.4])
    cols = ["e[r]", "e[phi]"]

    def pair(scale_r: float) -> dict:
        return {"e[r]": stats.paired(list(2 * scale_r * b_r), list(scale_r * b_r), n_resamples=99),
                "e[phi]": stats.paired(list(8 * b_phi), list(b_phi), n_resamples=99)}

    assert stats.geometric_mean_ratio(pair(1.0), cols) == pytest.approx(4.0)  # sqrt(2 · 8)
    assert stats.geometric_mean_ratio(pair(1e3), cols) == pytest.approx(4.0)
    assert stats.geometric_mean_ratio({"e[r]": {"median_ratio": None}}, ["e[r]"]) is None
    assert stats.geometric_mean_ratio({}, []) is None
