"""The report's fair-tuning section (bench/reporting/report_tuning.py)."""

from __future__ import annotations

from typing import Any

from bench.reporting.report_tuning import gains_text, tuning_markdown
from bench.studies.optimize import KIND


def test_gains_text_uses_symbols_and_four_digits() -> None:
    assert gains_text({"kd": [326.123, 145.0], "Lambda": 95.4}, {"kd": 2.174, "Lambda": 9.54}) \
        == "K_d = [326.1, 145] (×2.17), Λ = 95.4 (×9.54)"
    assert gains_text({"lambda": 25.0, "gamma_inv": [100.0, 100.0]}) == "λ = 25, Γ⁻¹ = [100, 100]"


def _result(controller: str, best: dict[str, Any] | None) -> dict[str, Any]:
    return {"scenario": "rt-motor", "controller": controller, "n_trials": 4,
            "sampler": "TPE (seed 0)", "extra": {}, "best_metrics": None, "best": best,
            "printed": {"gains": {"lambda": 10.0}, "value": 0.21111, "state": "complete"},
            "counts": {"complete": 3, "diverged": 1}}


def test_section_tables_name_controllers_and_mark_missing_trials() -> None:
    studies = {"opt": {"kind": KIND, "results": [
        _result("kelly", {"gains": {"lambda": 10.5}, "factors": {"lambda": 1.05},
                          "value": 0.0112403, "number": 3}),
        _result("slotine_li", None)]}}
    md = "\n".join(tuning_markdown([], studies))
    assert "### rt-motor tuned" in md
    kelly = next(line for line in md.splitlines() if line.startswith("| Kelly"))
    assert "λ = 10.5 (×1.05)" in kelly and "0.01124 (trial 3)" in kelly and "0.2111" in kelly
    assert "4 (1 diverged)" in kelly
    sl = next(line for line in md.splitlines() if line.startswith("| Slotine-Li"))
    assert "no trial completed" in sl and "—" in sl
    assert "(holds)" not in md and "(fails)" not in md
    assert tuning_markdown([], {"opt": {"kind": KIND, "results": []}}) == []
