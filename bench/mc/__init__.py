"""Monte Carlo studies: perturbed episodes of a scenario, paired across controllers.

- :mod:`bench.mc.perturb`: ``KEY=DIST`` perturbation specs and their draws;
- :mod:`bench.mc.study`: :func:`~bench.mc.study.run_study` (episodes.parquet + summary.json),
  mapping the pure :func:`~bench.mc.tasks.run_task` over tasks (batches of episode specs);
- :mod:`bench.mc.tasks`: the tasks and the pure functions that make their rows;
- :mod:`bench.mc.schedulers`: where tasks run (serial, local processes, Dask);
- :mod:`bench.mc.stats`: per-controller statistics and paired differences.
"""
