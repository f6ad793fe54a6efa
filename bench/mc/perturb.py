"""Perturbation specs ``KEY=DIST`` and their draws for one episode.

KEY is any configuration key the run accepts (checked by resolving a configuration with it,
:meth:`~bench.experiments.scenarios.Scenario.effective`). DIST is one of

- ``uniform:X``: nominal · (1 + U(−X, X)), 0 < X ≤ 1 (refused for a nominal value of 0:
  it would draw 0 every time);
- ``normal:S``: nominal · (1 + N(0, S²)), S > 0;
- ``abs-uniform:LO:HI``: U(LO, HI), absolute, LO < HI;
- ``choice:[a,b,c]``: one of a JSON list.

Per-axis (list) values are perturbed entry-wise, each entry with its own draw. Any
configuration key can be perturbed (initial estimates, gains, disturbance, encoder noise,
Kalman settings, ...), among them the plant's physical parameters ``plant.mass``,
``plant.friction``, ``plant.payload``, ... (:mod:`bench.robots.perturbation`): the resolved
configuration holds their full nominal lists (one scale per body or DOF of the robot), so a
relative distribution draws each entry.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from bench.errors import AdaptiveBenchError, ConfigError
from bench.experiments.config import SENSING_ALIASES
from bench.experiments.scenarios import Scenario
from bench.experiments.spec import RunSpec

FORMS = ("uniform:X (relative ±X·nominal, 0 < X <= 1)", "normal:S (relative σ, S > 0)",
         "abs-uniform:LO:HI (absolute, LO < HI)", "choice:[a,b,...] (a JSON list)")


@dataclass(frozen=True)
class Perturbation:
    """One parsed spec: ``key``, ``kind`` (uniform/normal/abs-uniform/choice), ``args``."""

    key: str
    kind: str
    args: tuple[Any, ...]
    text: str

    @property
    def relative(self) -> bool:
        return self.kind in ("uniform", "normal")


def _bad(key: str, text: str, why: str) -> ConfigError:
    return ConfigError(f"perturbation {key or '?'}: {text!r} {why}; allowed forms: KEY=DIST "
                       f"with DIST one of " + ", ".join(FORMS))


def _num(key: str, text: str, s: str) -> float:
    try:
        x = float(s)
    except ValueError:
        raise _bad(key, text, f"has {s!r}, not a number") from None
    if not math.isfinite(x):
        raise _bad(key, text, f"has a non-finite number {s!r}")
    return x


def parse(text: str) -> Perturbation:
    """Parse one ``KEY=DIST`` spec (syntax only; :func:`check` checks the key).

    Raises:
        ConfigError: malformed, naming the key and the allowed forms.
    """
    if not isinstance(text, str) or "=" not in text:
        raise _bad("", str(text), "is not KEY=DIST")
    key, dist = (s.strip() for s in text.split("=", 1))
    if not key:
        raise _bad("", text, "has no key")
    kind, _, rest = dist.partition(":")
    if kind == "uniform":
        x = _num(key, text, rest)
        if not 0 < x <= 1:
            raise _bad(key, text, "needs 0 < X <= 1")
        return Perturbation(key, kind, (x,), text)
    if kind == "normal":
        s = _num(key, text, rest)
        if s <= 0:
            raise _bad(key, text, "needs S > 0")
        return Perturbation(key, kind, (s,), text)
    if kind == "abs-uniform":
        parts = rest.split(":")
        if len(parts) != 2:
            raise _bad(key, text, "needs LO:HI")
        lo, hi = (_num(key, text, p) for p in parts)
        if not lo < hi:
            raise _bad(key, text, "needs LO < HI")
        return Perturbation(key, kind, (lo, hi), text)
    if kind == "choice":
        try:
            vals = json.loads(rest)
        except ValueError:
            raise _bad(key, text, "has no valid JSON list") from None
        if not isinstance(vals, list) or not vals:
            raise _bad(key, text, "needs a non-empty JSON list")
        return Perturbation(key, kind, tuple(vals), text)
    raise _bad(key, text, f"has an unknown distribution {kind!r}")


def canonical(key: str, cfg: RunSpec) -> str | None:
    """The name under which a resolved configuration holds ``key`` (``None``: not read)."""
    for k in (key, SENSING_ALIASES.get(key, key), f"{cfg.controller}.{key}",
              f"{cfg.get('robot')}.{key}"):
        if k in cfg:
            return k
    return None


def _probe(p: Perturbation, nominal: Any) -> Any:
    """A value of the distribution unlike the nominal one (a key set to its default is
    accepted by any run, so it would not tell whether the run reads the key)."""
    if p.kind == "choice":
        return next((v for v in p.args if v != nominal), p.args[0])
    if p.kind == "abs-uniform":
        lo, hi = p.args
        mid = (lo + hi) / 2
        return mid if mid != nominal else hi
    def scale(v: Any) -> Any:
        if isinstance(v, (list, tuple)):
            return [scale(x) for x in v]
        if isinstance(v, (int, np.integer)):
            return round(float(v) * 1.5)
        return float(v) * 1.001
    return scale(nominal)


def check(specs: list[Perturbation], scenario: Scenario, controllers: list[str],
          base: dict[str, Any], *, zero_ok: bool = False) -> dict[str, list[str]]:
    """Check every key by resolving the scenario with it for each controller.

    ``zero_ok``: accept a relative distribution of a key whose nominal value is 0 (the
    robustness study's groups, :mod:`bench.mc.claims.runs`: a factor of the group leaves a
    run whose nominal is 0, e.g. the θ̂(0) = 0 point of B2, at 0 by design; the group is
    refused when no run of it reads the key).

    Returns:
        key -> the controllers that read it (a draw of a key is applied to those only).

    Raises:
        ConfigError: a key no controller's run accepts (the resolver's refusal), a relative
            distribution of a key without a numeric nominal value or whose nominal value
            is 0 (every draw would be 0), a key given twice (or as an alias and its full
            name, ``lambda`` and ``kelly.lambda``), an absolute distribution (``abs-uniform``,
            ``choice``) that reaches a value the key refuses.
    """
    seen: set[str] = set()
    names: dict[str, str] = {}  # resolved name -> the spec's key (an alias and its full name)
    readers: dict[str, list[str]] = {}
    for p in specs:
        if p.key in seen:
            raise ConfigError(f"perturbation {p.key}: given twice")
        seen.add(p.key)
        errors: list[AdaptiveBenchError] = []
        readers[p.key] = []
        nominal, found, name = None, False, None
        for c in controllers:
            nom_cfg = scenario.effective(base, c)
            name = canonical(p.key, nom_cfg)
            if name is not None:
                nominal, found = nom_cfg[name], True
                break
        if found and p.relative and not _numeric(nominal):
            raise _bad(p.key, p.text, f"is relative but the nominal value is {nominal!r}; "
                       f"use abs-uniform or choice")
        if found and p.relative and not zero_ok and _all_zero(nominal):
            raise _bad(p.key, p.text, f"is relative but the nominal value is {nominal!r}: "
                       f"it would draw 0 in every episode; use abs-uniform or choice")
        if found:
            full = str(name) if p.key != name else p.key
            if full in names:
                raise ConfigError(f"perturbation {p.key}: the same key as perturbation "
                                  f"{names[full]} ({full}); give it once")
            names[full] = p.key
        probe = _probe(p, nominal) if found or not p.relative else 1.0
        for c in controllers:
            try:
                cfg = scenario.effective({**base, p.key: probe}, c)
            except AdaptiveBenchError as e:
                errors.append(e)
                continue
            if canonical(p.key, cfg) is not None:
                readers[p.key].append(c)
        if not readers[p.key]:
            if found and errors:  # the key is the runs', the probe value is not allowed
                raise ConfigError(f"perturbation {p.key}: {p.text!r} draws values the key "
                                  f"refuses ({errors[0]})")
            raise ConfigError(f"perturbation {p.key}: not a key of this study's runs "
                              f"({'; '.join(str(e) for e in errors) or 'not read'})")
        for v in _bounds(p):  # an absolute support reaching out of the key's range
            try:
                scenario.effective({**base, p.key: v}, readers[p.key][0])
            except AdaptiveBenchError as e:
                raise ConfigError(f"perturbation {p.key}: {p.text!r} reaches {v!r}, which the "
                                  f"key refuses ({e})") from None
    return readers


def _bounds(p: Perturbation) -> tuple[Any, ...]:
    """The values an absolute distribution reaches at its ends: LO and HI of abs-uniform,
    every value of choice; none for the relative ones (their draws are checked one by one)."""
    if p.kind == "abs-uniform":
        return tuple(p.args)
    if p.kind == "choice":
        return tuple(p.args)
    return ()


def _all_zero(v: Any) -> bool:
    """Whether every entry of a numeric nominal value is 0 (a relative draw of it is 0)."""
    if isinstance(v, (list, tuple)):
        return all(_all_zero(x) for x in v)
    return float(v) == 0.0


def _numeric(v: Any) -> bool:
    if isinstance(v, (list, tuple)):
        return len(v) > 0 and all(_numeric(x) for x in v)
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _draw_one(p: Perturbation, nominal: Any, rng: np.random.Generator) -> Any:
    if p.kind == "choice":
        return p.args[int(rng.integers(len(p.args)))]
    if isinstance(nominal, (list, tuple)):
        return [_draw_one(p, x, rng) for x in nominal]
    if p.kind == "abs-uniform":
        return float(rng.uniform(*p.args))
    f = 1.0 + (rng.uniform(-p.args[0], p.args[0]) if p.kind == "uniform"
               else rng.normal(0.0, p.args[0]))
    v = float(nominal) * float(f)
    if isinstance(nominal, (int, np.integer)):
        return round(v)
    return v


def draw(specs: list[Perturbation], nominal_cfg: RunSpec | dict[str, Any],
         rng: np.random.Generator) -> dict[str, Any]:
    """The overrides of one episode: one draw per spec, in spec order, from ``rng``.

    ``nominal_cfg`` gives the nominal values (relative distributions, shapes); a key it does
    not hold is drawn as a scalar (abs-uniform, choice).
    """
    out: dict[str, Any] = {}
    for p in specs:
        name = canonical(p.key, nominal_cfg) if isinstance(nominal_cfg, RunSpec) else (
            p.key if p.key in nominal_cfg else None)
        nominal = nominal_cfg.get(name) if name else None
        if p.relative and not _numeric(nominal):
            raise _bad(p.key, p.text, f"is relative but the nominal value is {nominal!r}")
        out[p.key] = _draw_one(p, nominal, rng)
    return out
