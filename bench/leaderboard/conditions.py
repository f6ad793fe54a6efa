"""The leaderboard's robots and standard conditions, as declared data.

A **robot entry** names a registered scenario (its nominal cell), fixed keys of every cell
(the episode length) and the Monte Carlo draw of its episodes (``KEY=DIST``,
:mod:`bench.mc.perturb`): each episode ``i`` of a cell draws from ``(seed, i)`` alone and every
law runs that same draw (paired). A **condition** says, per robot, what changes: configuration
keys, another registered scenario (the panda's vendor-model mismatch is the ``panda_real``
plant), or a torque limit as a stated fraction of the peak torque; or why it does not apply
(a robot without the key, or a condition already in the robot's nominal setup, like the
XY-table experiment's motor lag and one-sample delay of §5.3). :func:`cells` lists the cells
and the pairs left out with their reason, so the report can state both.

The values are chosen before any result (docs/leaderboard.md says why each one).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from bench.errors import UnknownNameError

#: the fraction of the peak torque (computed torque, true model, nominal cell) the torque
#: limit condition allows, per joint
TORQUE_FRACTION = 0.7
#: encoder counts per revolution and noise std [m or rad] of the sensor condition
ENCODER = {"observer": "filtered_difference", "encoder.counts": 4096, "encoder.noise": 1e-5}
#: every episode's plant draw: each body's mass ±10 % (uniform), unknown to the law
MASS_DRAW = ("plant.mass=uniform:0.1",)


@dataclass(frozen=True)
class RobotEntry:
    """A robot of the leaderboard.

    Attributes:
        name: short name (a column of the table), e.g. ``"puma"``.
        label: what the report calls it.
        scenario: its nominal cell's registered scenario.
        overrides: keys of every cell (the episode length ``duration`` [s]).
        perturb: the draw of every episode (``KEY=DIST``).
    """

    name: str
    label: str
    scenario: str
    overrides: dict[str, Any] = field(default_factory=dict)
    perturb: tuple[str, ...] = MASS_DRAW


@dataclass(frozen=True)
class Setting:
    """What a condition does on one robot: ``overrides`` on the nominal cell's, or another
    ``scenario`` (with its own ``perturb`` draw if given), or a torque limit of
    ``torque_fraction`` × the peak |τ| per joint of computed torque on the nominal cell."""

    overrides: dict[str, Any] = field(default_factory=dict)
    scenario: str | None = None
    perturb: tuple[str, ...] | None = None
    torque_fraction: float | None = None


@dataclass(frozen=True)
class Condition:
    """A standard condition: a name, one line, and per robot a :class:`Setting` or the
    reason it does not apply (a string)."""

    name: str
    description: str
    per_robot: dict[str, Setting | str]


ROBOTS = (
    # a digital controller at 1 ms (RK4 at 1 ms is converged on the RT robot's plants,
    # docs/convergence.md), not chapter 3's 0.25-ms stand-in for continuous time
    RobotEntry("rt", "RT robot (91.044 ch. 3)", "rt-equivalent",
               {"duration": 3.0, "control_period": 0.001, "physics_dt": 0.001}),
    RobotEntry("xy", "XY-table experiment (91.044 §5.4.1, rigid, diagonal)",
               "xy-exp-rigid-diagonal", {"duration": 3.0}),
    RobotEntry("puma", "PUMA 560", "puma-nominal-8ms", {"duration": 2.0}),
    RobotEntry("panda", "Franka Panda", "panda-nominal-8ms", {"duration": 2.0}),
)

_NO_PAYLOAD = "no payload key (its load is the link masses, drawn in every episode)"
_NO_LIMIT = "no declared drive torque limit"
_NO_VENDOR = "no identified plant to set against the vendor model"

CONDITIONS = (
    Condition("nominal", "the robot's nominal cell (arms: their model files' torque limits)",
              {r.name: Setting() for r in ROBOTS}),
    Condition("payload", "an unknown point mass on the flange (PUMA 2.5 kg, Panda 1.5 kg)",
              {"rt": _NO_PAYLOAD, "xy": _NO_PAYLOAD,
               "puma": Setting(scenario="puma-payload-8ms"),
               "panda": Setting(scenario="panda-payload-8ms")}),
    Condition("friction", "joint friction (RT: §3.4.3's Coulomb + viscous with its motor; XY: "
              "guide friction b = 1; arms: RTB's / Gaz et al.'s values, estimated)",
              {"rt": Setting(scenario="rt-motor-friction"),
               "xy": Setting({"xy_table.carriage_friction": 1.0}),
               "puma": Setting(scenario="puma-friction-8ms"),
               "panda": Setting(scenario="panda-friction-8ms")}),
    Condition("motor", "unmodelled actuator dynamics (RT: §3.4.2's DC motor; arms: 2 ms lag)",
              {"rt": Setting(scenario="rt-motor"),
               "xy": "in its nominal cell (τ_e = 2 ms, §5.3)",
               "puma": Setting(scenario="puma-motor-8ms"),
               "panda": Setting(scenario="panda-motor-8ms")}),
    Condition("vendor", "vendor-model mismatch: the panda_real plant (Gaz et al. 2019) against "
              "the vendor URDF, pick-and-place; the plant has no mass key, so each episode draws the "
              "initial estimates θ̂(0) = U(0.9, 1.1) × nominal (laws without estimates repeat)",
              {"rt": _NO_VENDOR, "xy": _NO_VENDOR, "puma": _NO_VENDOR,
               "panda": Setting(scenario="panda-real-pickplace-8ms",
                                perturb=("theta0_fraction=abs-uniform:0.9:1.1",))}),
    Condition("torque-limit", f"drive torque limited to {TORQUE_FRACTION:g} × the peak |τ| per "
              "joint of computed torque on the nominal cell",
              {"rt": _NO_LIMIT, "xy": _NO_LIMIT,
               "puma": Setting(torque_fraction=TORQUE_FRACTION),
               "panda": Setting(torque_fraction=TORQUE_FRACTION)}),
    Condition("sensors", "encoders of 4096 counts/rev with noise σ = 1e-5 (m or rad), "
              "filtered-difference velocity (XY: its Kalman observer and 2000 counts, plus "
              "the noise)",
              {"rt": Setting(dict(ENCODER)), "xy": Setting({"encoder.noise": 1e-5}),
               "puma": Setting(dict(ENCODER)), "panda": Setting(dict(ENCODER))}),
    Condition("delay", "one sample between measuring and applying the input (input_delay = 1)",
              {"rt": Setting({"input_delay": 1}), "xy": "in its nominal cell (§5.3)",
               "puma": Setting({"input_delay": 1}), "panda": Setting({"input_delay": 1})}),
)


@dataclass(frozen=True)
class Cell:
    """One robot × condition: the scenario, the fixed keys, the draw, the torque fraction."""

    robot: str
    condition: str
    scenario: str
    overrides: dict[str, Any]
    perturb: tuple[str, ...]
    torque_fraction: float | None = None

    @property
    def name(self) -> str:
        return f"{self.robot}__{self.condition}"


def _pick(items: tuple[Any, ...], names: list[str] | None, what: str) -> list[Any]:
    if not names:
        return list(items)
    known = {i.name: i for i in items}
    for n in names:
        if n not in known:
            raise UnknownNameError(what, n, list(known))
    return [known[n] for n in names]


def cells(robots: list[str] | None = None, conditions: list[str] | None = None,
          overrides: dict[str, Any] | None = None) -> tuple[list[Cell], list[tuple[str, str, str]]]:
    """The cells of the selected robots and conditions (all when None), robot by robot,
    and the pairs left out as ``(robot, condition, reason)``; ``overrides`` (e.g. a shorter
    ``duration``) are set in every cell after the robot's own.

    Raises:
        UnknownNameError: a robot or condition not declared here.
    """
    out, skipped = [], []
    for r in _pick(ROBOTS, robots, "robot"):
        for c in _pick(CONDITIONS, conditions, "condition"):
            s = c.per_robot.get(r.name, "not declared")
            if isinstance(s, str):
                skipped.append((r.name, c.name, s))
                continue
            out.append(Cell(r.name, c.name, s.scenario or r.scenario,
                            {**r.overrides, **s.overrides, **(overrides or {})},
                            s.perturb if s.perturb is not None else r.perturb,
                            s.torque_fraction))
    return out, skipped
