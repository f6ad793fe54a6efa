"""Figs. S.1–S.3 (bench/reporting/sensitivity.py): the plotted points are the claim's ratios.

From synthetic metric rows of the ``X-*`` sweeps, the line data read back from the figure equal
the ratios computed here by hand from the rows (F = Σ_i F_i/|θ_i| of the detrended std; the
root-sum-square of the two motor axes' RMS errors), and the horizontal lines sit at claim C5a's
thresholds as the claims table gives them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest

from bench.evaluation.claims import load_claims
from bench.experiments.scenarios import SWEEPS
from bench.reporting import sensitivity as S

THETA = [46.5, 4.3, 56.4, 2.48]


def _rows(rng: np.random.Generator, diverged: str | None = None) -> list[dict[str, Any]]:
    """One row per run of every X-* sweep; ``diverged``: a run id marked diverged."""
    rows = []
    for name, sw in SWEEPS.items():
        if not name.startswith("X-"):
            continue
        for rid in sw.run_ids():
            rows.append({
                "run_id": str(rid), "diverged": str(rid) == diverged, "diverged_at": None,
                "theta_true": THETA,
                "theta_fluct_detrended": list(rng.uniform(0.01, 1.0, 4)),
                "rms_error": list(rng.uniform(1e-4, 3e-3, 4)),
            })
    return rows


def _by_id(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {r["run_id"]: r for r in rows}


def _F(r: dict[str, Any]) -> float:
    return float(sum(f / abs(t) for f, t in zip(r["theta_fluct_detrended"], r["theta_true"],
                                                strict=True)))


def _rss2(r: dict[str, Any]) -> float:
    return math.hypot(r["rms_error"][0], r["rms_error"][1])


@pytest.fixture(scope="module")
def c5a() -> dict[str, Any]:
    return next(c for c in load_claims() if c["id"] == "C5a")


def test_panels_are_c5a_checks(c5a) -> None:
    ps = S.panels()
    assert [p.check["kind"] for p in ps] == ["fluct_ratio", "ratio"]
    assert all(any(p.check == ch for ch in c5a["checks"]) for p in ps)
    assert ps[0].check["a"]["controller"] == "slotine_li" and ps[1].check["a"]["controller"] == "kelly"


@pytest.mark.parametrize("effect", [e[0] for e in S.EFFECTS])
def test_lines_equal_the_ratios_of_the_rows(effect: str) -> None:
    rows = _rows(np.random.default_rng(7))
    ix = _by_id(rows)
    fig = S.sensitivity_figure(rows, effect)
    try:
        ax_f, ax_e = fig.axes[:2]
        for path in S.PATHS:
            name = S.sweep_name(effect, path)
            sw = SWEEPS[name]
            want_f = [_F(ix[str(sw.run_id(v, "slotine_li"))]) / _F(ix[str(sw.run_id(v, "kelly"))])
                      for v in sw.values]
            want_e = [_rss2(ix[str(sw.run_id(v, "kelly"))])
                      / _rss2(ix[str(sw.run_id(v, "slotine_li"))]) for v in sw.values]
            (lf,) = [ln for ln in ax_f.get_lines() if ln.get_gid() == name]
            (le,) = [ln for ln in ax_e.get_lines() if ln.get_gid() == name]
            np.testing.assert_allclose(lf.get_xdata(), [0.0, 0.5, 1.0, 2.0])
            np.testing.assert_allclose(lf.get_ydata(), want_f, rtol=1e-12)
            np.testing.assert_allclose(le.get_ydata(), want_e, rtol=1e-12)
            # random rows: the ratios do vary, so a constant or swapped line would fail
            assert np.ptp(want_f) > 0.05 and not np.allclose(want_e, 1.0)
    finally:
        plt.close(fig)


def test_thresholds_are_the_claims(c5a) -> None:
    fig = S.sensitivity_figure(_rows(np.random.default_rng(1)), "backlash")
    try:
        ys = [sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines()
                     if ln.get_gid() == "threshold") for ax in fig.axes[:2]]
    finally:
        plt.close(fig)
    fl = next(c for c in c5a["checks"] if c["kind"] == "fluct_ratio")
    rt = next(c for c in c5a["checks"] if c["kind"] == "ratio" and c["op"] == "between")
    assert ys[0] == [fl["lo"]] == [2.0]
    assert ys[1] == [rt["lo"], rt["hi"]] == [0.8, 1.25]


def test_diverged_run_is_a_gap() -> None:
    sw = SWEEPS[S.sweep_name("backlash", "circle")]
    bad = str(sw.run_id(1.0, "kelly"))
    rows = _rows(np.random.default_rng(3), diverged=bad)
    xs, ys = S.series(rows, S.panels()[1], sw.name)
    assert xs == [0.0, 0.5, 1.0, 2.0]
    assert math.isnan(ys[2]) and all(math.isfinite(y) for y in ys[:2] + ys[3:])


def test_files_and_figure_dicts(tmp_path: Path) -> None:
    rows = [r for r in _rows(np.random.default_rng(5))
            if not r["run_id"].startswith("X-belt")]  # no belt runs: no Fig. S.3
    figs = S.sensitivity_figures(tmp_path, rows)
    assert [f["number"] for f in figs] == ["S.1", "S.2"]
    for f in figs:
        assert set(f) == {"number", "caption", "file", "scenario", "chapter", "title"}
        assert f["chapter"] == "5" and f["title"].startswith(f"Fig. {f['number']} — ")
        assert (tmp_path / f["file"]).stat().st_size > 1000
    assert S.sensitivity_figures(tmp_path, []) == []


def test_report_places_them_in_chapter_5(tmp_path: Path) -> None:
    from bench.reporting.report import build_markdown

    figs = S.sensitivity_figures(tmp_path, _rows(np.random.default_rng(2)))
    md = build_markdown([], [], figs, {})
    ch5 = md.index("\n## Chapter 5 ")
    nxt = md.find("\n## ", ch5 + 1)
    for f in figs:
        assert ch5 < md.index(f"**Fig. {f['number']}**") < (nxt if nxt > 0 else len(md))
