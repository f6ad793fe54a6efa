"""Checks of a resolved configuration against the run: rules that depend on values, and the
dimensions of per-axis and per-parameter keys.

Which owner reads a key is decided by :mod:`bench.experiments.merge`; the rules here are
the ones that depend on other values of the run. A key the user set (and not to its
default) must change the run:

- ``duration`` must be at least one ``control_period`` (a shorter one would still simulate
  one period, :func:`bench.experiments.episode.episode_setup`), whoever set it;
- ``beta`` needs ``omega0`` (it is the damping of the §5.3 design from ω0), and ``omega0``
  a law that declares a gain the design sets (``kv``, ``kp``, ``kd``, ``Lambda``: every
  built-in law does; an outside law with gains of its own names does not);
- ``kalman.q`` and ``kalman.r`` need ``kalman.gain = "dare"``;
- ``seed`` needs encoder noise (an observer other than ``ideal`` and ``encoder.noise`` > 0):
  the encoders' Gaussian noise is the only random draw of a run (:func:`seed_acts`; the
  perturbations of a Monte Carlo study are drawn from the study's seed, the excitations and
  the model check's poses from fixed ones);
- ``adapt = false``, ``theta0_fraction`` and ``theta0`` need an adaptive law, and with
  ``adapt = false`` the keys of the adaptation rule (Γ⁻¹, the SVD tuning, the robust
  modifications, ``aid_q``) act on nothing; ``theta0`` (absolute initial
  estimates, e.g. App. B.1's θ̂0 = [1, 1, 1]ᵀ) replaces ``theta0_fraction`` × nominal θ, so
  a ``theta0_fraction`` the user sets beside it does nothing;
- ``acceleration`` needs a law that uses :math:`\\ddot q`; ``acceleration = "observer"``
  needs an observer, whoever set it.

A per-axis key is a number or one value per axis; ``gamma_inv`` a number or one per
estimated parameter.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from bench.errors import ConfigError, OutOfRangeError
from bench.experiments.config import RUN, owners
from bench.experiments.design import DESIGNED


def _is_default(cfg: Mapping[str, Any], key: str) -> bool:
    return key in RUN and cfg[key] == RUN[key].default


def check_rules(cfg: Mapping[str, Any], explicit: Iterable[str], controllers: list[str]) -> None:
    """Refuse explicitly set keys that the run's other values make meaningless.

    Raises:
        ConfigError: naming the key and what it needs.
    """
    import controllers as ctrl_registry

    explicit = set(explicit)
    if cfg["duration"] < cfg["control_period"]:  # the loop would still run one period
        raise ConfigError(f"duration={cfg['duration']:g} s is shorter than one control period "
                          f"(control_period={cfg['control_period']:g} s): the run would "
                          f"simulate {cfg['control_period']:g} s; give duration >= "
                          f"control_period")
    if cfg["acceleration"] == "observer" and cfg["observer"] == "ideal":
        raise ConfigError("acceleration='observer' needs an observer (observer = kalman or "
                          "filtered_difference); with ideal sensing use 'engine' or 'none'")
    if "beta" in explicit and cfg["beta"] is not None and cfg["omega0"] is None:
        raise ConfigError("beta does nothing without omega0: it is the damping of the "
                          "§5.3 design from omega0")
    if "omega0" in explicit and cfg["omega0"] is not None and controllers and not any(
            DESIGNED & set(ctrl_registry.get(c).Params.specs()) for c in controllers):
        raise ConfigError(f"omega0 does nothing for {', '.join(controllers)}: the §5.3 design "
                          f"sets the gains {', '.join(sorted(DESIGNED))}, which "
                          f"{'it does' if len(controllers) == 1 else 'they do'} not declare")
    for key in ("kalman.q", "kalman.r"):
        if key in explicit and cfg.get("kalman.gain") != "dare":
            raise ConfigError(f"{key} does nothing with kalman.gain={cfg.get('kalman.gain')!r}: "
                              f"it applies with kalman.gain=dare")
    if "seed" in explicit and not _is_default(cfg, "seed") and not seed_acts(cfg):
        why = "observer=ideal" if cfg["observer"] == "ideal" else \
            f"encoder.noise={cfg.get('encoder.noise', 0.0):g}"
        raise ConfigError(f"seed does nothing with {why}: it seeds the encoder noise, the only "
                          f"random draw of a run (set observer=kalman or filtered_difference "
                          f"and encoder.noise > 0; a Monte Carlo study's episodes come from "
                          f"mc --seed)")
    if ("theta0_fraction" in explicit and not _is_default(cfg, "theta0_fraction")
            and cfg.get("theta0") is not None):
        raise ConfigError("theta0_fraction does nothing when theta0 is set: theta0 gives the "
                          "initial estimates θ̂(0) absolutely; set one or the other")
    if len(controllers) != 1:
        return
    (name,) = controllers
    cls = ctrl_registry.get(name)
    needs = {"adapt": (cls.adaptive, "adaptive controllers (adapt=false holds their "
                                     "estimates; a fixed-model law has none to hold)"),
             "theta0_fraction": (cls.adaptive, "adaptive controllers"),
             "theta0": (cls.adaptive, "adaptive controllers"),
             "acceleration": (cls.needs_acceleration, "controllers that use q̈ ("
                              + ", ".join(n for n, c in ctrl_registry.CONTROLLERS.items()
                                          if c.needs_acceleration) + ")")}
    for key, (ok, where) in needs.items():
        if key in explicit and not ok and not _is_default(cfg, key):
            raise ConfigError(f"{key} does nothing for controller {name}: it applies to {where}")
    if cls.adaptive and not cfg["adapt"]:
        idle = _adaptation_keys() & set(cls.Params.specs())
        for key in sorted(explicit):
            if key.startswith(f"{name}.") and key.split(".", 1)[1] in idle:
                raise ConfigError(f"{key} does nothing with adapt=false: it shapes the "
                                  f"adaptation rule of {name}, which adapt=false turns off "
                                  f"(the estimates stay at θ̂(0))")


def seed_acts(cfg: Mapping[str, Any]) -> bool:
    """Whether the run-level ``seed`` can change a run of this configuration: it seeds the
    encoders' Gaussian noise (:class:`~bench.sim.sensing.PositionSensor`), which needs
    encoders (an observer other than ``ideal``) and ``encoder.noise`` > 0."""
    return cfg["observer"] != "ideal" and float(cfg.get("encoder.noise") or 0.0) > 0.0


def _adaptation_keys() -> set[str]:
    """A law's keys that act only through its adaptation rule: the rule's gain Γ⁻¹, the SVD
    tuning (eq. 4.5.19), the robust modifications and the AID weight ``aid_q``."""
    from controllers.gains import Adaptation
    from controllers.robust import Robust
    from controllers.svd import SVDTuning

    return {*Adaptation.specs(), *SVDTuning.specs(), *Robust.specs(), "aid_q"}


def check_dimensions(cfg: Mapping[str, Any], n: int, p: int) -> None:
    """Per-axis keys: a number or ``n`` values; per-parameter keys: a number or ``p`` values.

    Raises:
        OutOfRangeError: naming the key and the lengths allowed.
    """
    own = owners()
    for key, v in cfg.items():
        if not isinstance(v, list) or key.startswith("plant."):
            continue  # the plant's lists are the robot's entries (bench.robots.perturbation)
        if key in RUN:
            shape = RUN[key].shape
        else:
            owner, sub = key.split(".", 1)
            shape = own[owner].specs()[sub].shape
        want = n if shape == "axis" else p if shape == "param" else None
        if want is not None and len(v) != want:
            what = "one per axis" if shape == "axis" else "one per parameter"
            raise OutOfRangeError(key, v, f"a scalar or a list of {want} values ({what})")
