"""The split of the claims evaluator: the measurement kinds live in
bench/evaluation/claim_kinds.py, and bench/evaluation/claims.py keeps loading, evaluation,
verdicts and formatting while re-exporting every public name of the kinds module, so every
``from bench.evaluation.claims import ...`` of the package and its tests still resolves.
The kinds' own behaviour is tested in tests/test_evaluation_claims.py.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from bench.errors import ConfigError
from bench.evaluation import claim_kinds as CK
from bench.evaluation import claims as C
from bench.experiments.scenarios import SWEEPS

ROOT = Path(__file__).resolve().parents[1]
CLAIMS = "bench.evaluation.claims"


def _names_used() -> dict[str, list[str]]:
    """name -> files that take it from bench.evaluation.claims (``from ... import name``, or
    ``claims.name`` / ``C.name`` on the module imported under any alias)."""
    used: dict[str, list[str]] = {}
    for p in sorted([*ROOT.glob("bench/**/*.py"), *ROOT.glob("tests/**/*.py")]):
        if p.name in ("claims.py", "claim_kinds.py") and p.parent.name == "evaluation":
            continue
        tree = ast.parse(p.read_text("utf-8"))
        aliases = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module == CLAIMS:
                for a in node.names:
                    used.setdefault(a.name, []).append(p.name)
            elif isinstance(node, ast.ImportFrom) and node.module == "bench.evaluation":
                aliases |= {a.asname or a.name for a in node.names if a.name == "claims"}
            elif isinstance(node, ast.Import):
                aliases |= {a.asname for a in node.names if a.name == CLAIMS and a.asname}
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases):
                used.setdefault(node.attr, []).append(p.name)
    return used


def test_every_name_taken_from_claims_resolves():
    used = _names_used()
    # the scan sees the known users (so that it cannot pass on an empty list)
    for name in ("evaluate_claims", "load_claims", "run_id", "sweep_run_ids", "RULES", "check",
                 "KINDS", "validate_claims", "format_claims", "load_table", "verdict"):
        assert name in used, name
    missing = {n: files for n, files in used.items() if not hasattr(C, n)}
    assert missing == {}


def test_the_kinds_module_holds_the_kinds_and_claims_reexports_them():
    assert C.KINDS is CK.KINDS and len(CK.KINDS) >= 20
    for k in CK.KINDS.values():
        assert k.measure.__module__ == CK.__name__, k.name
    defined = [n for n, v in vars(CK).items() if not n.startswith("_")
               and getattr(v, "__module__", None) == CK.__name__]  # functions and classes
    public = [*defined, "KINDS", "ESTIMATES", "LIST_METRICS", "Index", "Check", "Measure",
              "Validator"]
    assert {"row", "run_id", "sweep_run_ids", "kind", "Kind", "Missing", "div"} <= set(defined)
    for n in public:
        assert getattr(C, n) is getattr(CK, n), n
    assert set(C.__all__) <= set(vars(C)), sorted(set(C.__all__) - set(vars(C)))
    # the evaluator's own part stayed in claims.py
    for n in ("load_claims", "evaluate_claims", "verdict", "format_claims", "validate_claims"):
        assert getattr(C, n).__module__ == C.__name__, n
    assert not hasattr(CK, "evaluate_claims") and not hasattr(CK, "load_claims")


def test_a_list_names_a_sweep_s_per_parameter_value():
    """B3-friction's point is a tuple of five fractions; claims.toml writes it as a list."""
    sw = SWEEPS["B3-friction"]
    (value,) = sw.values
    assert isinstance(value, tuple) and len(value) == 5
    table = {"sweep": "B3-friction", "value": [0.0, 0.0, 0.0, 0.5, 0.5], "controller": "kelly"}
    assert C.run_id(table) == sw.run_id(value, "kelly")
    assert str(C.run_id(table)) == \
        "B3-friction__rt-motor-friction__theta0_fraction=[0.0,0.0,0.0,0.5,0.5]__kelly"
    # integer entries name the same run, as 0 names 0.0 on a scalar sweep
    assert C.run_id({**table, "value": [0, 0, 0, 0.5, 0.5]}) == sw.run_id(value, "kelly")


@pytest.mark.parametrize("value", [[0.0, 0.0, 0.0, 0.5], [0.0, 0.0, 0.0, 0.5, 0.25], 0.0])
def test_a_wrong_per_parameter_value_is_refused(value):
    chk = {"text": "t", "kind": "ratio", "op": "<", "lo": 1.0, "metric": "rms_error",
           "coord": "rss", "a": {"sweep": "B3-friction", "value": value, "controller": "kelly"},
           "b": {"scenario": "rt-motor", "controller": "kelly"}}
    table = [{"id": "X", "source": "s", "wording": "w", "checks": [chk]}]
    with pytest.raises(ConfigError, match=r"field 'a'.*is not a value of sweep B3-friction"):
        C.validate_claims(table)
