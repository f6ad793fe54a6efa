"""The scenario registry: named configurations, each tied to a section and figures of a seed.

A scenario is a partial configuration (see :mod:`bench.config`) plus metadata. Sweeps vary one
key of a scenario over values (appendix B, E, G). Both are registered with decorators-free
calls :func:`scenario` and :func:`sweep` at import time of this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from bench.config import validate
from bench.errors import UnknownNameError

#: the controllers of the report's comparisons
REPORT_PAIR = ("kelly", "slotine_li")
#: every controller of the benchmark (Tar's controllers join when registered)
BASELINES = ("pd", "computed_torque")


@dataclass(frozen=True)
class Scenario:
    """A named configuration.

    Attributes:
        name: registry name, e.g. ``"rt-equivalent"``.
        section: the seed's section, e.g. ``"91.044 §3.4.1"``.
        figures: figure numbers it reproduces, e.g. ``("3.6", ..., "3.10")``.
        description: one line.
        config: the configuration keys it sets.
    """

    name: str
    section: str
    figures: tuple[str, ...]
    description: str
    config: dict[str, Any] = field(default_factory=dict)

    def effective(self, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        """The complete, validated configuration with ``overrides`` applied."""
        cfg = dict(self.config)
        cfg.update(overrides or {})
        return validate(cfg)


@dataclass(frozen=True)
class Sweep:
    """One key of a scenario varied over values (a figure family of an appendix).

    Attributes:
        name: registry name, e.g. ``"B1-lambda"``.
        scenario: base scenario.
        key: configuration key varied.
        values: the values.
        controllers: controllers run at every value.
        figures: figure numbers.
        extra: further keys set for the whole sweep.
    """

    name: str
    scenario: str
    key: str
    values: tuple[Any, ...]
    controllers: tuple[str, ...]
    figures: tuple[str, ...]
    extra: dict[str, Any] = field(default_factory=dict)


SCENARIOS: dict[str, Scenario] = {}
SWEEPS: dict[str, Sweep] = {}


def scenario(
    name: str, section: str, figures: tuple[str, ...], description: str, **config: Any
) -> Scenario:
    """Register a scenario (its configuration is validated now)."""
    sc = Scenario(name, section, figures, description, config)
    sc.effective()
    SCENARIOS[name] = sc
    return sc


def sweep(
    name: str,
    scenario_name: str,
    key: str,
    values: tuple[Any, ...],
    controllers: tuple[str, ...],
    figures: tuple[str, ...],
    **extra: Any,
) -> Sweep:
    """Register a sweep."""
    sw = Sweep(name, scenario_name, key, values, controllers, figures, extra)
    SWEEPS[name] = sw
    return sw


def get_scenario(name: str) -> Scenario:
    """Return the registered scenario ``name``."""
    if name not in SCENARIOS:
        raise UnknownNameError("scenario", name, SCENARIOS)
    return SCENARIOS[name]


# --- chapter 3: the RT robot --------------------------------------------------------------
# The report's chapter-3 simulations are continuous-time (AT-Matlab). They are sampled here at
# 1 ms = the physics step, the closest to continuous time; `rt-equivalent-8ms` shows what the
# harness default of 8 ms does to the same loop.
_RT = {"robot": "rt_robot", "trajectory": "rt_pick_place", "duration": 3.0,
       "control_period": 0.001}

scenario("rt-equivalent", "91.044 §3.4.1", ("3.6", "3.7", "3.8", "3.9", "3.10"),
         "RT robot, plant = controller model, λ = 25, 0 % initial estimates",
         **_RT, variant="equivalent", **{"lambda": 25.0})
scenario("rt-motor", "91.044 §3.4.2", ("3.11", "3.12", "3.13", "3.14", "3.15"),
         "RT robot with unmodelled DC-motor dynamics (3.15), λ = 10, 100 % initial estimates",
         **_RT, variant="motor", theta0_fraction=1.0, **{"lambda": 10.0})
scenario("rt-motor-friction", "91.044 §3.4.3", ("3.16", "3.17", "3.18", "3.19", "3.20",
                                                "3.21", "3.22"),
         "RT robot with motor dynamics and Coulomb + viscous friction, λ = 10, 0 % estimates",
         **_RT, variant="motor_friction", **{"lambda": 10.0})
scenario("rt-equivalent-8ms", "91.044 §3.4.1 at T_s = 8 ms", (),
         "rt-equivalent sampled at the harness default 8 ms (not in the report)",
         **{**_RT, "control_period": 0.008}, variant="equivalent", **{"lambda": 25.0})

# --- appendix B sweeps --------------------------------------------------------------------
sweep("B1-lambda", "rt-equivalent", "lambda", (10.0, 25.0, 50.0), ("kelly",),
      ("B.1", "B.2", "B.3", "B.4", "B.5"))
sweep("B1-theta0", "rt-equivalent", "theta0_fraction", (0.0, 0.5, 0.75), REPORT_PAIR,
      ("B.6", "B.7", "B.8", "B.9", "B.10"))
sweep("B1-gamma", "rt-equivalent", "gamma_inv", (50.0, 100.0, 200.0), REPORT_PAIR,
      ("B.11", "B.12", "B.13", "B.14", "B.15"))
sweep("B2-lambda", "rt-motor", "lambda", (10.0, 25.0, 50.0), ("kelly",),
      ("B.16", "B.17", "B.18", "B.19", "B.20"), theta0_fraction=0.0)
sweep("B2-theta0", "rt-motor", "theta0_fraction", (0.0, 1.0), REPORT_PAIR,
      ("B.21", "B.22", "B.23", "B.24", "B.25"))
sweep("B3-friction", "rt-motor-friction", "theta0_fraction", (0.0,), REPORT_PAIR,
      ("B.26", "B.27", "B.28", "B.29", "B.30", "B.31", "B.32"))
