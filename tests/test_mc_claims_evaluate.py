"""The claims evaluated over the robustness study's episodes (bench/mc/claims/evaluate.py):
every check is the claim's own measure per episode, the study check is not evaluated over MC,
and the statistics per case (on the tiny real study of ``tests/conftest.py``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

RUNS = ["rt-equivalent__kelly", "rt-equivalent__slotine_li",
        "B2-theta0__rt-motor__theta0_fraction=0.0__kelly",
        "B2-theta0__rt-motor__theta0_fraction=1.0__kelly"]


def _rows(folder: Path, name: str = "runs.parquet") -> list[dict[str, Any]]:
    return pq.read_table(folder / name).to_pylist()


def test_every_check_is_the_claims_own_measure_per_episode(tiny_robustness: dict[str, Any]) -> None:
    folder, summary = tiny_robustness["folder"], tiny_robustness["summary"]
    rows = {(r["episode"], r["run_id"]): r for r in _rows(folder)}
    tidy = _rows(folder, "checks.parquet")
    assert {t["check"] for t in tidy} == {0, 1}  # the study check is not evaluated over MC
    assert len(tidy) == 2 * 3
    for t in tidy:
        i = t["episode"]
        if t["check"] == 0:
            a, b = rows[(i, RUNS[0])], rows[(i, RUNS[1])]
            want = a["rms_error[r]"] / b["rms_error[r]"]
            assert t["holds"] == (0.5 <= want <= 2.0)
        else:
            def rss(r: dict[str, Any]) -> float:
                return math.hypot(r["rms_error[r]"], r["rms_error[phi]"])
            xa, xb = rss(rows[(i, RUNS[2])]), rss(rows[(i, RUNS[3])])
            want = abs(xa - xb) / xb
            assert t["holds"] == (want < 0.25)
        assert t["measured"] and t["value"] == pytest.approx(want, rel=1e-12)
    (claim,) = summary["claims"]
    c0, c1, c2 = claim["checks"]
    assert c1["n_measured"] == 3
    assert c0["n"] == 3 and c0["held"] == sum(t["holds"] for t in tidy if t["check"] == 0)
    assert c0["median"] == pytest.approx(np.median([t["value"] for t in tidy if t["check"] == 0]))
    assert c2["label"] == "not evaluated" and "kind study" in c2["reason"]
    assert claim["label"] in ("robust", "fragile")
    assert set(summary["cases"]) == {"rt-equivalent", "B2-theta0__rt-motor__theta0_fraction=0.0",
                                     "B2-theta0__rt-motor__theta0_fraction=1.0"}
    case = summary["cases"]["rt-equivalent"]
    # per coordinate with its unit, never m + rad summed
    assert case["metrics"] == ["rms_error_after_1s[r]", "rms_error_after_1s[phi]"]
    assert case["units"] == {"rms_error_after_1s[r]": "m", "rms_error_after_1s[phi]": "rad"}
    st = case["stats"]
    for col in case["metrics"]:
        assert st["controllers"]["kelly"][col]["n"] == 0  # 0.3 s: no t ≥ 1 s
    assert not [k for k in st["controllers"]["kelly"] if k.endswith("_total")]
    assert case["ratio_geomean"] == {"kelly - slotine_li": None}  # no ratio without values
    assert "kelly - slotine_li" in st["pairs"]
