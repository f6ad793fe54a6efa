"""The coordinates a check reads and their units: no check adds metres to radians.

A check of a per-coordinate metric names its coordinate (``coord``): an index, ``"rss"``
(the root sum of squares over the coordinates), ``"max"`` (their largest value) or
``"each"`` (every coordinate, one reading each). ``rss`` and ``max`` combine the
coordinates' values with each other, which means something only when they share a unit. On
the RT robot, q = (r, φ) in (m, rad),

.. math::

    \\sqrt{e_r^2 + e_\\varphi^2}

adds m² to rad²: its value, the coordinate that dominates it and any verdict read from it
change with the units one writes the errors in (mm and mrad, or m and degrees), so it is no
reasonable reading of "smaller errors". The rule (:func:`check_units`, at load): a check (or
an experiment's variant check) whose runs' coordinates do not all have one unit (the plants'
``report_units``, ``bench/robots/*``) may not write ``rss`` or ``max``; it writes
``coord = "each"``. Such a check is read on each coordinate, each coordinate one reading of
the same phrase: the first coordinate (the report's order) is the reading as written (the
mechanism needs one), every other coordinate a reading named ``on <name>``, and each
reading of the check's phrase on it too, ``<reading> on <name>``
(:func:`coordinate_readings`). A claim's checks read on the same coordinate form one
reading of the claim, so the claim is *robust to reading* when its verdict is the same on
every coordinate and *reading-dependent* when it is not (``docs/readings.md``).

The units are the plants' own: each run table is resolved as the benchmark runs it (the
scenario's keys, a sweep's ``extra`` and value) and its plant built once per robot, variant
and robot parameters (cached; a plant is a MuJoCo model compiled in well under a second).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, cast

from bench.evaluation.kinds.registry import Check, Where
from bench.evaluation.kinds.rows import frozen
from bench.experiments.scenarios import SCENARIOS, SWEEPS, needs_extra
from bench.robots import get_robot

#: the ``coord`` values that combine the coordinates with each other (one unit needed)
COMBINED = ("rss", "max")
#: the ``coord`` of a check read on each coordinate
EACH = "each"
#: the fields of a check that name runs (tables with ``scenario`` or ``sweep``)
_RUN_FIELDS = ("run", "a", "b", "c", "d")

#: a run's coordinates: their names and their units
Coords = tuple[tuple[str, ...], tuple[str, ...]]


# =================================================================================================
# the coordinates of a run
# =================================================================================================
#: (robot, variant, its parameters as JSON) -> the plant's labels: a metrics row's
#: ``coords``, ``units``, ``input_units`` (what :func:`unit_of` reads)
_PLANTS: dict[tuple[str, str, str], dict[str, Any]] = {}


@functools.cache
def _plant_of(scenario: str, sweep: str | None, point: int) -> dict[str, Any]:
    """The labels of a scenario's run, or of point ``point`` of a sweep, as a metrics row
    has them (without the metrics). The robot is resolved for every controller: the plant
    does not depend on the controller."""
    if sweep is not None:
        sw = SWEEPS[sweep]
        sc, over = SCENARIOS[sw.scenario], {**sw.extra, sw.key: sw.values[point]}
    else:
        sc, over = SCENARIOS[scenario], {}
    rb = sc.robot(over, None)
    key = (rb.name, rb.variant, json.dumps(rb.params.to_config(), sort_keys=True, default=str))
    if key not in _PLANTS:
        p = rb.built.plant()
        _PLANTS[key] = {"robot": rb.name, "coords": list(p.report_names),
                        "units": list(p.report_units), "input_units": list(p.input_units),
                        "rms_effort": [0.0] * len(p.input_units)}  # its length: the axes
    return _PLANTS[key]


def run_labels(table: Mapping[str, Any]) -> dict[str, Any] | None:
    """The coordinate names and units of the run a run table names, as a metrics row has
    them (None: a robot that is not installed)."""
    if "sweep" in table:
        sw = SWEEPS[table["sweep"]]
        v = table["value"] if "value" in table else table["values"][0]
        point = next(i for i, x in enumerate(sw.values) if frozen(x) == frozen(v))
        base = _plant_of(sw.scenario, sw.name, 0)
        # a sweep that varies no key of the robot (its parameters, variant, trajectory) runs
        # the plant of its first point at every point
        own = get_robot(base["robot"]).Params.specs()
        head, _, sub = sw.key.rpartition(".")
        varies = sw.key in ("robot", "variant", "trajectory") or (
            head in ("", base["robot"]) and sub in own)
        return _plant_of(sw.scenario, sw.name, point) if varies else base
    if table["scenario"] not in SCENARIOS and needs_extra(table["scenario"]) is not None:
        return None  # an optional robot that is not installed: its checks are not run
    return _plant_of(table["scenario"], None, 0)


def metric_coords(name: str, labels: Mapping[str, Any]) -> Coords:
    """The entries of a per-coordinate metric on a run and their units: ``(("r", "phi"),
    ("m", "rad"))`` for ``rms_error`` on the RT robot, ``(("u1", "u2"), ("1", "1"))`` for the
    dimensionless ``chatter``."""
    from bench.evaluation.metric_fields import index_names, unit_of

    names = index_names(name, labels)
    return tuple(names), tuple(unit_of(name, labels, j) for j in range(len(names)))


def run_tables(ch: Check) -> Iterator[Mapping[str, Any]]:
    """The run tables a check reads (a sweep's runs: one table per value)."""
    for f in _RUN_FIELDS:
        if isinstance(ch.get(f), Mapping):
            yield ch[f]
    rs = ch.get("runs")
    if isinstance(rs, Mapping) and isinstance(rs.get("values"), list):
        for v in rs["values"]:
            yield {"sweep": rs["sweep"], "value": v, "controller": rs["controller"]}


def check_coords(ch: Check) -> list[Coords]:
    """The entries of every metric a check reads on every run it reads (the robots
    installed), with their units; the first ``first`` when the check takes only those."""
    k = ch.get("first")
    metrics = [ch[f] for f in ("metric", "metric_b") if isinstance(ch.get(f), str)]
    out = []
    for t in run_tables(ch):
        lab = run_labels(t)
        for m in metrics if lab is not None else ():
            ns, us = metric_coords(m, cast(Mapping[str, Any], lab))
            out.append((ns, us) if k is None else (ns[:k], us[:k]))
    return out


def _described(coords: list[Coords], ch: Check) -> str:
    """The coordinates of a check's runs as text: ``r [m], phi [rad] (rt-motor)``."""
    names = dict.fromkeys(f"{n} [{u}]" for ns, us in coords for n, u in zip(ns, us, strict=True))
    runs = dict.fromkeys(t.get("scenario") or t.get("sweep") for t in run_tables(ch))
    return f"{', '.join(names)} ({', '.join(map(str, runs))})"


# =================================================================================================
# the rule at load
# =================================================================================================
def check_coordinates(ch: Check, w: Where) -> None:
    """Refuse ``coord = "rss"`` or ``"max"`` (or in ``coords``) where the check's coordinates
    do not share one unit, and ``coord = "each"`` where its runs' coordinates differ or are
    fewer than two.

    Raises:
        ConfigError: naming the claim, the check, the field and the coordinates with their units.
    """
    field = "coord" if "coord" in ch else "coords"
    cs = [ch["coord"]] if "coord" in ch else list(ch.get("coords") or [])
    combined = [c for c in cs if c in COMBINED]
    if not combined and EACH not in cs:
        return
    coords = check_coords(ch)
    if not coords:
        return  # only robots that are not installed: nothing to read, nothing to refuse
    units = {u for _, us in coords for u in us}
    if combined and len(units) > 1:
        how = "a root sum of squares" if combined[0] == "rss" else "a largest value"
        raise w.error(field, f"{combined[0]!r} is {how} over coordinates of different units, "
                      f"{_described(coords, ch)}: no reasonable reading; write coord = \"each\" "
                      "(each coordinate one reading, docs/readings.md) or name a coordinate")
    if EACH in cs:
        if len(set(coords)) > 1:
            raise w.error(field, f"\"each\" reads runs with different coordinates, "
                          f"{_described(coords, ch)}: name a coordinate")
        if len(coords[0][0]) < 2:
            raise w.error(field, f"\"each\" on a single coordinate {_described(coords, ch)}: "
                          "write coord = 0")


def check_units(claims: list[Mapping[str, Any]], vocab: Mapping[str, Any],
                source: str = "claims") -> None:
    """:func:`check_coordinates` for every check of a claims table, under each reading of its
    phrase that concerns it (a reading may name another metric: V2's absolute amplitude, in
    m/s and rad/s where the share it replaces is dimensionless), and for every experiment's
    variant check (whose coordinates are its own fields)."""
    from bench.evaluation.readings import family, read

    for cl in claims:
        for i, ch in enumerate(cl["checks"]):
            check_coordinates(ch, Where(source, cl["id"], i, ch["kind"]))
            for r in family(vocab, ch) if ch.get("phrase") in vocab else ():
                if "missing" not in r:
                    check_coordinates(read(r, ch), Where(
                        source, f"{cl['id']} under {r['name']}", i, ch["kind"]))
        for j, ex in enumerate(cl.get("experiments", [])):
            check_coordinates(ex, Where(source, f"{cl['id']} experiment {j + 1}"))


# =================================================================================================
# the readings of a check read on each coordinate
# =================================================================================================
def as_written(ch: Check) -> Check:
    """The check as written: ``coord = "each"`` read on the first coordinate."""
    return {**ch, "coord": 0} if ch.get("coord") == EACH else ch


def written_coordinate(ch: Check) -> str | None:
    """``"r [m]"``: the coordinate a ``coord = "each"`` check is read on as written, with the
    metric's unit there (``"r"`` for a metric without one; None for another check, or one
    whose robot is not installed)."""
    if ch.get("coord") != EACH or not (cs := check_coords(ch)):
        return None
    name, unit = cs[0][0][0], cs[0][1][0]
    return name if unit in ("", "1") else f"{name} [{unit}]"


def coordinate_readings(ch: Check, measure: Callable[[Check], dict[str, Any]],
                        family: Sequence[Mapping[str, Any]] = ()) -> list[dict[str, Any]]:
    """The outcomes of a ``coord = "each"`` check on its other coordinates, one reading each,
    ``{reading: "on phi", value, holds[, missing], op, lo[, hi]}`` (named by the coordinate
    alone, so that the checks of a claim read on φ form one reading of it; the rule is the
    check's; ``measure(check) -> {value, holds[, missing]}``), then each reading of its
    phrase (``family``: :func:`bench.evaluation.readings.family`) on each of them too,
    ``"V1/after convergence on phi"`` (the phrase's readings apply to every
    coordinate, not only to the first); ``[]`` for another check."""
    from bench.evaluation.readings import read

    if ch.get("coord") != EACH or not (cs := check_coords(ch)):
        return []
    names, out = cs[0][0], []
    for j, n in enumerate(names):
        if j == 0:
            continue
        on = {**ch, "coord": j}
        for name, rc in [("", on), *((f"{r['name']} ", read(r, on)) for r in family
                                     if "missing" not in r)]:
            out.append({"reading": f"{name}on {n}", **measure(rc), "op": rc["op"],
                        "lo": rc["lo"], **({"hi": rc["hi"]} if rc["op"] == "between" else {})})
    return out
