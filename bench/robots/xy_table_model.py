"""The XY-table's controller model (report 91.044 eqs. 4.1–4.2, or 5.1–5.2 in linear units),
built by Pinocchio from ``mjcf/xy_table/controller_model.xml``, and §5.1's model values."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from bench.sim.models import MJCF_DIR
from dynamics.model import FrictionColumn, PinocchioModel, ThetaDef


@lru_cache(maxsize=8)
def xy_model(lin: bool, s_x: float, s_y: float, harmonic: bool = False) -> PinocchioModel:
    """The XY-table's controller model (eqs. 4.1–4.2, or 5.1–5.2 in linear units, scale s).

    ``harmonic``: append the harmonic-friction columns θ5, θ6 of axes x, y,
    :math:`\\mathrm{sign}(\\dot q_i)\\sin(q_i/s_i)` (wheel angles φ1, φ3), the part
    :math:`W_0 a\\sin\\varphi\\,\\mathrm{sign}\\dot\\varphi` of §5.3's friction
    :math:`W(\\varphi) = W_0(1 + a\\sin\\varphi)`, linear in :math:`W_0 a` (claim C44)."""
    s = (s_x, s_y)
    theta = (
        ThetaDef("theta1", "kg" if lin else "kg m^2", (("wheel_1_equivalent", "Izz", 1 / s[0] ** 2),)),
        ThetaDef("theta2", "kg" if lin else "kg m^2", (("wheel_3_equivalent", "Izz", 1 / s[1] ** 2),)),
    )
    fu = "N" if lin else "N m"
    fric: tuple[FrictionColumn, ...] = (FrictionColumn("theta3", fu, 0, "coulomb"),
                                        FrictionColumn("theta4", fu, 1, "coulomb"))
    if harmonic:
        fric += (FrictionColumn("theta5", fu, 0, "harmonic"),
                 FrictionColumn("theta6", fu, 1, "harmonic"))
    coords = ("x_motor", "y_motor") if lin else ("phi1", "phi3")
    return PinocchioModel(MJCF_DIR / "xy_table" / "controller_model.xml", coords,
                          ("phi1", "phi3"), theta, fric, scale=s)


#: §5.1's linear controller model: θ1 [kg], θ2 [kg], θ3 [N], θ4 [N] (not the plant's values)
XY_THETA_CH5 = np.array([46.5, 4.3, 50.0, 15.0])
