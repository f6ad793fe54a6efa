"""The resolution of a run: configuration layers in, one :class:`~bench.experiments.spec.RunSpec`
out.

:func:`resolve` runs once per run, in this order:

1. merge the layers (:func:`bench.experiments.merge.merge`: run-level keys checked, the other
   keys routed to the owners that read them);
2. the time grid: a whole number of physics steps per control period;
3. the sensing parts' parameters (built: their keys checked);
4. the robot: its parameters and the plant's perturbation (built: checked), then the robot
   itself (built once: the run uses this one), which decides the variant, the trajectory,
   the nominal ``plant.*`` lists, the divergence bound, Γ⁻¹ and :math:`H(q_0)`;
5. the rules between values (:mod:`bench.experiments.applies`);
6. each controller's parameters: the §5.3 design applied (:func:`bench.experiments.design.apply`),
   the robot's Γ⁻¹ where the law leaves it ``None``, the model inertia :math:`H(q_0)` for a
   law that declares it takes it (:attr:`controllers.base.Controller.design_inertia`); then
   built (checked), and its initial estimates;
7. the dimensions of per-axis and per-parameter keys against the robot's model.

A value is checked once, by its owner: building an owner's ``Params`` is the check, and a
refusal names the key as it was given (``lambda``, ``kalman_q``) or as the design made it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from bench.experiments.applies import check_dimensions, check_rules
from bench.experiments.config import PLANT, RUN, SENSING, plain
from bench.experiments.design import apply, designed_gains
from bench.experiments.merge import Layer, Request, merge
from bench.experiments.spec import LawSpec, RobotSpec, RunSpec, SensingSpec, Timing
from bench.robots import Robot, get_robot
from bench.robots.perturbation import PlantParams, complete
from bench.sim.timing import substeps
from benchcore.errors import OutOfRangeError, ParameterError
from benchcore.params import Params
from controllers.guard import constructed
from controllers.registry import origin


def build(cls: type[Params], values: Mapping[str, Any], names: Mapping[str, str] | None = None,
          **extra: Any) -> Any:
    """An owner's parameters from its keys (without the prefix): building them checks them.

    Args:
        cls: the owner's ``Params``.
        values: the keys given (missing keys default).
        names: how each key was given, when not as ``owner.key`` (for the message).
        extra: fields set by the harness (a matrix such as :math:`H(q_0)`).

    Raises:
        ParameterError: naming the key as it was given.
    """
    try:
        return cls.from_config(dict(values), **extra)
    except ParameterError as exc:
        msg = str(exc)
        for sub, name in (names or {}).items():
            label = f"{cls.owner}.{sub}"
            if name != label and (msg.startswith((label + "=", label + ":"))
                                  or f"'{label}'" in msg):
                exc.args = (msg.replace(label, name, 1),)
                if isinstance(exc, OutOfRangeError):
                    exc.key = name
                break
        raise


def build_robot(config: Mapping[str, Any]) -> Robot:
    """The robot of a flat configuration (a resolved run's keys, or a stored run's record),
    configured with its own keys and the plant's (``plant.*``)."""
    cls = get_robot(config["robot"])
    own, plant = _section(config, cls.name), _section(config, "plant")
    return cls(build(cls.Params, own), config.get("variant"), config.get("trajectory"),
               config["physics_dt"]).perturb(build(PlantParams, plant).to_config())


def _section(config: Mapping[str, Any], owner: str) -> dict[str, Any]:
    pre = owner + "."
    return {k[len(pre):]: v for k, v in config.items() if k.startswith(pre)}


def _robot(req: Request) -> RobotSpec:
    """Step 4: the robot's parameters, the plant's, and the robot built from them."""
    run, name = req.run, req.run["robot"]
    cls = get_robot(name)
    params = build(cls.Params, req.given(name), req.given_names(name))
    plant = build(PlantParams, req.given("plant"), req.given_names("plant"))
    robot = cls(params, run["variant"], run["trajectory"], run["physics_dt"])
    robot.perturb(plant.to_config())
    return RobotSpec(name, robot.variant, robot.trajectory, params, plant, robot)


def _sensing(req: Request) -> SensingSpec:
    """Step 3: the encoders and the observer (none with ideal sensing)."""
    obs = req.run["observer"]
    parts = {o: build(SENSING[o], req.given(o), req.given_names(o))
             for o in ("encoder", obs) if obs != "ideal"}
    return SensingSpec(obs, req.run["acceleration"], **parts)


