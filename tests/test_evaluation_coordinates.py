"""No check adds metres to radians (bench/evaluation/coordinates.py): ``coord = "rss"`` or
``"max"`` over coordinates of different units is refused at load, as written and under a
reading; ``coord = "each"`` reads every coordinate, one reading each, the first as written."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from bench.errors import ConfigError
from bench.evaluation import claims as C
from bench.evaluation import coordinates as X
from bench.evaluation.readings import DEPENDENT, ROBUST
from bench.experiments.scenarios import SCENARIOS

VOCAB = ('[vocabulary.V9]\nwords = "w"\nrules = [{ op = "<", lo = 1.0 }]\nwhy = "y"\n'
         'readings = [{ name = "only", why = "w" }]\n\n')
#: a phrase whose one other reading names a metric in the coordinates' units
VOCAB_AMP = ('[vocabulary.V9]\nwords = "w"\nrules = [{ op = "<", lo = 1.0 }]\nwhy = "y"\n'
             'readings = [{ name = "amplitude", replace = { metric = { hf_measure = '
             '"hf_measure_amp" } }, why = "w" }]\n\n')


def table(tmp_path: Path, *, scenario: str = "rt-equivalent", coord: str = "rss",
          metric: str = "rms_error", vocab: str = VOCAB) -> Path:
    f = tmp_path / "c.toml"
    f.write_text(vocab + '[[claim]]\nid = "C1"\nsource = "s §1"\nwording = "w"\n\n'
                 '[[claim.checks]]\ntext = "t"\nphrase = "V9"\nkind = "ratio"\n'
                 f'a = {{ scenario = "{scenario}", controller = "kelly" }}\n'
                 f'b = {{ scenario = "{scenario}", controller = "slotine_li" }}\n'
                 f'metric = "{metric}"\ncoord = "{coord}"\nop = "<"\nlo = 1.0\n')
    return f


# =================================================================================================
# the rule at load
# =================================================================================================
def test_the_rt_robots_coordinates_are_metres_and_radians():
    lab = X.run_labels({"scenario": "rt-equivalent", "controller": "kelly"})
    assert X.metric_coords("rms_error", lab) == (("r", "phi"), ("m", "rad"))
    assert X.metric_coords("rms_sliding_last_1s", lab) == (("r", "phi"), ("m/s", "rad/s"))
    assert X.metric_coords("hf_measure", lab) == (("r", "phi"), ("1", "1"))  # a share: no unit
    xy = X.run_labels({"scenario": "xy-sim", "controller": "kelly"})
    assert X.metric_coords("rms_error", xy) == (("x", "y"), ("m", "m"))


@pytest.mark.parametrize("coord", ["rss", "max"])
def test_rss_or_max_over_metres_and_radians_is_refused_at_load(tmp_path, coord):
    with pytest.raises(ConfigError, match=(
            rf"c.toml: claim 'C1', check 1 \(kind 'ratio'\), field 'coord': '{coord}' is a "
            r".* over coordinates of different units, r \[m\], phi \[rad\] \(rt-equivalent\).*"
            r'write coord = "each"')):
        C.load_claims(table(tmp_path, coord=coord))


def test_each_loads_and_one_unit_allows_rss(tmp_path):
    assert C.load_claims(table(tmp_path, coord="each"))[0]["checks"][0]["coord"] == "each"
    # the XY table's x, y are both metres; a share of variance has no unit on any robot
    assert C.load_claims(table(tmp_path, scenario="xy-sim"))
    assert C.load_claims(table(tmp_path, metric="hf_measure"))


def test_a_reading_that_mixes_units_is_refused(tmp_path):
    """The written share (dimensionless) may be summed, its reading in m/s and rad/s may not:
    the check must be read on each coordinate."""
    with pytest.raises(ConfigError, match=r"claim 'C1 under V9/amplitude', check 1 .*"
                                          r"r \[m/s\], phi \[rad/s\]"):
        C.load_claims(table(tmp_path, metric="hf_measure", vocab=VOCAB_AMP))
    assert C.load_claims(table(tmp_path, metric="hf_measure", vocab=VOCAB_AMP, coord="each"))


def test_each_is_not_a_coordinate_of_a_ratio_of_ratios():
    from bench.evaluation.kinds.fields import coords
    from bench.evaluation.kinds.registry import Where

    with pytest.raises(ConfigError, match='"each" reads one coordinate at a time'):
        coords(["each", 0], Where("t", "C1", 0), "coords")


def test_the_shipped_table_sums_no_metres_and_radians():
    """Every check of the table, and every reading of it, passes the rule (load_table), and
    the RT robot's error comparisons that summed r and φ are read on each coordinate."""
    tb = C.load_table()
    mixed = {cl["id"] for cl in tb["claim"] for ch in cl["checks"]
             if any(len(set(us)) > 1 for _, us in X.check_coords(ch))}
    assert not [(cl["id"], ch["text"]) for cl in tb["claim"] for ch in cl["checks"]
                if ch.get("coord") in X.COMBINED
                and any(len(set(us)) > 1 for _, us in X.check_coords(ch))]
    assert {"C2", "C3", "C6", "C7", "C9", "C10", "C11", "C12", "C13", "C48", "C49",
            "T3", "T4", "T5", "T8", "T12"} <= mixed


