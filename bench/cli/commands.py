"""What each command of the command line does (``cmd_<command>``, :data:`COMMANDS`); the
bigger ones live in their own modules (:mod:`bench.cli.config_view`, :mod:`bench.cli.tune`,
:mod:`bench.cli.mc`, :mod:`bench.cli.video`, :mod:`bench.cli.show`, :mod:`bench.cli.listing`).
Each takes the parsed arguments (:func:`bench.cli.parser.build_parser`), the controllers'
names and a ``--robot-file``'s scenario already resolved (:func:`bench.cli.main.main`), and
returns the exit status.
"""

from __future__ import annotations

import argparse
from typing import Any

from bench.cli.options import config_overrides
from bench.errors import ConfigError
from benchcore.jsonio import dumps_strict


def cmd_list(args: argparse.Namespace) -> int:
    from bench.cli.listing import list_command

    return list_command(args)


def cmd_run(args: argparse.Namespace) -> int:
    import controllers
    from bench.evaluation.metrics import compute
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario
    from bench.paths import output_file
    from bench.results.npz import save_episode

    overrides = config_overrides(args)  # a model file's robot is registered by now (main)
    sc = get_scenario(args.scenario)
    controllers.get(args.controller)
    cfg = sc.effective(overrides, args.controller)
    if args.theta0_from is not None:  # an identification's estimate as θ̂(0) (absolute)
        from bench.cli.identify import theta0_from

        if "theta0" in overrides:
            raise ConfigError("give --theta0-from or theta0, not both")
        overrides["theta0"] = theta0_from(args.theta0_from, cfg.robot.name,
                                          tuple(cfg.robot.built.model().theta_names))
        cfg = sc.effective(overrides, args.controller)
    save = None if args.save is None else output_file(args.save, "--save", (".npz",))
    ep = run_episode(cfg, args.controller)
    met = compute(ep, sc.name)
    out = met.to_dict()
    from bench.cli.robot_file import ENGINE_LOG, MODEL_NOTES

    if sc.name in ENGINE_LOG:  # a model file's run: what the engines said loading it
        out["engine_warnings"] = list(ENGINE_LOG[sc.name])
    if sc.name in MODEL_NOTES:  # and what its preparation changed (a dropped mesh, ...)
        out["model_notes"] = list(MODEL_NOTES[sc.name])
    if save is not None:
        save_episode(save, ep)
        out["saved"] = str(save)
    if args.json:
        print(dumps_strict(out))
    else:
        from bench.reporting.text import metrics_table

        print(metrics_table([out]))
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    from bench.cli.config_view import config_command

    return config_command(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from bench.paths import output_dir
    from bench.pipeline.suite import run_suite

    if not args.out.strip():  # run_suite checks the folder too (after the names); never "."
        output_dir(args.out, "--out")
    extra: dict[str, Any] = {}
    if args.scenario:
        extra["scenarios"] = args.scenario
    if args.controller:
        extra["controllers"] = args.controller
    if args.mc is not None:
        extra["mc"] = args.mc
    return run_suite(out=args.out, jobs=args.jobs, quiet=args.quiet, only=args.only, **extra)


def cmd_tune(args: argparse.Namespace) -> int:
    from bench.cli.tune import tune_command

    return tune_command(args)


def cmd_perf(args: argparse.Namespace) -> int:
    from bench.perf import perf_command

    return perf_command(args)


def cmd_video(args: argparse.Namespace) -> int:
    from bench.cli.video import video_command

    return video_command(args)


def cmd_show(args: argparse.Namespace) -> int:
    from bench.cli.show import show_command

    return show_command(args)


def cmd_mc(args: argparse.Namespace) -> int:
    from bench.cli.mc import mc_command

    return mc_command(args)


def _identify(name: str, args: argparse.Namespace) -> int:
    """``identify`` / ``excite`` (:mod:`bench.cli.identify`)."""
    from bench.cli import identify

    return int(getattr(identify, name)(args))


def cmd_leaderboard(args: argparse.Namespace) -> int:
    from bench.cli.leaderboard import leaderboard_command

    return leaderboard_command(args)


#: the command's function, by name (``bench`` is the old name of ``suite``)
COMMANDS = {
    "list": cmd_list,
    "run": cmd_run,
    "config": cmd_config,
    "bench": cmd_bench,
    "suite": cmd_bench,
    "tune": cmd_tune,
    "perf": cmd_perf,
    "mc": cmd_mc,
    "video": cmd_video,
    "show": cmd_show,
    "compare": cmd_show,
    "identify": lambda args: _identify("identify_command", args),
    "excite": lambda args: _identify("excite_command", args),
    "leaderboard": cmd_leaderboard,
}
