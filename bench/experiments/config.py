"""Run configuration: run-level keys, and keys owned by the part of the run that reads them.

A run is described by one flat mapping of keys (scenario defaults, then a TOML file, then
``--set`` overrides). Two kinds of key:

- **run-level** keys (:data:`RUN`): timing, duration, which robot, variant, trajectory and
  observer, initial estimates, the §5.3 gain design, divergence bound, seed;
- **owned** keys ``owner.key``: each controller, robot and sensing part declares its own
  parameters (a :class:`~benchcore.params.Params` dataclass next to its code) and owns
  their names: ``kelly.lambda``, ``slotine_li.Lambda``, ``xy_table.weight_ee``,
  ``kalman.q``, ``encoder.counts``. In TOML they are tables (``[kelly]``) or dotted keys.
  The plant's parameters ``plant.mass`` ... (:data:`PLANT`) are read by every run; the
  robot decides which apply and fills their nominal lists (:mod:`bench.experiments.resolve`).

**Short aliases** (documented in the README, kept for scripts): a controller's or a robot's
key without the owner (``lambda``, ``kv``, ``gamma_inv``, ``units``, ...) means that key of
the run's controller or robot; the observer keys keep their old names (``kalman_gain`` =
``kalman.gain``, ``diff_cutoff`` = ``filtered_difference.cutoff``, ``encoder_counts`` =
``encoder.counts``, ...).

A key that the user sets must be read by the run: a key of an owner that is not in the run
is an error naming where it applies (a key set to its default asks for nothing and is
accepted). Keys a *scenario* sets for every controller are kept only for the controllers
that read them. The layers are merged by :func:`bench.experiments.merge.merge` and resolved
into the run's typed specification by :func:`bench.experiments.resolve.resolve`
(:class:`~bench.experiments.spec.RunSpec`: every key the run reads, with its value or
default, and nothing else).
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from bench.errors import ConfigError, UnknownNameError
from bench.robots.perturbation import PlantParams
from bench.sim.kalman import KalmanParams
from bench.sim.observers import FilteredDifferenceParams
from bench.sim.sensing import EncoderParams
from benchcore.params import Params, Spec

#: the run-level keys
RUN: dict[str, Spec] = {
    "robot": Spec("str", "rt_robot", doc="robot"),
    "variant": Spec("str", None, doc="plant variant (None: the robot's first)"),
    "trajectory": Spec("str", None, doc="desired trajectory (None: the robot's first)"),
    "duration": Spec("float", 3.0, "s", "episode length", 0.01, 600.0),
    "physics_dt": Spec("float", 0.001, "s", "physics time step", 1e-6, 0.01),
    "integrator": Spec("str", None, doc="MuJoCo's integrator (None: the scene file's; "
                       "docs/convergence.md)", choices=("euler", "rk4", "implicit",
                                                        "implicitfast")),
    "control_period": Spec("float", 0.008, "s", "controller sampling period", 1e-6, 0.1),
    "observer": Spec("str", "ideal", doc="state observer",
                     choices=("ideal", "kalman", "filtered_difference")),
    "acceleration": Spec("str", "engine", doc="source of q̈ for laws that use it",
                         choices=("engine", "observer", "none")),
    "input_delay": Spec("int", 0, "samples", "control samples between sampling and applying u",
                        0, 10),
    "theta0_fraction": Spec("float", 0.0, doc="initial estimates / nominal values (a number, "
                            "or one per parameter)", lo=0.0, hi=10.0, shape="param"),
    "theta0": Spec("float", None, "model units", "initial estimates θ̂(0), absolute, one per "
                   "parameter in the report's order (None: theta0_fraction × nominal θ)",
                   lo=-1e6, hi=1e6, shape="param"),
    "adapt": Spec("bool", True, doc="adaptation on"),
    "omega0": Spec("float", None, "rad/s", "§5.3 design: eigenfrequency ω0 per axis", 1e-3,
                   1e4, shape="axis"),
    "beta": Spec("float", None, doc="§5.3 design: damping β per axis (None: 1)", lo=1e-3,
                 hi=10.0, shape="axis"),
    "divergence_bound": Spec("float", None, "m or rad",
                             "|error| that ends a run (None: the robot's)", 1e-9, 1e9),
    "seed": Spec("int", 0, doc="random seed (encoder noise)", lo=0, hi=2**31 - 1),
    "q0_offset": Spec("float", None, "m or rad", "offset of the plant's initial position from "
                      "the reference's start, per axis (None: none; the sensitivity ensembles "
                      "of docs/convergence.md)", lo=-1e-3, hi=1e-3, shape="axis"),
}
#: the sensing parts, by owner name
SENSING: dict[str, type[Params]] = {
    "encoder": EncoderParams, "kalman": KalmanParams,
    "filtered_difference": FilteredDifferenceParams,
}
#: the plant's parameters (``plant.mass`` ...), read by every run; the robot fills them
#: (:func:`bench.experiments.resolve.resolve`)
PLANT: dict[str, type[Params]] = {"plant": PlantParams}
#: where every configuration key is listed (named by messages about an unknown key)
FULL_LIST = "python -m bench config SCENARIO"
#: owners whose keys have no short alias
NO_ALIAS = (*SENSING, *PLANT)
#: old names of the sensing keys
SENSING_ALIASES = {
    "kalman_gain": "kalman.gain", "kalman_bd": "kalman.bd", "kalman_q": "kalman.q",
    "kalman_r": "kalman.r", "diff_cutoff": "filtered_difference.cutoff",
    "encoder_counts": "encoder.counts", "encoder_noise": "encoder.noise",
}


# --- the owners ----------------------------------------------------------------------------------
def controller_params() -> dict[str, type[Params]]:
    """Each registered controller's parameter class."""
    import controllers

    return {n: c.Params for n, c in controllers.CONTROLLERS.items()}


