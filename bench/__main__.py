"""Command line: ``python -m bench {list,run,config,bench,tune,perf,video,show,compare}``.

Bad input (unknown scenario, controller or key; a value out of range) exits with status 2 and
one line on stderr naming it and the valid choices or range.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, NoReturn

from bench.errors import AdaptiveBenchError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, status 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    from bench.config import load_toml, parse_sets

    cfg: dict[str, Any] = {}
    if getattr(args, "config", None):
        cfg.update(load_toml(args.config))
    cfg.update(parse_sets(args.set or []))
    return cfg


def cmd_list(args: argparse.Namespace) -> int:
    import controllers
    from bench.scenarios import SCENARIOS, SWEEPS

    print("scenarios:")
    for sc in SCENARIOS.values():
        figs = f" (Fig. {sc.figures[0]}–{sc.figures[-1]})" if sc.figures else ""
        print(f"  {sc.name:28s} {sc.section}{figs}: {sc.description}")
    print("sweeps:")
    for sw in SWEEPS.values():
        print(f"  {sw.name:28s} {sw.scenario}: {sw.key} in {list(sw.values)}")
    print("controllers:")
    for name, cls in controllers.CONTROLLERS.items():
        doc = (cls.__doc__ or "").strip().splitlines()[0]
        print(f"  {name:28s} {doc}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    import controllers
    from bench.harness import run_episode
    from bench.metrics import compute
    from bench.results import save_episode
    from bench.scenarios import get_scenario

    sc = get_scenario(args.scenario)
    controllers.get(args.controller)
    cfg = sc.effective(_overrides(args), args.controller)
    ep = run_episode(cfg, args.controller)
    met = compute(ep, sc.name)
    out = met.to_dict()
    if args.save:
        from pathlib import Path

        save_episode(Path(args.save), ep)
        out["saved"] = args.save
    if args.json:
        print(json.dumps(out))
    else:
        from bench.report_text import metrics_table

        print(metrics_table([out]))
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    from bench.config import to_toml
    from bench.scenarios import get_scenario

    sc = get_scenario(args.scenario)
    print(f"# effective configuration of {sc.name} ({sc.section})")
    print(to_toml(sc.effective(_overrides(args))), end="")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from bench.suite import run_suite

    return run_suite(out=args.out, jobs=args.jobs, quiet=args.quiet, only=args.only)


def cmd_tune(args: argparse.Namespace) -> int:
    from bench.tune import tune_command

    return tune_command(args)


def cmd_perf(args: argparse.Namespace) -> int:
    from bench.perf import perf_command

    return perf_command(args)


def cmd_video(args: argparse.Namespace) -> int:
    from bench.video_cli import video_command

    return video_command(args)


def cmd_show(args: argparse.Namespace) -> int:
    from bench.plots import show_command

    return show_command(args)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m bench", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    sub.add_parser("list", help="list scenarios, sweeps and controllers")

    def with_cfg(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key")
        sp.add_argument("--config", metavar="FILE.toml", help="configuration file")

    r = sub.add_parser("run", help="run one scenario with one controller")
    r.add_argument("scenario")
    r.add_argument("--controller", required=True)
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--save", metavar="FILE.npz", help="store the time series")
    with_cfg(r)
    c = sub.add_parser("config", help="print a scenario's effective configuration (TOML)")
    c.add_argument("scenario")
    with_cfg(c)
    b = sub.add_parser("bench", help="run the whole benchmark and write results/")
    b.add_argument("--out", default="results")
    b.add_argument("--jobs", type=int, default=1)
    b.add_argument("--quiet", action="store_true")
    b.add_argument("--only", action="append", help="restrict to chapters: 3, 4, 5, tar")
    t = sub.add_parser("tune", help="pick the value of a key minimising J_e (appendix G)")
    t.add_argument("scenario")
    t.add_argument("--controller", required=True)
    t.add_argument("--param", required=True)
    t.add_argument("--values", required=True, nargs="+")
    t.add_argument("--jobs", type=int, default=1)
    t.add_argument("--quiet", action="store_true")
    with_cfg(t)
    pf = sub.add_parser("perf", help="harness vs bare MuJoCo + Pinocchio floor")
    pf.add_argument("--repeat", type=int, default=5)
    v = sub.add_parser("video", help="render an MP4 off-screen (EGL)")
    v.add_argument("scenario")
    v.add_argument("--controller", required=True)
    v.add_argument("--compare")
    v.add_argument("--out")
    v.add_argument("--width", type=int, default=640)
    v.add_argument("--height", type=int, default=480)
    v.add_argument("--shadows", action="store_true")
    v.add_argument("--fps", type=int, default=30)
    v.add_argument("--quiet", action="store_true")
    with_cfg(v)
    s = sub.add_parser("show", help="plot one stored run (.npz)")
    s.add_argument("run")
    s.add_argument("--out")
    cp = sub.add_parser("compare", help="overlay two stored runs")
    cp.add_argument("run")
    cp.add_argument("other")
    cp.add_argument("--out")
    return p


COMMANDS = {
    "list": cmd_list,
    "run": cmd_run,
    "config": cmd_config,
    "bench": cmd_bench,
    "tune": cmd_tune,
    "perf": cmd_perf,
    "video": cmd_video,
    "show": cmd_show,
    "compare": cmd_show,
}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.cmd](args)
    except AdaptiveBenchError as exc:
        sys.stderr.write(f"python -m bench {args.cmd}: error: {exc}\n")
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
