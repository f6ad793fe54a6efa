"""``make bench``: the suite run, every job and every study into one results folder.

:func:`run_suite` checks its arguments (all before any run), takes the folder's lock
(:class:`~bench.pipeline.lock.FolderLock`; a second process is refused at once), removes the
temporary files a killed writer left and the summaries of the previous run
(:mod:`bench.pipeline.folder`), then runs the benchmark's jobs
(:func:`~bench.pipeline.jobs.all_jobs`, :func:`~bench.pipeline.pool.run_jobs`), the studies
(:func:`run_all_studies`, which give their runs to the same runner), the robustness study of
the claims, and writes the summaries, figures, claims and report
(:func:`~bench.pipeline.outputs.write_outputs`) from the verified runs. The suite run owns
the :class:`~bench.pipeline.pool.Tally` of the runs it finished: Ctrl-C stops at once and says
how many runs are stored; the same command resumes.

Progress goes to stderr through :mod:`bench.progress` (a bar on a terminal, a line every few
seconds in a log): the runs, the studies' runs, the robustness study, the figures, and one
line at the start and end of the claims and the report.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.errors import ConfigError, OutOfRangeError
from bench.paths import output_dir
from bench.pipeline.folder import ROBUSTNESS, clear_summaries, remove_temporaries
from bench.pipeline.jobs import all_jobs, check_jobs
from bench.pipeline.lock import FolderLock
from bench.pipeline.outputs import write_outputs
from bench.pipeline.pool import Tally, run_jobs
from bench.progress import progress
from bench.results.key import versions
from bench.results.tables import write_metrics, write_versions
from bench.studies.registry import STUDIES, Job

#: exit status after Ctrl-C (128 + SIGINT, as a shell reports it)
INTERRUPTED = 130
#: at most this many runs of one scenario and controller stepped together by the batched
#: loop (:func:`~bench.pipeline.pool.run_jobs`; the same stored runs as one at a time)
BATCH = 16


def run_all_studies(folder: Path, n_jobs: int = 1, quiet: bool = False,
                    only: list[str] | None = None, *, lock: FolderLock | None = None,
                    tally: Tally | None = None) -> dict[str, Any]:
    """Run the registered studies of the chapters ``only`` (all when empty), as
    :func:`bench.studies.registry.run_studies` does, with one progress bar over all their
    runs (a study decides its runs as it goes, so the bar counts them, and names the study
    and how many are done) instead of a bar per batch of runs.

    Args:
        folder: the results folder.
        n_jobs: worker processes.
        quiet: no progress bar.
        only: chapters; None or empty: all.
        lock: the folder's lock, when the caller holds it (see
            :func:`~bench.pipeline.pool.run_jobs`).
        tally: counts the studies' finished runs.
    """
    todo = [(name, st) for name, st in STUDIES.items() if not only or st.chapter in only]
    out: dict[str, Any] = {}
    with progress(None, "studies", unit="run", quiet=quiet) as bar:
        def runner(jobs: Sequence[Job], /) -> list[dict[str, Any]]:
            rows = run_jobs(jobs, folder, n_jobs, quiet=True, lock=lock, tally=tally,
                            batch=BATCH)
            bar.update(len(jobs))
            return rows

        for i, (name, st) in enumerate(todo):
            bar.set_description_str(f"studies {i}/{len(todo)} ({name})", refresh=False)
            out[name] = st.fn(folder, runner)
        bar.set_description_str(f"studies {len(todo)}/{len(todo)}", refresh=False)
    return out


def _interrupted(folder: Path, ids: list[str], tally: Tally, phase: str) -> str:
    """The line after Ctrl-C in ``phase``: what is stored, and how to resume."""
    n = tally.stored(folder, ids)
    extra = tally.others(ids)
    where = f"{folder / 'runs'}"
    if phase == "runs":
        what = f"{n} of {len(ids)} runs are stored in {where}"
    else:
        what = (f"all {len(ids)} runs{f' and {extra} study runs' if extra else ''} are "
                f"stored in {where}, the summaries and the report are not written")
        if phase == "robustness":
            what += (f"; the robustness study keeps its finished episodes in "
                     f"{folder / ROBUSTNESS / 'runs.parquet'}")
    return f"interrupted: {what}; rerun the same command to resume\n"


def run_suite(out: str = "results", jobs: int = 1, quiet: bool = False,
              only: list[str] | None = None, *, scenarios: list[str] | None = None,
              controllers: list[str] | None = None, mc: int | None = None) -> int:
    """Run the benchmark, write metrics, figures, claims and the report; print a summary
    (:func:`bench.reporting.summary.format_summary`: per chapter the runs, the diverged ones
    by controller and scenario, the claims' verdicts; the robustness per claim; the totals
    and the paths of ``report.html`` and ``metrics.csv``, where the full tables are).

    After the studies, the robustness study of the headline claims runs into
    ``out/robustness`` (:mod:`bench.mc.claims`, plan ``bench/data/robustness.toml``; not with
    ``scenarios``/``controllers``; with ``only``, the claims whose runs lie in the chapters).

    Args:
        out: the results folder (``--out``).
        jobs: worker processes (``--jobs``, >= 1).
        quiet: no progress, and of the summary only the totals and the paths.
        only: chapters (as declared, see :func:`bench.pipeline.jobs.chapters`).
        scenarios: scenario or sweep names to run (see :func:`bench.pipeline.jobs.all_jobs`);
            with this or ``controllers`` the studies (which need their own runs) are skipped.
        controllers: controller names to run.
        mc: episodes of the robustness study (``--mc N``, >= 2; None: the plan's).

    Returns:
        The exit status: 0, or :data:`INTERRUPTED` (130) after Ctrl-C, which prints one line
        saying how many runs are stored.

    Raises:
        ConfigError: bad ``--out``, ``--jobs``, chapter, scenario or controller, a selection
            of no run, or the folder is in use by another bench process (all before any run).
    """
    from bench.mc.claims.plan import load_plan
    from bench.mc.claims.study import run_robustness
    from bench.reporting.summary import format_summary

    check_jobs(jobs)
    if mc is not None and (isinstance(mc, bool) or not isinstance(mc, int) or mc < 2):
        raise OutOfRangeError("--mc", mc, "an integer >= 2")
    if mc is not None and (scenarios or controllers):
        raise ConfigError("--mc runs the robustness study of the claims, which needs the "
                          "whole benchmark: not with --scenario or --controller")
    plan = load_plan().with_episodes(mc)  # a bad plan is refused before any run
    js = all_jobs(only, scenarios=scenarios, controllers=controllers)
    folder = output_dir(out, "--out")
    ids = [j.run_id for j in js]
    with FolderLock(folder) as lock:
        remove_temporaries(folder)
        tally = Tally()
        phase = "runs"
        try:
            clear_summaries(folder)
            rows = run_jobs(js, folder, jobs, quiet, lock=lock, tally=tally, batch=BATCH)
            phase = "studies"
            n_cached = sum(r.pop("cached", False) for r in rows)
            studies = ({} if scenarios or controllers else
                       run_all_studies(folder, jobs, quiet, only, lock=lock, tally=tally))
            phase = "robustness"
            robustness = ({} if scenarios or controllers else
                          run_robustness(folder / ROBUSTNESS, plan, jobs=jobs, quiet=quiet,
                                         chapters=only))
            phase = "outputs"
            write_metrics(folder, rows)
            write_versions(folder, rows)
            claims, figs = write_outputs(folder, rows, studies, quiet, robustness,
                                          jobs=jobs, lock=lock)
        except KeyboardInterrupt:
            sys.stderr.write(_interrupted(folder, ids, tally, phase))
            sys.stderr.flush()
            return INTERRUPTED
    print(format_summary(rows, claims, folder, cached=n_cached, figures=len(figs),
                         robustness=robustness, versions=versions(), quiet=quiet))
    return 0
