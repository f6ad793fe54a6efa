"""The command line's parser (:func:`build_parser`): every command, every argument with its help
line (what, unit, default). What each command does is :mod:`bench.cli.commands`; the entry
point and its error handling :mod:`bench.cli.main`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

#: the help of ``--controller``: a registered name or a reference to a user's class
CONTROLLER_HELP = ("a registered controller (python -m bench list), or your own Controller "
                   "subclass as FILE.py:CLASS or MODULE:CLASS (README: Your own controller)")
#: the top-level help's description and epilog (plain text: no markup reaches a terminal)
DESCRIPTION = ("adaptive-bench: adaptive robot controllers compared on MuJoCo models\n"
               "(WFW report 91.044, J.K. Tar chapter 4).")
EPILOG = """\
start with:
  python -m bench list                          every scenario, controller, robot, ...
  python -m bench run rt-equivalent --controller kelly
  python -m bench config rt-equivalent          the values a run reads, with their origin
  python -m bench COMMAND --help                the arguments of a command

exit status: 0 done, 2 bad input (one line naming it and the valid choices),
130 interrupted, 1 internal error (ADAPTIVE_BENCH_DEBUG=1 shows the traceback)"""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:  # one line, status 2
        sys.stderr.write(f"{self.prog}: error: {one_line(message)}\n")
        raise SystemExit(2)


def one_line(text: str) -> str:
    """``text`` with its line breaks (and the blanks around them) folded into single spaces."""
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _version() -> str:
    """The installed project's version (``unknown`` when run from a tree not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("adaptive-bench")
    except PackageNotFoundError:
        return "unknown"


