"""The tidy results API (bench/results/tidy.py) on the files a (partial) suite writes.

- every metric entry of ``metrics.json`` is one row of the long frame, with the unit its field
  declares (m and rad on the RT robot's r and φ, never summed), θ with name, unit and true value;
- one run's samples: T rows per signal entry, the error equal to desired − actual;
- ``studies.json``, ``episodes.parquet`` of a Monte Carlo study and the robustness parquet files
  read the same way; the columns follow the one rule ``<field>[<name>]``;
- a folder that is not a results folder is refused in one line.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bench.errors import ResultsError
from bench.evaluation.metric_fields import field_docs
from bench.results.tidy import episode, load, monte_carlo, robustness

pytestmark = pytest.mark.usefixtures("fixed_version")

SCEN = ["rt-equivalent-8ms"]
CTRL = ["kelly", "slotine_li"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    from bench.pipeline.suite import run_suite

    out = tmp_path_factory.mktemp("tidy") / "out"
    assert run_suite(str(out), 1, True, scenarios=SCEN, controllers=CTRL) == 0
    return out


def _entries(row: dict) -> int:
    """The number of long rows a metrics row makes: one per entry of every measured field."""
    n = 0
    for k, d in field_docs().items():
        v = row[k]
        if d.index == "text" or isinstance(v, bool) or (d.index == "run" and isinstance(v, str)):
            continue
        if d.index == "run":
            n += len(v) if isinstance(v, dict | list) else 1  # one row per entry
        else:
            n += 2 * len(v) if d.index == "input bounds" else len(v or ())
    return n


def test_metrics_long_frame(folder):
    rows = json.loads((folder / "metrics.json").read_text())
    res = load(folder)
    assert len(res.metrics) == sum(_entries(r) for r in rows) and len(res.runs) == len(rows)
    m = res.metrics
    assert m["value"].dtype == np.float64
    err = m[(m["metric"] == "rms_error") & (m["controller"] == "kelly")
            & (m["scenario"] == "rt-equivalent-8ms")]
    assert list(err["name"]) == ["r", "phi"] and list(err["unit"]) == ["m", "rad"]
    row = next(r for r in rows if r["run_id"] == "rt-equivalent-8ms__kelly")
    assert list(err["value"]) == row["rms_error"]
    eff = m[(m["metric"] == "rms_effort") & (m["run_id"] == row["run_id"])]
    assert list(eff["name"]) == ["u1", "u2"] and list(eff["unit"]) == ["N", "N m"]
    assert set(m.loc[m["metric"] == "chatter", "unit"]) == {"1"}
    je = m[(m["metric"] == "J_e") & (m["run_id"] == row["run_id"])]
    assert list(je["unit"]) == ["m² + rad²"] and je["value"].iloc[0] == row["J_e"]
    hf = m[(m["metric"] == "hf_theta") & (m["run_id"] == row["run_id"])]
    assert list(hf["name"]) == row["theta_names"]  # per estimate, not per coordinate


def test_estimates_name_unit_and_true_value(folder):
    est = load(folder).estimates
    k = est[est["run_id"] == "rt-equivalent-8ms__kelly"]
    assert list(k["name"]) == ["theta1", "theta2", "theta3"]
    assert list(k["unit"]) == ["kg", "kg m", "kg m^2"]
    assert list(k["true"]) == pytest.approx([15.0, 5.0, 25.0 / 3.0])
    assert k["final"].notna().all() and k["initial"].notna().all()
    rows = json.loads((folder / "metrics.json").read_text())
    assert all(len(r["theta_units"]) == len(r["theta_names"]) for r in rows)


def test_claims_and_studies(folder):
    res = load(folder)
    assert len(res.claims) == len(json.loads((folder / "claims.json").read_text()))
    st = res.studies
    assert set(st["study"]) == {"T3-T4"} and len(st) > 0
    assert not st["key"].str.endswith("table").any()


def test_episode_frame(folder):
    ep = episode(folder, "rt-equivalent-8ms__kelly")
    T = ep["t"].nunique()
    sizes = ep.groupby(["signal", "name"]).size()
    assert (sizes == T).all()
    assert set(ep.loc[ep["signal"] == "theta", "unit"]) == {"kg", "kg m", "kg m^2"}
    r = ep[ep["name"] == "r"].pivot(index="t", columns="signal", values="value")
    assert np.allclose(r["error"], r["report_desired"] - r["report"])
    assert set(ep.loc[(ep["signal"] == "qd") & (ep["name"] == "phi"), "unit"]) == {"rad/s"}
    with pytest.raises(ResultsError, match="no such run"):
        episode(folder, "nope")


def test_monte_carlo_study(tmp_path):
    from bench.mc.study import run_study

    out = run_study(SCEN[0], ["kelly", "slotine_li"], 2, 3,
                    ["theta0_fraction=abs-uniform:0:1"], tmp_path / "mc",
                    overrides={"duration": 0.5}, n_resamples=50)
    long, summary = monte_carlo(out)
    wide = pd.read_parquet(out / "episodes.parquet")
    assert "rms_effort[u1]" in wide.columns and "rms_effort[r]" not in wide.columns
    assert set(long["controller"]) == {"kelly", "slotine_li"} and set(long["episode"]) == {0, 1}
    r = long[(long["metric"] == "rms_error") & (long["name"] == "phi")]
    assert len(r) == 4 and r["value"].gt(0).all()
    assert set(long.loc[long["metric"] == "chatter", "unit"]) == {"1"}
    assert summary and "drawn" not in long["metric"].values
    # the coordinates' units, as summary.json records them for every column
    assert set(r["unit"]) == {"rad"}
    u = long.drop_duplicates(["metric", "name"]).set_index(["metric", "name"])["unit"]
    assert u[("rms_error", "r")] == "m" and u[("rms_effort", "u2")] == "N m"
    assert u[("theta_hat_final", "theta3")] == "kg m^2"


def test_robustness_files(folder, tmp_path):
    """The robustness study's runs (flattened by the suite's own rule) read in long form with
    the units of the same run in metrics.json."""
    from bench.mc.tasks import flatten_metrics

    rows = json.loads((folder / "metrics.json").read_text())
    sub = tmp_path / "robustness"
    sub.mkdir()
    wide = pd.DataFrame([{"group": "rt_robot", "episode": 0, "run_id": r["run_id"],
                          "controller": r["controller"], "plant.mass[0]": 1.1,
                          **flatten_metrics(r)} for r in rows])
    wide.to_parquet(sub / "runs.parquet")
    pd.DataFrame({"claim": ["C1"], "check": [0], "episode": [0], "value": [1.2],
                  "holds": [True], "measured": [True]}).to_parquet(sub / "checks.parquet")
    (tmp_path / "metrics.json").write_text(json.dumps(rows))
    long, checks = robustness(tmp_path)
    e = long[(long["metric"] == "rms_error") & (long["run_id"] == rows[0]["run_id"])]
    assert list(e["unit"]) == ["m", "rad"] and "plant.mass" not in set(long["metric"])
    assert len(checks) == 1


def test_not_a_results_folder(tmp_path):
    with pytest.raises(ResultsError, match=r"no metrics\.json"):
        load(tmp_path)
    with pytest.raises(ResultsError, match="not a Monte Carlo study"):
        monte_carlo(tmp_path)
