"""The leaderboard's score on synthetic tables (closed forms) and its flagged cells."""

from __future__ import annotations

import math

import pytest

from bench.errors import ConfigError
from bench.leaderboard.score import REFERENCE, cell_status, cell_table, scores


def _rows(cell, law, values, diverged=(), saturated=(), coordinate="x", unit="m"):
    return [{"cell": cell, "controller": law, "episode": i, "value": v,
             "coordinate": coordinate, "unit": unit,
             "diverged": i in diverged, "saturated": i in saturated}
            for i, v in enumerate(values)]


def _rt(law, r, phi, cell="rt"):
    """A cell of two coordinates of different units (the RT robot's r [m], phi [rad])."""
    return _rows(cell, law, r, coordinate="r", unit="m") + _rows(cell, law, phi,
                                                                 coordinate="phi", unit="rad")


def test_a_cell_of_two_units_scores_the_geometric_mean_of_its_coordinate_ratios() -> None:
    r, phi = [1e-3, 2e-3, 3e-3], [0.1, 0.3, 0.2]
    rows = _rt(REFERENCE, r, phi) + _rt("law", [2 * x for x in r], [8 * x for x in phi])
    by = {s["controller"]: s for s in scores(rows, n_resamples=200)}
    assert by["law"]["score"] == pytest.approx(4.0)  # sqrt(2 * 8), not a ratio of m + rad sums
    assert by["law"]["ci_low"] == pytest.approx(4.0) and by["law"]["ci_high"] == pytest.approx(4.0)
    # r in mm instead of m: the same score (the ratios are dimensionless)
    mm = [{**x, "value": 1e3 * x["value"], "unit": "mm"} if x["coordinate"] == "r" else x
          for x in rows]
    assert {s["controller"]: s for s in scores(mm, n_resamples=200)}["law"]["score"] == \
        pytest.approx(4.0)
    # a cell weighs the same whatever its number of coordinates: (4 · 0.5)^(1/2)
    rows += _rows("xy", REFERENCE, [1.0, 1.0, 1.0]) + _rows("xy", "law", [0.5, 0.5, 0.5])
    assert {s["controller"]: s for s in scores(rows, n_resamples=50)}["law"]["score"] == \
        pytest.approx(math.sqrt(4.0 * 0.5))
    t = {(x["controller"], x["coordinate"]): x for x in cell_table(rows, n_resamples=50)
         if x["cell"] == "rt"}
    assert t[("law", "r")]["unit"] == "m" and t[("law", "phi")]["unit"] == "rad"
    assert t[("law", "phi")]["median"] == pytest.approx(8 * 0.2)


def test_score_is_the_geometric_mean_of_median_ratios() -> None:
    ref_a, ref_b = [1.0, 2.0, 3.0, 4.0, 5.0], [0.1, 0.4, 0.2, 0.3, 0.5]
    rows = (_rows("a", REFERENCE, ref_a) + _rows("b", REFERENCE, ref_b)
            + _rows("a", "law", [2 * x for x in ref_a]) + _rows("b", "law", [8 * x for x in ref_b]))
    by = {s["controller"]: s for s in scores(rows, n_resamples=300)}
    assert by["law"]["score"] == pytest.approx(math.sqrt(2 * 8))  # = 4
    # every paired resample has the same ratios: the CI collapses onto the score
    assert by["law"]["ci_low"] == pytest.approx(4.0) and by["law"]["ci_high"] == pytest.approx(4.0)
    assert by[REFERENCE]["score"] == pytest.approx(1.0)
    assert by[REFERENCE]["rank"] == 1 and by["law"]["rank"] == 2


def test_medians_not_means_and_ci_brackets_the_score() -> None:
    ref = [1.0, 1.0, 1.0, 1.0, 1.0]
    law = [0.5, 0.5, 0.5, 100.0, 0.6]  # one outlier episode: the median ignores it
    rows = _rows("a", REFERENCE, ref) + _rows("a", "law", law)
    s = {r["controller"]: r for r in scores(rows, n_resamples=500)}["law"]
    assert s["score"] == pytest.approx(0.5)
    assert s["ci_low"] <= s["score"] <= s["ci_high"]
    t = {r["controller"]: r for r in cell_table(rows, n_resamples=200)}
    assert t["law"]["median"] == pytest.approx(0.5) and t["law"]["status"] == "clean"


