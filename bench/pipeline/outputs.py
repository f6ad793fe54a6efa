"""What a suite run writes from its finished runs and studies: studies, figures, claims, report.

:func:`write_outputs` writes ``studies.json`` (with the T3-T4 table), the figures (those of
the report, the sensitivity figures of the ``X-*`` sweeps and, with the robustness study, its
figures), ``claims.json``, ``report.md`` and ``report.html``; the figures drawn from the
studies' runs read those runs' metrics verified like every cached run (:func:`study_rows`).
A phase without a progress bar of its own says one line when it starts and one with its
duration when it ends (stderr).
"""

from __future__ import annotations

import contextlib
import itertools
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from bench.errors import ResultsError
from bench.pipeline.folder import ROBUSTNESS
from bench.pipeline.lock import FolderLock
from bench.pipeline.workers import Workers, _abandon, _worker_init
from bench.progress import note, progress
from bench.results.cache import read_run
from benchcore.jsonio import write_json


@contextlib.contextmanager
def _phase(what: str, quiet: bool) -> Iterator[None]:
    """One line when a phase without a bar of its own starts and one with its duration when
    it ends (stderr; nothing when ``quiet``)."""
    t0 = time.perf_counter()
    if not quiet:
        note(f"{what} ...")
    yield
    if not quiet:
        note(f"{what}: done in {time.perf_counter() - t0:.1f} s")


def study_rows(folder: Path, studies: dict[str, Any],
               rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The metrics of the runs a study lists under ``"runs"`` (run by this benchmark, so
    current; verified like every cached run), for the figures drawn from them; runs already
    in ``rows`` are skipped.

    Raises:
        ResultsError: such a run is missing or damaged (changed since it was computed).
    """
    have = {r["run_id"] for r in rows}
    out = []
    for res in studies.values():
        for rid in res.get("runs", []) if isinstance(res, dict) else []:
            if rid not in have:
                have.add(rid)
                found = read_run(folder / "runs", rid, key=None, controller=None)
                if found.status != "ok" or found.metrics is None:
                    raise ResultsError(
                        f"{folder / 'runs' / rid}: {found.reason or found.status} since this "
                        "benchmark computed it; rerun the same command")
                out.append(found.metrics)
    return out


def _figures(folder: Path, rows: list[dict[str, Any]], all_rows: list[dict[str, Any]],
             robustness: dict[str, Any] | None, quiet: bool, jobs: int,
             lock: FolderLock | None, meanwhile: Callable[[], Any],
             workers: Workers | None = None) -> tuple[list[dict[str, Any]], list[dict[str, Any]], Any]:
    """The report's figures (of ``all_rows``), the sensitivity figures (of ``rows``) and the
    robustness figures; returns ``(figures, robustness figures, meanwhile())``.

    The figures are independent (each reads its runs and draws with the theme alone), so
    with ``jobs`` > 1 they are drawn in a pool of ``jobs`` worker processes, the report's
    cut into contiguous parts (neighbours share runs: each part loads a run once) about four
    per worker, the sensitivity and robustness figures a task each, while this process runs
    ``meanwhile`` (the claims); the files are those of one process. Ctrl-C terminates the
    workers (every file is written atomically). ``workers``: the suite run's shared pool
    (:class:`~bench.pipeline.workers.Workers`) instead of a pool of its own.
    """
    from bench.reporting.figures import draw_figures, figure_specs, make_figures
    from bench.reporting.mc_robustness_figures import robustness_figures
    from bench.reporting.sensitivity import sensitivity_figures

    if jobs <= 1:
        figs = make_figures(folder, all_rows, quiet)
        figs += sensitivity_figures(folder, rows)  # Figs. S.1-S.3 of the X-* sweeps (ch. 5)
        rfigs = []
        if robustness:
            with _phase("robustness figures", quiet):
                rfigs = robustness_figures(folder, robustness, ROBUSTNESS)
        return figs, rfigs, meanwhile()
    specs = figure_specs(all_rows)
    k = max(1, min(len(specs), 4 * jobs))
    cuts = [len(specs) * i // k for i in range(k + 1)]
    parts = [specs[a:b] for a, b in itertools.pairwise(cuts)]
    own = workers is None
    pool: Any = (ProcessPoolExecutor(max_workers=jobs, initializer=_worker_init,
                                     initargs=(lock,)) if workers is None else workers)
    futs: dict[Future, int] = {}
    try:
        futs = {pool.submit(draw_figures, folder, part): len(part) for part in parts}
        f_sens = pool.submit(sensitivity_figures, folder, rows)
        f_rob = pool.submit(robustness_figures, folder, robustness, ROBUSTNESS) \
            if robustness else None
        futs.update({f_sens: 0, **({f_rob: 0} if f_rob is not None else {})})
        side = meanwhile()
        with progress(len(specs), "figures", unit="figure", quiet=quiet) as bar:
            for f in as_completed(futs):
                bar.update(futs[f])
        figs = [fig for f in futs if futs[f] for fig in f.result()] + f_sens.result()
        rfigs = f_rob.result() if f_rob is not None else []
    except BaseException:
        if own:
            _abandon(pool, futs)
        raise  # the shared pool: its owner, the suite run, abandons it
    if own:
        pool.shutdown()
    return figs, rfigs, side


def write_outputs(folder: Path, rows: list[dict[str, Any]], studies: dict[str, Any],
                  quiet: bool = False, robustness: dict[str, Any] | None = None, *,
                  jobs: int = 1, lock: FolderLock | None = None,
                  workers: Workers | None = None) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """From finished runs and studies: ``studies.json`` (with the T3-T4 table), the figures,
    ``claims.json``, ``report.md`` and ``report.html`` (with the robustness study's column,
    paragraph and figures when ``robustness``, its summary, is given). Returns
    ``(claims, figures)``.

    Args:
        jobs: worker processes drawing the figures (:func:`_figures`; 1: this process).
        lock: the folder's lock, held by the caller (the workers close their inherited
            descriptor of it).
        workers: the suite run's shared pool, to draw the figures on.
    """
    from bench.evaluation.claims import evaluate_claims
    from bench.reporting.report import write_report
    from bench.studies.tar import t3_t4_table

    studies = {**studies, "T3-T4": t3_t4_table(rows)}
    write_json(folder / "studies.json", studies)

    def claims_json() -> list[dict[str, Any]]:
        with _phase("claims", quiet):
            claims = evaluate_claims(rows, studies)
            write_json(folder / "claims.json", claims)
        return claims

    figs, rfigs, claims = _figures(folder, rows, rows + study_rows(folder, studies, rows),
                                   robustness, quiet, jobs, lock, claims_json, workers)
    with _phase("report.md, report.html", quiet):
        write_report(folder, rows, claims, figs, studies, robustness=robustness,
                     robustness_figs=rfigs)
    return claims, figs + rfigs
