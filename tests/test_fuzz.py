"""Property-based fuzz test of the command line over the whole configuration schema (and, at
the end of the module, of two stores and model files: random damage to a Monte Carlo
``episodes.parquet`` is never reused, random URDF ``<limit>`` text is used or one line).

Every example builds one random invocation and calls ``bench.__main__.main(argv)`` in process
(stdout and stderr captured with ``contextlib.redirect_stdout`` / ``redirect_stderr``; Python
warnings raised during the call are appended to the captured stderr, as a fresh process would
print them)::

    run    SCENARIO --controller NAME [--config FILE.toml] [--set KEY=VALUE ...] --json
    config SCENARIO [--controller NAME] [--config FILE.toml] [--set KEY=VALUE ...]

The schema is read from the code when the test runs (nothing of ``bench`` is imported at
collection): the run-level keys (``bench.experiments.config.RUN``) and every owner's keys
(controllers, robots, sensing parts: ``owner.key``, the short aliases and the old sensing
names), or the flat ``bench.config.SCHEMA`` of the earlier layout; each key with its kind,
default, range, shape (scalar, per axis, per parameter) and choices.

The strategy
------------
- a scenario of the registry (4 in 5 the short RT ones, else an XY one);
- a registered controller;
- 0-4 ``--set`` items: mostly keys of the schema (run-level keys, the run's controller's and
  robot's keys short and as ``owner.key``, sensing keys, any key at all), sometimes an unknown
  or misspelled key, a key given twice, or an item without ``=``; each value rendered as typed
  on the command line (JSON, else a bare word) from one of the categories below;
- 3 examples in 20 also get ``--config FILE.toml`` (written to a temporary folder): random
  entries (values of the same categories in TOML syntax, owners' keys as ``[owner]`` tables or
  dotted keys, TOML datetimes, tables that are no owner), malformed TOML (syntax errors,
  duplicate keys and tables, unterminated strings/arrays, bytes that are not UTF-8, random
  text, arrays nested 3000 deep, a 5000-digit integer), or a path that does not exist or is a
  folder;
- always ``--set duration=D`` with D in [0.01, 0.1] s appended, unless the example sets
  ``duration`` itself; a valid ``duration`` that would make more than 2e5 physics steps or 2e4
  control samples (for the smallest ``physics_dt`` / ``control_period`` anywhere in the
  example) is replaced by a shorter one, so an example runs in milliseconds. Each call also
  has a time limit (``FUZZ_CALL_TIMEOUT``, 30 s): a hang is a failure, not a stuck test.

Categories (tallied per example; one example can be in several; ``valid`` = every item and
every TOML entry valid on its own — the run may still refuse a combination, or a key it does
not read):

==================== ========================================================================
``valid``            in-range numbers and lists, booleans, choice strings, names
``null``             ``null`` (also inside a list)
``bool_for_number``  ``true``/``false`` for a number key (also inside a list)
``number_for_bool``  ``0``, ``1``, ``2``, ``-1``, ``0.5``, ... for a boolean key
``nan_inf``          ``NaN``, ``Infinity``, ``-Infinity``, ``1e309``, ``-1e309``, bare ``nan``
                     / ``inf`` / ``-inf`` (TOML ``nan``, ``inf``)
``out_of_range``     finite numbers just outside or far outside the key's range, 0 and
                     negatives where not allowed, ``1e300``, ``10**30``, ``10**400`` (overflows
                     a float), a 5000-digit integer (beyond Python's int-parsing limit)
``wrong_type_string`` a bare word for a number or boolean key, a string that is not one of a
                     key's choices or a robot's variant/trajectory names, the empty string
``wrong_type_other`` a number or boolean for a string key, a non-integer for an integer key,
                     a list for a scalar key, a TOML datetime
``wrong_list_length`` ``[]`` and lists of the wrong length for per-axis and per-parameter keys
``nested_list``      ``[[1, 2], [3, 4]]``, ``[[1], [2]]``, ``[[]]``, ``[1, [2]]``, 3000 deep
``object``           ``{}``, ``{"a": 1}``, a TOML table that is no owner
``unknown_key``      misspelled / unknown key names and owners, the empty key
``duplicate_key``    one key given twice with ``--set``
``set_syntax``       a ``--set`` item without ``=``
``malformed_toml``   a ``--config`` file that is not (UTF-8) TOML
``missing_file``     a ``--config`` path that does not exist or is a folder
``bad_combination``  (derived) a variant or trajectory of another robot, a control period that
                     is not a whole multiple of the physics step
==================== ========================================================================

The property
------------
``run``: no uncaught exception, no "Traceback"; exit status 0 or 2, never 1 or anything else.

- exit 0: stdout is exactly one JSON object that a strict parser accepts (``NaN``,
  ``Infinity`` and duplicate names rejected); ``diverged`` is a boolean; if it is true,
  ``diverged_at`` is a number >= 0, ``diverged_reason`` a non-empty string, no error metric
  (every key with ``error`` in its name, and ``J_e``) is 0, and they are null or absent —
  except the ``*_until_divergence`` ones the README documents as numbers (still never 0); if
  it is false, every ``rms_error`` and ``max_error`` entry is a finite number >= 0, the other
  error metrics are null or >= 0, and ``diverged_at`` / ``diverged_reason`` null or absent;
- exit 2: nothing on stdout and exactly one non-empty line on stderr;
- input that the schema and the README declare invalid must be refused (exit 2): an unknown
  key, an item without ``=``, a ``--config`` file that is missing or not TOML (or nests
  tables deeper than an owner's), and for the value that takes effect (the last ``--set``,
  else the TOML entry) checked against the spec the key has in the run (for a short alias of
  an owner the run does not have: refused only if every owner's spec refuses it): ``null``
  for a key whose default is not ``null``; NaN/inf or a number out of the key's range; a
  boolean or string for a number key; a non-integer for an integer key; a list for a scalar
  key; an empty, nested or wrong-length list (per axis: 2 values; per parameter: the robot's
  parameter count, 3 or 5 on the RT robot, 4 on the XY-table); an object; a number (other than
  0/1) or a non-boolean word for a boolean key; a non-string, or a string outside the
  choices, for a string key; a robot, variant or trajectory that does not exist (for that
  robot); a control period that is not a whole multiple of the physics step. (Not demanded
  either way: an invalid value hidden by a later ``--set`` of the same key, ``null`` for a
  key whose default is ``null``, 0/1 or yes/no/on/off for a boolean, keys the run does not
  read, combinations of valid values the harness refuses for its own reasons.)

``config`` (same items): the same status rules; exit 0: stdout parses with
:func:`tomllib.loads`; exit 2: one line, empty stdout; it refuses what must be refused; and,
when ``config`` has the ``--controller`` option (it is then called with the example's
controller), it refuses whatever ``run`` refused for the same items.

Each clause raises its own exception type, so Hypothesis reports (and shrinks) every distinct
failing clause separately.

Running it
----------
``FUZZ_EXAMPLES`` (default 200) sets the number of examples (``make fuzz``: 3000);
``CI`` set: derandomised, no example database; ``FUZZ_SURVEY=1``: record violations without
raising, so every example runs (no shrinking) and the tally is the plain count, then fail once
at the end listing them; ``FUZZ_TALLY=FILE.json`` writes the tally. The tally (tried / failed
per category, and per violated clause with its shortest example) is printed at the end of the
module (visible with ``pytest -s``); while Hypothesis shrinks, replayed examples count too.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import math
import os
import shlex
import shutil
import signal
import sys
import tempfile
import tomllib
import traceback
import warnings
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("hypothesis")

from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st
from hypothesis.database import DirectoryBasedExampleDatabase

pytestmark = pytest.mark.fuzz

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", 200))
SURVEY = os.environ.get("FUZZ_SURVEY", "") not in ("", "0")
CI = bool(os.environ.get("CI"))
CALL_TIMEOUT = float(os.environ.get("FUZZ_CALL_TIMEOUT", 30))
MAX_PHYSICS_STEPS = 2e5
MAX_CONTROL_SAMPLES = 2e4
#: per-axis values: one per controlled coordinate (both robots of the sources have 2)
N_AXES = 2
#: per-parameter values (Γ⁻¹): one per estimated parameter (RT: 3, or 5 with friction)
PARAM_LENGTHS = {"rt_robot": (3, 5), "xy_table": (4,)}
#: words a boolean key may (but need not) accept as strings
BOOL_WORDS = ("true", "false", "yes", "no", "on", "off", "1", "0")
CATEGORIES = ("valid", "null", "bool_for_number", "number_for_bool", "nan_inf", "out_of_range",
              "wrong_type_string", "wrong_type_other", "wrong_list_length", "nested_list",
              "object", "unknown_key", "duplicate_key", "set_syntax", "malformed_toml",
              "missing_file", "bad_combination")


# --- the schema, read from the code (imported when the test runs, not when it is collected) -------
@dataclass(frozen=True)
class KeySpec:
    """What the schema declares for one key."""

    kind: str  # "float", "int", "bool", "str"
    default: Any
    lo: float = -math.inf
    hi: float = math.inf
    choices: tuple[str, ...] = ()
    shape: str = "scalar"  # "scalar", "axis" (per axis), "param" (per estimated parameter)


@dataclass
class World:
    """The registries and the configuration schema of the code under test."""

    main: Callable[[list[str]], Any]
    build_parser: Callable[[], Any]
    scenarios: dict[str, dict[str, Any]]  # name -> the keys the scenario sets
    rt_scenarios: list[str]
    xy_scenarios: list[str]
    controllers: list[str]
    robots: dict[str, dict[str, tuple[str, ...]]]  # robot -> {"variant": ..., "trajectory": ...}
    run_keys: dict[str, KeySpec]
    owned: dict[str, dict[str, KeySpec]]  # owner -> key -> spec (empty: a flat schema)
    owner_kind: dict[str, str]  # owner -> "controller", "robot", "sensing"
    aliases: dict[str, str]  # old sensing names -> owner.key

    @functools.cached_property
    def names(self) -> list[str]:
        """Every key name a user can write (run-level, owner.key, short aliases)."""
        out = set(self.run_keys) | set(self.aliases)
        for owner, specs in self.owned.items():
            out |= {f"{owner}.{k}" for k in specs} | set(specs)
        return sorted(out)

    def candidates(self, name: str) -> list[KeySpec] | None:
        """The specs a key name may mean (None: no such key)."""
        if name in self.run_keys:
            return [self.run_keys[name]]
        name = self.aliases.get(name, name)
        if "." in name:
            owner, sub = name.split(".", 1)
            spec = self.owned.get(owner, {}).get(sub)
            return None if spec is None else [spec]
        hits = [specs[name] for specs in self.owned.values() if name in specs]
        return hits or None

    def live(self, name: str, controller: str, robot: str) -> KeySpec | None:
        """The spec a key name means in a run of ``controller`` on ``robot`` (None: several
        or none; then a value is demanded refused only if every candidate refuses it)."""
        if name in self.run_keys:
            return self.run_keys[name]
        name = self.aliases.get(name, name)
        if "." in name:
            c = self.candidates(name)
            return c[0] if c else None
        for owner in (controller, robot):
            if name in self.owned.get(owner, {}):
                return self.owned[owner][name]
        return None

    def spec_for_values(self, name: str, controller: str, robot: str) -> KeySpec | None:
        """The spec whose values to draw for ``name``."""
        s = self.live(name, controller, robot)
        if s is not None:
            return s
        c = self.candidates(name)
        return c[0] if c else None


def _spec(s: Any, **extra: Any) -> KeySpec:
    default = list(s.default) if isinstance(s.default, tuple) else s.default
    args = {"kind": s.kind, "default": default, "lo": s.lo, "hi": s.hi,
            "choices": tuple(getattr(s, "choices", ()) or ()),
            "shape": getattr(s, "shape", "scalar")}
    args.update(extra)
    return KeySpec(**args)


@functools.cache
def world() -> World:
    """Read the registries and the schema: the layout with owners (``bench.experiments``:
    run-level keys plus ``owner.key``) or the flat one (``bench.config.SCHEMA``)."""
    import bench.__main__ as entry
    import controllers

    main = entry.main
    build_parser = getattr(sys.modules[main.__module__], "build_parser", None) or \
        entry.build_parser  # type: ignore[attr-defined]
    try:
        from bench.robots import ROBOTS
        robots = dict(ROBOTS)
    except ImportError:
        robots = {}
    try:
        from bench.experiments import config as cfg
        from bench.experiments.scenarios import SCENARIOS
    except ImportError:
        cfg = None  # type: ignore[assignment]
        from bench.scenarios import SCENARIOS  # type: ignore[no-redef]
    if cfg is not None:
        run = {k: _spec(s) for k, s in cfg.RUN.items()}
        own = cfg.owners()
        # the plant's keys (bench/robots/perturbation.py) have robot- and variant-specific lengths
        # and applicability that this oracle does not model; tests/test_robots_perturbation.py
        # checks their values, lengths and refusals per robot
        owned = {o: {k: _spec(s) for k, s in cls.specs().items()} for o, cls in own.items()
                 if o != "plant"}
        ctrl_owners = set(cfg.controller_params())
        robot_owners = set(cfg.robot_params())
        kinds = {o: "controller" if o in ctrl_owners else "robot" if o in robot_owners
                 else "sensing" for o in owned}
        aliases = dict(cfg.SENSING_ALIASES)
    else:  # the flat schema: every key run-level; "floats" = a scalar or a list
        from bench.config import SCHEMA
        run = {k: _spec(s, kind="float", shape="param" if k == "gamma_inv" else "axis")
               if s.kind == "floats" else _spec(s) for k, s in SCHEMA.items()}
        owned, kinds, aliases = {}, {}, {}
        if not robots:
            from bench.robots import ROBOTS
            robots = dict(ROBOTS)
    robot_names = tuple(sorted(robots))
    run["robot"] = KeySpec("str", run["robot"].default, choices=robot_names)
    default_robot = run["robot"].default
    scen = {n: dict(sc.config) for n, sc in SCENARIOS.items()}
    # shrinking prefers the first: the plainest scenario of each robot
    rt = sorted((n for n, c in scen.items() if c.get("robot", default_robot) == "rt_robot"),
                key=lambda n: (n != "rt-equivalent", n))
    xy = sorted((n for n, c in scen.items() if c.get("robot", default_robot) == "xy_table"),
                key=lambda n: (n != "xy-sim", n))
    first = ("kelly", "slotine_li", "pd", "computed_torque")  # shrinking prefers the first
    ctrls = [c for c in first if c in controllers.CONTROLLERS] + sorted(
        c for c in controllers.CONTROLLERS if c not in first)
    rob = {n: {"variant": tuple(r.variants), "trajectory": tuple(r.trajectories)}
           for n, r in robots.items()}
    return World(main, build_parser, scen, rt, xy or rt, ctrls, rob, run, owned, kinds, aliases)


# --- values ----------------------------------------------------------------------------------------
class _HugeInt:
    """A 5000-digit integer (beyond Python's default limit for parsing integers)."""

    TEXT = "9" * 5000

    def __repr__(self) -> str:
        return "9...9 (5000 digits)"


class _Deep:
    """An array nested 3000 deep."""

    TEXT = "[" * 3000 + "]" * 3000

    def __repr__(self) -> str:
        return "[[[...]]] (3000 deep)"


HUGE, DEEP = _HugeInt(), _Deep()


@dataclass(frozen=True)
class V:
    """One value: its command-line text, what the text means, its category."""

    text: str
    value: Any
    cat: str


def _bare(s: str) -> str:
    """A string as typed after ``KEY=``: bare unless it would parse as JSON."""
    try:
        json.loads(s)
    except ValueError:
        if s == s.strip():
            return s
    return json.dumps(s)


def j(x: Any, cat: str) -> V:
    """A value typed as JSON (strings bare where possible)."""
    if isinstance(x, str):
        return V(_bare(x), x, cat)
    if x is HUGE or x is DEEP:
        return V(x.TEXT, x, cat)
    return V(json.dumps(x), x, cat)


def _is_num(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _valid_numbers(name: str, key: KeySpec) -> st.SearchStrategy[Any]:
    """In-range numbers for a number key (short durations; time steps that often divide)."""
    if name == "duration":
        return st.sampled_from([0.05, 0.01, 0.02, 0.1]) | st.floats(0.01, 0.1)
    if name == "physics_dt":
        return st.sampled_from([0.001, 0.0005, 0.002, 0.0001, 0.004, 0.01, 0.00025, 1e-5, 1e-6]) \
            | st.floats(key.lo, key.hi)
    if name == "control_period":
        return st.sampled_from([0.001, 0.008, 0.002, 0.004, 0.01, 0.016, 0.1, 0.0005, 0.0015,
                                0.003, 0.005, 1e-6]) | st.floats(key.lo, key.hi)
    lo, hi = key.lo, key.hi
    d = key.default
    defaults = [x for x in (d if isinstance(d, list) else [d]) if _is_num(x)]
    if key.kind == "int":
        ilo = int(lo) if math.isfinite(lo) else -(10**6)
        ihi = int(hi) if math.isfinite(hi) else 10**6
        ipts = sorted({ilo, min(ihi, 2**62), *(int(x) for x in defaults)})
        return st.sampled_from(ipts) | st.integers(ilo, min(ihi, ilo + 10**4))
    flo = lo if math.isfinite(lo) else -1e6
    fhi = hi if math.isfinite(hi) else 1e6
    pts = {flo, fhi, *(float(x) for x in defaults), *(x for x in (0.0, 1.0) if flo <= x <= fhi)}
    strategies = [st.sampled_from(sorted(pts)), st.floats(flo, fhi)]
    if flo >= 0 and fhi > 0:  # log-uniform over the positive part
        a = math.log10(max(flo, fhi * 1e-15, 1e-30))
        strategies.append(st.floats(a, math.log10(fhi)).map(lambda e: 10.0**e)
                          .filter(lambda x: flo <= x <= fhi))
    return st.one_of(strategies)


def _out_of_range(key: KeySpec) -> list[Any]:
    lo, hi = key.lo, key.hi
    cands: list[Any] = [math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf), lo - 1,
                        hi * 10 + 1, -1, -1e-300, 0, 0.0, 1e300, -1e300, 10**30, 10**400,
                        -(10**400), 2**63, HUGE]
    out = []
    for x in cands:
        if x is HUGE:
            out.append(x)
            continue
        try:
            f = float(x)
        except OverflowError:
            out.append(x)
            continue
        if math.isfinite(f) and not (lo <= f <= hi):
            out.append(x)
    return out


NAN_INF = [V("NaN", math.nan, "nan_inf"), V("Infinity", math.inf, "nan_inf"),
           V("-Infinity", -math.inf, "nan_inf"), V("1e309", math.inf, "nan_inf"),
           V("-1e309", -math.inf, "nan_inf"), V("nan", "nan", "nan_inf"),
           V("inf", "inf", "nan_inf"), V("-inf", "-inf", "nan_inf")]
WORDS = ["abc", "fast", "1,5", "3 m", "", "0.5.1", "None", "undefined", "½", "1_000x"]
OBJECTS = [j({}, "object"), j({"a": 1}, "object")]


def _good_lengths(key: KeySpec) -> list[int]:
    return [N_AXES] if key.shape == "axis" else sorted({n for v in PARAM_LENGTHS.values()
                                                        for n in v})


@st.composite
def values_for(draw: Any, name: str, key: KeySpec) -> V:
    """A value for key ``name``: a category first (valid 4 times as likely as each invalid
    one), then a value of it."""
    w = world()
    kind = key.kind
    listy = key.shape in ("axis", "param")
    by_cat: dict[str, list[V]] = {"null": [j(None, "null")], "object": OBJECTS}
    if kind in ("float", "int"):
        num = _valid_numbers(name, key)
        x = draw(num)
        valid = [j(x, "valid")]
        if listy:
            n = draw(st.sampled_from(_good_lengths(key)))
            valid.append(j(draw(st.lists(num, min_size=n, max_size=n)), "valid"))
        by_cat |= {
            "valid": valid,
            "bool_for_number": [j(True, "bool_for_number"), j(False, "bool_for_number")],
            "nan_inf": NAN_INF,
            "out_of_range": [j(v, "out_of_range") for v in _out_of_range(key)],
            "wrong_type_string": [j(w_, "wrong_type_string") for w_ in WORDS],
        }
        other = [j(v, "wrong_type_other") for v in (0.5, 1.5, key.lo + 0.25)
                 if math.isfinite(v)] if kind == "int" else []
        if not listy:
            other += [j([x], "wrong_type_other"), j([x, x], "wrong_type_other"),
                      j([], "wrong_type_other")]
        else:
            good = _good_lengths(key)
            by_cat["wrong_list_length"] = [j([x] * n, "wrong_list_length")
                                           for n in (0, 1, 2, 3, 4, 6, 7) if n not in good]
            by_cat["nested_list"] = [j([[x, x], [x, x]], "nested_list"),
                                     j([[x], [x]], "nested_list"), j([[]], "nested_list"),
                                     j([x, [x]], "nested_list"), j(DEEP, "nested_list")]
            n = good[0]
            oor = _out_of_range(key)
            for bad, cat in ((None, "null"), (True, "bool_for_number"),
                             ("abc", "wrong_type_string"), (math.nan, "nan_inf"),
                             (oor[0] if oor else None, "out_of_range")):
                lst = [x] * (n - 1) + [bad]
                by_cat[cat] = [*by_cat[cat], V(json.dumps(lst), lst, cat)]
        if other:
            by_cat["wrong_type_other"] = other
    elif kind == "bool":
        by_cat |= {
            "valid": [j(True, "valid"), j(False, "valid"), j("yes", "valid"), j("off", "valid")],
            "number_for_bool": [j(v, "number_for_bool")
                                for v in (0, 1, 2, -1, 0.5, 1.0, 1e300, 10**400)],
            "nan_inf": NAN_INF[:2],
            "wrong_type_string": [j(w_, "wrong_type_string")
                                  for w_ in ("maybe", "tru", "", "none", "enabled")],
            "wrong_type_other": [j([True], "wrong_type_other"), j([], "wrong_type_other")],
        }
    else:  # strings
        if name in ("variant", "trajectory"):
            names = sorted({n for r in w.robots.values() for n in r[name]})
        else:
            names = list(key.choices) or ["x"]
        wrong = ["", "none", names[0].upper(), names[0] + "_", names[0][:-1], "all",
                 ",".join(names[:2]), "no_such_" + name.replace(".", "_")]
        by_cat |= {
            "valid": [j(n, "valid") for n in names],
            "wrong_type_string": [j(w_, "wrong_type_string") for w_ in wrong
                                  if w_ not in names],
            "wrong_type_other": [j(v, "wrong_type_other")
                                 for v in (0, 1, 2.5, True, False, [names[0]], [])],
            "nan_inf": NAN_INF[:1],
        }
    cats = ["valid"] * 4 + sorted(c for c in by_cat if c != "valid")
    return draw(st.sampled_from(by_cat[draw(st.sampled_from(cats))]))


# --- keys, items, TOML -----------------------------------------------------------------------------
def _misspell(k: str, how: int) -> str:
    return [k[:-1], k + k[-1], k.upper(), k.replace("_", "-") if "_" in k else "-" + k,
            k + "s", "x" + k, k[0].swapcase() + k[1:], k.replace(".", "_") if "." in k
            else "kelly." + k][how]


@st.composite
def unknown_keys(draw: Any) -> str:
    w = world()
    if draw(st.sampled_from([0] * 9 + [1])):
        return draw(st.sampled_from(["", "no_such_key", "seed.x", "kp[0]", "λ", "kelly.",
                                     ".lambda", "no_such_owner.kp"]))
    k = _misspell(draw(st.sampled_from(w.names)), draw(st.integers(0, 7)))
    if w.candidates(k) is not None or k != k.strip() or "=" in k or not k:
        return "no_such_key"
    return k


@st.composite
def known_keys(draw: Any, controller: str, robot: str) -> str:
    """A key of the schema: run-level, the run's controller's or robot's (short or
    ``owner.key``), a sensing part's, or any key at all (often one the run does not read)."""
    w = world()
    if not w.owned:
        return draw(st.sampled_from(w.names))
    pools: list[list[str]] = [sorted(w.run_keys)]
    for owner in (controller, robot):
        specs = w.owned.get(owner, {})
        if specs:
            pools.append(sorted(specs) + sorted(f"{owner}.{k}" for k in specs))
    sensing = sorted(w.aliases) + sorted(f"{o}.{k}" for o, kind in w.owner_kind.items()
                                         if kind == "sensing" for k in w.owned[o])
    if sensing:
        pools.append(sensing)
    pools.append(w.names)
    weights = [4, 3, 1, 1, 2][: len(pools)]
    pool = draw(st.sampled_from([i for i, n in enumerate(weights) for _ in range(n)]))
    return draw(st.sampled_from(pools[pool]))


@dataclass(frozen=True)
class Item:
    """One ``--set`` item."""

    key: str | None  # None: no '=' in the item
    v: V
    cats: tuple[str, ...]

    @property
    def text(self) -> str:
        return self.v.text if self.key is None else f"{self.key}={self.v.text}"


def _toml_value(x: Any) -> str | None:
    """``x`` in TOML syntax (None: TOML cannot write it)."""
    if x is None:
        return None
    if isinstance(x, bool):
        return "true" if x else "false"
    if x is HUGE or x is DEEP:
        return x.TEXT
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(x, str):
        return json.dumps(x)
    if isinstance(x, list):
        parts = [_toml_value(e) for e in x]
        return None if None in parts else "[" + ", ".join(parts) + "]"  # type: ignore[arg-type]
    if isinstance(x, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in x.items()) + "}"
    return None


MALFORMED_TOML = [
    b"duration = ", b"kp = [1, 2", b"[[", b"kp = 1\nkp = 2\n", b"= 5\n", b"lambda = 1 2\n",
    b'observer = "kalman\n', b"kp = [1,,2]\n", b"\xff\xfe\x00k\x00p", b"kp = 1e\n",
    b"lambda = 0x\n", b"adapt = True\n", b"observer = kalman\n", b"[kelly\n", b"kp = {a = }\n",
    b"duration = 1979-13-45\n", b"kp = '''\n", b"lambda = " + HUGE.TEXT.encode() + b"\n",
    b"kp = " + DEEP.TEXT.encode() + b"\n", b"\x00", b"\xef\xbb\xbfkp = 1\n\xc3\x28",
    b"[kelly]\nlambda = 5\n[kelly]\nkv = 1\n",
]
DATETIMES = ["1979-05-27T07:32:00Z", "1979-05-27", "07:32:00", "1979-05-27 07:32:00.5"]


@dataclass(frozen=True)
class Toml:
    """A ``--config`` file: its bytes (None: the path does not exist, or is a folder)."""

    content: bytes | None
    cats: tuple[str, ...]
    folder: bool = False


@st.composite
def toml_files(draw: Any, controller: str, robot: str) -> Toml:
    w = world()
    kind = draw(st.sampled_from(["entries", "entries", "entries", "malformed", "random",
                                 "missing"]))
    if kind == "missing":
        return Toml(None, ("missing_file",), folder=draw(st.booleans()))
    if kind == "malformed":
        return Toml(draw(st.sampled_from(MALFORMED_TOML)), ("malformed_toml",))
    if kind == "random":
        data = draw(st.binary(max_size=40) | st.text(max_size=40).map(str.encode))
        return Toml(data, ())  # category from tomllib's verdict in _analyse
    top: list[str] = []
    tables: dict[str, list[str]] = {}
    cats: list[str] = []
    for _ in range(draw(st.integers(1, 3))):
        r = draw(st.sampled_from(["key"] * 15 + ["unknown"] * 2 + ["datetime"] * 2
                                 + ["table"]))
        if r == "key":
            name = draw(known_keys(controller, robot))
            spec = w.spec_for_values(name, controller, robot)
            assert spec is not None
            v = draw(values_for(name, spec))
            text = _toml_value(v.value)
            if text is None:  # null: TOML has none; write the key's default instead
                text = _toml_value(spec.default) or "0"
                v = V(text, spec.default, "valid")
            cats.append(v.cat)
            if "." in name and w.owned and draw(st.booleans()):  # as a table [owner]
                owner, sub = name.split(".", 1)
                tables.setdefault(owner, []).append(f"{sub} = {text}")
            else:  # a dotted key is a table to TOML too
                top.append(f"{name} = {text}")
        elif r == "unknown":
            top.append(f"{json.dumps(draw(unknown_keys()))} = 1")
            cats.append("unknown_key")
        elif r == "datetime":
            top.append(f"{draw(known_keys(controller, robot))} = "
                       f"{draw(st.sampled_from(DATETIMES))}")
            cats.append("wrong_type_other")
        else:  # a table that is no owner, or a table in an owner's table
            name = draw(st.sampled_from(sorted(w.run_keys)))
            tables.setdefault(name, []).append("x = 1")
            cats.append("object")
    lines = top + [f"[{o}]\n" + "\n".join(body) for o, body in tables.items()]
    return Toml(("\n".join(lines) + "\n").encode(), tuple(cats))


@dataclass
class Example:
    scenario: str
    controller: str
    items: list[Item]
    toml: Toml | None
    cats: set[str] = field(default_factory=set)

    def argv(self, config_path: str | None, cmd: str = "run",
             with_controller: bool = True) -> list[str]:
        a = [cmd, self.scenario]
        if cmd == "run" or with_controller:
            a += ["--controller", self.controller]
        if config_path is not None:
            a += ["--config", config_path]
        for it in self.items:
            a += ["--set", it.text]
        if cmd == "run":
            a.append("--json")
        return a

    def __repr__(self) -> str:
        s = "python -m bench " + shlex.join(self.argv("FILE.toml" if self.toml else None))
        if self.toml is not None:
            c = self.toml.content
            s += ("   # FILE.toml missing" if c is None and not self.toml.folder else
                  "   # FILE.toml is a folder" if c is None else
                  f"   # FILE.toml = {c[:300]!r}{'...' if len(c) > 300 else ''}")
        return s


def _positive(v: Any) -> float | None:
    """A positive number a (buggy) coercion could make of ``v``, for the step budget."""
    if isinstance(v, str):
        try:
            v = float(v)
        except ValueError:
            return None
    if isinstance(v, bool):
        v = float(v)
    if _is_num(v):
        try:
            f = float(v)
        except OverflowError:
            return None
        return f if math.isfinite(f) and f > 0 else None
    return None


def _toml_data(t: Toml | None) -> tuple[dict[str, Any] | None, str | None]:
    """The TOML file's table, or why it is not a configuration file."""
    if t is None:
        return {}, None
    if t.content is None:
        return None, "the --config file is a folder" if t.folder else "no --config file"
    try:
        return tomllib.loads(t.content.decode("utf-8")), None
    except Exception as exc:  # not UTF-8, not TOML, nested too deep, too many digits
        return None, f"the --config file is not TOML ({type(exc).__name__})"


def _flat(data: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
    """A TOML table's keys as configuration keys (owners' tables one level deep), and the
    entries that cannot be keys."""
    flat: dict[str, Any] = {}
    bad: list[str] = []
    owned = bool(world().owned)
    for k, v in data.items():
        if isinstance(v, dict) and owned:
            for sk, sv in v.items():
                if isinstance(sv, dict):
                    bad.append(f"a table [{k}.{sk}] (an owner's keys are one level deep)")
                flat[f"{k}.{sk}"] = sv
        else:
            flat[k] = v
    return flat, bad


@st.composite
def examples(draw: Any) -> Example:
    w = world()
    scen = draw(st.sampled_from(w.rt_scenarios)) if draw(st.sampled_from([1, 1, 1, 1, 0])) \
        else draw(st.sampled_from(w.xy_scenarios))
    ctrl = draw(st.sampled_from(w.controllers))
    robot = w.scenarios[scen].get("robot", w.run_keys["robot"].default)
    items: list[Item] = []
    for _ in range(draw(st.integers(0, 4))):
        r = draw(st.sampled_from(["key"] * 7 + ["unknown", "duplicate", "duplicate", "syntax"]))
        known = [it.key for it in items if it.key is not None and w.candidates(it.key)]
        if r == "key" or (r == "duplicate" and not known):
            name = draw(known_keys(ctrl, robot))
            spec = w.spec_for_values(name, ctrl, robot)
            assert spec is not None
            v = draw(values_for(name, spec))
            items.append(Item(name, v, (v.cat,)))
        elif r == "unknown":
            name = draw(unknown_keys())
            v = draw(st.sampled_from([j(1, "valid"), j(0.5, "valid"), j("kalman", "valid")]))
            items.append(Item(name, v, ("unknown_key",)))
        elif r == "duplicate":
            name = draw(st.sampled_from(known))
            spec = w.spec_for_values(name, ctrl, robot)
            assert spec is not None
            v = draw(values_for(name, spec))
            items.append(Item(name, v, (v.cat, "duplicate_key")))
        else:
            word = draw(st.sampled_from(["duration", "kp 5", "", "lambda:5", "--json"]))
            items.append(Item(None, V(word, None, "set_syntax"), ("set_syntax",)))
    toml = draw(toml_files(ctrl, robot)) if draw(st.sampled_from([0] * 17 + [1] * 3)) else None
    # the step budget: the smallest time step and control period anywhere in the example
    sc_cfg = w.scenarios[scen]
    data, _ = _toml_data(toml)
    dts = [sc_cfg.get("physics_dt", w.run_keys["physics_dt"].default)]
    tss = [sc_cfg.get("control_period", w.run_keys["control_period"].default)]
    for it in items:
        if it.key in ("physics_dt", "control_period"):
            p = _positive(it.v.value)
            if p is not None:
                (dts if it.key == "physics_dt" else tss).append(p)
    for k, lst in (("physics_dt", dts), ("control_period", tss)):
        if data and k in data:
            p = _positive(data[k])
            if p is not None:
                lst.append(p)
    cap = max(0.01, min(0.1, MAX_PHYSICS_STEPS * min(dts), MAX_CONTROL_SAMPLES * min(tss)))
    dur = w.run_keys["duration"]
    if any(it.key == "duration" for it in items):
        for i, it in enumerate(items):
            if it.key == "duration":
                p = _positive(it.v.value)
                if p is not None and p > cap and dur.lo <= p <= dur.hi:
                    items[i] = Item(it.key, V(json.dumps(cap), cap, it.v.cat), it.cats)
    else:
        d = min(draw(st.sampled_from([0.05, 0.01, 0.02, 0.1])), cap)
        items.append(Item("duration", V(json.dumps(d), d, "valid"), ("valid",)))
    return Example(scen, ctrl, items, toml)


# --- the oracle: what must be refused --------------------------------------------------------------
def _bad_number(key: KeySpec, x: Any, integer: bool = False) -> str | None:
    if x is HUGE:
        return "a 5000-digit number"
    if isinstance(x, bool):
        return "a boolean for a number"
    if isinstance(x, str):
        return "a string for a number"
    if x is None:
        return "null in a list"
    if isinstance(x, list) or x is DEEP:
        return "a nested list"
    if not _is_num(x):
        return f"a {type(x).__name__} for a number"
    try:
        f = float(x)
    except OverflowError:
        return "a number beyond the float range"
    if not math.isfinite(f):
        return "NaN or infinity"
    if not (key.lo <= f <= key.hi):
        return f"out of range [{key.lo:g}, {key.hi:g}]"
    if integer and not f.is_integer():
        return "a non-integer for an integer key"
    return None


def refusal(key: KeySpec, name: str, value: Any, robot: str) -> str | None:
    """Why the schema forbids ``name = value`` (None: allowed, or not decided here)."""
    w = world()
    if value is None:
        return None if key.default is None else "null for a key that has a default"
    if isinstance(value, dict):
        return "an object"
    kind = key.kind
    if kind in ("float", "int"):
        integer = kind == "int"
        if key.shape == "scalar":
            if isinstance(value, list) or value is DEEP:
                return "a list for a scalar key"
            return _bad_number(key, value, integer)
        if value is DEEP:
            return "a nested list"
        if isinstance(value, list):
            if any(isinstance(x, list) for x in value):
                return "a nested list"
            allowed = (N_AXES,) if key.shape == "axis" else PARAM_LENGTHS.get(robot)
            if not value or (allowed is not None and len(value) not in allowed):
                return f"a list of {len(value)} values"
            for x in value:
                r = _bad_number(key, x, integer)
                if r:
                    return f"a list element: {r}"
            return None
        return _bad_number(key, value, integer)
    if kind == "bool":
        if isinstance(value, bool):
            return None
        if isinstance(value, str):
            return None if value.lower() in BOOL_WORDS else "a word that is not a boolean"
        if _is_num(value) and value in (0, 1):
            return None  # tolerated either way
        return "not a boolean"
    if not isinstance(value, str):
        return "not a string"
    if key.choices:
        return None if value in key.choices else "not one of the choices"
    if name in ("variant", "trajectory") and robot in w.robots and \
            value not in w.robots[robot][name]:
        return f"not a {name} of {robot}"
    return None


def _value_refusal(name: str, value: Any, controller: str, robot: str) -> str | None:
    w = world()
    cands = w.candidates(name)
    if cands is None:
        return "an unknown key"
    live = w.live(name, controller, robot)
    if live is not None:
        return refusal(live, name, value, robot)
    reasons = [refusal(c, name, value, robot) for c in cands]
    return reasons[0] if all(reasons) else None


def _analyse(ex: Example) -> str | None:
    """The reason the example must be refused (None: not demanded); fills ``ex.cats``."""
    w = world()
    cats: set[str] = set()
    reasons: list[str] = []
    for it in ex.items:
        cats.update(it.cats)
    sets: dict[str, Any] = {}
    for it in ex.items:
        if it.key is None:
            reasons.append(f"--set {it.text!r} has no '='")
        elif w.candidates(it.key) is None:
            reasons.append(f"--set key {it.key!r}: an unknown key")
        else:
            sets[it.key] = it.v.value
    data, why = _toml_data(ex.toml)
    if ex.toml is not None:
        cats.update(ex.toml.cats)
        if why is not None:
            reasons.append(why)
            if ex.toml.content is not None:
                cats.add("malformed_toml")
        elif not ex.toml.cats:  # random bytes that are TOML
            cats.add("valid" if not data else "unknown_key")
    flat, bad = _flat(data or {})
    reasons += [f"--config: {b}" for b in bad]
    sc_cfg = w.scenarios[ex.scenario]

    def eff(name: str) -> Any:
        if name in sets:
            return sets[name]
        if name in flat:
            return flat[name]
        return sc_cfg.get(name, w.run_keys[name].default)

    robot = eff("robot")
    if not isinstance(robot, str) or robot not in w.robots:
        robot = sc_cfg.get("robot", w.run_keys["robot"].default)
    for k, v in flat.items():
        if k not in sets:
            r = _value_refusal(k, v, ex.controller, robot)
            if r:
                reasons.append(f"--config {k} = {v!r}: {r}")
    for k, v in sets.items():
        r = _value_refusal(k, v, ex.controller, robot)
        if r:
            reasons.append(f"--set {k}={v!r}: {r}")
    if any("a list of" in r for r in reasons):  # e.g. 3 values of Γ⁻¹ on the XY-table
        cats.add("wrong_list_length")
    for k in ("variant", "trajectory"):
        v = eff(k)
        if isinstance(v, str) and v not in w.robots[robot][k]:
            cats.add("bad_combination")
            reasons.append(f"{k} {v!r} is not one of robot {robot}'s")
    ts, dt = eff("control_period"), eff("physics_dt")
    if _is_num(ts) and _is_num(dt) and \
            refusal(w.run_keys["control_period"], "control_period", ts, robot) is None and \
            refusal(w.run_keys["physics_dt"], "physics_dt", dt, robot) is None:
        ratio = ts / dt
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-6:
            cats.add("bad_combination")
            reasons.append(f"control_period={ts!r} is not a whole multiple of physics_dt={dt!r}")
    if cats <= {"valid", "duplicate_key"} and not reasons:
        cats.add("valid")
    else:
        cats.discard("valid")
    ex.cats = cats
    return reasons[0] if reasons else None


# --- calling the command line ----------------------------------------------------------------------
class _Timeout(BaseException):
    """The call took longer than FUZZ_CALL_TIMEOUT (a BaseException: no ``except Exception``
    of the code under test swallows it)."""


@contextlib.contextmanager
def _time_limit(seconds: float):  # type: ignore[no-untyped-def]
    if not hasattr(signal, "setitimer") or seconds <= 0:
        yield
        return

    def on_alarm(signum: int, frame: Any) -> None:
        raise _Timeout(f"no answer after {seconds:g} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@dataclass
class Result:
    rc: Any
    out: str
    err: str
    exc: str | None  # the traceback of an uncaught exception


@contextlib.contextmanager
def _fd_capture(fd: int):  # type: ignore[no-untyped-def]
    """What native code (MuJoCo, Pinocchio) writes to file descriptor ``fd``."""
    with tempfile.TemporaryFile() as tmp:
        saved = os.dup(fd)
        os.dup2(tmp.fileno(), fd)
        got: list[str] = []
        try:
            yield got
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            got.append(tmp.read().decode("utf-8", "replace"))


def call(argv: list[str]) -> Result:
    """``main(argv)`` in process: exit status, stdout, stderr, and the traceback of an
    escaping exception. Like a fresh process, stdout and stderr include what native code
    writes to file descriptors 1 and 2, and stderr the Python warnings raised."""
    out, err = io.StringIO(), io.StringIO()
    exc: str | None = None
    rc: Any = None
    sys.stdout.flush()
    sys.stderr.flush()
    with warnings.catch_warnings(record=True) as caught, _fd_capture(1) as fd1, \
            _fd_capture(2) as fd2:
        warnings.simplefilter("default")
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                with _time_limit(CALL_TIMEOUT):
                    rc = world().main(argv)
            except SystemExit as e:
                rc = 0 if e.code is None else e.code
            except (Exception, _Timeout):
                exc = traceback.format_exc(limit=-8)
    text = fd2[0] + err.getvalue() + "".join(
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught)
    return Result(rc, fd1[0] + out.getvalue(), text, exc)


def _one_line(err: str) -> bool:
    return len(err.strip().splitlines()) == 1


def _reject_constant(name: str) -> Any:
    raise ValueError(f"non-standard JSON constant {name}")


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d = dict(pairs)
    if len(d) != len(pairs):
        raise ValueError("duplicate names in a JSON object")
    return d


def _entries(v: Any) -> list[Any]:
    return list(v) if isinstance(v, list) else [v]


def _is_error_metric(k: str) -> bool:
    return "error" in k or k == "J_e"


# --- violations, tally -----------------------------------------------------------------------------
_VIOLATION_TYPES: dict[str, type[AssertionError]] = {}


def violation(tag: str) -> type[AssertionError]:
    """An exception type per clause: Hypothesis tells distinct failures apart by type."""
    if tag not in _VIOLATION_TYPES:
        _VIOLATION_TYPES[tag] = type(f"Violation_{tag}", (AssertionError,), {"tag": tag})
    return _VIOLATION_TYPES[tag]


def _show(res: Result) -> str:
    return (f"exit {res.rc!r}\n--- stdout ---\n{res.out[:1500]}\n--- stderr ---\n{res.err[:1500]}"
            + (f"\n--- exception ---\n{res.exc}" if res.exc else ""))


def _check(tag: str, ok: bool, what: str, argv: list[str], res: Result) -> None:
    if not ok:
        raise violation(tag)(f"[{tag}] {what}\n  python -m bench {shlex.join(argv)}\n"
                             + _show(res))


def check_status(cmd: str, argv: list[str], res: Result, must: str | None) -> None:
    c = cmd.upper()
    _check(f"{c}_UNCAUGHT_EXCEPTION", res.exc is None, "an uncaught exception", argv, res)
    _check(f"{c}_TRACEBACK", "Traceback" not in res.out + res.err, "a traceback in the output",
           argv, res)
    _check(f"{c}_EXIT_STATUS", res.rc in (0, 2) and not isinstance(res.rc, bool),
           f"exit status {res.rc!r} (only 0 or 2 allowed)", argv, res)
    if res.rc == 2:
        _check(f"{c}_EXIT2_STDOUT", res.out == "", "exit 2 with output on stdout", argv, res)
        _check(f"{c}_EXIT2_STDERR", _one_line(res.err),
               "exit 2 without exactly one non-empty line on stderr", argv, res)
    _check(f"{c}_ACCEPTS_INVALID", must is None or res.rc == 2,
           f"exit {res.rc} for input that must be refused: {must}", argv, res)


def check_run_output(argv: list[str], res: Result) -> None:
    obj: Any = None
    try:
        obj = json.loads(res.out, parse_constant=_reject_constant,
                         object_pairs_hook=_no_duplicates)
        why = None if isinstance(obj, dict) else f"a JSON {type(obj).__name__}, not an object"
    except ValueError as exc:
        why = f"not exactly one strict JSON value: {exc}"
    _check("RUN_JSON", why is None, str(why), argv, res)
    dv = obj.get("diverged")
    _check("RUN_DIVERGED_NOT_BOOL", isinstance(dv, bool), f"diverged = {dv!r}", argv, res)
    # README: a MuJoCo warning (an unstable state it reset, a huge input it zeroed) ends
    # the run as diverged
    _check("RUN_MUJOCO_WARNING_NOT_DIVERGED", dv or "WARNING:" not in res.err,
           "MuJoCo warned, but the run is not diverged", argv, res)
    errs = {k: v for k, v in obj.items() if _is_error_metric(k)}
    if dv:
        at, why_div = obj.get("diverged_at"), obj.get("diverged_reason")
        _check("RUN_DIVERGED_FIELDS",
               _is_num(at) and at >= 0 and isinstance(why_div, str) and why_div.strip() != "",
               f"diverged with diverged_at={at!r}, diverged_reason={why_div!r}", argv, res)
        zero = {k: v for k, v in errs.items()
                if any(_is_num(x) and x == 0 for x in _entries(v))}
        _check("RUN_DIVERGED_ZERO_ERROR", not zero,
               f"a diverged run reports error metrics of 0: {zero}", argv, res)
        # the README documents `rms_error_until_divergence` (the error over the time the run
        # covered) as a number for a diverged run: the *_until_divergence metrics are exempt
        # from "null or absent", not from "never 0"
        numbers = {k: v for k, v in errs.items() if not k.endswith("_until_divergence")
                   and any(x is not None for x in _entries(v))}
        _check("RUN_DIVERGED_ERROR_NOT_NULL", not numbers,
               f"a diverged run reports error metrics (must be null or absent): {numbers}",
               argv, res)
    else:
        bad = {k: errs.get(k) for k in ("rms_error", "max_error")
               if not (isinstance(errs.get(k), list) and errs[k] and all(
                   _is_num(x) and math.isfinite(x) and x >= 0 for x in errs[k]))}
        _check("RUN_NOT_DIVERGED_ERROR_NOT_FINITE", not bad,
               f"a run that did not diverge has error metrics that are not finite >= 0: {bad}",
               argv, res)
        other = {k: v for k, v in errs.items()
                 if any(x is not None and not (_is_num(x) and x >= 0) for x in _entries(v))}
        _check("RUN_NOT_DIVERGED_ERROR_NOT_FINITE", not other,
               f"error metrics neither null nor >= 0: {other}", argv, res)
        extra = {k: obj.get(k) for k in ("diverged_at", "diverged_reason")
                 if obj.get(k) is not None}
        _check("RUN_NOT_DIVERGED_FIELDS", not extra, f"not diverged but {extra}", argv, res)


def check_config_output(argv: list[str], res: Result) -> None:
    try:
        tomllib.loads(res.out)
        why = None
    except Exception as exc:
        why = f"stdout is not TOML: {exc}"
    _check("CONFIG_TOML", why is None, str(why), argv, res)


@functools.cache
def config_has_controller() -> bool:
    """Whether ``config`` takes ``--controller NAME`` (it was being added)."""
    parser = world().build_parser()
    for action in parser._actions:  # the subcommands
        choices = getattr(action, "choices", None)
        if isinstance(choices, dict) and "config" in choices:
            return "--controller" in choices["config"]._option_string_actions
    return False


_TMP = Path(tempfile.mkdtemp(prefix="bench-fuzz-"))
_COUNTER = [0]
#: category -> [examples tried, examples that failed the property]
TALLY: dict[str, list[int]] = defaultdict(lambda: [0, 0])
#: clause -> [count, shortest example]
CLASSES: dict[str, list[Any]] = {}
SURVEY_FAILURES: list[str] = []


def _config_path(ex: Example) -> str | None:
    if ex.toml is None:
        return None
    _COUNTER[0] += 1
    p = _TMP / f"cfg{_COUNTER[0]}.toml"
    if ex.toml.content is not None:
        p.write_bytes(ex.toml.content)
    elif ex.toml.folder:
        p.mkdir()
    return str(p)


def check_example(ex: Example) -> None:
    must = _analyse(ex)
    path = _config_path(ex)
    run_argv = ex.argv(path)
    res = call(run_argv)
    check_status("run", run_argv, res, must)
    if res.rc == 0:
        check_run_output(run_argv, res)
    with_ctrl = config_has_controller()
    cfg_argv = ex.argv(path, "config", with_controller=with_ctrl)
    cres = call(cfg_argv)
    check_status("config", cfg_argv, cres, must)
    if cres.rc == 0:
        check_config_output(cfg_argv, cres)
    # config must refuse what run refuses for the same items; only meaningful when config
    # knows the controller (per-controller keys and checks), so skipped while it has no
    # --controller option
    if with_ctrl and res.rc == 2:
        _check("CONFIG_ACCEPTS_WHAT_RUN_REFUSES", cres.rc == 2,
               f"run refused ({res.err.strip()[:300]}) but config exited {cres.rc}",
               cfg_argv, cres)


def _record(ex: Example, tag: str | None) -> None:
    for c in ex.cats:
        TALLY[c][0] += 1
        TALLY[c][1] += tag is not None
        event(f"category: {c}")
    TALLY["(all)"][0] += 1
    TALLY["(all)"][1] += tag is not None
    if tag is not None:
        event(f"violation: {tag}")
        cur = CLASSES.setdefault(tag, [0, None])
        cur[0] += 1
        r = repr(ex)
        if cur[1] is None or len(r) < len(cur[1]):
            cur[1] = r


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=CI,
    database=None if CI else DirectoryBasedExampleDatabase(
        str(ROOT / ".pytest_cache" / "hypothesis-fuzz")),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.filter_too_much],
)
@given(ex=examples())
def _property(ex: Example) -> None:
    note(f"as typed: {ex!r}")
    try:
        check_example(ex)
    except AssertionError as exc:
        tag = getattr(exc, "tag", "ASSERTION")
        _record(ex, tag)
        if SURVEY:
            SURVEY_FAILURES.append(str(exc).splitlines()[0] + f"\n    {ex!r}")
            return
        raise
    _record(ex, None)


@pytest.fixture(scope="module", autouse=True)
def _tally_report():  # type: ignore[no-untyped-def]
    yield
    shutil.rmtree(_TMP, ignore_errors=True)
    lines = ["", f"fuzz tally ({EXAMPLES} examples requested"
             + ("; survey mode" if SURVEY else "; shrinking replays included") + ")",
             f"  {'category':20s} {'tried':>7s} {'failed':>7s}"]
    for c in (*CATEGORIES, "(all)"):
        if c in TALLY:
            tried, failed = TALLY[c]
            lines.append(f"  {c:20s} {tried:7d} {failed:7d}")
    if CLASSES:
        lines.append("  violated clauses (count, shortest example):")
        for tag, (n, r) in sorted(CLASSES.items()):
            lines.append(f"    {tag} x{n}: {r[:600]}")
    print("\n".join(lines))
    out = os.environ.get("FUZZ_TALLY")
    if out:
        Path(out).write_text(json.dumps({"tally": dict(TALLY), "classes": CLASSES}, indent=1))


def test_cli_fuzz() -> None:
    """The property of the module docstring over ``FUZZ_EXAMPLES`` random invocations."""
    _property()
    if SURVEY and SURVEY_FAILURES:
        pytest.fail(f"{len(SURVEY_FAILURES)} examples violate the property; first ones:\n"
                    + "\n".join(SURVEY_FAILURES[:20]), pytrace=False)


# --- stores and model files: damaged input is refused or recomputed, never used ----
#: a small Monte Carlo table of the layout bench.mc.study writes (no simulation)
def _store_rows() -> list[dict[str, Any]]:
    rows = []
    for i in range(3):
        for c in ("kelly", "pd"):
            rows.append({"episode": i, "controller": c, "episode_seed": 100 + i,
                         "kelly.lambda": 5.0 + i, "complete": True, "diverged": False,
                         "diverged_reason": None, "rms_error[r]": 0.01 * (i + 1),
                         "rms_error_after_1s[r]": (None if i == 2 else 0.02 * (i + 1))})
    return rows


_STORE_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-5, 5),
                          st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=4))


