"""Monte Carlo figures (bench.reporting.mc_figures): labels, what is drawn, files written."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest

from bench.mc.study import run_study
from bench.reporting import mc_figures as mf

#: a metric column of one coordinate (a study has no column summing over coordinates)
COL = "rms_error_after_1s[r]"

PNG = b"\x89PNG\r\n\x1a\n"


def _rows() -> list[dict[str, Any]]:
    """5 episodes of two controllers; Slotine-Li's episode 2 diverged; plant.mass[1] and
    encoder.noise are constant (not drawn columns)."""
    rng = np.random.default_rng(0)
    out = []
    for i in range(5):
        m0, th = 1 + rng.uniform(-0.1, 0.1), rng.uniform(0.5, 1.0)
        for c, base in (("kelly", 0.01), ("slotine_li", 0.03)):
            div = c == "slotine_li" and i == 2
            out.append({"episode": i, "controller": c, "diverged": div,
                        COL: None if div else base * m0 + 0.001 * th,
                        "plant.mass[0]": m0, "plant.mass[1]": 1.0, "theta0_fraction": th,
                        "encoder.noise": 0.0})
    return out


def _points(ax: Any) -> int:
    return sum(len(ln.get_xdata()) for ln in ax.get_lines() if ln.get_marker() == "o")


def test_distribution_labels_and_counts() -> None:
    fig = mf.plot_distribution(_rows(), COL)
    ax = fig.axes[0]
    assert ax.get_ylabel() == mf.metric_label(COL) == "RMS error t ≥ 1 s: radius error $r_{e}$ [m]"
    assert ax.get_xlabel() == "controller"
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert ticks == ["Kelly\n(n = 5)", "Slotine-Li\n(n = 4, 1 diverged)"]
    assert _points(ax) == 9  # the diverged episode is counted, never drawn as a value
    plt.close(fig)


def test_paired_differences_with_the_summarys_ci() -> None:
    pairs = {"kelly - slotine_li": {COL: {"mean_diff": -0.02, "ci_low": -0.025,
                                          "ci_high": -0.015, "wilcoxon_p": 0.125}}}
    _, ax = plt.subplots()
    fig = mf.plot_paired(_rows(), pairs, COL, ax=ax)
    assert fig is ax.figure
    assert ax.get_ylabel() == f"paired difference of\n{mf.metric_label(COL)}"
    assert ax.get_xlabel() == "pair of controllers (Wilcoxon signed-rank p)"
    assert [t.get_text() for t in ax.get_xticklabels()] == [
        "Kelly − Slotine-Li\n(n = 4, p = 0.12)"]
    assert _points(ax) == 4  # the episodes where both ran their course
    (bar,) = ax.containers  # the error bar: the mean and the CI from summary.json
    (seg,) = bar.lines[2]  # type: ignore[attr-defined]
    lo, hi = sorted(seg.get_segments()[0][:, 1])
    assert (lo, hi) == pytest.approx((-0.025, -0.015))
    plt.close("all")


def test_metric_against_the_draws() -> None:
    rows = _rows()
    cols = mf.draw_columns(rows, ["plant.mass", "theta0_fraction", "encoder.noise"])
    assert cols == ["plant.mass[0]", "theta0_fraction"]  # constant columns are not draws
    fig = mf.plot_vs_draws(rows, cols, COL)
    axes = [a for a in fig.axes if a.get_visible()]
    assert [a.get_xlabel() for a in axes] == ["plant mass scale [1], entry 0",
                                              r"initial estimates $\hat\theta(0)/\theta$ [1]"]
    assert axes[0].get_ylabel() == mf.metric_label(COL)
    assert [_points(a) for a in axes] == [9, 9]
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["Kelly", "Slotine-Li"]
    plt.close(fig)
    assert mf.metric_label("rms_error[phi]") == r"RMS error: angle error $\varphi_{e}$ [rad]"
    assert mf.draw_label("gamma_inv[2]") == r"adaptation gain $\Gamma^{-1}$, entry 2"
    # a coordinate without a label of its own (an arm's joint) takes the study's unit
    assert mf.metric_label("rms_error_after_1s[q1]", "rad") == "RMS error t ≥ 1 s: q1 [rad]"
    assert mf.metric_label("rms_error[phi]", "rad").count("[rad]") == 1


def test_a_study_folders_figures(tmp_path: Path) -> None:
    out = run_study("rt-equivalent-8ms", ["kelly", "computed_torque"], 3, 7,
                    ["plant.mass=uniform:0.1"], tmp_path / "study",
                    overrides={"duration": 1.2}, n_resamples=200)
    paths = mf.write_study_figures(out)
    assert [p.name for p in paths] == ["distribution.png", "paired.png", "draws.png"]
    for p in paths:
        assert p.parent == out / "figures" and p.read_bytes()[:8] == PNG


def test_paired_tick_names_the_median_ratio() -> None:
    pairs = {"kelly - slotine_li": {COL: {"mean_diff": -0.02, "ci_low": -0.025,
                                          "ci_high": -0.015, "wilcoxon_p": 0.125,
                                          "median_ratio": 0.8123}}}
    _, ax = plt.subplots()
    mf.plot_paired(_rows(), pairs, COL, ax=ax)
    assert [t.get_text() for t in ax.get_xticklabels()] == [
        "Kelly − Slotine-Li\n(n = 4, p = 0.12; median Kelly / Slotine-Li = 0.812)"]
    plt.close(ax.figure)
