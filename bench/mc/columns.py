"""The metric columns a Monte Carlo study summarises, one coordinate each, with their units.

``episodes.parquet`` holds one column per metric entry, named by the rule of
:func:`bench.evaluation.metric_fields.column_names` (``rms_error_after_1s[r]``,
``rms_effort[u1]``, ``theta_hat_final[theta1]``). ``python -m bench mc --metric NAME`` takes a
metric (all its columns) or one column (:func:`metric_columns`); a column whose value sums
different units (``J_e`` = Σ eᵀe, m² + rad² on the RT robot) is refused where the units
differ, so that no statistic adds metres to radians. No column of a study sums over
coordinates: the RMS error after 1 s is ``rms_error_after_1s[<coordinate>]``, one column per
coordinate with its unit (:func:`coordinate_columns`), and a comparison across coordinates
is a ratio per coordinate (dimensionless, :mod:`bench.mc.stats`). The units
(:func:`column_units`) are those of :mod:`bench.evaluation.metric_fields`, resolved for the
study's runs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from bench.errors import ConfigError

#: metric fields not stored per row (labels, and the wall time, which would make tables of
#: the same study differ)
SKIP = ("scenario", "label", "coords", "units", "theta_names", "theta_units", "input_units",
        "input_limits", "wall_time_s")
#: the metrics a study summarises when given none: its per-coordinate columns
DEFAULT_METRICS = ("rms_error_after_1s",)
#: the shortest run :func:`column_units` makes [s] (the lower bound of ``duration``)
PROBE_S = 0.01
#: index kinds whose columns are named by the run (``name[<entry>]``)
_LISTS = ("coordinate", "axis", "input", "estimate")


def column_units(scenario: str, controller: str,
                 overrides: dict[str, Any] | None = None) -> dict[str, str]:
    """The unit of every numeric metric column of a controller's rows (``""`` for a number
    without one), from a run of three control periods, at least :data:`PROBE_S` (names and
    units do not depend on the run's length). A column that sums over coordinates names each
    unit: ``"m + rad"``."""
    from bench.evaluation.metric_fields import field_docs, index_names, unit_of
    from bench.evaluation.metrics import compute
    from bench.experiments.episode import run_episode
    from bench.experiments.scenarios import get_scenario

    sc = get_scenario(scenario)
    ts = sc.effective(dict(overrides or {}), controller)["control_period"]
    cfg = sc.effective({**(overrides or {}), "duration": max(3 * ts, PROBE_S)}, controller)
    meta = compute(run_episode(cfg, controller), scenario).to_dict()
    out: dict[str, str] = {}
    for k, d in field_docs().items():
        if k in SKIP or d.index == "text":
            continue
        if d.index in _LISTS:
            for j, n in enumerate(index_names(k, meta)):
                out[f"{k}[{n}]"] = unit_of(k, meta, j)
        elif isinstance(meta.get(k), dict):
            out.update({f"{k}[{n}]": unit_of(k, meta) for n in meta[k]})
        elif d.index == "run" and not isinstance(meta.get(k), bool | str):
            out[k] = unit_of(k, meta)
    return out


def coordinate_columns(name: str, met: Mapping[str, Any]) -> dict[str, str]:
    """The columns of a per-coordinate metric of a metrics row and their units, in the
    coordinates' order: ``{"rms_error_after_1s[r]": "m", "rms_error_after_1s[phi]": "rad"}``
    on the RT robot (:func:`bench.evaluation.metric_fields.column_names`, ``unit_of``)."""
    from bench.evaluation.metric_fields import column_names, unit_of

    n = len(met[name]) if isinstance(met.get(name), list) else len(met["coords"])
    return {c: unit_of(name, met, j) for j, c in enumerate(column_names(name, met, n))}


def metric_columns(names: Sequence[str], units: dict[str, str]) -> list[str]:
    """The columns of ``--metric`` names: a column as it is (``rms_error_after_1s[r]``), a
    metric as all its columns (``rms_error_after_1s``: one per coordinate), in order, once.

    Args:
        names: metric names or columns.
        units: the unit of every column (:func:`column_units`).

    Raises:
        ConfigError: an unknown name (naming the metrics there are), or a column whose value
            sums different units (``J_e`` on the RT robot).
    """
    out: list[str] = []
    for name in names:
        cols = [name] if name in units else [c for c in units if c.startswith(f"{name}[")]
        if not cols:
            fields = sorted({c.split("[", 1)[0] for c in units})
            raise ConfigError(f"--metric {name!r}: no such metric of these runs; the metrics: "
                              f"{', '.join(fields)} (or one column, e.g. "
                              f"'rms_error_after_1s[<coordinate>]')")
        for c in cols:
            if " + " in units[c]:
                raise ConfigError(f"--metric {c!r} sums {units[c]}: take a metric per "
                                  f"coordinate (e.g. rms_error_after_1s, its columns)")
            if c not in out:
                out.append(c)
    return out