def program_name(argv0: str | None = None) -> str:
    """The name the command was started by, for its usage lines: ``adaptive-bench`` for the
    console script (``pyproject.toml``'s ``[project.scripts]``), else ``python -m bench``."""
    name = Path(sys.argv[0] if argv0 is None else argv0).name
    return "adaptive-bench" if name.startswith("adaptive-bench") else "python -m bench"


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser: every argument has a help line (what, unit, default).
    ``prog``: the name in its usage lines (default :func:`program_name`)."""
    from bench.cli.tune import DEFAULT_METRIC, DEFAULT_SEED, DEFAULT_TRIALS

    p = Parser(prog=prog or program_name(), description=DESCRIPTION, epilog=EPILOG,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"adaptive-bench {_version()}",
                   help="print the installed version and exit")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=Parser, metavar="COMMAND")

    def with_cfg(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override a configuration key, e.g. duration=5 or kelly.lambda=10 "
                             "(repeatable; python -m bench config SCENARIO lists the keys)")
        sp.add_argument("--config", metavar="FILE.toml",
                        help="read configuration keys from a TOML file (top-level keys and "
                             "[owner] tables); --set wins over it")

    def jobs(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                        help="worker processes (default: 1)")

    def quiet(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--quiet", action="store_true", help="no progress output on stderr")

    def robot_file(sp: argparse.ArgumentParser, scenario: str = "the SCENARIO") -> None:
        sp.add_argument("--robot-file", metavar="PATH",
                        help=f"an arm's MJCF (.xml) or URDF (.urdf) file, in place of {scenario}: "
                             "5 s of its exciting trajectory at 1 ms, its keys file_<stem>.* "
                             "(README: Your own arm, no code)")
        sp.add_argument("--package-path", metavar="DIR", action="append",
                        help="a folder to search for a URDF's package:// packages (repeatable; "
                             "also ROS_PACKAGE_PATH)")

    ls = sub.add_parser("list", help="list scenarios, sweeps, controllers, robots, "
                                     "trajectories, studies, observers and chapters",
                        description="Every registered name, one line each.")
    ls.add_argument("--json", action="store_true", help="print one JSON object of lists")

    r = sub.add_parser("run", help="run one scenario with one controller",
                       description="Run one episode and print its metrics.")
    r.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="a registered scenario (python -m bench list); omitted with --robot-file")
    robot_file(r)
    r.add_argument("--controller", required=True, metavar="NAME", help=CONTROLLER_HELP)
    r.add_argument("--json", action="store_true",
                   help="print the metrics as one JSON object instead of a table")
    r.add_argument("--save", metavar="FILE.npz",
                   help="also store the time series in FILE.npz (for show and compare)")
    r.add_argument("--theta0-from", metavar="FILE.json",
                   help="start the adaptive law's estimates at an identification's result "
                        "(identify --out; the same robot and parameters; sets theta0)")
    with_cfg(r)

    c = sub.add_parser("config", help="print a scenario's effective configuration (TOML)",
                       description="Print the values a run reads, each marked with its origin "
                                   "(--set, --config, scenario, §5.3 design, robot default, "
                                   "declared default).")
    c.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="a registered scenario (python -m bench list); omitted with --robot-file")
    robot_file(c)
    c.add_argument("--controller", metavar="NAME",
                   help="the configuration as run --controller NAME reads it (default: every "
                        "controller's keys)")
    with_cfg(c)

    b = sub.add_parser("suite", aliases=["bench"],
                       help="run the whole benchmark and write the results folder (make bench)",
                       description="Run the scenarios, sweeps and studies (all, or a selection) "
                                   "and write the report, figures and metrics.")
    b.add_argument("--out", default="results", metavar="DIR",
                   help="results folder; finished runs there are reused (default: results)")
    jobs(b)
    quiet(b)
    b.add_argument("--only", "--chapter", action="append", metavar="CHAPTER", dest="only",
                   help="restrict to a chapter as the scenarios, sweeps and studies declare "
                        "them, e.g. 3, 4, 5 or tar (repeatable; python -m bench list shows the "
                        "chapters; default: all)")
    b.add_argument("--scenario", action="append", metavar="NAME",
                   help="restrict to a scenario or sweep, without the studies (repeatable; "
                        "default: all)")
    b.add_argument("--controller", action="append", metavar="NAME",
                   help="restrict to a controller (repeatable, as run --controller; "
                        "default: all)")
    robot_file(b, "--scenario (its runs alone, no studies)")
    b.add_argument("--mc", type=positive_int, metavar="N",
                   help="episodes of the claims' robustness study (default: those of "
                        "bench/data/robustness.toml; make bench-mc: 200)")

    t = sub.add_parser("tune", help="pick the value of a key minimising J_e (appendix G), "
                                    "or search a controller's gains (--optimize)",
                       description="The J_e table of appendix G over the values of one key, "
                                   "or a seeded search over the gains a controller declares.")
    t.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="a registered scenario (python -m bench list); omitted with --robot-file")
    robot_file(t)
    t.add_argument("--controller", required=True, metavar="NAME", help=CONTROLLER_HELP)
    t.add_argument("--param", metavar="KEY",
                   help="the configuration key of the grid, one the run reads, e.g. lambda "
                        "(App. G; not with --optimize)")
    t.add_argument("--values", nargs="+", metavar="V",
                   help="the grid's values, each a JSON value (10, 2.5, [1, 2]) or a word")
    t.add_argument("--optimize", action="store_true",
                   help="a seeded Optuna (TPE) search over the gains the controller declares "
                        "tunable, stored in DIR/tuning/ and resumed there")
    t.add_argument("--trials", type=int, metavar="N",
                   help=f"--optimize: total budget of trials (default: {DEFAULT_TRIALS})")
    t.add_argument("--seed", type=int, metavar="S",
                   help=f"--optimize: sampler seed (default: {DEFAULT_SEED})")
    t.add_argument("--metric", metavar="NAME",
                   help=f"--optimize: the metric minimised (default: {DEFAULT_METRIC} = Σ eᵀe "
                        "over the samples at t ≥ 2 s, the source's definition (App. G): "
                        "m² + rad² on the RT robot; a per-coordinate metric, e.g. rms_error, "
                        "is scored by its geometric mean over the coordinates, whose optimum "
                        "does not depend on their units)")
    t.add_argument("--json", action="store_true", help="print the result as one JSON object")
    jobs(t)
    quiet(t)
    t.add_argument("--out", default="results", metavar="DIR",
                   help="results folder; the runs are cached there (default: results)")
    with_cfg(t)

    mc = sub.add_parser("mc", help="a Monte Carlo study: paired episodes under perturbations",
                        description="Episodes with random perturbations, every controller on "
                                    "the same draws; each option may also come from the [mc] "
                                    "table of --config (flags win).")
    mc.add_argument("scenario", nargs="?", metavar="SCENARIO",
                    help="a registered scenario (or [mc] scenario of --config)")
    mc.add_argument("--controller", action="append", metavar="NAME",
                    help="a controller (repeatable; all run on the same draws; as run "
                         "--controller)")
    mc.add_argument("--episodes", type=positive_int, metavar="N",
                    help="episodes of the study, 0 ... N-1 (or [mc] episodes)")
    mc.add_argument("--seed", type=int, metavar="S",
                    help="study seed; episode i draws from (seed, i) alone (default: 0)")
    mc.add_argument("--perturb", action="append", metavar="KEY=DIST",
                    help="a perturbed key, DIST one of uniform:X (relative ±X), normal:S "
                         "(relative σ), abs-uniform:LO:HI (absolute), choice:[a,b] "
                         "(repeatable; default: none)")
    mc.add_argument("--scheduler", metavar="SPEC",
                    help="where episodes run: processes | threads | serial | dask-local | "
                         "tcp://HOST:PORT (default: processes; docs/cluster.md)")
    mc.add_argument("--jobs", type=positive_int, metavar="N",
                    help="local workers (default: 1)")
    mc.add_argument("--out", metavar="DIR",
                    help="the study's folder (or [mc] out); a rerun computes only the "
                         "missing episodes")
    mc.add_argument("--metric", action="append", metavar="NAME",
                    help="a metric summarised per coordinate (all its columns, e.g. "
                         "rms_effort) or one column (rms_error_after_1s[r]); repeatable; "
                         "default: rms_error_after_1s; one that sums units (J_e on the RT "
                         "robot) is refused")
    mc.add_argument("--json", action="store_true", help="print summary.json")
    mc.add_argument("--quiet", action="store_true",
                    help="no progress (default: a bar on a terminal, a line every few "
                         "seconds in a log)")
    robot_file(mc)
    with_cfg(mc)

    pf = sub.add_parser("perf", help="harness vs bare MuJoCo + Pinocchio floor",
                        description="Time episodes of the harness against a bare MuJoCo + "
                                    "Pinocchio loop of the same work.")
    pf.add_argument("--repeat", type=int, default=5, metavar="N",
                    help="timings of each episode; the best counts (default: 5)")

    v = sub.add_parser("video", help="render an MP4 off-screen (EGL)",
                       description="Render a run of a scenario to an MP4 (headless, EGL).")
    v.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="a registered scenario (python -m bench list); omitted with --robot-file")
    robot_file(v)
    v.add_argument("--controller", required=True, metavar="NAME", help=CONTROLLER_HELP)
    v.add_argument("--compare", metavar="NAME",
                   help="a second controller, side by side (as --controller)")
    v.add_argument("--out", metavar="FILE.mp4",
                   help="output file (default: results/videos/SCENARIO__CONTROLLER.mp4)")
    v.add_argument("--width", type=int, default=640, metavar="PX",
                   help="frame width [pixels] (default: 640)")
    v.add_argument("--height", type=int, default=480, metavar="PX",
                   help="frame height [pixels] (default: 480)")
    v.add_argument("--shadows", action="store_true", help="draw shadows (default: off)")
    v.add_argument("--fps", type=int, default=30, metavar="N",
                   help="frames per second of the video [1/s] (default: 30)")
    quiet(v)
    with_cfg(v)

    s = sub.add_parser("show", help="plot one stored run (.npz)",
                       description="Plot the errors and estimates of a stored run to a PNG.")
    s.add_argument("run", metavar="RUN.npz",
                   help="a stored run (run --save, or results/runs/ of suite)")
    s.add_argument("--out", metavar="FILE.png",
                   help="output file (default: RUN_show.png beside the run)")
    cp = sub.add_parser("compare", help="overlay two stored runs of one robot",
                        description="Overlay the errors and estimates of two stored runs of one "
                                    "robot: one colour per run, one legend.")
    cp.add_argument("run", metavar="A.npz", help="the first stored run")
    cp.add_argument("other", metavar="B.npz", help="the second stored run (the same robot)")
    cp.add_argument("--out", metavar="FILE.png",
                    help="output file (default: A_show.png beside the first run)")
    from bench.cli.identify import add_parsers
    from bench.cli.leaderboard import add_parser as add_leaderboard

    add_parsers(sub, positive_int)
    add_leaderboard(sub, positive_int)
    return p