def test_diverged_and_saturated_cells_are_counted_not_scored() -> None:
    ref = [1.0, 2.0, 3.0]
    rows = (_rows("a", REFERENCE, ref) + _rows("b", REFERENCE, ref) + _rows("c", REFERENCE, ref)
            + _rows("a", "law", [0.5, 1.0, 1.5])
            + _rows("b", "law", [None, 1.0, 1.0], diverged={0})
            + _rows("c", "law", [0.01, 0.01, 0.01], saturated={2}))
    s = {r["controller"]: r for r in scores(rows, n_resamples=100)}["law"]
    assert (s["n_scored"], s["n_diverged"], s["n_saturated"]) == (1, 1, 1)
    assert s["score"] == pytest.approx(0.5)  # the saturated cell's tiny errors left out
    # a flagged law ranks below a clean one even with a better score
    assert s["rank"] == 2
    assert cell_status(_rows("b", "law", [None, 1.0, 1.0], diverged={0})) == "diverged"
    t = {(r["cell"], r["controller"]): r for r in cell_table(rows)}
    assert t[("c", "law")]["median"] is None and t[("c", "law")]["n_saturated"] == 1


def test_cells_where_the_reference_is_flagged_are_left_out() -> None:
    rows = (_rows("a", REFERENCE, [1.0, 1.0]) + _rows("b", REFERENCE, [None, 1.0], diverged={0})
            + _rows("a", "law", [3.0, 3.0]) + _rows("b", "law", [0.1, 0.1]))
    s = {r["controller"]: r for r in scores(rows, n_resamples=50)}["law"]
    assert s["score"] == pytest.approx(3.0) and s["n_reference_flagged"] == 1


def test_unpaired_episodes_and_missing_reference_are_refused() -> None:
    shifted = [{**r, "controller": "law", "episode": r["episode"] + 5}
               for r in _rows("a", REFERENCE, [1.0, 1.0])]
    rows = _rows("a", REFERENCE, [1.0, 2.0]) + shifted
    with pytest.raises(ConfigError, match="not paired"):
        scores(rows)
    with pytest.raises(ConfigError, match="reference"):
        scores(_rows("a", "law", [1.0]))


def test_scores_are_deterministic() -> None:
    rows = _rows("a", REFERENCE, [1.0, 2.0, 4.0, 3.0]) + _rows("a", "law", [1.5, 1.0, 2.0, 5.0])
    assert scores(rows, seed=3) == scores(rows, seed=3)


def test_one_episode_per_cell_has_a_score_and_no_ci(tmp_path) -> None:
    """N = 1: the score is the single ratio, and no CI (resampling one value is no confidence;
    it used to come out a zero-width interval a rounding off the score, which the figure
    refused: ``'xerr' must not contain negative values``)."""
    from bench.leaderboard.figure import score_figure

    rows = (_rows("a", REFERENCE, [2.0]) + _rows("a", "law", [3.0])
            + _rows("b", REFERENCE, [1.0]) + _rows("b", "law", [0.7]))
    by = {s["controller"]: s for s in scores(rows, n_resamples=100)}
    assert by["law"]["score"] == pytest.approx(math.sqrt(1.5 * 0.7))
    assert by["law"]["ci_low"] is None and by["law"]["ci_high"] is None
    # an interval that does not contain its estimate (a percentile bootstrap's can) is drawn too
    res = {"scores": [{**by["law"], "policy": "default"},
                      {**by[REFERENCE], "policy": "default", "ci_low": 1.01, "ci_high": 1.2}],
           "policies_built": ["default"], "metric": "rms", "reference": REFERENCE}
    for s in res["scores"]:
        s.setdefault("n_diverged", 0), s.setdefault("n_saturated", 0), s.setdefault("n_missing", 0)
    out = score_figure(res, tmp_path / "scores.png")
    assert out.stat().st_size > 1000
