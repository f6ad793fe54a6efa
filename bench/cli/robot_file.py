"""``run --robot-file PATH``: a user's arm from its model file alone, no code.

The file (MJCF or URDF with hinge/slide joints) becomes a robot
(:func:`bench.robots.arm.from_file.arm_robot`: torque actuators added, the controller's model
with its base parameters from the same file, checked against MuJoCo) and a scenario of the same
name: 5 s of the arm's exciting trajectory, physics and control at 1 ms, the §5.3 gains with
ω0 = 2π·2 rad/s and β = 1 for every controller, estimates starting at the file's values.
``--set`` changes any of it (``file_<stem>.payload=2`` or its short form ``payload=2``,
``control_period=0.008``, ...).
In a ``--config`` file the path is the top-level key ``robot_file``. Every command that runs a
scenario takes the file in its place (``run``, ``config``, ``tune``, ``video``, ``mc``,
``suite``: :func:`apply_robot_file`). A URDF runs as its makers ship it (:mod:`bench.robots.arm.urdf`:
``package://`` meshes through ``--package-path``, ``ROS_PACKAGE_PATH`` and installed
description packages; what the preparation changed is one line each on stderr, and in
``run --json`` as ``model_notes``: :data:`MODEL_NOTES`). What the
engines print while loading it (MuJoCo's compiler warnings, Pinocchio's messages) is kept for
the run's record (:data:`ENGINE_LOG`, ``run --json``: ``engine_warnings``), with one line on
stderr saying how much there was.
"""

from __future__ import annotations

import math
import re
import sys
from argparse import Namespace
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from bench.cli.engine_log import engine_note, engine_output
from bench.errors import ConfigError
from bench.paths import input_file

#: the engines' output while each model file's robot was loaded, by its scenario
#: (:mod:`bench.cli.engine_log`; ``run --json`` carries it as ``engine_warnings``)
ENGINE_LOG: dict[str, list[str]] = {}
#: what the preparation of each model file changed (a dropped collision mesh, a merged
#: inertia, locked joints: :attr:`~bench.robots.arm.urdf.PreparedURDF.notes`), by its scenario;
#: ``run --json`` carries it as ``model_notes``
MODEL_NOTES: dict[str, list[str]] = {}


def robot_name(path: Path) -> str:
    """The registry name of a model file's robot: ``file_<stem>``."""
    stem = re.sub(r"[^a-z0-9]+", "_", path.stem.lower()).strip("_") or "arm"
    return f"file_{stem}"


def scenario_for_file(path: str | Path, package_path: Iterable[str] = (),
                      overrides: Mapping[str, Any] | None = None) -> str:
    """Register (once per process) the robot and scenario of a model file; the scenario's name.

    Args:
        path: the MJCF or URDF file.
        package_path: folders to search for a URDF's ``package://`` packages.
        overrides: the run's keys; a ``robot`` other than the file's is refused (the run
            would simulate that robot under the file's scenario name).

    Raises:
        ConfigError: the path is not a readable regular file, the model fails the checks,
            or ``robot`` names another robot.
    """
    from bench.experiments.scenarios import SCENARIOS, scenario
    from bench.robots import ROBOTS
    from bench.robots.arm.from_file import arm_robot
    from bench.robots.arm.packages import add_package_path

    p = input_file(path, "--robot-file").resolve()
    if p.suffix.lower() not in (".xml", ".urdf", ".mjcf"):
        raise ConfigError(f"--robot-file: {p} must be an MJCF (.xml) or URDF (.urdf) file")
    name = robot_name(p)
    other = (overrides or {}).get("robot", name)
    if other != name:
        raise ConfigError(f"--robot-file {p.name} is robot {name}; robot={other!r} would "
                          f"simulate another robot under its name: drop robot= or the file")
    known = ROBOTS.get(name)
    if known is not None and Path(getattr(known, "model_file", "")).resolve() != p:
        raise ConfigError(f"--robot-file: robot {name} is already another file "
                          f"({getattr(known, 'model_file', '?')}); rename one of them")
    sc = name.replace("_", "-")
    if known is None:
        add_package_path(package_path)
        engine: list[str] = []
        with engine_output(engine):  # the engines' own prints: the run's record, not here
            prep = arm_robot(name, p).prepared()
        ENGINE_LOG[sc] = engine
        MODEL_NOTES[sc] = list(prep.notes) if prep is not None else []
        for note in MODEL_NOTES[sc]:
            print(note, file=sys.stderr)
        if engine:
            print(engine_note(p.name, engine), file=sys.stderr)
    if sc not in SCENARIOS:
        scenario(sc, f"user file {p.name}", (), f"the arm of {p.name}: exciting trajectory",
                 chapter="user", robot=name, duration=5.0, physics_dt=0.001,
                 control_period=0.001, omega0=2.0 * math.pi * 2.0, beta=1.0,
                 theta0_fraction=1.0)
    return sc


#: the commands whose SCENARIO a model file may replace; ``suite``'s is a list (``--scenario``)
SINGLE, MANY = ("run", "config", "tune", "video", "mc"), ("suite", "bench")
#: the schedulers whose workers are forks of this process (they know the file's robot)
LOCAL_SCHEDULERS = (None, "processes", "threads", "serial")


def apply_robot_file(args: Namespace) -> None:
    """Register the model file a command names (``--robot-file``, else ``robot_file`` of its
    ``--config``) and put its scenario in place of SCENARIO, before any key is read: the
    file's robot owns keys (``file_<stem>.payload``, ...) that exist from then on.

    Raises:
        ConfigError: a SCENARIO and a file both given, or neither where one is needed; a
            Dask scheduler with a file (its workers are other processes that do not know the
            file's robot); a bad file.
    """
    from bench.cli.options import config_robot_file

    if args.cmd not in SINGLE + MANY:
        return
    path = args.robot_file or config_robot_file(args)
    if path is None:
        if args.cmd in ("run", "config", "tune", "video") and args.scenario is None:
            raise ConfigError("give a SCENARIO (see `list`) or --robot-file PATH")
        return
    if args.scenario:  # None, or suite's empty list
        what = "--scenario" if args.cmd in MANY else "a SCENARIO"
        raise ConfigError(f"give {what} or --robot-file, not both")
    if args.cmd == "mc" and args.scheduler not in LOCAL_SCHEDULERS:
        raise ConfigError(f"--robot-file runs on --scheduler processes, threads or serial, not "
                          f"{args.scheduler}: that scheduler's workers do not know the file's "
                          f"robot")
    if args.cmd == "video":  # MUJOCO_GL is set before the file's robot imports MuJoCo
        from bench.video.egl import ensure_egl

        ensure_egl()
    from bench.experiments.config import parse_value

    robots = [parse_value(item.split("=", 1)[1].strip()) for item in (getattr(args, "set", None) or [])
              if "=" in item and item.split("=", 1)[0].strip() == "robot"]
    sc = scenario_for_file(path, args.package_path or (), {"robot": robots[-1]} if robots else None)
    args.scenario = [sc] if args.cmd in MANY else sc
