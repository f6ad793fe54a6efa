"""MuJoCo's RK4 and the activations it integrates exactly (docs/convergence.md, "RK4 and
exactly integrated activations").

MuJoCo integrates two activation types with the analytic integral of a first-order filter
with time constant :math:`\\tau` instead of a plain step: ``filterexact`` and the current of a
``dcmotor`` with inductance (:math:`\\tau = L/R`). For the one-step integrators this is the
exact solution over the step with the input (and the motor's velocity) held. MuJoCo's RK4
applies the same rule at the end of the step to the *combined* derivative
:math:`k = (k_1 + 2k_2 + 2k_3 + k_4)/6` of its four stages:

.. math::

    w_{t+h} = w_t + k\\,\\tau\\,(1 - e^{-h/\\tau}) \\quad\\text{instead of}\\quad
    w_{t+h} = w_t + h\\,k

(measured on MuJoCo 4.0.1: one RK4 step from a known state matches the left-hand rule to
7·10⁻⁹ of its 6·10⁻⁵ error; ``tests/test_sim_activation.py``). The factor differs from h by
:math:`h^2/(2\\tau)`, so the activation, and through the force the whole state, converges only
to first order (rt-motor: the current after 1 s of a held open-loop voltage is off by
6.3·10⁻³ A at 1 ms, halving with the step). :func:`rk4_scale` gives the factor that turns the
first rule into the second, :func:`corrected_steps` applies it after every physics step:
RK4 is then RK4 for these activations too (the same open loop agrees with a DOP853 solution
to 5·10⁻¹¹).

A second device of the one-step schemes, ``actearly`` (the force from the *next*
activation, MuJoCo's default for ``dcmotor``), is an O(h) lead under RK4: each stage's force
would be that of the activation one step ahead. :func:`early_under_rk4` names the actuators
whose flag :meth:`bench.sim.plant.Plant.use_integrator` clears under RK4, so that the force is
the continuous-time model's, e.g. :math:`\\tau = K i(t)` for eq. 3.15.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

RK4 = mujoco.mjtIntegrator.mjINT_RK4
_EXACT = (mujoco.mjtDyn.mjDYN_FILTEREXACT, mujoco.mjtDyn.mjDYN_DCMOTOR)


def _exact(m: mujoco.MjModel) -> NDArray[np.bool_]:
    """Actuators with one exactly integrated activation and nothing that clamps it: a
    ``filterexact`` filter, or a ``dcmotor`` whose only state is the current (no thermal or
    LuGre state, no current-rate limit ``dynprm[1]``), ``actlimited`` false."""
    dyn = m.actuator_dyntype
    one = (m.actuator_actnum == 1) & ~m.actuator_actlimited.astype(bool)
    fexact = dyn == mujoco.mjtDyn.mjDYN_FILTEREXACT
    motor = (dyn == mujoco.mjtDyn.mjDYN_DCMOTOR) & ~np.any(m.actuator_dynprm[:, 1:] != 0, axis=1)
    return one & (fexact | motor) & (m.actuator_dynprm[:, 0] > 0)


def early_under_rk4(m: mujoco.MjModel) -> NDArray[np.bool_]:
    """Per actuator: ``actearly`` set on a stateful actuator (a lead of one step under RK4)."""
    return m.actuator_actearly.astype(bool) & (m.actuator_actnum > 0)


def rk4_scale(m: mujoco.MjModel) -> tuple[NDArray[np.intp], NDArray[np.float64]] | None:
    """``(act indices, factors)`` that turn MuJoCo's RK4 increment of the exactly integrated
    activations into RK4's, :math:`h / (\\tau (1 - e^{-h/\\tau}))` each; None when the model
    is not stepped by RK4 or has no such activation (then ``mj_step`` is right as it is)."""
    if m.opt.integrator != RK4:
        return None
    ids = np.flatnonzero(_exact(m))
    if ids.size == 0:
        return None
    h, tau = m.opt.timestep, m.actuator_dynprm[ids, 0]
    return m.actuator_actadr[ids].astype(np.intp), h / (tau * -np.expm1(-h / tau))


def corrected_steps(m: mujoco.MjModel, d: mujoco.MjData, nstep: int,
                    scale: tuple[NDArray[np.intp], NDArray[np.float64]]) -> CorrectedSteps:
    """``nstep`` RK4 steps of ``d``, each activation increment of :func:`rk4_scale`'s
    actuators rescaled to RK4's :math:`h\\,k` after the step (the stages themselves are
    MuJoCo's: only the final update differs)."""
    return CorrectedSteps(m, d, nstep, *scale)


class CorrectedSteps:
    """The callable of :func:`corrected_steps`. It holds the model and the data themselves
    (no view into ``d``), so that a deep copy or a pickle of an episode (a Gymnasium env
    mid-episode) steps its own copy of the data."""

    def __init__(self, m: mujoco.MjModel, d: mujoco.MjData, nstep: int,
                 adr: NDArray[np.intp], fac: NDArray[np.float64]) -> None:
        self.m, self.d, self.nstep, self.adr, self.fac = m, d, nstep, adr, fac

    def __call__(self) -> None:
        m, d, adr, fac, step = self.m, self.d, self.adr, self.fac, mujoco.mj_step
        act = d.act
        for _ in range(self.nstep):
            a0 = act[adr]
            step(m, d)
            act[adr] = a0 + (act[adr] - a0) * fac
