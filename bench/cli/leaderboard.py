"""``python -m bench leaderboard``: every law × robot × standard condition, ranked.

Each cell is a paired Monte Carlo study (:mod:`bench.leaderboard.build`); ``--controller
FILE.py:CLASS`` (repeatable) enters a law from outside the package, which runs the same
episodes (the same seeds and draws) as the built-in laws and is ranked among them. Writes
``OUT/leaderboard.csv``, ``scores.csv``, ``leaderboard.json``, ``leaderboard.md`` and
``index.html`` (``--tune-trials``: the tuned gain policy too; ``--report DIR``: the chapter
added to DIR's report); prints the ranking.
"""

from __future__ import annotations

import argparse
from typing import Any


class HeldRunner:
    """A :class:`~bench.studies.registry.Runner` of the tuning trials: the jobs run in the
    calling process (``bench.pipeline.pool.run_jobs`` with one job) into ``out``, whose lock
    ``lock`` this command holds. Picklable, so that the leaderboard runs each tuning study
    whole in a worker of its scheduler (:func:`bench.leaderboard.tuned.tune`)."""

    #: the jobs run where it is called (what :func:`bench.leaderboard.tuned.tune` asks)
    in_process = True

    def __init__(self, out: Any, lock: Any) -> None:
        self.out, self.lock = out, lock

    def __call__(self, jobs: Any, /) -> list[dict[str, Any]]:
        from bench.pipeline.pool import run_jobs

        return run_jobs(jobs, self.out, 1, True, lock=self.lock)


def add_parser(sub: Any, positive_int: Any) -> None:
    """The ``leaderboard`` subcommand."""
    lb = sub.add_parser("leaderboard", help="every law on every robot and standard condition, "
                                            "ranked (paired Monte Carlo cells)",
                        description="Run every law x robot x standard condition as paired "
                                    "Monte Carlo cells and rank the laws by one score "
                                    "(docs/leaderboard.md).")
    lb.add_argument("--out", default="results/leaderboard", metavar="DIR",
                    help="output folder; finished episodes there are reused "
                         "(default: results/leaderboard)")
    lb.add_argument("--episodes", type=positive_int, default=4, metavar="N",
                    help="episodes per cell (default: 4; make bench-mc: 32)")
    lb.add_argument("--seed", type=int, default=0, metavar="S", help="study seed (default: 0)")
    lb.add_argument("--controller", action="append", metavar="FILE.py:CLASS",
                    help="your law (or MODULE:CLASS), ranked beside the built-in laws on "
                         "the same episodes (repeatable)")
    lb.add_argument("--law", action="append", metavar="NAME",
                    help="restrict the built-in laws (repeatable; default: all; the "
                         "reference computed_torque always runs)")
    lb.add_argument("--robot", action="append", metavar="NAME",
                    help="restrict to a robot: rt, xy, puma, panda (repeatable)")
    lb.add_argument("--condition", action="append", metavar="NAME",
                    help="restrict to a condition: nominal, payload, friction, motor, vendor, "
                         "torque-limit, sensors, delay (repeatable)")
    lb.add_argument("--duration", type=float, metavar="S",
                    help="episode length of every cell [s] (default: each robot's)")
    lb.add_argument("--tune-trials", type=positive_int, metavar="T",
                    help="also the tuned gain policy: every law tuned per robot with T "
                         "Optuna trials of one episode (the same for all; make bench: 4, "
                         "make bench-mc: 16; default: the default gains only)")
    lb.add_argument("--report", metavar="DIR",
                    help="add the leaderboard chapter to DIR's report.md and report.html "
                         "(a results folder the suite wrote; make bench: results)")
    lb.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                    help="worker processes (the tables do not depend on it; default: 1)")
    lb.add_argument("--quiet", action="store_true", help="no progress bars")


def leaderboard_command(args: argparse.Namespace) -> int:
    """Build the leaderboard and print its ranking."""
    import sys

    import controllers
    from bench.errors import ConfigError, OutOfRangeError
    from bench.leaderboard.build import build
    from bench.leaderboard.page import _ci, _g

    extra = [controllers.get(c).name for c in (args.controller or [])]
    for c in args.law or []:
        controllers.get(c)
    if args.report is not None:
        from pathlib import Path

        if not (Path(args.report) / "report.md").is_file():  # before any run
            raise ConfigError(f"--report {args.report}: no report.md there (python -m bench "
                              f"suite writes it)")
    ov = {}
    if args.duration is not None:
        if not args.duration > 1.0:
            raise OutOfRangeError("--duration", args.duration,
                                  "> 1 s (the score is the RMS error after 1 s)")
        ov["duration"] = args.duration
    kw = {"n": args.episodes, "seed": args.seed, "jobs": args.jobs, "controllers": args.law,
          "extra": extra, "robots": args.robot, "conditions": args.condition, "overrides": ov,
          "progress": not args.quiet and sys.stderr.isatty()}
    if args.tune_trials is None:
        res = build(args.out, **kw)
    else:  # the tuning trials run like every run, into the folder it holds (its lock)
        from pathlib import Path

        from bench.pipeline.lock import FolderLock

        Path(args.out).mkdir(parents=True, exist_ok=True)
        with FolderLock(Path(args.out)) as lock:
            res = build(args.out, tune_trials=args.tune_trials,
                        runner=HeldRunner(Path(args.out), lock), **kw)
    if args.report is not None:
        from bench.leaderboard.attach import attach

        attach(args.report, args.out, res)
    mine = set(extra)
    print(f"{'policy':<8} {'rank':>4}  {'law':<22} {'score':>8}  {'95 % CI':<20} scored  "
          f"div/sat/miss")
    for s in res["scores"]:
        name = s["controller"] + (" *" if s["controller"] in mine else "")
        print(f"{s['policy']:<8} {s['rank']:>4}  {name:<22} {_g(s['score']):>8}  "
              f"{_ci(s['ci_low'], s['ci_high']):<20} {s['n_scored']:>6}  "
              f"{s['n_diverged']}/{s['n_saturated']}/{s['n_missing']}")
    print(f"{len(res['cells'])} cells x {res['n_episodes']} episodes, seed {res['seed']}, "
          f"policies {', '.join(res['policies_built'])}; {res['wall_time_s']:.0f} s; "
          f"{args.out}/index.html")
    return 0
