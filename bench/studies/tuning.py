"""Tuning by the criterion of appendix G, and the chattering limit of §5.4.2.

:func:`tune_table` runs a scenario at each value of one key and picks the one minimising

.. math::

    J_e = \\sum_{t_i \\ge 2\\,s} e_i^T W e_i, \\qquad W = I

(the errors on the controlled axes, App. G); ``python -m bench tune`` prints it
(:mod:`bench.cli.tune`). The chattering search raises ω0 in x until the run chatters
(:data:`bench.evaluation.metrics.CHATTER_LEVEL`) or diverges, per controller (§5.4.2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bench.evaluation.metrics import CHATTER_LEVEL
from bench.experiments.runid import RunId
from bench.experiments.scenarios import get_scenario
from bench.studies.registry import Job, Runner, study

#: the study name of a tuning table's runs (``tune__<scenario>__<key>=<value>__<controller>``)
TUNE = "tune"
#: the study name of the chattering search's runs
CHATTER = "chatter"
#: the chapter of the studies registered here
CHAPTER = "5"


def tune_table(scenario: str, controller: str, key: str, values: list[Any], runner: Runner,
               extra: dict[str, Any] | None = None, chapter: str = "") -> dict[str, Any]:
    """Run the values through ``runner``; return ``{"rows": [...], "best": value}`` (argmin
    of J_e).

    Args:
        scenario, controller: the run.
        key: the configuration key varied; ``values`` its values.
        runner: executes the jobs (:class:`bench.studies.registry.Runner`).
        extra: further keys set for every value (``--set`` of ``tune``).
        chapter: the chapter the runs are counted in (default: the scenario's).
    """
    if not callable(runner):
        raise TypeError(f"tune_table needs a runner (jobs -> rows), not {type(runner).__name__}; "
                        "bench.pipeline.pool.job_runner(folder) makes one")
    get_scenario(scenario)
    js = [Job(RunId(scenario, controller, TUNE, ((key, v),)), {**(extra or {}), key: v},
              f"{key}={v}", chapter) for v in values]
    rows = runner(js)
    table = []
    for v, r in zip(values, rows, strict=True):
        je = r["J_e"] if not r["diverged"] else math.inf
        table.append({"value": v, "J_e": je, "rms_error": r["rms_error"], "diverged": r["diverged"]})
    finite = [t for t in table if t["J_e"] is not None and math.isfinite(t["J_e"])]
    best = min(finite, key=lambda t: t["J_e"])["value"] if finite else None
    return {"scenario": scenario, "controller": controller, "key": key, "rows": table, "best": best}


def je_text(row: dict[str, Any]) -> str:
    """A grid row's J_e as text: the value (4 significant digits), ``diverged`` or
    ``undefined``."""
    if row["diverged"]:
        return "diverged"
    return "undefined" if row["J_e"] is None else f"{row['J_e']:.4g}"


def format_tune(res: dict[str, Any]) -> str:
    """The tuning table as text."""
    lines = [f"tune {res['scenario']} / {res['controller']}: {res['key']}",
             f"  {'value':>12s} {'J_e [m^2]':>12s}  rms error"]
    for t in res["rows"]:
        mark = " <- best" if t["value"] == res["best"] else ""
        je = je_text(t)
        rms = ", ".join(f"{x:.3g}" for x in t["rms_error"] if x is not None)
        lines.append(f"  {t['value']!s:>12s} {je:>12s}  {rms}{mark}")
    return "\n".join(lines)


#: J_e sums the errors from this time on (App. G) [s]
JE_FROM_S = 2.0


def je_defined(cfg: Mapping[str, Any]) -> tuple[bool, float]:
    """Whether an episode of ``cfg`` has samples at t >= :data:`JE_FROM_S` (so J_e exists),
    and the time of its last sample [s] (the harness records ``round(duration / Ts)``
    samples at ``k Ts``)."""
    ts = cfg["control_period"]
    last = (max(1, round(cfg["duration"] / ts)) - 1) * ts
    return last >= JE_FROM_S, last


@study("G-tuning", CHAPTER)
def tuning_study(folder: Path, runner: Runner) -> dict[str, Any]:
    """App. G / E.3–E.4: λ minimising J_e on the rigid table, diagonal and circle (Kelly)."""
    diag = tune_table("xy-exp-rigid-diagonal", "kelly", "lambda", [10.0, 20.0], runner,
                      chapter=CHAPTER)
    circ = tune_table("xy-exp-rigid-circle", "kelly", "lambda", [5.0, 10.0, 20.0], runner,
                      chapter=CHAPTER)
    return {"diagonal": diag, "circle": circ,
            "table": format_tune(diag) + "\n" + format_tune(circ)}


CHATTER_HZ = (2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0)

#: variants of the rigid-table search (claims C25, C47): name -> (table, configuration keys set
#: on top of the scenario, the keys that name the point in the run id). ``rigid-no-unmodelled``
#: switches off §5.3's unmodelled dynamics the plant has (motor/amplifier lag, harmonic
#: friction); ``rigid-4ms-dare`` samples at T_s = 4 ms with the Kalman gain from the discrete
#: Riccati equation (the report's fixed gains of App. F were designed for 8 ms; see
#: bench/sim/kalman.py, ``KalmanGain``), so the run id names only the sampling time.
CHATTER_VARIANTS: dict[str, tuple[str, dict[str, Any], tuple[str, ...]]] = {
    "rigid-no-unmodelled": ("rigid", {"motor_dynamics": False, "harmonic_friction": 0.0},
                            ("motor_dynamics", "harmonic_friction")),
    "rigid-4ms-dare": ("rigid", {"control_period": 0.004, "kalman_gain": "dare"},
                       ("control_period",)),
}


def _chatter_limit(table: str, c: str, runner: Runner, overrides: dict[str, Any] | None = None,
                   point: tuple[str, ...] = ()) -> dict[str, Any]:
    """One chattering search over :data:`CHATTER_HZ` on ``xy-exp-<table>-diagonal``.

    Returns ``{"limit_hz", "onset_hz", "rows"}``: the limit is the largest frequency below the
    first chattering one (None: the lowest chatters), the onset that first chattering frequency
    [Hz] (None: no frequency of the grid chatters, the onset lies above it). On the uniform grid
    a resolved limit is the onset minus one step, so two onsets differ by as much as the two
    limits; a limit at the grid's top is only a lower bound, an onset of None says so.
    """
    ov = overrides or {}
    sc = f"xy-exp-{table}-diagonal"
    js = [Job(RunId(sc, c, CHATTER, (("f", f), *((k, ov[k]) for k in point))),
              {**ov, "omega0": [f * 2 * math.pi, 4 * 2 * math.pi]}, f"f0x={f}", CHAPTER)
          for f in CHATTER_HZ]
    rows = runner(js)
    limit = onset = None
    table_rows = []
    for f, r in zip(CHATTER_HZ, rows, strict=True):
        ch = r["diverged"] or (r["chatter"][0] or 0.0) > CHATTER_LEVEL
        table_rows.append({"f0x_hz": f, "chatter": r["chatter"][0],
                           "diverged": r["diverged"], "chattering": ch})
        if ch:
            onset = f
            break
        limit = f
    return {"limit_hz": limit, "onset_hz": onset, "rows": table_rows}


def _chatter_line(name: str, c: str, res: dict[str, Any]) -> str:
    """One line of the study's text: the limit and each frequency's index."""
    return f"  {name:5s} {c:12s} limit {res['limit_hz']} Hz: " + ", ".join(
        f"{t['f0x_hz']:g}Hz={'div' if t['diverged'] else format(t['chatter'], '.3f')}"
        for t in res["rows"])


@study("chattering-limit", CHAPTER)
def chattering_study(folder: Path, runner: Runner) -> dict[str, Any]:
    """§5.4.2: the largest ω0x without chattering per controller, flexible and rigid table,
    and on the rigid table without the motor lag and harmonic friction and at T_s = 4 ms (§5.3,
    §5.5; claims C25, C47). The onset is the first chattering ω0x/2π (—: none on the grid).

    The variants are :data:`CHATTER_VARIANTS`. ω0y stays at 4·2π rad/s; a value chatters when
    the chattering index of u_x exceeds :data:`CHATTER_LEVEL` or the run diverges. The limit is
    the largest value below the first chattering one (the onset); results by
    ``"<table or variant>/<controller>"``.
    """
    out: dict[str, Any] = {}
    lines = [f"chattering limit (index of u_x > {CHATTER_LEVEL:g} or diverged), diagonal path"]
    for table in ("flex", "rigid"):
        for c in ("kelly", "slotine_li"):
            out[f"{table}/{c}"] = res = _chatter_limit(table, c, runner)
            lines.append(_chatter_line(table, c, res))
    for name, (table, ov, point) in CHATTER_VARIANTS.items():
        for c in ("kelly", "slotine_li"):
            out[f"{name}/{c}"] = res = _chatter_limit(table, c, runner, ov, point)
            lines.append(_chatter_line(name, c, res))
    out["table"] = "\n".join(lines)
    return out
