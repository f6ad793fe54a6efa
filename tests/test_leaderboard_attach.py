"""bench/leaderboard/attach.py: the leaderboard chapter in the results folder's report, once,
with paths relative to the report, replaced (not repeated) by a rerun."""

from __future__ import annotations

from pathlib import Path

import pytest

from bench.errors import ConfigError
from bench.leaderboard.attach import BEGIN, END, attach


def _res(score: float) -> dict:
    s = {"controller": "slotine_li", "score": score, "ci_low": 0.5, "ci_high": 0.9,
         "n_scored": 2, "n_diverged": 0, "n_saturated": 1, "n_missing": 0, "rank": 1}
    return {"n_episodes": 2, "seed": 0, "metric": "rms_error_after_1s_total",
            "reference": "computed_torque", "figure": "scores.png", "cells": [], "skipped": [],
            "policies_built": ["default", "tuned"],
            "tuning": {"trials": 4, "episodes_per_trial": 1, "metric": "rms_error_after_1s",
                       "seed": 1, "wall_time_s": 3.0, "studies": []},
            "scores": [{**s, "policy": "default"}, {**s, "policy": "tuned", "score": score / 2}]}


def test_the_chapter_goes_in_once_with_relative_paths(tmp_path: Path) -> None:
    (tmp_path / "report.md").write_text("# Reproduction report\n\n## Claims\n\ntext\n")
    (tmp_path / "report.html").write_text("<html><body><h1>R</h1>\n</body></html>\n")
    board = tmp_path / "leaderboard"
    attach(tmp_path, board, _res(0.8))
    md = (tmp_path / "report.md").read_text()
    assert md.startswith("# Reproduction report\n\n## Claims\n\ntext\n")  # untouched before
    assert md.count(BEGIN) == md.count(END) == 1
    assert "\n## Leaderboard\n" in md and "\n# Leaderboard" not in md  # a chapter, one level down
    assert "](leaderboard/scores.png)" in md and "(leaderboard/index.html)" in md
    assert "| default | 1 | slotine_li | 0.8 |" in md and "| tuned | 1 | slotine_li | 0.4 |" in md
    assert "4 seeded Optuna trials of 1 episode each" in md and "seed 1" in md
    attach(tmp_path, board, _res(0.6))  # a rerun replaces the chapter
    md = (tmp_path / "report.md").read_text()
    assert md.count(BEGIN) == 1 and "0.6" in md and "| 0.8 |" not in md
    html = (tmp_path / "report.html").read_text()
    assert html.count(BEGIN) == 1 and html.index(END) < html.index("</body>")
    assert '<img alt="score with its 95 % CI per law and policy" src="leaderboard/scores.png"' \
        in html or 'src="leaderboard/scores.png"' in html
    assert "<table>" in html and "<td>slotine_li</td>" in html


def test_a_folder_without_a_report_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"^--report .*: no report.md there"):
        attach(tmp_path, tmp_path / "leaderboard", _res(1.0))


def test_the_cli_refuses_a_report_folder_without_a_report_before_any_run(tmp_path: Path,
                                                                          capsys) -> None:
    from bench.cli.main import main

    code = main(["leaderboard", "--out", str(tmp_path / "b"), "--robot", "rt", "--quiet",
                 "--report", str(tmp_path)])
    assert code == 2
    assert "no report.md there" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()  # nothing ran
