"""The claims evaluated over the robustness study's episodes: every check of every claim on
every episode's runs, as ``make bench`` evaluates it on the nominal runs
(:func:`bench.evaluation.claims.evaluate_claims`), turned into each check's robustness and
the claim's label (:mod:`bench.evaluation.robustness`); and the statistics per case over the
episodes (:func:`bench.mc.stats.summarize`) of the RMS error after 1 s per coordinate
(:data:`CASE_METRIC`: ``rms_error_after_1s[r]`` [m] beside ``rms_error_after_1s[phi]`` [rad]
on the RT robot, never their sum), with per pair of controllers the geometric mean over the
coordinates of the median paired ratios (:func:`bench.mc.stats.geometric_mean_ratio`,
unit-free).

Checks of a kind in :data:`NOT_OVER_MC` (``study``: it reads a whole study's result, which an
episode does not have) are not evaluated over MC.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bench.evaluation import robustness as rb
from bench.evaluation.claims import evaluate_claims
from bench.experiments.runid import RunId
from bench.mc import stats
from bench.mc.claims.plan import Prepared, claim_runs
from bench.mc.claims.runs import case_of
from bench.mc.columns import coordinate_columns

#: the per-coordinate metric whose statistics :func:`case_stats` gives per case
CASE_METRIC = "rms_error_after_1s"
#: kinds of check not evaluated over episodes, and why
NOT_OVER_MC = {"study": "not evaluated over MC: it reads a whole study's result (kind study)"}


def _metrics_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """The metrics row of a stored run row (as ``metrics.json`` holds it)."""
    from benchcore.jsonio import loads_strict

    met = loads_strict(row["metrics_json"])
    met["run_id"] = row["run_id"]
    return met


def evaluate(prep: Prepared, rows: Mapping[tuple[str, int, str], dict[str, Any]]
             ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Every check of every claim on every episode, and the claims' robustness.

    Returns:
        ``(tidy, claims)``: tidy rows (claim, check, episode, value, holds, measured) and per
        claim its label and the :class:`~bench.evaluation.robustness.CheckRobustness` of
        each check (as dictionaries).
    """
    n, plan = prep.plan.episodes, prep.plan
    tidy: list[dict[str, Any]] = []
    out: list[dict[str, Any]] = []
    for cl in prep.claims:
        g = prep.group_of[cl["id"]]
        runs = [str(r) for r in claim_runs(cl)]
        per: list[tuple[list[float], list[bool | None]]] = [([], []) for _ in cl["checks"]]
        if g is not None:
            for i in range(n):
                index = [_metrics_row(rows[(g, i, r)]) for r in runs if (g, i, r) in rows]
                res = evaluate_claims(index, {}, [cl])[0]
                for j, c in enumerate(res["checks"]):
                    if c["kind"] in NOT_OVER_MC:
                        continue
                    per[j][0].append(float(c["value"]))
                    per[j][1].append(c["holds"])
                    tidy.append({"claim": cl["id"], "check": j, "episode": i,
                                 "value": float(c["value"]), "holds": bool(c["holds"]),
                                 "measured": c["holds"] is not None})
        checks = []
        for j, ch in enumerate(cl["checks"]):
            if ch["kind"] in NOT_OVER_MC:
                r = rb.not_evaluated(ch, j, n, NOT_OVER_MC[ch["kind"]])
            else:
                r = rb.check_robustness(ch, j, per[j][0], per[j][1],
                                        n_resamples=plan.n_resamples, seed=plan.seed)
            checks.append(r.to_dict())
        labels = [c["label"] for c in checks]
        out.append({"id": cl["id"], "label": rb.claim_label(labels), "group": g,
                    "runs": runs, "n": n, "checks": checks,
                    "n_robust": labels.count("robust"), "n_fragile": labels.count("fragile")})
    return tidy, out


def case_stats(prep: Prepared, rows: Mapping[tuple[str, int, str], dict[str, Any]]
           ) -> dict[str, Any]:
    """Per case (a run without its controller) of each group: its controllers, the keys
    drawn, the columns of :data:`CASE_METRIC` (``metrics``, one per coordinate) with their
    ``units``, :func:`bench.mc.stats.summarize` of them over the episodes (``stats``) and per
    pair the geometric mean of the per-coordinate median ratios (``ratio_geomean``)."""
    out: dict[str, Any] = {}
    for g in prep.groups.values():
        by: dict[str, list[RunId]] = {}
        for rid in g.runs:
            by.setdefault(case_of(rid), []).append(rid)
        for case, rids in by.items():
            name = case if case not in out else f"{g.name}:{case}"
            ctrls = [r.controller for r in rids]
            crow = [rows[(g.name, i, str(r))] for i in range(prep.plan.episodes) for r in rids
                    if (g.name, i, str(r)) in rows]
            keys = list(dict.fromkeys(k for r in rids for k in g.readers[str(r)]))
            units = coordinate_columns(CASE_METRIC, _metrics_row(crow[0])) if crow else {}
            cols = list(units)
            st = stats.summarize(crow, ctrls, cols, seed=prep.plan.seed,
                                 n_resamples=prep.plan.n_resamples)
            out[name] = {"group": g.name, "scenario": rids[0].scenario, "controllers": ctrls,
                         "runs": [str(r) for r in rids], "perturbations": keys,
                         "metrics": cols, "units": units, "stats": st,
                         "ratio_geomean": {p: stats.geometric_mean_ratio(v, cols)
                                           for p, v in st["pairs"].items()}}
    return out