def _law(name: str, req: Request, design: Mapping[str, list[float]], robot: Robot,
         run: Mapping[str, Any]) -> tuple[LawSpec, dict[str, Any]]:
    """Step 6: one controller's parameters and initial estimates (and the values given)."""
    import controllers

    cls = controllers.get(name)
    specs, model = cls.Params.specs(), robot.model()
    values, names = apply(name, specs, req.given(name), design, req.explicit)
    names = {**req.given_names(name), **names}
    if "gamma_inv" in specs and values.get("gamma_inv", specs["gamma_inv"].default) is None:
        values["gamma_inv"] = list(robot.gamma_inv(model.p))
    extra = {cls.design_inertia: robot.H0()} if cls.design_inertia is not None else {}
    ref = origin(name)
    if ref is None:
        params = build(cls.Params, values, names, **extra)
    else:  # the user's parameter class: a failure is one line naming it
        params = constructed(f"{name} ({ref})", lambda: build(cls.Params, values, names, **extra))
    if cls.adaptive and run["theta0"] is not None:  # absolute (App. B.1's [1, 1, 1]ᵀ)
        theta0 = np.broadcast_to(np.asarray(run["theta0"], dtype=float), (model.p,)).copy()
    else:  # a fraction of the nominal θ, one number or one per parameter (App. B.3)
        frac = (run["theta0_fraction"] if cls.adaptive else 1.0 if cls.fixed_fraction is None
                else getattr(params, cls.fixed_fraction))
        theta0 = np.asarray(frac, dtype=float) * robot.theta_nominal()
    return LawSpec(name, cls, params, theta0, bool(run["adapt"])), values


def _record(req: Request, run: Mapping[str, Any], parts: Mapping[str, tuple[Params, Mapping]],
            robot: Robot) -> dict[str, Any]:
    """The flat configuration: run-level keys, then each owner's keys (the checked value of
    a key given, else its declared default), the plant's last (full nominal lists)."""
    out = {k: plain(v) for k, v in run.items()}
    for owner in req.active:
        if owner in PLANT:
            continue
        params, given = parts[owner]
        checked = params.to_config()
        for sub, spec in params.specs().items():
            out[f"{owner}.{sub}"] = checked[sub] if sub in given else plain(spec.default)
    out.update(complete(robot.plant_layout(), robot.plant_scales))
    return out


def resolve_robot(layers: Sequence[Layer], controller: str | None) -> RobotSpec:
    """Only the robot of the run :func:`resolve` would give (its step 4: the robot's and the
    plant's parameters, the robot built), without its laws or sensing: what a plant's
    coordinates and their units depend on (``bench/evaluation/coordinates.py``).

    Raises:
        ConfigError: the robot's keys cannot be built.
    """
    return _robot(merge(layers, controller))


def resolve(layers: Sequence[Layer], controller: str | None) -> RunSpec:
    """Resolve configuration layers into the specification of one run (see the module
    docstring).

    Args:
        layers: ``(mapping, explicit)`` pairs, later layers winning
            (:func:`bench.experiments.merge.merge`).
        controller: the run's controller (``None``: every controller's, e.g. for
            ``python -m bench config``).

    Raises:
        ConfigError: the configuration cannot run.
    """
    req = merge(layers, controller)
    run = dict(req.run)
    substeps(run["control_period"], run["physics_dt"])  # a whole number of physics steps
    sensing = _sensing(req)
    rob = _robot(req)
    robot = rob.built
    run["variant"], run["trajectory"] = rob.variant, rob.trajectory
    model = robot.model()
    check_dimensions({k: v for k, v in run.items() if k in RUN}, model.n, model.p)
    check_rules({**run, **({"kalman.gain": sensing.kalman.gain} if sensing.kalman else {}),
                 **({"encoder.noise": sensing.encoder.noise} if sensing.encoder else {})},
                req.explicit, list(req.scope))
    if run["divergence_bound"] is None:
        run["divergence_bound"] = robot.divergence_bound()
    design = (designed_gains(run["omega0"], run["beta"], robot.H0(), model.n)
              if run["omega0"] is not None else {})
    parts: dict[str, tuple[Params, Mapping[str, Any]]] = {rob.name: (rob.params,
                                                                     req.given(rob.name))}
    for o in ("encoder", sensing.observer):
        if getattr(sensing, o, None) is not None:
            parts[o] = (getattr(sensing, o), req.given(o))
    laws = []
    for c in req.scope:
        law, given = _law(c, req, design, robot, run)
        laws.append(law)
        parts[c] = (law.params, given)
    config = _record(req, run, parts, robot)
    # the owned keys after the design: it replaces the laws' default gains (whose lengths are
    # the RT robot's, kd = (150, 200/3)) with gains of the robot's n axes
    check_dimensions(config, model.n, model.p)
    timing = Timing(run["duration"], run["physics_dt"], run["control_period"],
                    run["input_delay"], run["integrator"])
    return RunSpec(req.controller, rob, tuple(laws), sensing, timing, run["seed"],
                   run["divergence_bound"], config, req.explicit)