# =================================================================================================
# a check read on each coordinate
# =================================================================================================
EQ = {"scenario": "rt-equivalent"}


def _rows(k: list[float], s: list[float]) -> list[dict[str, Any]]:
    return [{"run_id": str(SCENARIOS["rt-equivalent"].run_id(c)), "diverged": False,
             "rms_error": e} for c, e in (("kelly", k), ("slotine_li", s))]


def _claim(*checks: dict[str, Any]) -> dict[str, Any]:
    return {"id": "X1", "source": "t §1", "wording": "w", "checks": list(checks)}


def _check(metric: str = "rms_error") -> dict[str, Any]:
    return {"text": "t", "phrase": "V2", "kind": "ratio", "a": {**EQ, "controller": "kelly"},
            "b": {**EQ, "controller": "slotine_li"}, "metric": metric, "coord": "each",
            "op": "<", "lo": 0.95}


def test_each_reads_the_first_coordinate_as_written_and_the_others_as_readings():
    """A / B per coordinate: r 1 mm / 2 mm = 0.5 (written), φ 3 / 2 mrad = 1.5 (a reading);
    the claim is reading-dependent, with the verdict on φ beside the written one."""
    tb = C.load_table()
    (cl,) = C.evaluate_claims(_rows([1e-3, 3e-3], [2e-3, 2e-3]), {}, [_claim(_check())], tb)
    c = cl["checks"][0]
    assert c["coordinate"] == "r [m]" and c["value"] == pytest.approx(0.5) and c["holds"]
    on_phi = next(o for o in c["readings"] if o["reading"] == "on phi")
    assert on_phi["value"] == pytest.approx(1.5) and on_phi["holds"] is False
    assert (on_phi["op"], on_phi["lo"]) == ("<", 0.95)
    assert cl["verdict"] == "reproduced"
    assert cl["reading"]["label"] == DEPENDENT
    assert cl["reading"]["verdicts"]["on phi"] == "not reproduced"
    # the sum it replaces, √(1² + 3²)/√(2² + 2²) = √(10/8) ≈ 1.12, would have failed the
    # check outright, with nothing to say that r holds (in mm and degrees: 0.51, it holds)
    assert math.hypot(1e-3, 3e-3) / math.hypot(2e-3, 2e-3) == pytest.approx(math.sqrt(10 / 8))
    deg = math.pi / 180
    assert math.hypot(1.0, 3e-3 / deg) / math.hypot(2.0, 2e-3 / deg) < 0.95


def test_each_is_robust_when_the_coordinates_agree_and_reads_them_together():
    """Two checks of one claim read on φ form one reading of the claim."""
    tb = C.load_table()
    rows = _rows([1e-3, 1e-3], [2e-3, 4e-3])
    (cl,) = C.evaluate_claims(rows, {}, [_claim(_check(), _check())], tb)
    assert [c["holds"] for c in cl["checks"]] == [True, True]
    assert cl["reading"]["label"] == ROBUST
    assert cl["reading"]["verdicts"]["on phi"] == "reproduced"
    phi = [o["value"] for c in cl["checks"] for o in c["readings"]
           if o["reading"] == "on phi"]
    assert phi == pytest.approx([0.25, 0.25])


def test_the_phrases_readings_apply_on_every_coordinate():
    """V2's "after convergence" reading (rms_error → rms_error_after_1s) on φ as well as on r:
    r 1/2 (written), φ 3/2; after 1 s r 4/2, φ 1/2."""
    tb = C.load_table()
    rows = _rows([1e-3, 3e-3], [2e-3, 2e-3])
    rows[0]["rms_error_after_1s"], rows[1]["rms_error_after_1s"] = [4e-3, 1e-3], [2e-3, 2e-3]
    (cl,) = C.evaluate_claims(rows, {}, [_claim(_check())], tb)
    got = {o["reading"]: o["value"] for o in cl["checks"][0]["readings"]}
    assert got["V2/after convergence"] == pytest.approx(2.0)
    assert got["on phi"] == pytest.approx(1.5)
    assert got["V2/after convergence on phi"] == pytest.approx(0.5)
    assert cl["reading"]["verdicts"]["V2/after convergence on phi"] == "reproduced"


def test_an_experiments_variant_check_is_held_to_the_rule():
    ex = {"check": 1, "sweep": "B2-theta0", "text": "t", "kind": "ratio",
          "a": {"sweep": "B2-theta0", "value": 0.0, "controller": "kelly"},
          "b": {"sweep": "B2-theta0", "value": 1.0, "controller": "kelly"},
          "metric": "rms_error_after_1s", "coord": "rss"}
    cl = {"id": "C1", "checks": [], "experiments": [ex]}
    with pytest.raises(ConfigError, match=r"claim 'C1 experiment 1', field 'coord': 'rss'"):
        X.check_units([cl], {}, "t")
    X.check_units([{**cl, "experiments": [{**ex, "coord": "each"}]}], {}, "t")