def robot_params() -> dict[str, type[Params]]:
    """Each registered robot's parameter class."""
    from bench.robots import ROBOTS

    return {n: r.Params for n, r in ROBOTS.items()}


def owners() -> dict[str, type[Params]]:
    """Every owner of keys: controllers, robots, sensing parts, the plant."""
    return {**controller_params(), **robot_params(), **SENSING, **PLANT}


def all_keys() -> list[str]:
    """Every valid key name (run-level, owned, aliases), for messages."""
    names = set(RUN) | set(SENSING_ALIASES)
    for owner, cls in owners().items():
        for k in cls.specs():
            names.add(f"{owner}.{k}")
            if owner not in NO_ALIAS:  # a controller's or robot's key also stands alone
                names.add(k)
    return sorted(names)


def spec_of(key: str) -> Spec:
    """The declaration of any key (run-level, ``owner.key`` or alias).

    Raises:
        UnknownNameError: no such key.
    """
    if key in RUN:
        return RUN[key]
    key = SENSING_ALIASES.get(key, key)
    own = owners()
    if "." in key:
        owner, sub = key.split(".", 1)
        if owner not in own:
            raise unknown_key(key)
        specs = own[owner].specs()
        if sub not in specs:
            raise UnknownNameError(f"key of {owner}", sub, specs)
        return specs[sub]
    for owner, cls in own.items():  # a short alias: a controller's or a robot's own key
        if owner not in NO_ALIAS and key in cls.specs():
            return cls.specs()[key]
    raise unknown_key(key)


def unknown_key(key: str) -> UnknownNameError:
    """The error of an unknown key: its close matches and where every key is listed (not the
    ~150 keys themselves); a ``file_<stem>.*`` key of no loaded file says how to load it."""
    hint = ""
    if key.startswith("file_") and "." in key:
        stem = key.split(".", 1)[0].removeprefix("file_")
        hint = (f"the keys of a model file's robot exist once the file is loaded: "
                f"--robot-file {stem}.xml (or .urdf), or robot_file in --config")
    return UnknownNameError("configuration key", key, all_keys(),
                            full_list=FULL_LIST, hint=hint)


def toml_value(v: Any) -> str:
    """A configuration value as TOML: JSON's numbers, strings, booleans and lists, a mapping
    as an inline table (``{"j1" = 0.5}``)."""
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}"
                               for k, x in v.items()) + "}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return json.dumps(v)


def plain(v: Any) -> Any:
    """A checked value as the configuration holds it (a tuple as a list)."""
    return list(v) if isinstance(v, tuple) else v