@st.composite
def store_damage(draw: Any) -> list[tuple[str, Any]]:
    """0-3 edits of a stored table: a cell set to a random value, a column dropped, a column
    cast to string, two rows' controllers swapped."""
    cols = list(_store_rows()[0])
    edits = []
    for _ in range(draw(st.integers(0, 3))):
        kind = draw(st.sampled_from(["cell", "drop", "string", "swap"]))
        col = draw(st.sampled_from(cols))
        edits.append((kind, (col, draw(st.integers(0, 5)), draw(_STORE_VALUES))))
    return edits


def _damage_table(table: Any, edits: list[tuple[str, Any]]) -> Any:
    import pyarrow as pa
    import pyarrow.compute as pc

    for kind, (col, row, value) in edits:
        if col not in table.column_names:
            continue
        i = table.schema.get_field_index(col)
        field = table.schema.field(i)
        if kind == "drop":
            table = table.remove_column(i)
        elif kind == "string":
            table = table.set_column(i, pa.field(col, pa.string()),
                                     pc.cast(table.column(col), pa.string()))
        elif kind == "swap":
            c = table.column("controller").to_pylist() if "controller" in table.column_names \
                else None
            if c is not None:
                c[0], c[1] = c[1], c[0]
                j = table.schema.get_field_index("controller")
                table = table.set_column(j, table.schema.field(j),
                                         pa.array(c, type=table.schema.field(j).type))
        else:
            vals = table.column(col).to_pylist()
            try:
                vals[row] = value
                arr = pa.array(vals, type=field.type)
            except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, ValueError, OverflowError):
                continue
            table = table.set_column(i, field, arr)
    return table


