"""``make bench``: every scenario × controller and every sweep, cached, in parallel.

Each run is cached under ``results/runs/<run_id>.{npz,json}``; the JSON holds the hash of the
full configuration and the code version, so an interrupted benchmark resumes without
recomputing finished runs, and a changed configuration or code recomputes. Every file is
written atomically.
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from bench.results import code_version, config_hash, save_episode, write_json, write_metrics


@dataclass(frozen=True)
class Job:
    """One run of the benchmark."""

    run_id: str
    scenario: str
    controller: str
    overrides: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    group: str = ""


def sweep_run_id(sweep_name: str, key: str, value: Any, controller: str) -> str:
    """The run id of one point of a sweep."""
    return f"{sweep_name}__{key}={json.dumps(value).replace(' ', '')}__{controller}"


def chapter_of(scenario: str) -> str:
    """The chapter key of a scenario name (``3``, ``4``, ``5``)."""
    if scenario.startswith("rt-"):
        return "3"
    if scenario.startswith("xy-sim"):
        return "4"
    return "5"


def all_jobs(only: list[str] | None = None) -> list[Job]:
    """The benchmark's jobs: scenarios × every registered controller, then the sweeps."""
    import controllers
    from bench.scenarios import SCENARIOS, SWEEPS

    jobs: list[Job] = []
    for sc in SCENARIOS.values():
        if only and chapter_of(sc.name) not in only:
            continue
        for c in controllers.CONTROLLERS:
            jobs.append(Job(f"{sc.name}__{c}", sc.name, c, {}, c, sc.name))
    for sw in SWEEPS.values():
        if only and chapter_of(sw.scenario) not in only and not (
            "tar" in only and sw.name.startswith("T")
        ):
            continue
        for v in sw.values:
            for c in sw.controllers:
                ov = {**sw.extra, sw.key: v}
                jobs.append(
                    Job(sweep_run_id(sw.name, sw.key, v, c), sw.scenario, c, ov,
                        f"{c} {sw.key}={json.dumps(v)}", sw.name)
                )
    return jobs


def _execute(job: Job, folder: str, version: str) -> dict[str, Any]:
    """Run one job (in a worker process) unless cached; return its metrics row."""
    import controllers  # noqa: F401
    from bench.harness import run_episode
    from bench.metrics import compute
    from bench.scenarios import get_scenario

    runs = Path(folder) / "runs"
    sc = get_scenario(job.scenario)
    cfg = sc.effective(job.overrides, job.controller)
    h = config_hash(cfg, job.controller, version)
    side = runs / f"{job.run_id}.json"
    if side.is_file() and (runs / f"{job.run_id}.npz").is_file():
        try:
            cached = json.loads(side.read_text())
            if cached.get("hash") == h:
                return {**cached["metrics"], "cached": True}
        except (json.JSONDecodeError, KeyError):
            pass
    ep = run_episode(cfg, job.controller)
    met = compute(ep, job.scenario, job.label).to_dict()
    met.update(run_id=job.run_id, group=job.group)
    save_episode(runs / f"{job.run_id}.npz", ep)
    write_json(side, {"hash": h, "config": cfg, "controller": job.controller, "metrics": met})
    return {**met, "cached": False}


def run_jobs(jobs: list[Job], out: Path, n_jobs: int = 1, quiet: bool = False) -> list[dict]:
    """Run jobs (cached, in ``n_jobs`` processes) with a progress bar; rows in job order."""
    version = code_version()
    rows: dict[str, dict[str, Any]] = {}
    # disable=None: no bar when stderr is not a terminal (logs, CI); --quiet: never
    bar = tqdm(total=len(jobs), desc="runs", disable=True if quiet else None, file=sys.stderr,
               unit="run")
    if n_jobs <= 1:
        for j in jobs:
            rows[j.run_id] = _execute(j, str(out), version)
            bar.update()
    else:
        with ProcessPoolExecutor(max_workers=n_jobs) as pool:
            futs = {pool.submit(_execute, j, str(out), version): j for j in jobs}
            for f in as_completed(futs):
                rows[futs[f].run_id] = f.result()
                bar.update()
    bar.close()
    return [rows[j.run_id] for j in jobs]


def study_rows(folder: Path, studies: dict[str, Any],
               rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The metrics of the runs a study lists under ``"runs"`` (run by this benchmark, so
    current), for the figures drawn from them; runs already in ``rows`` are skipped."""
    have = {r["run_id"] for r in rows}
    out = []
    for res in studies.values():
        for rid in res.get("runs", []) if isinstance(res, dict) else []:
            if rid not in have:
                have.add(rid)
                out.append(json.loads((folder / "runs" / f"{rid}.json").read_text())["metrics"])
    return out


def write_outputs(folder: Path, rows: list[dict[str, Any]], studies: dict[str, Any],
                  quiet: bool = False) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """From finished runs and studies: ``studies.json`` (with the T3-T4 table), the figures,
    ``claims.json``, ``report.md`` and ``report.html``. Returns ``(claims, figures)``."""
    import bench.tar_studies
    from bench.claims import evaluate_claims
    from bench.figures import make_figures
    from bench.report import write_report

    studies = {**studies, "T3-T4": bench.tar_studies.t3_t4_table(rows)}
    write_json(folder / "studies.json", studies)
    figs = make_figures(folder, rows + study_rows(folder, studies, rows), quiet)
    claims = evaluate_claims(rows, studies)
    write_json(folder / "claims.json", claims)
    write_report(folder, rows, claims, figs, studies)
    return claims, figs


def run_suite(out: str = "results", jobs: int = 1, quiet: bool = False,
              only: list[str] | None = None) -> int:
    """Run the benchmark, write metrics, figures, claims and the report; print a summary."""
    import bench.tar_studies  # registers Tar's studies
    import bench.tune  # noqa: F401  (registers the tuning studies)
    from bench.claims import format_claims
    from bench.report_text import metrics_table
    from bench.studies import run_studies

    folder = Path(out)
    js = all_jobs(only)
    rows = run_jobs(js, folder, jobs, quiet)
    n_cached = sum(r.pop("cached", False) for r in rows)
    write_metrics(folder, rows)
    studies = run_studies(folder, jobs, quiet, only)
    claims, figs = write_outputs(folder, rows, studies, quiet)
    if not quiet:
        print(metrics_table(r for r in rows if not r["group"].startswith(("B", "E", "G", "T"))))
        print()
    print(format_claims(claims))
    print(f"\n{len(rows)} runs ({n_cached} from cache), {len(figs)} figures -> {folder}/")
    return 0