# --- parsing ---------------------------------------------------------------------------------------
def parse_value(text: str) -> Any:
    """Parse a ``--set`` value: JSON (numbers, lists, true/false, null) else a bare string.

    JSON's extensions ``NaN`` and ``Infinity`` parse as numbers and are then refused by the
    range check; ``1e309`` overflows to infinity and is refused the same way.
    """
    try:
        return json.loads(text)
    except (json.JSONDecodeError, RecursionError):
        return text
    except ValueError:  # an integer of more digits than Python converts: beyond any range
        return math.inf


def parse_sets(items: Iterable[str]) -> dict[str, Any]:
    """Parse ``KEY=VALUE`` strings (``--set``) into a dictionary (keys and values checked).

    A key given twice (also as an alias and its full name) is refused: a later value must not
    hide an invalid earlier one.
    """
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        k = k.strip()
        value = spec_of(k).check(k, parse_value(v.strip()))
        if k in out or SENSING_ALIASES.get(k, k) in {SENSING_ALIASES.get(x, x) for x in out}:
            raise ConfigError(f"--set {k} given twice; give each key once")
        out[k] = plain(value)
    return out


def load_toml(path: str | Path, ignore: tuple[str, ...] = ()) -> dict[str, Any]:
    """Read a configuration file: run-level keys, and owners' keys as tables or dotted keys.

    Raises:
        ConfigError: the file is missing, a folder, unreadable, not UTF-8, not valid TOML
            (syntax error, duplicate key), or holds unknown keys or bad values.
    """
    p = Path(path)
    if str(path).strip() == "":
        raise ConfigError("--config: empty path")
    if p.is_dir():
        raise ConfigError(f"configuration file {p} is a folder, not a file")
    if not p.exists():
        raise ConfigError(f"configuration file {p} does not exist")
    if not p.is_file():  # a FIFO or a device: reading it would block or never end
        raise ConfigError(f"configuration file {p} is not a regular file (a FIFO, socket or "
                          f"device); give a TOML file")
    try:
        data = tomllib.loads(p.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ConfigError(f"configuration file {p}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"configuration file {p} is not UTF-8 text (TOML)") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"configuration file {p} is not valid TOML: {exc}") from None
    except (ValueError, RecursionError) as exc:  # a 5000-digit integer, arrays nested 3000 deep
        raise ConfigError(f"configuration file {p} cannot be read as TOML: "
                          f"{type(exc).__name__}: {str(exc)[:80]}") from None
    flat: dict[str, Any] = {}
    for k, v in data.items():
        if k in ignore:  # a key the caller reads itself (the CLI's robot_file)
            continue
        items = ({f"{k}.{sk}": sv for sk, sv in v.items()} if isinstance(v, dict) else {k: v})
        for fk, fv in items.items():
            if isinstance(fv, dict) and not _takes_mapping(fk):
                raise ConfigError(f"configuration file {p}: '{fk}' is a table; an owner's "
                                  f"keys are one level deep")
            try:
                spec_of(fk).check(fk, fv)
            except ConfigError as exc:
                raise ConfigError(f"{exc} (in {p})") from None
            flat[fk] = fv
    return flat


def _takes_mapping(key: str) -> bool:
    """Whether a key's value may be a table (a value by name, e.g. ``<arm>.q0``)."""
    try:
        return spec_of(key).shape == "named"
    except ConfigError:
        return False


def to_toml(cfg: Mapping[str, Any]) -> str:
    """Render a configuration as TOML: run-level keys, then one table per owner.

    Keys with value ``None`` (the documented default decides) are commented out.
    """

    def line(name: str, spec: Spec, v: Any) -> str:
        doc = spec.describe()
        if v is None:
            return f"# {name} = (unset)  # {doc}"
        return f"{name} = {toml_value(v)}  # {doc}"

    lines = [line(k, RUN[k], v) for k, v in cfg.items() if k in RUN]
    own = owners()
    sections: dict[str, list[str]] = {}
    for k, v in cfg.items():
        if "." in k:
            owner, sub = k.split(".", 1)
            sections.setdefault(owner, []).append(line(sub, own[owner].specs()[sub], v))
    for owner, body in sections.items():
        lines += ["", f"[{owner}]", *body]
    return "\n".join(lines) + "\n"
