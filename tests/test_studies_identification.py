"""The identification study (:mod:`bench.studies.identification`) run for real on the PUMA 560
(``puma-friction``: 21 s of computed torque for the log, then Slotine-Li from the vendor's and
from the identified model, 5 s each).

Claims (declared before the numbers): with the stated sensor noise the identification recovers
≥ 90 % of the base parameters within 2 standard errors and predicts the held-out torque of
the moving joints to within 10 % of the torque noise on every joint (q and q̇ noise perturb
the regressor a little: errors in variables; a joint stuck by dry friction has a torque that
no model of the state predicts, reported apart); the plant has no torque limit, so none was
reached; and Slotine-Li started from the identified model tracks better than from the
vendor's model, which has no friction (the friction estimates then start at 0).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    from bench.pipeline.execute import execute, stamp
    from bench.studies.identification import run_identification_study

    folder = tmp_path_factory.mktemp("results")
    (folder / "runs").mkdir()
    st = stamp()

    def runner(jobs: Any) -> list[dict[str, Any]]:
        return [execute(j, str(folder), st) for j in jobs]

    return run_identification_study(Path(folder), runner, "I-identify", "puma560",
                                    "puma-friction")


def test_identification_recovers_the_plant(result: dict[str, Any]) -> None:
    from bench.studies.identification import NOISE

    assert not result["log_diverged"]
    assert result["share_within_2se"] >= 0.9, result["table"]
    rms = np.array(result["validation_rms"])
    assert np.all(np.abs(rms / NOISE["tau"] - 1.0) <= 0.10), rms
    assert all(x is None for x in result["torque"]["limits"])


def test_identified_start_tracks_better(result: dict[str, Any]) -> None:
    total = result["rms_error_total"]
    assert total["identified"] < total["vendor"], result["table"]
    print(result["table"])


@pytest.fixture(scope="module")
def panda(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The panda-real study at a small size: the 21-s log (a shorter one leaves the held-out
    quarter outside the part of the trajectory fitted: 10 s gave up to 11 % above σ_τ), 3 s of
    Slotine-Li from each start."""
    from bench.pipeline.execute import execute, stamp
    from bench.robots.panda_files import available
    from bench.studies.identification import run_identification_study

    if not available():
        pytest.skip("the vendor URDF (example-robot-data) is not installed")
    folder = tmp_path_factory.mktemp("results")
    (folder / "runs").mkdir()
    st = stamp()

    def runner(jobs: Any) -> list[dict[str, Any]]:
        return [execute(j, str(folder), st) for j in jobs]

    return run_identification_study(Path(folder), runner, "I-identify-panda-real", "panda_real",
                                    "panda-gaz-excitation", "panda-real-excitation-friction",
                                    duration=3.0, chapter="panda-real")


def test_panda_real_identification(panda: dict[str, Any]) -> None:
    """panda-real, log of computed torque with the vendor model: the held-out torque of every
    moving joint within 10 % of the torque noise; no torque limit reached (the limits are
    reported); the friction columns' truth is the sigmoid's φ1/2 (reported apart)."""
    from bench.studies.identification import NOISE

    assert not panda["log_diverged"]
    assert panda["adapt_scenario"] == "panda-real-excitation-friction"
    rms = np.array(panda["validation_rms"])
    assert np.all(np.abs(rms / NOISE["tau"] - 1.0) <= 0.10), panda["table"]
    assert panda["validation_rms_vs_noise"] < 0.10
    assert panda["torque"]["limits"] == [87.0] * 4 + [12.0] * 3
    assert max(panda["torque"]["share_at_limit"]) == 0.0
    assert len(panda["friction"]) == 14 and len(panda["parameters"]) == 57
    assert 0.0 <= panda["share_within_2se_rigid"] <= 1.0


def test_panda_real_identified_start_tracks_better(panda: dict[str, Any]) -> None:
    assert panda["ratio_identified_to_vendor"] < 0.95, panda["table"]
    print(panda["table"])
