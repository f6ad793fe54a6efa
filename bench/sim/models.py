"""The MJCF scenes compiled for a run: the model folder, the physics step and the friction's
time constant set at load (:func:`load_model`), one compiled model shared per configuration
(:func:`shared_model`), and the run-level integrators (docs/convergence.md)."""

from __future__ import annotations

import copy
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from bench.errors import ConfigError
from bench.resources import mjcf_dir
from bench.sim.activation import early_under_rk4

MJCF_DIR = mjcf_dir()  # the models of a checkout or of the installed wheel
#: the run-level key ``integrator`` -> MuJoCo's integrator (docs/convergence.md)
INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "rk4": mujoco.mjtIntegrator.mjINT_RK4,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
               "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}


def load_model(
    scene: Path, physics_dt: float, edit: Callable[[mujoco.MjSpec], None] | None = None,
    fixed_friction: bool = False,
) -> mujoco.MjModel:
    """Compile ``scene`` (optionally edited through ``MjSpec``) and set the physics step.

    A friction loss is a soft constraint with a time constant (engine notes M3): with
    ``fixed_friction`` the scene's, at every step (XY table, RT robot; docs/convergence.md);
    else, authored as ``2 * timestep``, it is rescaled to ``2 * physics_dt`` (the arms).

    Raises:
        ConfigError: ``fixed_friction`` and ``physics_dt`` above half the time constant
            (MuJoCo would clamp it to 2 steps: another friction model).
    """
    if edit is None:
        m = mujoco.MjModel.from_xml_path(str(scene))
    else:
        spec = mujoco.MjSpec.from_file(str(scene))
        edit(spec)
        try:
            m = spec.compile()
        except ValueError as exc:  # e.g. an inertia a perturbation made invalid
            raise ConfigError(f"{scene.name}: MuJoCo cannot compile the edited model "
                              f"({' '.join(str(exc).split())})") from None
    authored = m.opt.timestep
    m.opt.timestep = physics_dt
    fric_dof, fric_ten = m.dof_frictionloss > 0, m.tendon_frictionloss > 0
    if fixed_friction:
        tau = min(m.dof_solref[fric_dof, 0].min(initial=np.inf),
                  m.tendon_solref_fri[fric_ten, 0].min(initial=np.inf))
        if physics_dt > tau / 2 * (1 + 1e-9):
            raise ConfigError(f"physics_dt={physics_dt:g}: {scene.name}'s friction time "
                              f"constant {tau:g} s needs physics_dt <= {tau / 2:g} s "
                              f"(2 steps at least, engine notes M3)")
        return m
    m.dof_solref[fric_dof, 0] = m.dof_solref[fric_dof, 0] * physics_dt / authored
    m.tendon_solref_fri[fric_ten, 0] = m.tendon_solref_fri[fric_ten, 0] * physics_dt / authored
    return m


@lru_cache(maxsize=32)
def shared_model(
    scene: Path, physics_dt: float, edit: Callable[[mujoco.MjSpec], None] | None = None,
    fixed_friction: bool = False,
) -> mujoco.MjModel:
    """:func:`load_model`, compiled once per process and shared: treat it as read-only.

    A sweep builds hundreds of plants of a few configurations; compiling each costs ≈ 1.4 ms
    against ≈ 5 ms for a whole 3-s episode at 8 ms, so the plants share the compiled model.
    """
    return load_model(scene, physics_dt, edit, fixed_friction)


@lru_cache(maxsize=64)
def with_integrator(m: mujoco.MjModel, name: str) -> mujoco.MjModel:
    """A shared model (:func:`shared_model`) stepped by MuJoCo's integrator ``name`` (a key of
    :data:`INTEGRATORS`), copied once per process and shared, read-only like the model it
    copies. Under ``rk4`` the copy also computes every force from the current activation
    (``actearly`` cleared: under RK4 it is a one-step lead, :mod:`bench.sim.activation`).

    Copying a model costs ≈ 1 ms and the ``MjData`` of a new model ≈ 0.8 ms more: per episode
    of a sweep that is about 6 % of a 3-s episode at 8 ms, which the shared copy saves.
    """
    out = copy.copy(m)
    out.opt.integrator = INTEGRATORS[name]
    if name == "rk4":
        out.actuator_actearly[early_under_rk4(out)] = 0
    return out

