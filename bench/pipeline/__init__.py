"""``make bench``: every scenario × controller and every sweep, cached, in parallel.

Every run is a :class:`~bench.studies.registry.Job`. The benchmark's jobs are every
registered scenario with every controller and every point of every sweep, then the studies'
(which are given a runner of jobs). Each run is cached under ``results/runs/<run_id>.{npz,json}``
and reused only once verified (:mod:`bench.results.cache`); a damaged, swapped, edited or
unreadable run is removed, recomputed and reported in one line on stderr. So an interrupted
benchmark resumes without recomputing finished runs, a changed input recomputes, and a
damaged file is never used. When only the metrics code changed, the metrics are recomputed
from the stored time series, without simulating (one line says how many).

One ``bench`` process at a time writes a results folder: it holds ``OUT/.lock`` for the whole
run; a second one is refused at once. Holding the lock, it removes temporary files left by a
killed process and the summary files of the previous run, which are then regenerated from the
verified runs: a summary present in the folder always belongs to its runs. Ctrl-C stops at
once (workers are terminated; every file is written atomically) and says how many runs are
stored; the same command resumes.

The modules, one job each:

- :mod:`bench.pipeline.jobs`: the job list (``--only``, ``--scenario``, ``--controller``);
- :mod:`bench.pipeline.lock`: the lock of a results folder;
- :mod:`bench.pipeline.folder`: the housekeeping its holder does (temporaries, summaries);
- :mod:`bench.pipeline.execute`: one job, reused from the cache or simulated and stored;
- :mod:`bench.pipeline.workers`: the one warm pool of worker processes a suite run shares;
- :mod:`bench.pipeline.pool`: running jobs, serially, in worker processes or on that pool;
- :mod:`bench.pipeline.outputs`: studies, figures, claims and report from finished runs;
- :mod:`bench.pipeline.suite`: the suite run, :func:`~bench.pipeline.suite.run_suite`.
"""