@settings(max_examples=min(EXAMPLES, 60), deadline=None, derandomize=CI, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(edits=store_damage())
def test_fuzz_mc_store_never_reuses_a_damaged_row(edits: list[tuple[str, Any]]) -> None:
    """``bench.mc.store.read_rows`` after random damage: no exception, every row it returns
    is an original row unchanged (NaN compared as NaN), and it says so when rows went."""
    import pyarrow.parquet as pq

    from bench.mc.store import read_rows, to_table, write_table
    from bench.mc.study import FIXED, KEYS

    rows = _store_rows()
    path = _TMP / "fuzz-store.parquet"
    write_table(path, to_table(rows, "k", FIXED))
    pq.write_table(_damage_table(pq.read_table(path), edits), path)
    got = read_rows(path, "k", KEYS)
    clean = {(r["episode"], r["controller"]): json.dumps(r, sort_keys=True, default=str)
             for r in rows}
    for r in got.rows:
        assert json.dumps(r, sort_keys=True, default=str) == clean[(r["episode"],
                                                                    r["controller"])], r
    assert (len(got.rows) < len(rows)) == bool(got.note), got.note
    assert "\n" not in got.note


_LIMIT_TEXT = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                        st.integers(-3, 3).map(str), st.text(max_size=5),
                        st.sampled_from(["0", "-0", "1e309", "nan", "", " 1"]))


@settings(max_examples=min(EXAMPLES, 40), deadline=None, derandomize=CI, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(attrs=st.dictionaries(st.sampled_from(["lower", "upper", "velocity", "effort"]),
                             _LIMIT_TEXT, max_size=4),
       joint=st.sampled_from(["shoulder", "elbow"]))
def test_fuzz_urdf_limits_are_used_or_one_line(attrs: dict[str, str], joint: str) -> None:
    """A URDF ``<limit>`` of random text: prepared, or one ``ArmModelError`` line naming the
    joint; never another exception."""
    import xml.etree.ElementTree as ET

    from bench.robots.arm.check import ArmModelError
    from bench.robots.arm.urdf import prepare_urdf

    root = ET.parse(ROOT / "tests" / "data" / "arms" / "vendor2r.urdf").getroot()
    j = next(j for j in root.findall("joint") if j.get("name") == joint)
    j.find("limit").attrib.update(attrs)
    path = _TMP / "fuzz-limits" / "vendor2r.urdf"
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path)
    try:
        prep = prepare_urdf(path)
    except ArmModelError as exc:
        msg = str(exc)
        assert "\n" not in msg and "vendor2r.urdf" in msg, msg
        return
    assert dict(prep.velocity).get(joint, 1.0) > 0
