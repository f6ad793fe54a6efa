"""``python -m bench mc``: a Monte Carlo study of one scenario, on local processes or Dask.

Each episode draws the perturbations from ``(seed, episode index)`` alone and runs every
controller on the same draw; ``DIR/episodes.parquet`` holds one row per (episode,
controller), ``DIR/summary.json`` the statistics (:mod:`bench.mc`). A rerun into the same
folder computes only the missing episodes. ``--scheduler`` picks where the tasks run
(:mod:`bench.mc.schedulers`; a cluster: docs/cluster.md).

The study can live in a configuration file: ``--config FILE`` with an ``[mc]`` table
(:data:`MC_KEYS`) beside the run overrides of any configuration file (top-level keys and
owners' tables, as for ``run --config``)::

    duration = 5.0
    [mc]
    scenario = "rt-motor"
    controllers = ["kelly", "slotine_li"]
    episodes = 200
    seed = 1
    perturb = ["theta0_fraction=abs-uniform:0.5:1.0"]
    scheduler = "dask-local"
    jobs = 2
    out = "studies/motor"   # relative to the file's folder

Command-line flags override the file (a repeatable flag replaces the file's whole list), and
``--set`` overrides its run keys.

The terminal shows :func:`summary_table`: per metric column (one coordinate, its unit) and
controller the median with its 5–95 % range, and per pair the median paired ratio with its
bootstrap CI beside the Wilcoxon p-value (:mod:`bench.mc.stats`). ``--metric`` chooses the
columns (:mod:`bench.mc.columns`); a rerun with other metrics recomputes no episode. On Ctrl-C
one line says how many episode rows were kept in ``episodes.parquet`` (a rerun resumes there).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench.errors import ConfigError, OutOfRangeError, UnknownNameError
from benchcore.jsonio import dumps_strict

#: keys of the ``[mc]`` table and what each holds
MC_KEYS = {
    "scenario": "a registered scenario",
    "controllers": "a list of controller names",
    "episodes": "an integer >= 1",
    "seed": "an integer",
    "perturb": "a list of KEY=DIST strings",
    "scheduler": "processes | threads | serial | dask-local | tcp://HOST:PORT",
    "jobs": "an integer >= 1",
    "out": "a folder (relative to the configuration file)",
    "metrics": "a list of metric names or columns",
}


@dataclass(frozen=True)
class StudyOptions:
    """A study as the command line and ``[mc]`` table give it (flags already applied).

    Args:
        scenario: registered scenario name.
        controllers: controllers run on every episode (paired; distinct, non-empty).
        episodes: episodes 0 … n−1 (≥ 1).
        seed: study seed.
        perturb: ``KEY=DIST`` specs.
        scheduler: a ``--scheduler`` spec (None: ``processes``).
        jobs: local workers (≥ 1).
        out: the study's folder.
        overrides: run keys of every episode (``--config`` top level, ``--set``).
        metrics: the metrics summarised (:mod:`bench.mc.columns`; empty: the default).
    """

    scenario: str
    controllers: tuple[str, ...]
    episodes: int
    out: str
    seed: int = 0
    perturb: tuple[str, ...] = ()
    scheduler: str | None = None
    jobs: int = 1
    overrides: dict[str, Any] = field(default_factory=dict)
    metrics: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.controllers or len(set(self.controllers)) != len(self.controllers):
            raise ConfigError(f"controllers must be distinct and non-empty, got "
                              f"{list(self.controllers)}")
        if self.episodes < 1:
            raise OutOfRangeError("episodes", self.episodes, ">= 1")
        if self.jobs < 1:
            raise OutOfRangeError("jobs", self.jobs, ">= 1")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_str_list(v: Any) -> bool:
    return isinstance(v, list) and all(isinstance(x, str) for x in v)


#: the check of each ``[mc]`` value
_CHECKS = {
    "scenario": lambda v: isinstance(v, str),
    "controllers": lambda v: _is_str_list(v) and len(v) > 0,
    "episodes": lambda v: _is_int(v) and v >= 1,
    "seed": _is_int,
    "perturb": _is_str_list,
    "scheduler": lambda v: isinstance(v, str),
    "jobs": lambda v: _is_int(v) and v >= 1,
    "out": lambda v: isinstance(v, str) and v.strip() != "",
    "metrics": lambda v: _is_str_list(v) and len(v) > 0,
}


def mc_table(path: Path) -> dict[str, Any]:
    """The checked ``[mc]`` table of a configuration file (empty if it has none; ``out``
    made relative to the file's folder).

    Raises:
        ConfigError: the file cannot be read as TOML; ``mc`` is not a table, or holds an
            unknown key (listing the valid ones) or a value of the wrong kind (naming the
            key and what it takes).
    """
    import tomllib

    from bench.experiments.config import load_toml

    try:
        data = tomllib.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        load_toml(path)  # raises its one-line message
        raise
    table = data.get("mc", {})
    if not isinstance(table, dict):
        raise ConfigError(f"--config: {path}: 'mc' must be a table ([mc])")
    for k, v in table.items():
        if k not in MC_KEYS:
            raise ConfigError(f"{UnknownNameError('[mc] key', k, MC_KEYS)} (in {path})")
        if not _CHECKS[k](v):
            raise ConfigError(f"--config: {path}: [mc] {k} = {v!r}: expected {MC_KEYS[k]}")
    if "out" in table:
        table["out"] = str(path.parent / table["out"])
    return table


def _name(controller: str) -> str:
    """A controller's registered name (a reference ``FILE.py:CLASS`` is loaded)."""
    import controllers

    return controllers.get(controller).name


def study_options(args: argparse.Namespace) -> StudyOptions:
    """The study of the command line: flags, else the ``[mc]`` table, else the defaults.

    Raises:
        ConfigError: a bad configuration file or ``[mc]`` table, a bad ``--set``, or a
            required option (scenario, controllers, episodes, out) given nowhere.
    """
    from bench.experiments.config import load_toml, parse_sets
    from bench.paths import input_file

    table: dict[str, Any] = {}
    overrides: dict[str, Any] = {}
    if args.config is not None:
        path = input_file(args.config, "--config")
        table = mc_table(path)
        if args.controller is None and "controllers" in table:  # a user's class owns keys
            table["controllers"] = [_name(c) for c in table["controllers"]]  # of the file
        overrides.update(load_toml(path, ignore=("mc", "robot_file")))
    overrides.update(parse_sets(args.set or []))
    flags = {"scenario": args.scenario, "controllers": args.controller,
             "episodes": args.episodes, "seed": args.seed, "perturb": args.perturb,
             "scheduler": args.scheduler, "jobs": args.jobs, "out": args.out,
             "metrics": getattr(args, "metric", None)}
    got: dict[str, Any] = {k: table.get(k) if v is None else v for k, v in flags.items()}
    need = {"scenario": "a SCENARIO", "controllers": "--controller NAME",
            "episodes": "--episodes N", "out": "--out DIR"}
    for k, what in need.items():
        if got[k] is None:
            raise ConfigError(f"give {what} (or {k} in the [mc] table of --config)")
    return StudyOptions(
        scenario=got["scenario"], controllers=tuple(got["controllers"]),
        episodes=int(got["episodes"]), out=got["out"], seed=int(got["seed"] or 0),
        perturb=tuple(got["perturb"] or ()), scheduler=got["scheduler"],
        jobs=int(got["jobs"] or 1), overrides=overrides, metrics=tuple(got["metrics"] or ()))


def mc_command(args: argparse.Namespace) -> int:
    """Run or resume the study; print ``summary.json`` with ``--json``.

    Refused before anything runs: a seed out of range, more episodes than fit in memory
    (:func:`bench.mc.study.check_size`), a duration whose episodes all lack the statistic
    (:func:`bench.mc.study.check_statistic`), a bad perturbation; the study's folder is
    locked while it runs (:class:`~bench.pipeline.lock.FolderLock`, as for ``suite`` and
    ``tune``: a second ``mc`` on it is refused at once).

    A progress bar over episodes is shown when stderr is a terminal; with Dask the
    dashboard's address is printed once on stderr.
    """
    import controllers
    from bench.experiments.scenarios import get_scenario
    from bench.mc.columns import DEFAULT_METRICS
    from bench.mc.study import check_size, check_statistic, episode_specs
    from bench.paths import output_dir
    from bench.pipeline.lock import FolderLock

    opts = study_options(args)
    sc = get_scenario(opts.scenario)
    for c in opts.controllers:
        controllers.get(c)
        sc.effective(opts.overrides, c)
    # every refusal before a cluster starts: the perturbations are checked on no episode
    check_size(opts.episodes, len(opts.controllers), opts.seed)
    if all("after_1s" in m for m in (opts.metrics or DEFAULT_METRICS)):  # over t >= 1 s
        check_statistic(opts.scenario, opts.controllers, opts.overrides)
    episode_specs(opts.scenario, opts.controllers, [], opts.seed, opts.perturb, opts.overrides)
    out = output_dir(opts.out, "--out")
    with FolderLock(out):  # one writer of the study's folder (as for suite and tune)
        return _run(args, opts, out)


def _run(args: argparse.Namespace, opts: StudyOptions, out: Path) -> int:
    """:func:`mc_command` once the study is checked and its folder locked."""
    from bench.mc.columns import DEFAULT_METRICS
    from bench.mc.schedulers import get_scheduler
    from bench.mc.study import run_study

    sched = get_scheduler(opts.scheduler, opts.jobs)
    try:
        board = getattr(sched, "dashboard", None)
        if board:
            print(f"Dask dashboard: {board}", file=sys.stderr, flush=True)
        workers = getattr(sched, "workers", opts.jobs)
        if workers == 0:
            print(f"{opts.scheduler} has no workers yet: the study waits for "
                  f"`dask worker {opts.scheduler}`", file=sys.stderr, flush=True)
        folder = run_study(opts.scenario, opts.controllers, opts.episodes, opts.seed,
                           opts.perturb, out, jobs=max(1, workers), scheduler=sched,
                           overrides=opts.overrides, progress=not args.quiet,
                           metrics=opts.metrics or DEFAULT_METRICS)
    except KeyboardInterrupt:
        print(kept_line(opts, out), file=sys.stderr, flush=True)
        raise
    finally:
        sched.close()
    from bench.reporting.mc_figures import write_study_figures

    summary = json.loads((folder / "summary.json").read_text())
    # DIR/figures/{distribution,paired,draws}.png of the first metric column
    write_study_figures(folder, summary["metrics"][0])
    if args.json:
        print(dumps_strict(summary))
    else:
        print(f"{opts.episodes} episodes × {len(opts.controllers)} controllers -> {folder}/ "
              f"(computed {summary['computed']}, reused {summary['reused']}; "
              f"{sched.description})")
        print(summary_table(summary))
    return 0


def kept_line(opts: StudyOptions, out: Path) -> str:
    """What an interrupted study kept: its rows in ``episodes.parquet`` (the verified rows of
    this study's key: :func:`bench.mc.store.read_rows`)."""
    from bench.mc.store import read_rows
    from bench.mc.study import KEYS, study_key

    key = study_key(opts.scenario, list(opts.controllers), opts.seed, list(opts.perturb),
                    opts.overrides)
    path = out / "episodes.parquet"
    n = len([r for r in read_rows(path, key, KEYS).rows if r["episode"] < opts.episodes
             and r["controller"] in opts.controllers])
    total = opts.episodes * len(opts.controllers)
    if n == 0:
        return f"interrupted: no episode had finished; nothing kept in {path}"
    return (f"interrupted: kept {n} of {total} episode runs (episode × controller) in {path}; "
            f"the same command computes the other {total - n} (summary.json and figures are "
            f"written then)")


def _g(x: float | None) -> str:
    return "—" if x is None else f"{x:.4g}"


def summary_table(summary: dict[str, Any]) -> str:
    """The study's statistics as a plain-text table: per metric column and controller n,
    diverged, median [5 %, 95 %]; per pair the median ratio a / b [CI] and Wilcoxon p."""
    st, units = summary["stats"], summary.get("units", {})
    conf = "95 %"
    rows = [("metric [unit]", "controller", "n", "diverged", "median", "[5 %, 95 %]")]
    for m in summary["metrics"]:
        label = f"{m} [{units.get(m) or '1'}]"
        for c in summary["controllers"]:
            d = st["controllers"][c][m]
            rows.append((label, c, str(d["n"]), str(d["n_diverged"]), _g(d["median"]),
                         f"[{_g(d['q05'])}, {_g(d['q95'])}]"))
    out = [_aligned(rows)]
    if st["pairs"]:
        prs = [("metric", "pair a / b", "n", f"median ratio [{conf} CI]", "median a − b",
                "Wilcoxon p")]
        for m in summary["metrics"]:
            for pair, by in st["pairs"].items():
                d = by[m]
                prs.append((m, pair.replace(" - ", " / "), str(d["n_ratio"]),
                            f"{_g(d['median_ratio'])} [{_g(d['ratio_ci_low'])}, "
                            f"{_g(d['ratio_ci_high'])}]", _g(d["median_diff"]),
                            _g(d["wilcoxon_p"])))
        out += ["", "paired, over the episodes both ran to the end (ratio < 1: a smaller):",
                _aligned(prs)]
    return "\n".join(out)


def _aligned(rows: Sequence[tuple[str, ...]]) -> str:
    """Columns padded to their widest cell, two spaces apart."""
    w = [max(len(r[j]) for r in rows) for j in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w[j]) for j, c in enumerate(r)).rstrip() for r in rows)
