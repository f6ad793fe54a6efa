"""The robustness study's figures (bench.reporting.mc_robustness_figures): the files the report
embeds, the check panel's rows and thresholds."""

from __future__ import annotations

import json
from typing import Any

import matplotlib.pyplot as plt
import pytest

from bench.reporting import mc_robustness_figures as rf

PNG = b"\x89PNG\r\n\x1a\n"


def test_robustness_figures(tiny_robustness: dict[str, Any]) -> None:
    root, summary = tiny_robustness["root"], tiny_robustness["summary"]
    figs = rf.robustness_figures(root, summary)
    # the case's figures: one coordinate per row (r [m], phi [rad]), the draws one file each
    assert [f["file"] for f in figs] == ["figures/mc_checks.png", "figures/mc_rt-equivalent.png",
                                        "figures/mc_rt-equivalent_draws_r.png",
                                        "figures/mc_rt-equivalent_draws_phi.png"]
    for f in figs:
        assert (root / f["file"]).read_bytes()[:8] == PNG and f["caption"]
    assert "r [m]" in figs[2]["caption"] and "phi [rad]" in figs[3]["caption"]
    # the check panel: one row per measured check, the thresholds drawn where the rule says
    import pyarrow.parquet as pq

    tidy = pq.read_table(root / "robustness" / "checks.parquet").to_pylist()
    (claim,) = summary["claims"]
    fig = rf.plot_check_values(tidy, claim)
    ax = fig.axes[0]
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert len(ticks) == 2 and ticks[0].startswith("1: ") and "in [0.5, 2]" in ticks[0]
    assert "< 0.25" in ticks[1]
    # each row names its check (the claims table's text, on at most two lines)
    for t, c in zip(ticks, rf.measured_checks(claim), strict=True):
        name = " ".join(t.split("\n")[:-1])[len(f"{c['index'] + 1}: "):]
        assert c["text"] and (name == c["text"] or (name.endswith(" …")
                                                    and c["text"].startswith(name[:-2])))
        assert t.split("\n")[-1].startswith(c["label"]) and len(t.split("\n")) <= 3
    red = sorted({ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_color() == "r"})
    assert red == [0.25, 0.5, 2.0]
    assert ax.get_title() == f"X1: {claim['label']}"
    plt.close(fig)
    # the summary is strict JSON (what the report reads)
    json.loads((root / "robustness" / "summary.json").read_text(),
               parse_constant=lambda c: pytest.fail(f"{c} in summary.json"))


def test_a_long_check_name_is_wrapped_on_two_lines():
    c = {"index": 4, "text": "max |θ̄ − θ|/|θ| (θ̄: mean over the last second) of Kelly on "
         "the flexible XY-table, diagonal as printed", "label": "robust", "side": "holds",
         "held": 11, "n": 12, "op": "<", "lo": 0.05}
    lines = rf.row_label(c).split("\n")
    assert len(lines) == 3 and lines[0].startswith("5: max |θ̄ − θ|/|θ|")
    assert lines[1].endswith("…") and all(len(x) <= rf.NAME_WIDTH + 3 for x in lines[:2])
    assert lines[2] == "robust, holds (11/12 hold, < 0.05)"


def test_a_cases_panels_are_one_coordinate_each_in_its_unit(tiny_robustness: dict[str, Any],
                                                             monkeypatch) -> None:
    root, summary = tiny_robustness["root"], tiny_robustness["summary"]
    info = summary["cases"]["rt-equivalent"]
    made = []
    monkeypatch.setattr(rf, "save_figure", lambda fig, path: made.append(fig))
    rf.case_figures(root, "rt-equivalent", info, [], summary["episodes"])
    labels = [a.get_ylabel() for a in made[0].axes]
    assert len(labels) == 4  # 2 coordinates x (distribution, paired)
    assert "[m]" in labels[0] and "[m]" in labels[1] and "[rad]" in labels[2] and "[rad]" in labels[3]
    plt.close("all")
