"""The stiffest time scale of the Vehicle's explicit sub-steps: the yaw damper's viscous
band (model.md V-22). Its own module so that the parameter table can bound ``h_sub``
by it without importing the integrator."""

from __future__ import annotations

import math

from .parameter_set import VehicleParams

#: RK4 is stable on the negative real axis for h*|lambda| <= 2.785.
RK4_REAL_STABILITY = 2.785


def band_step_limit(params: VehicleParams) -> float:
    """Largest stable RK4 sub-step in the yaw damper's viscous band [s] (model.md V-22).

    Inside the band the truck's yaw relative to the much heavier carbody relaxes with
    time constant ``tau = I_Tz / c_o`` (inf if c_o = 0); RK4 needs ``h <= 2.785 tau``.
    """
    if params.c_o <= 0.0 or params.T_o <= 0.0:
        return math.inf
    return RK4_REAL_STABILITY * params.I_Tz / params.c_o
