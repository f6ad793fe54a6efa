"""``python -m bench config SCENARIO``: the values a run reads, each with where it comes from.

The run's specification is resolved exactly as a run resolves it
(:meth:`bench.experiments.scenarios.Scenario.effective`: the scenario's keys, its
per-controller keys, ``--config``, ``--set``, then what the robot and the §5.3 design decide,
:func:`bench.experiments.resolve.resolve`), and printed as TOML a run can read back
(``--config``); for one controller (``--controller``) a comment line first says what the
specification decided beyond the keys (its initial estimates :math:`\\hat\\theta(0)`). Each value
is marked with its origin:

- ``--set`` / ``--config``: the user's;
- ``scenario``: the scenario sets it;
- ``§5.3 design``: a gain designed from ``omega0``/``beta`` (eqs. 5.3–5.6);
- ``robot default``: the robot decides it (a key declared ``None``: the robot's variant,
  trajectory, Γ⁻¹, divergence bound) or it is a key of the robot's own with its declared
  default;
- ``controller default``, ``<owner> default`` (observer, encoder, plant) and ``default``
  (run-level keys): the declared default.

A value left ``None`` (``(unset)``) is read as such: its description says what ``None`` means.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from bench.experiments.config import RUN, SENSING_ALIASES, owners, toml_value
from bench.experiments.design import DESIGNED
from bench.experiments.scenarios import Scenario
from bench.experiments.spec import RunSpec

#: the origin marks
SET, FILE, SCENARIO, DESIGN, ROBOT = "--set", "--config", "scenario", "§5.3 design", "robot default"


def named(keys: Sequence[str], cfg: Mapping[str, Any], controllers: Sequence[str]) -> set[str]:
    """The keys of ``cfg`` that configuration keys name (as the resolution reads them: a
    short key means the run's controllers' key, else its robot's)."""
    out: set[str] = set()
    for key in keys:
        k = SENSING_ALIASES.get(key, key)
        if k in cfg:
            out.add(k)
            continue
        hits = {f"{c}.{k}" for c in controllers if f"{c}.{k}" in cfg}
        out |= hits or ({f"{cfg['robot']}.{k}"} & set(cfg))
    return out


def origins(sc: Scenario, cfg: RunSpec, file_keys: Sequence[str],
            set_keys: Sequence[str]) -> dict[str, str]:
    """The origin of every value of a resolved configuration (see the module docstring).

    Args:
        sc: the scenario resolved.
        cfg: its specification (for ``cfg.controller``, or for every controller).
        file_keys, set_keys: the keys the user gave in ``--config`` and with ``--set``.
    """
    import controllers

    laws = [cfg.controller] if cfg.controller is not None else list(controllers.CONTROLLERS)
    scenario_keys = list(sc.config)
    for c, keys in sc.by_controller.items():
        if cfg.controller == c:
            scenario_keys += list(keys)
        elif cfg.controller is None:
            scenario_keys += [f"{c}.{k}" for k in keys if k not in RUN]
    user: dict[str, str] = {}
    for mark, given in ((FILE, file_keys), (SET, set_keys)):
        user.update(dict.fromkeys(named(given, cfg, laws), mark))
    from_scenario = named(scenario_keys, cfg, laws)
    designed = DESIGNED if cfg.get("omega0") is not None else frozenset()
    own = owners()
    out: dict[str, str] = {}
    for k in cfg:
        owner, sub = k.split(".", 1) if "." in k else ("", k)
        spec = own[owner].specs()[sub] if owner else RUN[k]
        if k in user:
            out[k] = user[k]
        elif owner in laws and sub in designed:  # the design replaces a scenario's gains
            out[k] = DESIGN
        elif k in from_scenario:
            out[k] = SCENARIO
        elif (spec.default is None and cfg[k] is not None) or owner == cfg["robot"]:
            out[k] = ROBOT
        elif owner in controllers.CONTROLLERS:
            out[k] = "controller default"
        else:
            out[k] = f"{owner} default" if owner else "default"
    return out


def _line(name: str, value: Any, origin: str, doc: str) -> str:
    if value is None:
        return f"# {name} = (unset)  # [{origin}] {doc}"
    return f"{name} = {toml_value(value)}  # [{origin}] {doc}"


def config_toml(sc: Scenario, cfg: RunSpec, file_keys: Sequence[str] = (),
                set_keys: Sequence[str] = ()) -> str:
    """The configuration as TOML, run-level keys first, then one table per owner; each line
    ends with ``# [origin] description [unit]``."""
    marks = origins(sc, cfg, file_keys, set_keys)
    own = owners()
    lines = [_line(k, v, marks[k], RUN[k].describe()) for k, v in cfg.items() if k in RUN]
    sections: dict[str, list[str]] = {}
    for k, v in cfg.items():
        if "." in k:
            owner, sub = k.split(".", 1)
            sections.setdefault(owner, []).append(
                _line(sub, v, marks[k], own[owner].specs()[sub].describe()))
    for owner, body in sections.items():
        lines += ["", f"[{owner}]", *body]
    return "\n".join(lines) + "\n"


def decided(spec: RunSpec) -> str:
    """What the specification of one controller's run decided beyond its keys, as a comment
    line: the initial estimates θ̂(0) (from ``theta0``, ``theta0_fraction`` or the law's fixed
    fraction, times the robot's nominal θ)."""
    law = spec.law()
    theta0 = json.dumps([float(x) for x in law.theta0])
    return f"# decided: initial estimates θ̂(0) of {law.name} = {theta0} [model units]"


def start_pose(spec: RunSpec) -> str | None:
    """An arm's start pose as a comment line, by joint (``<arm>.q0`` given, or the default
    rule: 0 inside the limits, else mid-range); None for a robot without one."""
    from bench.robots import get_robot

    if not hasattr(get_robot(spec["robot"]), "start_pose"):
        return None
    robot: Any = spec.robot.built  # <arm>.joints / <arm>.q0 applied
    q0 = ", ".join(f"{j} = {v:.6g}"
                   for j, v in zip(robot.info.joints, robot.start_pose(), strict=True))
    return f"# start pose q0 [rad, m]: {q0}"


def config_command(args: Any) -> int:
    """Print a scenario's effective configuration (``--controller``: that run's)."""
    import controllers
    from bench.cli.options import override_layers
    from bench.experiments.scenarios import get_scenario

    sc = get_scenario(args.scenario)
    of = ""
    if args.controller is not None:
        controllers.get(args.controller)
        of = f", controller {args.controller}"
    file_layer, sets = override_layers(args)
    # the whole text first: nothing reaches stdout before an error
    cfg = sc.effective({**file_layer, **sets}, args.controller)
    if args.controller is not None:  # refuse what run would refuse: build it, don't run it
        from bench.experiments.episode import check_buildable

        check_buildable(cfg, args.controller)
        head_extra = [decided(cfg)]
    else:
        head_extra = []
    pose = start_pose(cfg)
    if pose is not None:
        head_extra.append(pose)
    head = [f"# effective configuration of {sc.name} ({sc.section}{of})",
            "# each value: [origin] description [unit]; origin is --set, --config, scenario, "
            "§5.3 design, robot default or a declared default"]
    if args.controller is None and sc.by_controller:
        per = "; ".join(f"{c}: " + ", ".join(f"{k} = {json.dumps(v)}" for k, v in keys.items())
                        for c, keys in sc.by_controller.items())
        head.append(f"# this scenario also sets per controller ({per}); "
                    "config --controller NAME shows one run")
    head += head_extra
    print("\n".join(head) + "\n" + config_toml(sc, cfg, list(file_layer), list(sets)), end="")
    return 0
