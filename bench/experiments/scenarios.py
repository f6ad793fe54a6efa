"""The scenario registry: named configurations, each tied to a section and figures of a source document.

A scenario is a partial configuration (see :mod:`bench.experiments.config`) plus metadata:
its source section, the figures it reproduces and its report chapter. Sweeps vary one key of
a scenario over values (appendices B, E, G). A robot declares its own scenarios, sweeps and
chapter notes as plain data (:meth:`bench.robots.base.Robot.declarations`); this module
registers them when it is imported, robot by robot (by ``listing_rank``, then in the order
of registration); a user's are registered by calling :func:`scenario` and :func:`sweep`
anywhere (the registry has no list of robots or chapters).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from bench.errors import ConfigError, UnknownNameError
from bench.experiments.config import RUN
from bench.experiments.resolve import resolve, resolve_robot
from bench.experiments.runid import RunId
from bench.experiments.spec import RobotSpec, RunSpec
from bench.robots.base import ChapterNote, ScenarioDecl, SweepDecl, needs_extra


@dataclass(frozen=True)
class Scenario:
    """A named configuration.

    Attributes:
        name: registry name, e.g. ``"rt-equivalent"``.
        section: the source's section, e.g. ``"91.044 §3.4.1"``.
        figures: figure numbers it reproduces, e.g. ``("3.6", ..., "3.10")``.
        description: one line.
        config: the configuration keys it sets.
        by_controller: per-controller keys (e.g. §5.4.2's per-controller ω0).
        chapter: the report chapter it belongs to (``"3"``, ``"4"``, ``"5"``, ``"tar"``, or
            any label a user's scenario declares).
        controllers: the controllers the benchmark runs it with (empty: every registered
            one); ``run --controller`` runs it with any.
    """

    name: str
    section: str
    figures: tuple[str, ...]
    description: str
    config: dict[str, Any] = field(default_factory=dict)
    by_controller: dict[str, dict[str, Any]] = field(default_factory=dict)
    chapter: str = ""
    controllers: tuple[str, ...] = ()

    def run_id(self, controller: str) -> RunId:
        """The scenario's own run with ``controller``."""
        return RunId(self.name, controller)

    def effective(
        self, overrides: dict[str, Any] | None = None, controller: str | None = None
    ) -> RunSpec:
        """The run's specification: the scenario's keys (for every controller), then the
        controller's own keys of the scenario (e.g. §5.4.2's per-controller ω0), then the
        user's ``overrides`` (which must all be read by the run), resolved once
        (:func:`bench.experiments.resolve.resolve`).

        ``controller=None`` keeps every controller's keys (e.g. for ``config``); a scenario's
        run-level keys for one controller (e.g. ω0) are then left out: a run of one
        controller is resolved for that controller.
        """
        return resolve(self.layers(overrides, controller), controller)

    def robot(self, overrides: dict[str, Any] | None = None,
              controller: str | None = None) -> RobotSpec:
        """The robot of :meth:`effective`'s run, without resolving its laws or sensing."""
        return resolve_robot(self.layers(overrides, controller), controller)

    def layers(self, overrides: dict[str, Any] | None = None,
               controller: str | None = None) -> list[tuple[dict[str, Any], bool]]:
        """The configuration layers of a run (:meth:`effective`), lowest first."""
        layers: list[tuple[dict[str, Any], bool]] = [(self.config, False)]
        for c, keys in self.by_controller.items():
            if controller == c:
                layers.append((keys, False))
            elif controller is None:
                layers.append(({f"{c}.{k}": v for k, v in keys.items() if k not in RUN}, False))
        layers.append((overrides or {}, True))
        return layers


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
        chapter: the report chapter (default: the base scenario's).
    """

    name: str
    scenario: str
    key: str
    values: tuple[Any, ...]
    controllers: tuple[str, ...]
    figures: tuple[str, ...]
    extra: dict[str, Any] = field(default_factory=dict)
    chapter: str = ""

    def run_ids(self) -> list[RunId]:
        """The runs of the sweep: every value for every controller."""
        return [self.run_id(v, c) for v in self.values for c in self.controllers]

    def run_id(self, value: Any, controller: str) -> RunId:
        """The run of one value for one controller."""
        return RunId(self.scenario, controller, self.name, ((self.key, value),))


SCENARIOS: dict[str, Scenario] = {}
#: chapter -> a paragraph the report prints at the head of the chapter (its common settings)
CHAPTER_NOTES: dict[str, str] = {}


def chapter_note(chapter: str, text: str) -> None:
    """Declare the paragraph the report prints at the head of ``chapter``."""
    CHAPTER_NOTES[chapter] = " ".join(text.split())
SWEEPS: dict[str, Sweep] = {}


def scenario(
    name: str, section: str, figures: tuple[str, ...], description: str, *, chapter: str,
    **config: Any
) -> Scenario:
    """Register a scenario.

    ``by_controller={name: {key: value}}`` among the keywords gives per-controller overrides;
    every other keyword is a configuration key. The configuration is validated when it is
    first resolved (:meth:`Scenario.effective`), not here: resolving builds the robot (for an
    arm, its base-parameter model), which would cost every process that imports the registry
    seconds (a Dask worker, a short ``python -m bench list``); ``tests/test_experiments_scenarios.py``
    resolves every registered scenario.
    """
    by_controller: dict[str, dict[str, Any]] = config.pop("by_controller", None) or {}
    ctrls: tuple[str, ...] = tuple(config.pop("controllers", None) or ())
    sc = Scenario(name, section, figures, description, config, by_controller, chapter, ctrls)
    SCENARIOS[name] = sc
    return sc


def sweep(
    name: str,
    scenario_name: str,
    key: str,
    values: tuple[Any, ...],
    controllers: tuple[str, ...],
    figures: tuple[str, ...],
    chapter: str = "",
    **extra: Any,
) -> Sweep:
    """Register a sweep (its chapter defaults to its base scenario's)."""
    sw = Sweep(name, scenario_name, key, values, controllers, figures, extra,
               chapter or get_scenario(scenario_name).chapter)
    SWEEPS[name] = sw
    return sw


def get_scenario(name: str) -> Scenario:
    """Return the registered scenario ``name``."""
    if name not in SCENARIOS:
        raise unknown_scenario(name, "scenario", SCENARIOS)
    return SCENARIOS[name]


def unknown_scenario(name: str, kind: str, valid: Iterable[str]) -> ConfigError:
    """The error of an unknown scenario name: the extra to install when the name is one of an
    optional robot's (``panda-*`` without ``[arms]``), else the valid names."""
    missing = needs_extra(name)
    return ConfigError(missing) if missing is not None else UnknownNameError(kind, name, valid)


def register(decl: ScenarioDecl | SweepDecl | ChapterNote) -> None:
    """Register what a robot declares (:meth:`bench.robots.base.Robot.declarations`)."""
    if isinstance(decl, ScenarioDecl):
        scenario(decl.name, decl.section, decl.figures, decl.description, chapter=decl.chapter,
                 by_controller=decl.by_controller, controllers=decl.controllers, **decl.config)
    elif isinstance(decl, SweepDecl):
        sweep(decl.name, decl.scenario, decl.key, decl.values, decl.controllers, decl.figures,
              decl.chapter, **decl.extra)
    else:
        chapter_note(decl.chapter, decl.text)


def _register_robots() -> None:
    """Register every robot's declarations, by ``listing_rank`` (stable)."""
    from bench.robots import ROBOTS

    for cls in sorted(ROBOTS.values(), key=lambda r: r.listing_rank):
        for decl in cls.declarations():
            register(decl)


_register_robots()
